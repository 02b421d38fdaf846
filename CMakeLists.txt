cmake_minimum_required(VERSION 3.25)
project(openplace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Installed binaries keep the run path of libraries outside the build tree
# (Debian's OpenBLAS lives in its own directory).
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH TRUE)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(OPENPLACE_BUILD_TESTS "Build the unit tests" ON)
option(OPENPLACE_BUILD_BENCH "Build the benchmarks" ON)
option(OPENPLACE_BUILD_FUZZ "Build the fuzz targets (libFuzzer with clang, else a driver that replays files)" ON)
# A comma-separated list for -fsanitize=, e.g. "address,undefined" or "thread"; empty: none.
set(OPENPLACE_SANITIZE "" CACHE STRING "Sanitizers for the whole build (-fsanitize=...)")

if(OPENPLACE_SANITIZE)
  # Every target, tests and fuzz targets included; a report is an error (no recovery), so a test
  # that triggers one fails. Frame pointers keep the reports' stacks readable at -O1 and above.
  add_compile_options(-fsanitize=${OPENPLACE_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${OPENPLACE_SANITIZE} -fno-sanitize-recover=all)
endif()

# Python bindings (python/, `import openplace`): on by default where Debian's python3 has its
# development headers, NumPy and pybind11 (python3-dev, python3-numpy, pybind11-dev), and not in
# sanitizer builds (the interpreter is not instrumented). The stage libraries are then compiled as
# position-independent code, so that the extension module can link them.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)  # where Debian's python3-* packages install, not a pyenv shim
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.6 CONFIG QUIET)
set(OPENPLACE_PYTHON_DEFAULT OFF)
if(Python3_Development.Module_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND AND NOT OPENPLACE_SANITIZE)
  set(OPENPLACE_PYTHON_DEFAULT ON)
endif()
option(OPENPLACE_PYTHON "Build the Python module (python/)" ${OPENPLACE_PYTHON_DEFAULT})
if(OPENPLACE_PYTHON)
  if(NOT (Python3_Development.Module_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "OPENPLACE_PYTHON needs python3-dev, python3-numpy and pybind11-dev (make deps installs them)")
  endif()
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# -Wno-restrict: GCC 12 reports false positives in std::string concatenation (GCC PR 105329).
# -Wno-missing-field-initializers: aggregates are built with their trailing defaults on purpose.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
pkg_check_modules(CURL REQUIRED IMPORTED_TARGET libcurl)
pkg_check_modules(LIBCRYPTO REQUIRED IMPORTED_TARGET libcrypto)
find_path(LZF_INCLUDE_DIR lzf.h PATH_SUFFIXES liblzf REQUIRED)
find_library(LZF_LIBRARY lzf REQUIRED)

if(OPENPLACE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # openplace serve; the hub tests' fake hub

# openplace_add_library(NAME SOURCES ... DEPS ... [PRIVATE_DEPS ...]): one CMake target per stage.
# DEPS are what its headers use (the stages below it, Eigen, nlohmann-json): users get them too;
# PRIVATE_DEPS only its sources (libpng, OpenBLAS, libcurl, ...): users link them, never include them.
function(openplace_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  if(ARG_PRIVATE_DEPS)
    target_link_libraries(${name} PRIVATE ${ARG_PRIVATE_DEPS})
  endif()
endfunction()

# openplace_add_test(NAME SOURCES ... DEPS ...): a GoogleTest executable run by ctest.
function(openplace_add_test name)
  if(NOT OPENPLACE_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    OPENPLACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OPENPLACE_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(src/openplace)
if(OPENPLACE_BUILD_TESTS)
  # The stage order of docs/ARCHITECTURE.md, checked against every #include and every CMake DEPS.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME Layering.IncludesFollowTheStageOrder
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/scripts/check_layering.py)
  endif()
endif()
if(OPENPLACE_PYTHON)
  add_subdirectory(python)
endif()

# `cmake --install build [--prefix P]`: the binary, the shipped data (found by
# the binary as ../share/openplace), the stage libraries and their headers.
include(GNUInstallDirs)
install(TARGETS openplace RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/openplace)
install(DIRECTORY src/openplace/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/openplace
        FILES_MATCHING PATTERN "*.h"
        PATTERN "testing" EXCLUDE PATTERN "cli" EXCLUDE PATTERN "fake_hub.h" EXCLUDE)
install(FILES ${PROJECT_BINARY_DIR}/src/openplace/util/generated/openplace/util/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/openplace/util)
install(TARGETS openplace_util openplace_geometry openplace_io openplace_synth openplace_segment openplace_plans
                openplace_snap openplace_hub openplace_encode openplace_detect openplace_eval openplace_select
                openplace_serve
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(OPENPLACE_BUILD_TESTS)
  add_test(NAME Install.IntoAPrefix
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/scripts/install_check.sh ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR})
endif()
if(OPENPLACE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(OPENPLACE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
