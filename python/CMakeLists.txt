# The Python module: python/openplace/ (the package) + _openplace (the
# extension), assembled in the build tree as ${PROJECT_BINARY_DIR}/python/openplace
# so that `PYTHONPATH=build/python python3 -c "import openplace"` works
# (docs/PYTHON.md). One binding file per stage.
pybind11_add_module(_openplace MODULE
  src/module.cc src/bind_io.cc src/bind_synth.cc src/bind_segment.cc src/bind_detect.cc src/bind_select.cc)
# The CLI library for what `openplace build` and `query` do around the stages
# (reading any input, the shipped calibration, the map's encoder).
target_link_libraries(_openplace PRIVATE openplace_cli_lib)
# pip install (setup.py) puts the extension where setuptools packs it.
set(OPENPLACE_PYTHON_OUTPUT_DIR "" CACHE PATH "Directory of the built extension module (default: build/python/openplace)")
set(OPENPLACE_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/openplace)
if(OPENPLACE_PYTHON_OUTPUT_DIR)
  set(OPENPLACE_PYTHON_PACKAGE_DIR ${OPENPLACE_PYTHON_OUTPUT_DIR})
endif()
set_target_properties(_openplace PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${OPENPLACE_PYTHON_PACKAGE_DIR})
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(openplace/${file} ${OPENPLACE_PYTHON_PACKAGE_DIR}/${file} COPYONLY)
endforeach()
add_custom_target(python DEPENDS _openplace openplace)

if(OPENPLACE_BUILD_TESTS)
  # One ctest per pytest file; each skips (exit 77) when pytest is missing.
  file(GLOB OPENPLACE_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${OPENPLACE_PYTHON_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME Python.${test_name}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_pytest.py ${test_file})
    set_tests_properties(Python.${test_name} PROPERTIES
      SKIP_RETURN_CODE 77 TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;OPENPLACE_BINARY=$<TARGET_FILE:openplace>;OPENPLACE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
