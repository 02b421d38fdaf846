openplace_add_library(openplace_eval
  SOURCES hungarian.cc segment_metrics.cc classify_metrics.cc plot.cc
  DEPS openplace_detect openplace_segment openplace_io openplace_util)
openplace_add_test(eval_test
  SOURCES hungarian_test.cc segment_metrics_test.cc classify_metrics_test.cc
  DEPS openplace_eval)
