# services/: the processes of the pipeline. Each folder holds a node class (the logic, on messages, no
# transport) and main.cc (configuration, transport, loop). Node libraries are also linked by the tests.
add_library(scrollgrid_service_nodes STATIC
  mapper/mapper_node.cc edt/edt_node.cc planner/planner_node.cc sim/sim_node.cc)
target_include_directories(scrollgrid_service_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_service_nodes PUBLIC scrollgrid::messages scrollgrid::flight PRIVATE scrollgrid_options)
