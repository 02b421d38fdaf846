openplace_add_library(openplace_snap
  SOURCES cameras.cc render.cc snap.cc
  DEPS openplace_io openplace_geometry openplace_util)
openplace_add_test(snap_test
  SOURCES snap_test.cc
  DEPS openplace_snap openplace_synth)
