cmake_minimum_required(VERSION 3.25)
project(rehabopt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(REHABOPT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(REHABOPT_BUILD_BENCH "Build the benchmarks (bench/: Google Benchmark, Orocos KDL)" ON)
# Optional back-ends: without one, `rehabopt` still names it and exits 3 with how to enable it.
option(REHABOPT_WITH_IPOPT "Build the Ipopt back-end (Debian: coinor-libipopt-dev)" ON)
option(REHABOPT_WITH_CERES "Build the Ceres back-end (Debian: libceres-dev)" ON)
if(REHABOPT_BUILD_TESTS AND NOT (REHABOPT_WITH_IPOPT AND REHABOPT_WITH_CERES))
  message(FATAL_ERROR "The test suite covers every back-end: configure with REHABOPT_BUILD_TESTS=OFF "
                      "when leaving one out.")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt 2.7 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Random's Sobol sequence
find_package(SQLite3 REQUIRED)  # the durable evaluation record
if(REHABOPT_WITH_CERES)
  find_package(Ceres 2.1 REQUIRED)
endif()
if(REHABOPT_WITH_IPOPT)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(Ipopt REQUIRED IMPORTED_TARGET ipopt>=3.11)
endif()

# A second configuration for the test suite (scripts/setup.sh test): AddressSanitizer and
# UndefinedBehaviorSanitizer over everything we compile; any report fails the test.
option(REHABOPT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer targets of the study loader and the points-file reader (Clang only; fuzz/).
option(REHABOPT_FUZZ "Build the libFuzzer targets (needs Clang and libfuzzer-14-dev)" OFF)
if(REHABOPT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(REHABOPT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "REHABOPT_FUZZ needs Clang (e.g. CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for the fuzzer, in every library
endif()

# Warnings for our own targets only; third-party headers come in as SYSTEM.
add_library(rehabopt_warnings INTERFACE)
target_compile_options(rehabopt_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(problems)
add_subdirectory(evaluators)
add_subdirectory(solvers)
add_subdirectory(engine)
add_subdirectory(cli)

if(REHABOPT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(REHABOPT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(fuzz)
endif()
