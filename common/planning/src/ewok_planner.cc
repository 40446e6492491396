#include "scrollgrid/planning/ewok_planner.h"

namespace scrollgrid::planning {

Result<EwokPlanner> EwokPlanner::create(const PlannerOptions& options) {
  if (Status s = options.validate(); !s) return s;
  return EwokPlanner(options);
}

RecedingHorizonPlanner::SolveOutput EwokPlanner::solve(const SolveInput& /*in*/) {
  SolveOutput out;
  out.x = currentFree();
  const OptimizerReport r = minimizeMma(cost_, &out.x, options_.optimizer);
  out.outcome = r.outcome;
  out.evaluations = r.evaluations;
  out.candidates = 1;
  (void)cost_.total(out.x.data(), nullptr, &out.cost);
  return out;
}

}  // namespace scrollgrid::planning
