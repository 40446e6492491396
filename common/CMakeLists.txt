# The algorithmic core depends on Eigen only; each module is one library target.
add_subdirectory(base)
add_subdirectory(grid)
add_subdirectory(occupancy)
add_subdirectory(edt)
add_subdirectory(sim)
add_subdirectory(planning)
add_subdirectory(flight)
# The pipeline's transport (not part of scrollgrid_core: the core runs without it).
add_subdirectory(transport)
add_subdirectory(messages)

# Everything of the core, for executables and tests.
add_library(scrollgrid_core INTERFACE)
target_link_libraries(scrollgrid_core INTERFACE scrollgrid::occupancy scrollgrid::edt scrollgrid::sim scrollgrid::planning
                      scrollgrid::flight)
