# The query server (openplace serve) on Debian's cpp-httplib.
openplace_add_library(openplace_serve
  SOURCES server.cc query_request.cc map_page.cc export.cc
  DEPS openplace_select openplace_detect openplace_encode openplace_io openplace_geometry openplace_util nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::HTTPLIB)
openplace_add_test(serve_test
  SOURCES server_test.cc
  DEPS openplace_serve PkgConfig::HTTPLIB)
