find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)

add_executable(rehabopt_bench bench_kernels.cpp)
target_include_directories(rehabopt_bench SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(rehabopt_bench PRIVATE rehabopt::engine benchmark::benchmark ${orocos_kdl_LIBRARIES} TBB::tbb
                                             rehabopt_warnings)
target_compile_definitions(rehabopt_bench PRIVATE REHABOPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
