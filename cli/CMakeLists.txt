add_executable(rehabopt main.cpp)
target_link_libraries(rehabopt PRIVATE rehabopt::engine CLI11::CLI11 rehabopt_warnings)
target_compile_definitions(rehabopt PRIVATE REHABOPT_VERSION="${PROJECT_VERSION}")
