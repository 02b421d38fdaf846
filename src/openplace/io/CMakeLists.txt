openplace_add_library(openplace_io
  SOURCES point_cloud.cc byte_stream.cc scalar.cc ply.cc pcd.cc xyz.cc read.cc mesh_sampling.cc png.cc layout.cc occupancy_map.cc room_types.cc safetensors.cc
  DEPS openplace_util openplace_geometry Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE_DEPS PNG::PNG ${LZF_LIBRARY})
target_include_directories(openplace_io PRIVATE ${LZF_INCLUDE_DIR})

openplace_add_test(io_test
  SOURCES ply_test.cc pcd_xyz_test.cc png_test.cc safetensors_test.cc
  DEPS openplace_io)
if(TARGET io_test)
  target_include_directories(io_test PRIVATE ${LZF_INCLUDE_DIR})
endif()
