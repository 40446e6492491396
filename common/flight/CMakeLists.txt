# common/flight: the core composed for one process: a flight through a simulated forest in simulated time
# (flight.h) and campaigns of flights (trials.h).
scrollgrid_module(flight
  SOURCES src/flight.cc src/trials.cc
  DEPS scrollgrid::edt_field scrollgrid::sim scrollgrid::planning)
