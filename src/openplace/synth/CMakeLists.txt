# The furniture catalogue is data (catalogue.json), compiled into the library
# so that the generator needs no file at run time.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/catalogue.json OPENPLACE_CATALOGUE_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS catalogue.json)
configure_file(catalogue_json.cc.in ${CMAKE_CURRENT_BINARY_DIR}/catalogue_json.cc @ONLY)
openplace_add_library(openplace_synth
  SOURCES catalogue.cc ${CMAKE_CURRENT_BINARY_DIR}/catalogue_json.cc walls.cc floorplan.cc double_height.cc furnish.cc scene.cc sampling.cc synth.cc topdown.cc
  DEPS openplace_io openplace_geometry openplace_util)
openplace_add_test(synth_test
  SOURCES synth_test.cc
  DEPS openplace_synth)
