openplace_add_library(openplace_plans
  SOURCES raster_plan.cc partition_openings.cc import.cc
  DEPS openplace_segment openplace_io openplace_geometry openplace_util)
openplace_add_test(plans_test
  SOURCES plans_test.cc
  DEPS openplace_plans openplace_synth)
