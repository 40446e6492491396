# NLopt from Debian (libnlopt-cxx-dev / libnlopt-dev): NLoptConfig.cmake provides NLopt::nlopt (or
# NLopt::nlopt_cxx); only the C API behind nlopt.hpp is used.
find_package(NLopt REQUIRED)
if(TARGET NLopt::nlopt)
  set(SCROLLGRID_NLOPT_TARGET NLopt::nlopt)
else()
  set(SCROLLGRID_NLOPT_TARGET NLopt::nlopt_cxx)
endif()

scrollgrid_module(planning
  SOURCES src/bspline.cc src/distance_field.cc src/reference.cc src/window_cost.cc src/optimizer.cc
          src/metrics.cc src/window_fit.cc src/planner.cc src/ewok_planner.cc src/corridor_search.cc
          src/guided_planner.cc src/committed_trajectory.cc src/planner_factory.cc
  DEPS scrollgrid::base Eigen3::Eigen ${SCROLLGRID_NLOPT_TARGET})
