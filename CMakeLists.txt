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

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt 2.7 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Random's Sobol sequence
find_package(PkgConfig REQUIRED)
pkg_check_modules(Ipopt REQUIRED IMPORTED_TARGET ipopt>=3.11)

# Warnings for our own targets only; third-party headers come in as SYSTEM.
add_library(rehabopt_warnings INTERFACE)
target_compile_options(rehabopt_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(problems)
add_subdirectory(evaluators)
add_subdirectory(solvers)
add_subdirectory(engine)
add_subdirectory(cli)

if(REHABOPT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
