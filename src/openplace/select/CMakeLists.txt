openplace_add_library(openplace_select
  SOURCES conformal.cc samples.cc calibration.cc calibration_file.cc query.cc scoring.cc temperature.cc set_metrics.cc query_json.cc score_lines.cc type_classifier.cc
  DEPS openplace_eval openplace_detect openplace_encode openplace_io openplace_util nlohmann_json::nlohmann_json)
openplace_add_test(select_test
  SOURCES conformal_test.cc calibration_test.cc scoring_test.cc temperature_test.cc set_metrics_test.cc type_classifier_test.cc
  DEPS openplace_select openplace_synth)
