openplace_add_library(openplace_detect
  SOURCES map.cc instructions.cc room_shape.cc
  DEPS openplace_encode openplace_snap openplace_segment openplace_io openplace_util)
openplace_add_test(detect_test
  SOURCES map_test.cc room_shape_test.cc
  DEPS openplace_detect openplace_synth)
