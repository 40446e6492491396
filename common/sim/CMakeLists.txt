scrollgrid_module(sim SOURCES src/forest.cc src/camera.cc src/scenario.cc DEPS scrollgrid::occupancy)
