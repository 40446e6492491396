#pragma once
// The planners by name, for the commands, the campaigns and the planner process: "ewok" (the faithful
// baseline of the thesis's experiments), "guided" (search-guided) or "safe" (guided with the safe stop,
// GuidedOptions::safe()). max_velocity_m_s sets the soft velocity limit. deterministic: no wall-clock budget
// binds, so outcomes do not depend on the machine's load (the guided planner's per-tick budget is lifted; its
// evaluation caps stay).

#include <memory>
#include <string>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/planner.h"

namespace scrollgrid::planning {

Result<std::unique_ptr<Planner>> makePlanner(const std::string& name, double max_velocity_m_s,
                                             bool deterministic);

}  // namespace scrollgrid::planning
