openplace_add_library(openplace_hub
  SOURCES model_hub.cc
  DEPS openplace_util nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::CURL PkgConfig::LIBCRYPTO)
# The test plays the hub with cpp-httplib on 127.0.0.1 (Debian: libcpp-httplib-dev).
if(TARGET PkgConfig::HTTPLIB)
  openplace_add_test(hub_test
    SOURCES model_hub_test.cc
    DEPS openplace_hub PkgConfig::HTTPLIB)
endif()
