# services/: the processes of the pipeline. Each folder holds a node class (the logic, on messages, no
# transport) and main.cc (configuration, transport, loop). Each node is its own library, with only what its
# process needs (the planner's: planning, the EDT and the messages; neither the simulator nor the flight
# harness, nor OpenCV); the tests link them all (scrollgrid_service_nodes).
function(scrollgrid_service_node name source)
  add_library(scrollgrid_${name}_node STATIC ${source})
  target_include_directories(scrollgrid_${name}_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(scrollgrid_${name}_node PUBLIC ${ARGN} PRIVATE scrollgrid_options)
endfunction()
# The occupancy mirror kept from the mapper's deltas and keyframes, one implementation for the EDT (its
# input) and the planner (the safe stop's seen-free space).
add_library(scrollgrid_occupancy_mirror STATIC mirror/occupancy_mirror.cc)
target_include_directories(scrollgrid_occupancy_mirror PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_occupancy_mirror PUBLIC scrollgrid::occupancy scrollgrid::edt scrollgrid::messages
                      PRIVATE scrollgrid_options)
scrollgrid_service_node(planner planner/planner_node.cc scrollgrid::planning scrollgrid::edt_field scrollgrid::messages
                        scrollgrid_occupancy_mirror)
scrollgrid_service_node(edt edt/edt_node.cc scrollgrid::edt scrollgrid::messages scrollgrid_occupancy_mirror)
scrollgrid_service_node(mapper mapper/mapper_node.cc scrollgrid::occupancy scrollgrid::messages)
scrollgrid_service_node(stereo stereo/stereo_node.cc scrollgrid::sim scrollgrid::messages)
scrollgrid_service_node(sim sim/sim_node.cc scrollgrid::flight scrollgrid::sim scrollgrid::messages)
# All nodes, and the chain that runs them in one process without transport (chain/node_chain.h).
add_library(scrollgrid_service_nodes STATIC chain/node_chain.cc)
target_include_directories(scrollgrid_service_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_service_nodes
                      PUBLIC scrollgrid_planner_node scrollgrid_edt_node scrollgrid_mapper_node scrollgrid_stereo_node
                             scrollgrid_sim_node scrollgrid::transport
                      PRIVATE scrollgrid_options)

# Shared by the mains: configuration, logging, signals, the bus (DDS + shared memory), health.
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
add_library(scrollgrid_service_runtime STATIC runtime/runtime.cc)
target_include_directories(scrollgrid_service_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_service_runtime PUBLIC scrollgrid::transport scrollgrid::messages yaml-cpp
                      spdlog::spdlog CLI11::CLI11 PRIVATE scrollgrid_options)

# build/bin/scrollgrid-<name> (targets service_<name>: scrollgrid_<name> are the core's libraries)
foreach(service sim stereo mapper edt planner)
  add_executable(service_${service} ${service}/main.cc)
  set_target_properties(service_${service} PROPERTIES OUTPUT_NAME scrollgrid-${service})
  target_include_directories(service_${service} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${service})
  target_link_libraries(service_${service} PRIVATE scrollgrid_${service}_node scrollgrid_service_runtime
                        scrollgrid_options)
endforeach()
