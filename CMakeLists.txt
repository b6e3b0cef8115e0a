# colibri: identification, tuning and flight runtime for velocity-commanded quadrotors.
cmake_minimum_required(VERSION 3.25)
project(colibri VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COLIBRI_WERROR "Treat compiler warnings as errors" OFF)
option(COLIBRI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COLIBRI_BENCH "Build the Google Benchmark programs in bench/" ON)
option(COLIBRI_TESTS "Build the test suite in tests/" ON)
option(COLIBRI_FUZZ "Build the libFuzzer targets in fuzz/ (clang; fuzz/run.sh)" OFF)

include(cmake/Warnings.cmake)
include(cmake/LinkCheck.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc calib3d imgcodecs)

add_subdirectory(core)
add_subdirectory(ardrone)
add_subdirectory(sim)
add_subdirectory(runtime)
add_subdirectory(simflight)
add_subdirectory(ident)
add_subdirectory(tuning)
add_subdirectory(report)
add_subdirectory(capture)
add_subdirectory(importers)
add_subdirectory(calibration)
add_subdirectory(emulator)
add_subdirectory(apps)

# What `colibri fly` needs to fly a real drone links neither the simulator, nor the reports (gnuplot),
# nor Ceres, nor NLopt.
foreach(runtime_lib colibri_flight colibri_estimation colibri_control colibri_missions colibri_vision colibri_ardrone)
  colibri_forbid_links(${runtime_lib} colibri_sim colibri_simflight colibri_report colibri_ident colibri_tuning Ceres::ceres
                       NLopt::nlopt)
endforeach()

if(COLIBRI_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(COLIBRI_FUZZ)
  add_subdirectory(fuzz)
endif()
if(COLIBRI_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
