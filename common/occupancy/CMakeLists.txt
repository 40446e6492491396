scrollgrid_module(occupancy
  SOURCES src/log_odds.cc src/camera.cc src/raycast.cc src/occupancy_grid.cc
  DEPS scrollgrid::grid)
