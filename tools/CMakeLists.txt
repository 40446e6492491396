find_package(CLI11 REQUIRED)
# build/bin/scrollgrid: the user-facing command (memory, demo, ...), one file per subcommand.
file(GLOB SCROLLGRID_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scrollgrid/*.cc)
add_executable(scrollgrid ${SCROLLGRID_CLI_SOURCES})
target_link_libraries(scrollgrid PRIVATE scrollgrid_core scrollgrid::transport scrollgrid::messages scrollgrid_service_nodes
                                         CLI11::CLI11
                                         scrollgrid_options)
