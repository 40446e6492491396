find_package(GTest REQUIRED)

# Shared test helpers: fixed seeds, scene generators, naive reference implementations.
file(GLOB SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(scrollgrid_test_support STATIC ${SUPPORT_SOURCES})
target_include_directories(scrollgrid_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scrollgrid_test_support PUBLIC scrollgrid_core GTest::gtest PRIVATE scrollgrid_options)

# One test binary per module of common/: tests/common/<module>/*_test.cc -> build/bin/test_<module>.
file(GLOB TEST_MODULES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/common ${CMAKE_CURRENT_SOURCE_DIR}/common/*)
foreach(module ${TEST_MODULES})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/${module}/*_test.cc)
  if(sources)
    add_executable(test_${module} ${sources})
    target_link_libraries(test_${module} PRIVATE scrollgrid_test_support GTest::gtest_main scrollgrid_options)
    if(TARGET scrollgrid::${module})  # modules outside scrollgrid_core (transport, messages)
      target_link_libraries(test_${module} PRIVATE scrollgrid::${module})
    endif()
    add_test(NAME ${module} COMMAND test_${module})
  endif()
endforeach()

# test_sim reads forest_gen's data (common/sim/data/forest_gen) and writes OctoMap trees with liboctomap.
if(TARGET test_sim)
  target_compile_definitions(test_sim PRIVATE SCROLLGRID_FOREST_GEN_DIR="${CMAKE_SOURCE_DIR}/common/sim/data/forest_gen")
  find_package(octomap REQUIRED)
  target_link_libraries(test_sim PRIVATE ${OCTOMAP_LIBRARIES})
  target_include_directories(test_sim SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
endif()
# test_sim parses the world files that common/sim writes (world_file_test.cc) with tinyxml2 itself.
if(TARGET test_sim)
  find_package(tinyxml2 REQUIRED)
  target_link_libraries(test_sim PRIVATE tinyxml2::tinyxml2)
endif()

# The services' node classes driven without transport: tests/services/*_test.cc -> build/bin/test_services.
file(GLOB SERVICE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/services/*_test.cc)
if(SERVICE_TESTS)
  add_executable(test_services ${SERVICE_TESTS})
  target_link_libraries(test_services PRIVATE scrollgrid_service_nodes scrollgrid_service_runtime
                                              scrollgrid_test_support GTest::gtest_main
                                              scrollgrid_options)
  add_test(NAME services COMMAND test_services)
endif()

# The pipeline's processes under supervisord (tests/integration): needs the service executables.
add_test(NAME integration COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/pipeline_test.sh
                                  $<TARGET_FILE:service_sim>)
set_tests_properties(integration PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
# The pipeline across two network namespaces (tools/two_hosts.sh); skipped where they cannot be made.
add_test(NAME two_hosts COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/two_hosts_test.sh
                                $<TARGET_FILE:service_sim>)
set_tests_properties(two_hosts PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

if(SCROLLGRID_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
