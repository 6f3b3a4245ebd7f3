find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)
if(NOT (REHABOPT_WITH_IPOPT AND REHABOPT_WITH_PAGMO))
  message(FATAL_ERROR "The benchmarks compare the tension LP and QP with Ipopt and pagmo's generations with "
                      "pagmo's own evaluator: configure with REHABOPT_BUILD_BENCH=OFF when leaving either out.")
endif()

add_executable(rehabopt_bench bench_kernels.cpp bench_pagmo.cpp ${PROJECT_SOURCE_DIR}/tests/ipopt_small_qp.cpp)
target_include_directories(rehabopt_bench SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_include_directories(rehabopt_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(rehabopt_bench PRIVATE rehabopt::engine benchmark::benchmark ${orocos_kdl_LIBRARIES} TBB::tbb PkgConfig::Ipopt Pagmo::pagmo
                                             rehabopt_warnings)
target_compile_definitions(rehabopt_bench PRIVATE REHABOPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
