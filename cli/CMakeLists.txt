# The command line's definition, shared by the executable and the generator of its man page
# and bash completion.
add_library(rehabopt_cli_definition STATIC app.cpp)
target_link_libraries(rehabopt_cli_definition PUBLIC rehabopt::engine CLI11::CLI11 PRIVATE rehabopt_warnings)

add_executable(rehabopt main.cpp)
target_link_libraries(rehabopt PRIVATE rehabopt_cli_definition rehabopt_warnings)

add_executable(rehabopt_cli_docs cli_docs.cpp)
target_link_libraries(rehabopt_cli_docs PRIVATE rehabopt_cli_definition rehabopt_warnings)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/rehabopt.1 ${CMAKE_CURRENT_BINARY_DIR}/rehabopt.bash
  COMMAND rehabopt_cli_docs ${CMAKE_CURRENT_BINARY_DIR}
  DEPENDS rehabopt_cli_docs
  COMMENT "Writing the man page and the bash completion from the command-line definition")
add_custom_target(rehabopt_cli_pages ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/rehabopt.1
                                                 ${CMAKE_CURRENT_BINARY_DIR}/rehabopt.bash)
