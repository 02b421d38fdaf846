openplace_add_library(openplace_encode
  SOURCES wordnet.cc wordnet_graph.cc walk_sum.cc lexical_encoder.cc encoder.cc lookup.cc clip_tokenizer.cc clip_model.cc clip_preprocess.cc clip_encoder.cc
  DEPS openplace_io openplace_util nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::PCRE2 PkgConfig::OPENBLAS)
openplace_add_test(encode_test
  SOURCES wordnet_test.cc walk_sum_test.cc lexical_encoder_test.cc lookup_test.cc clip_tokenizer_test.cc clip_fixture_test.cc
  DEPS openplace_encode)
# `#pragma omp simd` reductions in the CLIP kernels (no OpenMP runtime), and
# no trapping-math so that the clamps in FastExp if-convert and vectorise.
set_source_files_properties(clip_model.cc PROPERTIES COMPILE_OPTIONS "-fopenmp-simd;-fno-trapping-math")
