# services/: the processes of the pipeline. Each folder holds a node class (the logic, on messages, no
# transport) and main.cc (configuration, transport, loop). Node libraries are also linked by the tests.
add_library(scrollgrid_service_nodes STATIC
  mapper/mapper_node.cc edt/edt_node.cc planner/planner_node.cc sim/sim_node.cc stereo/stereo_node.cc
  chain/node_chain.cc)
target_include_directories(scrollgrid_service_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_service_nodes PUBLIC scrollgrid::messages scrollgrid::flight scrollgrid::transport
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
  target_link_libraries(service_${service} PRIVATE scrollgrid_service_nodes scrollgrid_service_runtime
                        scrollgrid_options)
endforeach()
