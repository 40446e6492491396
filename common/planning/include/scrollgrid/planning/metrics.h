#pragma once
// Trajectory metrics (REFERENCE.md, "Metrics"): the integral of squared jerk computed analytically from
// the spline (never by differencing sampled positions), path length, minimum clearance.

#include "scrollgrid/planning/bspline.h"
#include "scrollgrid/planning/distance_field.h"

namespace scrollgrid::planning {

struct TrajectoryMetrics {
  double duration_s = 0.0;
  double squared_jerk_integral_m2_s5 = 0.0;  // J = integral |p'''(t)|^2 dt (thesis eq. 5.3)
  double path_length_m = 0.0;
  double min_clearance_m = 0.0;       // NaN without a field
  double min_clearance_time_s = 0.0;  // where it occurs
};

// Arc length over [t0, t1]: 8-point Gauss-Legendre on 4 sub-intervals of every segment (relative error
// below 1e-9 on smooth speed profiles).
double pathLengthM(const UniformBspline& spline, double t0_s, double t1_s);

// Minimum of field distance over samples every step_s in [t0, t1] (both ends included).
double minClearanceM(const UniformBspline& spline, const DistanceField& field, double t0_s, double t1_s,
                     double step_s = 0.01, double* at_time_s = nullptr);

// All of the above over [t0, t1] (clamped to the spline's valid range); field may be null.
TrajectoryMetrics computeMetrics(const UniformBspline& spline, double t0_s, double t1_s,
                                 const DistanceField* field, double clearance_step_s = 0.01);

}  // namespace scrollgrid::planning
