openplace_add_library(openplace_select
  SOURCES conformal.cc calibration.cc
  DEPS openplace_eval openplace_detect openplace_encode openplace_util nlohmann_json::nlohmann_json)
target_compile_definitions(openplace_select PRIVATE OPENPLACE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
openplace_add_test(select_test
  SOURCES conformal_test.cc calibration_test.cc
  DEPS openplace_select openplace_synth)
