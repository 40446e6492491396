#include "scrollgrid/planning/optimizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include <nlopt.hpp>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {
namespace {

// Bounds the loop even without caps: MMA does not stop by itself on some degenerate inputs. Far above
// what a window of ewok's size needs (tens to a few hundred evaluations).
constexpr int kHardEvaluationCap = 20000;

struct Callback {
  const WindowCost* cost;
  int evaluations = 0;
};

double objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* cb = static_cast<Callback*>(data);
  ++cb->evaluations;
  const double v = cb->cost->total(x.data(), grad.empty() ? nullptr : grad.data());
  // A non-finite value or gradient (a broken distance field) would make MMA spin: stop instead.
  bool finite = std::isfinite(v);
  for (const double g : grad) finite = finite && std::isfinite(g);
  if (!finite) throw nlopt::forced_stop();
  return v;
}

}  // namespace

Status OptimizerOptions::validate() const {
  if (!(xtol_rel > 0.0) || !std::isfinite(xtol_rel)) return Status::invalid("xtol_rel must be > 0");
  if (!(max_time_s >= 0.0) || !std::isfinite(max_time_s)) return Status::invalid("max_time_s must be >= 0");
  if (max_evaluations < 0) return Status::invalid("max_evaluations must be >= 0");
  return Status::ok();
}

const char* optimizerOutcomeName(OptimizerOutcome outcome) {
  switch (outcome) {
    case OptimizerOutcome::kConverged:
      return "converged";
    case OptimizerOutcome::kTimeCap:
      return "time_cap";
    case OptimizerOutcome::kEvaluationCap:
      return "evaluation_cap";
    case OptimizerOutcome::kRoundoffLimited:
      return "roundoff_limited";
    case OptimizerOutcome::kFailed:
      return "failed";
  }
  return "unknown";
}

OptimizerReport minimizeMma(const WindowCost& cost, std::vector<double>* x, const OptimizerOptions& options) {
  SCROLLGRID_CHECK(static_cast<int>(x->size()) == cost.numVariables(), "minimizeMma: x has the wrong size");
  const auto t0 = std::chrono::steady_clock::now();
  OptimizerReport report;
  Callback cb{&cost};
  nlopt::opt opt(nlopt::LD_MMA, static_cast<unsigned>(x->size()));
  opt.set_lower_bounds(std::vector<double>(x->size(), -1e10));
  opt.set_min_objective(objective, &cb);
  opt.set_xtol_rel(options.xtol_rel);
  if (options.max_time_s > 0.0) opt.set_maxtime(options.max_time_s);
  opt.set_maxeval(options.max_evaluations > 0 ? std::min(options.max_evaluations, kHardEvaluationCap)
                                              : kHardEvaluationCap);
  const std::vector<double> start = *x;
  double minf = 0.0;
  try {
    const nlopt::result r = opt.optimize(*x, minf);
    report.nlopt_code = static_cast<int>(r);
    switch (r) {
      case nlopt::MAXTIME_REACHED:
        report.outcome = OptimizerOutcome::kTimeCap;
        break;
      case nlopt::MAXEVAL_REACHED:
        report.outcome = OptimizerOutcome::kEvaluationCap;
        break;
      default:
        report.outcome = OptimizerOutcome::kConverged;
        break;
    }
  } catch (const nlopt::roundoff_limited&) {
    // x holds the best point found; usable (the planner checks the result anyway).
    report.nlopt_code = static_cast<int>(nlopt::ROUNDOFF_LIMITED);
    report.outcome = OptimizerOutcome::kRoundoffLimited;
    minf = cost.total(x->data(), nullptr);
  } catch (const std::exception&) {
    report.nlopt_code = static_cast<int>(nlopt::FAILURE);
    report.outcome = OptimizerOutcome::kFailed;
    *x = start;
    minf = cost.total(x->data(), nullptr);
  }
  bool finite = std::isfinite(minf);
  for (const double v : *x) finite = finite && std::isfinite(v);
  if (!finite) {
    report.outcome = OptimizerOutcome::kFailed;
    *x = start;
    minf = cost.total(x->data(), nullptr);
  }
  report.cost = minf;
  report.evaluations = cb.evaluations;
  report.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace scrollgrid::planning
