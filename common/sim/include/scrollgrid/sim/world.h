#pragma once
// Forests from and to world files: forest_gen's Gazebo worlds (.world, .sdf) with its tree meshes, and
// OctoMaps (.bt) whose occupied leaves are the obstacles. forest_gen centres its square on the origin;
// here a forest covers [0, side]^2, so a world is moved by (side / 2, side / 2) on reading and back on
// writing, side being the whole metres that hold every tree (2 max(|x|, |y|) rounded up) or the OctoMap's
// bounds.

#include <string>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/forest.h"

namespace scrollgrid::sim {

// What a path's extension says it holds.
enum class WorldFormat { kSdf, kOctomap };
Result<WorldFormat> worldFormatOf(const std::string& path);

// Reads a world file into a forest of mesh trees (.world, .sdf) or of OctoMap leaves (.bt). An error names
// the file and what is wrong; nothing is returned for half a world.
Result<Forest> loadWorld(const std::string& path);

// Writes the forest's trees as a forest_gen world (cone trees as the mesh model of their shape) and links
// the tree models' directory beside it as models_low_res, so that Gazebo opens it there.
Status saveWorld(const std::string& path, const Forest& forest);

}  // namespace scrollgrid::sim
