#include "scrollgrid/planning/planner_factory.h"

#include <cmath>

#include "scrollgrid/planning/ewok_planner.h"
#include "scrollgrid/planning/guided_planner.h"

namespace scrollgrid::planning {

Result<std::unique_ptr<Planner>> makePlanner(const std::string& name, double max_velocity_m_s,
                                             bool deterministic) {
  if (!(max_velocity_m_s > 0.0) || !std::isfinite(max_velocity_m_s)) {
    return Status::invalid("planner: the maximum velocity must be positive and finite");
  }
  if (name == "ewok") {
    PlannerOptions o = PlannerOptions::ewok();
    o.cost.max_velocity_m_s = max_velocity_m_s;
    Result<EwokPlanner> p = EwokPlanner::create(o);
    if (!p) return p.status();
    return std::unique_ptr<Planner>(std::make_unique<EwokPlanner>(std::move(p).value()));
  }
  if (name == "guided" || name == "safe") {
    GuidedOptions o = name == "safe" ? GuidedOptions::safe() : GuidedOptions{};
    o.planner.cost.max_velocity_m_s = max_velocity_m_s;
    if (deterministic) o.time_budget_s = 1e3;  // never binds: the evaluation caps decide
    Result<GuidedPlanner> p = GuidedPlanner::create(o);
    if (!p) return p.status();
    return std::unique_ptr<Planner>(std::make_unique<GuidedPlanner>(std::move(p).value()));
  }
  return Status::invalid("unknown planner '" + name + "' (ewok, guided, safe)");
}

}  // namespace scrollgrid::planning
