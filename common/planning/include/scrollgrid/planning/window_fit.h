#pragma once
// Least-squares placement of a window's free points: the fallback's braking manoeuvre and the guided
// planner's initialisation from a searched path (docs/PLANNING.md).

#include <functional>
#include <vector>

#include "scrollgrid/planning/bspline.h"

namespace scrollgrid::planning {

// Free points (window points num_fixed ..; the fixed ones are kept) minimising
//   sum over samples |p(t) - target(t)|^2 + jerk_weight * integral |p'''|^2
// with 10 samples per segment from the first segment with a free point to the window's end (u = 1
// included). With rest_at_end the last min(free, order - 1) free points are one point, so the spline is at
// rest (every derivative zero) from the window's end on.
std::vector<Vector3> fitFreePoints(const UniformBspline& window, int num_fixed,
                                   const std::function<Vector3(double)>& target, double jerk_weight,
                                   bool rest_at_end);

// The fallback: brake to a stop along the window's current path. The free points are fitted (rest at
// end, jerk weight 1e-2 s^5 against creeping backwards on wiggly paths) to the braking motion q(t) = p(t_1 +
// s(t - t_1)), s(x) = x - x^2 / (2 T_b) for x < T_b, then T_b / 2, with t_1 the start of the first segment
// with a free point and
//   T_b = max(|p'(t_1)| / deceleration, 2 |P_last_fixed - p(t_1)| / |p'(t_1)|, dt):
// the fixed points carry the motion on to about the last fixed point (convex hull property), so the stop
// is never planned before it. The position and velocity at t_1 depend on fixed points only, so the
// manoeuvre starts exactly from the state the vehicle will have there.
std::vector<Vector3> brakingFreePoints(const UniformBspline& window, int num_fixed, double deceleration_m_s2);

// The safe stop's free points (PlannerOptions::safe_stop): every free point at the last fixed one, so the
// spline comes to rest there at the window's end: the shortest stop the fixed points allow, whatever
// path the free points held (a braking fit along a plan started from near rest would follow the plan).
std::vector<Vector3> restingFreePoints(const UniformBspline& window, int num_fixed);

}  // namespace scrollgrid::planning
