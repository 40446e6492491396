scrollgrid_module(grid SOURCES src/geometry.cc DEPS scrollgrid::base Eigen3::Eigen)
