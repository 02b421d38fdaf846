openplace_add_library(openplace_geometry
  SOURCES polygon.cc
  DEPS openplace_util Eigen3::Eigen)
openplace_add_test(geometry_test
  SOURCES polygon_test.cc
  DEPS openplace_geometry)
