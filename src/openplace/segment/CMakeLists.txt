openplace_add_library(openplace_segment
  SOURCES components.cc doors.cc floors.cc maps.cc region_detector.cc region_net.cc learned_detector.cc polygonize.cc open_plan.cc segment.cc overlay.cc sensor_frame.cc
  DEPS openplace_io openplace_geometry openplace_util
  PRIVATE_DEPS PkgConfig::OPENBLAS)
openplace_add_test(segment_test
  SOURCES segment_test.cc open_plan_test.cc sensor_frame_test.cc components_test.cc region_net_test.cc
  DEPS openplace_segment openplace_synth openplace_eval PkgConfig::OPENBLAS)
