scrollgrid_module(edt
  SOURCES src/multires_edt.cc src/edt_scan.cc src/edt_query.cc src/uniform_baseline.cc src/map_delta.cc
          src/distance_patch.cc
  DEPS scrollgrid::occupancy)
# The planner's view of the EDT (include/scrollgrid/edt/edt_field.h), header-only: its own target, so that
# the EDT does not depend on planning, and the planner service needs neither the flight harness nor the
# simulator for it.
add_library(scrollgrid_edt_field INTERFACE)
target_link_libraries(scrollgrid_edt_field INTERFACE scrollgrid::edt scrollgrid::planning)
add_library(scrollgrid::edt_field ALIAS scrollgrid_edt_field)
