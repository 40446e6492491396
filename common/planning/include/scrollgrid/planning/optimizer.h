#pragma once
// NLopt LD_MMA over a WindowCost, as ewok runs it (xtol_rel 1e-4, lower bounds -1e10, no other bound),
// plus the optional caps a real-time loop needs.

#include <cstdint>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/window_cost.h"

namespace scrollgrid::planning {

struct OptimizerOptions {
  double xtol_rel = 1e-4;
  double max_time_s = 0.0;  // wall-clock cap, 0: none (ewok)
  int max_evaluations = 0;  // 0: none (ewok)

  Status validate() const;
};

enum class OptimizerOutcome : std::uint8_t {
  kConverged,        // a tolerance was met
  kTimeCap,          // stopped by max_time_s; x is the best point found
  kEvaluationCap,    // stopped by max_evaluations; x is the best point found
  kRoundoffLimited,  // NLopt could not progress further; x is usable
  kFailed,           // NLopt error (invalid arguments, out of memory, ...) or a non-finite result
};

const char* optimizerOutcomeName(OptimizerOutcome outcome);

struct OptimizerReport {
  OptimizerOutcome outcome = OptimizerOutcome::kFailed;
  double cost = 0.0;
  int evaluations = 0;
  int nlopt_code = 0;  // nlopt::result, negative on failure
  double time_s = 0.0;

  bool usable() const { return outcome != OptimizerOutcome::kFailed; }
};

// Minimises cost from *x (the warm start) in place.
OptimizerReport minimizeMma(const WindowCost& cost, std::vector<double>* x, const OptimizerOptions& options);

}  // namespace scrollgrid::planning
