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
option(REHABOPT_WITH_PAGMO "Build the pagmo2 back-ends (Debian: libpagmo-dev)" ON)
# `mpirun ... rehabopt batch`: a batch handed out to MPI ranks. Without it, rehabopt still
# recognises mpirun and says how to enable it.
option(REHABOPT_WITH_MPI "Build MPI batches (Debian: libopenmpi-dev openmpi-bin)" ON)
if(REHABOPT_BUILD_TESTS AND NOT (REHABOPT_WITH_IPOPT AND REHABOPT_WITH_CERES AND REHABOPT_WITH_PAGMO AND REHABOPT_WITH_MPI))
  message(FATAL_ERROR "The test suite covers every back-end and MPI: configure with REHABOPT_BUILD_TESTS=OFF "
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
find_package(muparser 2.3 REQUIRED)  # derived parameters: expressions in study files
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(GLPK REQUIRED)  # the tension margin LP of robots with more than n + 1 cables
if(REHABOPT_WITH_CERES)
  find_package(Ceres 2.1 REQUIRED)
endif()
if(REHABOPT_WITH_PAGMO)
  find_package(pagmo 2.18 REQUIRED)
endif()
if(REHABOPT_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API from C++; not the removed C++ bindings
  find_package(MPI REQUIRED COMPONENTS CXX)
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

# Install directories (lib/, include/, share/...): known before the layers name them.
include(GNUInstallDirs)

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

# `cmake --install build --prefix P`: the executable with its man page and bash completion,
# the libraries and headers with a CMake package (find_package(rehabopt) from another
# project: tests/consumer/), the docs and the example studies.
include(CMakePackageConfigHelpers)
set(rehabopt_libraries rehabopt_problems rehabopt_evaluators rehabopt_solvers rehabopt_engine)
foreach(library IN LISTS rehabopt_libraries)
  string(REPLACE "rehabopt_" "" short ${library})
  set_target_properties(${library} PROPERTIES EXPORT_NAME ${short})
endforeach()
install(TARGETS ${rehabopt_libraries} EXPORT rehabopt-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rehabopt)
install(TARGETS rehabopt RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
foreach(layer problems evaluators solvers engine)
  # ceres_check.hpp is the library's own (it needs Ceres' headers, a private dependency).
  install(DIRECTORY ${layer}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rehabopt/${layer} FILES_MATCHING PATTERN "*.hpp"
          PATTERN "ceres_check.hpp" EXCLUDE)
endforeach()
install(FILES ${PROJECT_BINARY_DIR}/generated/engine/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rehabopt/engine)
set(rehabopt_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/rehabopt)
install(EXPORT rehabopt-targets NAMESPACE rehabopt:: DESTINATION ${rehabopt_cmake_dir})
configure_package_config_file(cmake/rehabopt-config.cmake.in ${PROJECT_BINARY_DIR}/rehabopt-config.cmake
                              INSTALL_DESTINATION ${rehabopt_cmake_dir} PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rehabopt-config-version.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rehabopt-config.cmake ${PROJECT_BINARY_DIR}/rehabopt-config-version.cmake
              cmake/FindGLPK.cmake
        DESTINATION ${rehabopt_cmake_dir})
install(FILES ${PROJECT_BINARY_DIR}/cli/rehabopt.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${PROJECT_BINARY_DIR}/cli/rehabopt.bash DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
        RENAME rehabopt)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY studies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/rehabopt/studies)
