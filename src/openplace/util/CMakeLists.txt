configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/openplace/util/version.h @ONLY)
openplace_add_library(openplace_util
  SOURCES logging.cc atomic_file.cc parallel.cc memory.cc mapped_file.cc
  DEPS Threads::Threads)
target_include_directories(openplace_util PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
openplace_add_test(util_test
  SOURCES logging_test.cc atomic_file_test.cc random_test.cc parallel_test.cc memory_test.cc enum_names_test.cc
  DEPS openplace_util)
