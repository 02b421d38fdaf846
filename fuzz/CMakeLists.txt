# Fuzz targets for every parser of outside input (docs/FUZZING.md).
#
# With clang and -DOPENPLACE_LIBFUZZER=ON each target links libFuzzer
# (bench/fuzz.sh builds and runs them so). Otherwise each links a small
# driver that replays files, and ctest replays the seed corpus of
# fuzz/corpus/<target>/, the committed bad inputs and every input the fuzzers
# ever failed on (fuzz/regressions/<target>/) through every target,
# under the build's sanitizers when OPENPLACE_SANITIZE is set.
option(OPENPLACE_LIBFUZZER "Link the fuzz targets with libFuzzer (clang only)" OFF)

add_library(openplace_fuzz_input STATIC fuzz_input.cc)
target_link_libraries(openplace_fuzz_input PUBLIC openplace_util)

set(OPENPLACE_FUZZ_TARGETS
  ply pcd xyz map_yaml map_image layout map calibration instructions score_lines
  tokenizer safetensors safetensors_index clip_config query_request)
set(fuzz_deps_ply openplace_io)
set(fuzz_deps_pcd openplace_io)
set(fuzz_deps_xyz openplace_io)
set(fuzz_deps_map_yaml openplace_io)
set(fuzz_deps_map_image openplace_io)
set(fuzz_deps_layout openplace_io)
set(fuzz_deps_map openplace_detect)
set(fuzz_deps_calibration openplace_select)
set(fuzz_deps_instructions openplace_detect)
set(fuzz_deps_score_lines openplace_select)
set(fuzz_deps_tokenizer openplace_encode)
set(fuzz_deps_safetensors openplace_io)
set(fuzz_deps_safetensors_index openplace_io)
set(fuzz_deps_clip_config openplace_encode)
set(fuzz_deps_query_request openplace_serve)

foreach(target IN LISTS OPENPLACE_FUZZ_TARGETS)
  set(exe fuzz_${target})
  if(OPENPLACE_LIBFUZZER)
    add_executable(${exe} ${target}_fuzz.cc)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${exe} ${target}_fuzz.cc replay_main.cc)
  endif()
  target_link_libraries(${exe} PRIVATE openplace_fuzz_input ${fuzz_deps_${target}})
  target_compile_definitions(${exe} PRIVATE OPENPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(OPENPLACE_BUILD_TESTS AND NOT OPENPLACE_LIBFUZZER)
    # Every target sees its own seeds and every committed bad input: a
    # reader must refuse another format's file as cleanly as a broken one.
    add_test(NAME Fuzz.Replay.${target}
             COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target} ${PROJECT_SOURCE_DIR}/tests/data/bad
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
  endif()
endforeach()
