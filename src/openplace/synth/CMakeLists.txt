openplace_add_library(openplace_synth
  SOURCES catalogue.cc walls.cc floorplan.cc double_height.cc furnish.cc scene.cc sampling.cc synth.cc topdown.cc
  DEPS openplace_io openplace_geometry openplace_util)
openplace_add_test(synth_test
  SOURCES synth_test.cc
  DEPS openplace_synth)
