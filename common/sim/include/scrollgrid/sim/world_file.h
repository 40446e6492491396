#pragma once
// Gazebo SDF world files in the format forest_gen writes (common/sim/data/forest_gen/worlds/*.world): read
// the trees of a world, and write trees as a world that Gazebo opens.
//
// What a forest_gen world is: SDF 1.4; <include>s of model://ground_plane and model://sun; one static
// <model name="forest"> with one <link name="treeN"> per tree holding <pose>x y 0 0 0 yaw</pose> and one
// <visual> and one <collision>, each <geometry><mesh><uri>file://models_low_res/TreeK.dae</uri>
// <scale>s s s</scale></mesh></geometry> (K = 1..6).
//
// Which links are trees (reading). A model "holds trees" when any of its links has <mesh> geometry. In such
// a model every link must be a tree, and a link that is not (no mesh geometry, a mesh that is not one of the
// six tree meshes, no <collision> mesh) is an error: forest_gen writes nothing else there, so such a link
// means a broken or hand-edited file, and skipping it would give a forest with a tree missing. A model none
// of whose links has mesh geometry (a box, a marker, a vehicle) is clearly not trees and is ignored, as are
// <include>s, lights, plugins and physics. Nested <model>s follow the same rule.
//
// What is refused (one message "NAME[:LINE]: [link 'L' of model 'M': ]reason", never a partial result):
// - NAME cannot be read; a NUL byte; an empty document; malformed XML (tinyxml2's line and error); a root
//   that is not <sdf> or more than one top-level element; no <world>, or more than one.
// - a tree link without <pose>, or a pose that is not 6 finite numbers, or with z, roll or pitch not 0
//   (forest_gen stands trees upright on the ground); a pose with a `relative_to` or `frame` attribute; a
//   non-zero <pose> on the model holding trees, on one of its ancestors, or on a tree's visual/collision
//   (the placements would not be in world coordinates).
// - a mesh uri whose file name is not exactly Tree1.dae .. Tree6.dae ("unknown mesh reference"); accepted
//   forms: file://models_low_res/TreeK.dae, model://<anything>/TreeK.dae, any path ending in /TreeK.dae
//   (and a bare TreeK.dae); surrounding whitespace is ignored.
// - a <scale> that is not 3 equal, finite, positive numbers (a missing <scale> is SDF's default 1 1 1).
// - visual and collision meshes that differ in mesh or scale; a tree link with more than one <visual>,
//   <collision>, <pose>, ...; two links of the same name in one model.
// - a world with no tree at all.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/tree_mesh.h"

namespace scrollgrid::sim {

// One tree of a world file as forest_gen places it, in the file's coordinates (forest_gen centres its
// square on the origin).
struct TreePlacement {
  int mesh = 0;  // 0..5 for models_low_res/Tree1.dae .. Tree6.dae
  Eigen::Vector2d position_m{0.0, 0.0};
  double yaw_rad = 0.0;
  double scale = 1.0;  // uniform
};

// Reads a forest_gen world: every link of every model whose collision geometry is one of the six tree
// meshes, in document order. Errors name `path`.
Result<std::vector<TreePlacement>> readWorldFile(const std::string& path);

// Writes the same format forest_gen writes (ground plane and sun includes, shadows off, one static model
// "forest", one link "treeN" per tree with visual and collision mesh file://models_low_res/TreeK.dae, and
// forest_gen's ODE physics block), so that Gazebo opens it with the models_low_res directory beside it.
// forest_gen's two rotors_simulator plugins (octomap, ROS interface) are left out: they need rotors and
// ROS, and Gazebo opens the world without them. Numbers are written in the shortest form that reads back
// to the same double, so readWorldFile(writeWorldFile(trees)) == trees bit for bit. Refuses (and writes
// nothing) an empty list or a tree with a mesh outside 0..5, a non-finite position or yaw, or a scale that
// is not finite and positive. The file is written beside `path` and renamed over it, so a failed write
// leaves no half file.
Status writeWorldFile(const std::string& path, const std::vector<TreePlacement>& trees);

// The same from / to a string (the file functions wrap these). `name_for_errors` starts every message.
Result<std::vector<TreePlacement>> parseWorld(std::string_view xml, std::string_view name_for_errors);
// Precondition (CHECK): the trees are ones writeWorldFile accepts.
std::string formatWorld(const std::vector<TreePlacement>& trees);

}  // namespace scrollgrid::sim
