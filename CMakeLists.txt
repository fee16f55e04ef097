cmake_minimum_required(VERSION 3.25)
# C and CXX both: PCL's CMake config probes the C compiler.
project(TalkingHeadStudio VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(THEAD_BUILD_TESTS "Build the unit and integration tests" ON)
option(THEAD_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(THEAD_BUILD_GUI "Build the Qt widgets and apps" ON)
option(THEAD_WERROR "Treat warnings in the project's own code as errors (CI)" OFF)
option(THEAD_BUILD_FUZZ "Build the libFuzzer targets (clang), everything under ASan + UBSan (scripts/fuzz.sh)" OFF)
set(THEAD_SANITIZE "" CACHE STRING "Build everything under sanitizers: address (ASan + UBSan) or thread (TSan); scripts/run-tests.sh --sanitize")
set_property(CACHE THEAD_SANITIZE PROPERTY STRINGS "" address thread)

if(THEAD_SANITIZE STREQUAL "address")
  # A UBSan report fails the test that made it (it does not print and go on).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(THEAD_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT THEAD_SANITIZE STREQUAL "")
  message(FATAL_ERROR "THEAD_SANITIZE is address, thread or empty, not \"${THEAD_SANITIZE}\"")
endif()

if(THEAD_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "THEAD_BUILD_FUZZ needs clang (CC=clang CXX=clang++; scripts/fuzz.sh sets them)")
  endif()
  # Every object instrumented for the fuzzer's coverage and checked by the sanitizers; a UBSan
  # report stops the run (a finding) instead of printing and going on.
  set(THEAD_FUZZ_FLAGS "-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer")
  set(CMAKE_C_FLAGS "${CMAKE_C_FLAGS} ${THEAD_FUZZ_FLAGS}")
  set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} ${THEAD_FUZZ_FLAGS}")
  add_link_options(-fsanitize=address,undefined)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(THEAD_RESOURCE_DIR ${CMAKE_SOURCE_DIR}/resources)
set(THEAD_SHARED_DATA_DIR ${CMAKE_SOURCE_DIR}/../shared/data)

include(cmake/TheadTargets.cmake)

# Libraries used by the core (no Qt anywhere in this list).
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Beast and Asio (core/service)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d objdetect)

add_subdirectory(core)
add_subdirectory(mesh)
if(THEAD_BUILD_GUI)
  add_subdirectory(widgets)
endif()
add_subdirectory(apps)

if(THEAD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(THEAD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(THEAD_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# The project's warnings on every executable of apps/, tests/ and bench/ (libraries get theirs
# in cmake/TheadTargets.cmake).
thead_warnings_under(apps)
if(THEAD_BUILD_TESTS)
  thead_warnings_under(tests TESTS)
endif()
if(THEAD_BUILD_BENCH)
  thead_warnings_under(bench TESTS)
endif()

# The layering is enforced here, not by convention: fails the configure step when a core or
# mesh library reaches Qt, or when mesh's OpenMesh/PCL dependencies leak into its interface.
thead_check_layers()
