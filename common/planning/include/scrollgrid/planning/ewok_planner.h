#pragma once
// The faithful baseline planner (ewok, Usenko et al. IROS 2017; REFERENCE.md "Planner"): one NLopt LD_MMA
// run of ewok's objective from the warm start (the last plan, shifted by one point with a copy of the
// last point appended). docs/PLANNING.md lists where it differs from ewok's code and why.

#include <memory>
#include <string_view>

#include "scrollgrid/planning/planner.h"

namespace scrollgrid::planning {

class EwokPlanner final : public RecedingHorizonPlanner {
 public:
  static Result<EwokPlanner> create(const PlannerOptions& options = PlannerOptions::ewok());

  std::string_view name() const override { return "ewok"; }
  std::unique_ptr<Planner> clone() const override { return std::make_unique<EwokPlanner>(*this); }

 private:
  explicit EwokPlanner(const PlannerOptions& options) : RecedingHorizonPlanner(options) {}
  SolveOutput solve(const SolveInput& in) override;
};

}  // namespace scrollgrid::planning
