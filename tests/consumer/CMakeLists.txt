# A program outside rehabopt's source tree, built against the installed package
# (tests/install_and_consume.sh): find_package(rehabopt) and one target to link.
cmake_minimum_required(VERSION 3.25)
project(rehabopt_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(rehabopt 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE rehabopt::engine)
target_compile_definitions(consumer PRIVATE PACKAGE_VERSION="${rehabopt_VERSION}"
                                            PACKAGE_EXECUTABLE="${rehabopt_EXECUTABLE}")
