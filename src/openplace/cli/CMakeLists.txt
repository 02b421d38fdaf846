openplace_add_library(openplace_cli_lib
  SOURCES terminal.cc shipped_data.cc synth_command.cc info_command.cc demo_command.cc segment_command.cc eval_command.cc snap_command.cc build_command.cc select_command.cc import_command.cc embed_command.cc model_command.cc features_command.cc serve_command.cc
  DEPS openplace_serve openplace_hub openplace_plans openplace_select openplace_detect openplace_eval openplace_encode openplace_segment openplace_synth openplace_io openplace_geometry openplace_util CLI11::CLI11)
target_compile_definitions(openplace_cli_lib PRIVATE OPENPLACE_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
add_executable(openplace main.cc)
target_link_libraries(openplace PRIVATE openplace_cli_lib)
set_target_properties(openplace PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
openplace_add_test(cli_test
  SOURCES cli_test.cc
  DEPS openplace_cli_lib)
if(TARGET cli_test)
  target_compile_definitions(cli_test PRIVATE OPENPLACE_BINARY="$<TARGET_FILE:openplace>")
  if(TARGET PkgConfig::HTTPLIB)  # model fetch against a local hub
    target_link_libraries(cli_test PRIVATE PkgConfig::HTTPLIB)
    target_compile_definitions(cli_test PRIVATE OPENPLACE_HAVE_HTTPLIB=1)
  endif()
  add_dependencies(cli_test openplace)
endif()
if(OPENPLACE_BUILD_TESTS)
  find_program(SYSTEM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(SYSTEM_PYTHON3)
    add_test(NAME Open3D.ReadsSynthPly
             COMMAND ${SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/scripts/open3d_reads_synth.py $<TARGET_FILE:openplace>)
    set_tests_properties(Open3D.ReadsSynthPly PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  endif()
endif()
