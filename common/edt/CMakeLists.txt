scrollgrid_module(edt
  SOURCES src/multires_edt.cc src/edt_scan.cc src/edt_query.cc src/uniform_baseline.cc src/map_delta.cc
          src/distance_patch.cc
  DEPS scrollgrid::occupancy)
