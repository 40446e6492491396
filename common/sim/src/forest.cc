#include "scrollgrid/sim/forest.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

#include "scrollgrid/sim/mesh_scene.h"
#include "scrollgrid/sim/octomap_world.h"

namespace scrollgrid::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Six tree shapes at scale 1 inside REFERENCE.md's ranges (height 9.5-14.8 m, trunk radius 0.21-0.41 m,
// crown base 1.4-3.7 m, crown radius 2.5-5.3 m), combined so that the mean obstacle radius over
// s ~ U(0.3, 1) and uniform shapes is 0.245 / 0.458 / 0.880 m at 0.5 / 1.0 / 1.5 m height, against
// forest_gen's 0.25 / 0.46 / 0.87 m (checked in forest_test.cc). forest_gen's meshes are not available, so
// these numbers are what ties our trees to the thesis's.
constexpr TreeShape kShapes[kNumTreeShapes] = {
    {9.5, 0.34, 1.4, 4.9},  {10.6, 0.35, 2.5, 2.5}, {11.7, 0.21, 3.7, 5.3},
    {12.7, 0.41, 3.5, 3.2}, {13.8, 0.41, 3.1, 4.0}, {14.8, 0.35, 3.7, 4.4},
};

struct Interval {
  double lo = -kInf, hi = kInf;
  bool empty() const { return lo > hi; }
};

// Parameters t where z(t) = o.z + t d.z lies in [z_lo, z_hi].
Interval slab(double o, double d, double z_lo, double z_hi) {
  if (std::abs(d) < 1e-15) return (o >= z_lo && o <= z_hi) ? Interval{} : Interval{1.0, 0.0};
  double t0 = (z_lo - o) / d, t1 = (z_hi - o) / d;
  if (t0 > t1) std::swap(t0, t1);
  return {t0, t1};
}

// Entry of the ray into a convex set given as the intersection of two intervals: the first t >= 0 inside,
// and which interval set the entry (true: a, false: b). nullopt when the ray misses within t_max.
struct Entry {
  double t;
  bool from_a;
  bool inside;  // the origin already lies inside
};
std::optional<Entry> enter(const Interval& a, const Interval& b, double t_max) {
  const double lo = std::max(a.lo, b.lo), hi = std::min(a.hi, b.hi);
  if (lo > hi || hi < 0.0) return std::nullopt;
  if (lo <= 0.0) return Entry{0.0, a.lo >= b.lo, true};
  if (lo > t_max) return std::nullopt;
  return Entry{lo, a.lo >= b.lo, false};
}

// The trunk: the solid cylinder rho <= r, 0 <= z <= h (lateral surface and both caps). Entry of the ray, or
// nullopt when it misses within t_max; trunkNormal gives the normal there.
std::optional<Entry> trunkEntry(const Tree& tr, const Point3& o, const Point3& d, double t_max) {
  const Eigen::Vector2d oc = o.head<2>() - tr.position_m;
  const Eigen::Vector2d dxy = d.head<2>();
  const double a = dxy.squaredNorm();
  const double b = oc.dot(dxy);
  const double c = oc.squaredNorm() - tr.trunk_radius_m * tr.trunk_radius_m;
  Interval lateral;
  if (a < 1e-18) {
    if (c > 0.0) return std::nullopt;
  } else {
    const double disc = b * b - a * c;
    if (disc < 0.0) return std::nullopt;
    const double s = std::sqrt(disc);
    lateral = {(-b - s) / a, (-b + s) / a};
  }
  const Interval z = slab(o.z(), d.z(), 0.0, tr.height_m);
  return enter(lateral, z, t_max);
}

Point3 trunkNormal(const Tree& tr, const Point3& o, const Point3& d, const Entry& e) {
  if (e.inside) return -d;
  if (e.from_a) {
    const Eigen::Vector2d radial = (o.head<2>() - tr.position_m + e.t * d.head<2>()) / tr.trunk_radius_m;
    return Point3(radial.x(), radial.y(), 0.0);
  }
  return Point3(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);  // top cap from above, bottom cap from below
}

double crownSlope(const Tree& tr) { return tr.crown_radius_m / (tr.height_m - tr.crown_base_m); }

// The crown: the solid cone rho <= k (h - z), zb <= z <= h with k = R / (h - zb) (lateral surface and base
// disc). It is convex, so the ray meets it in one interval: the slab [zb, h] intersected with the set where
// the quadratic |oc + t d_xy|^2 - k^2 (h - z(t))^2 <= 0 (both nappes of the double cone; only the lower one
// reaches into the slab).
// k is crownSlope(tr), which the index keeps at hand.
std::optional<Entry> crownEntry(const Tree& tr, double k, const Point3& o, const Point3& d, double t_max) {
  if (tr.crown_radius_m <= 0.0) return std::nullopt;
  const Interval z = slab(o.z(), d.z(), tr.crown_base_m, tr.height_m);
  if (z.empty() || z.lo > t_max || z.hi < 0.0) return std::nullopt;
  const Eigen::Vector2d oc = o.head<2>() - tr.position_m;
  const Eigen::Vector2d dxy = d.head<2>();
  const double hz = tr.height_m - o.z();
  const double a = dxy.squaredNorm() - k * k * d.z() * d.z();
  const double b = oc.dot(dxy) + k * k * hz * d.z();
  const double c = oc.squaredNorm() - k * k * hz * hz;
  Interval pieces[2];
  int n = 0;
  if (std::abs(a) < 1e-15) {
    if (std::abs(b) < 1e-15) {
      if (c > 0.0) return std::nullopt;
      pieces[n++] = Interval{};
    } else {
      const double t = -c / (2.0 * b);
      pieces[n++] = b > 0.0 ? Interval{-kInf, t} : Interval{t, kInf};
    }
  } else {
    const double disc = b * b - a * c;
    if (disc < 0.0) {
      if (a > 0.0) return std::nullopt;  // a < 0 and no roots: the whole line is inside the double cone
      pieces[n++] = Interval{};
    } else {
      const double s = std::sqrt(disc);
      const double t0 = (-b - s) / a, t1 = (-b + s) / a;
      if (a > 0.0) {
        pieces[n++] = Interval{std::min(t0, t1), std::max(t0, t1)};
      } else {
        pieces[n++] = Interval{-kInf, std::min(t0, t1)};
        pieces[n++] = Interval{std::max(t0, t1), kInf};
      }
    }
  }
  std::optional<Entry> best;
  for (int i = 0; i < n; ++i) {
    const std::optional<Entry> e = enter(pieces[i], z, t_max);
    if (e && (!best || e->t < best->t)) best = e;
  }
  return best;
}

Point3 crownNormal(const Tree& tr, const Point3& o, const Point3& d, const Entry& e) {
  if (e.inside) return -d;
  if (e.from_a) {
    const Eigen::Vector2d dxy = d.head<2>();
    const Eigen::Vector2d rel = o.head<2>() - tr.position_m + e.t * dxy;
    const double rho = rel.norm();
    const Eigen::Vector2d radial =
        rho > 1e-12 ? Eigen::Vector2d(rel / rho) : Eigen::Vector2d(-dxy.normalized());
    return Point3(radial.x(), radial.y(), crownSlope(tr)).normalized();
  }
  return Point3(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);  // the base disc (or the apex point)
}

// Ground first: below the ground counts as inside it.
std::optional<RayHit> hitGround(const Point3& o, const Point3& d, double t_max) {
  RayHit h;
  h.kind = SurfaceKind::kGround;
  h.normal = Point3::UnitZ();
  if (o.z() < 0.0) return h;
  if (d.z() >= -1e-15) return std::nullopt;
  h.t_m = -o.z() / d.z();
  if (h.t_m > t_max) return std::nullopt;
  return h;
}

// Signed distance from p to one tree (union of the capped trunk cylinder and the crown cone).
double treeClearance(const Tree& t, const Point3& p) {
  const double rho = (p.head<2>() - t.position_m).norm();
  // Trunk: a capped cylinder from the ground to the top.
  const double dz = std::max(-p.z(), p.z() - t.height_m);  // negative within the trunk's height
  const double dr = rho - t.trunk_radius_m;
  const double trunk =
      (dr <= 0.0 && dz <= 0.0) ? std::max(dr, dz) : std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
  // Crown: distance to the cone's cross-section in the (rho, z) half-plane, the triangle (0, zb) (R, zb)
  // (0, h), of which the axis side is not a surface. Exact for a solid of revolution.
  const double zb = t.crown_base_m, h = t.height_m, r = t.crown_radius_m;
  if (r <= 0.0) return trunk;
  const Eigen::Vector2d q(rho, p.z());
  auto segDist = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double u = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    return (q - (a + u * ab)).norm();
  };
  const double edge = std::min(segDist({0.0, zb}, {r, zb}), segDist({r, zb}, {0.0, h}));
  const bool inside_crown = p.z() >= zb && p.z() <= h && rho <= r * (h - p.z()) / (h - zb);
  return std::min(trunk, inside_crown ? -edge : edge);
}

}  // namespace

// A hit on a tree part before the normal is computed. Hits are ordered by distance, then by tree index,
// then trunk before crown: the order in which raycastHitBruteForce keeps them, so that the index returns the
// same hit on ties. Before any tree is hit, best holds the ground, which wins ties, or nothing at the
// maximum range, which loses them.
struct Forest::PartHit {
  static constexpr int kGround = -1, kNothing = std::numeric_limits<int>::max();
  double t;
  int tree;
  bool crown;
  bool from_side, inside;  // Entry's from_a and inside, for the normal
  static PartHit start(const std::optional<RayHit>& ground, double max_range_m) {
    return {ground ? ground->t_m : max_range_m, ground ? kGround : kNothing, false, false, false};
  }
  bool isTree() const { return tree != kGround && tree != kNothing; }
  bool before(const PartHit& other) const {
    if (t != other.t) return t < other.t;
    if (tree != other.tree) return tree < other.tree;
    return !crown && other.crown;
  }
  // The hit on tree tr with its outward normal.
  RayHit toRayHit(const Tree& tr, const Point3& o, const Point3& d) const {
    RayHit h;
    h.t_m = t;
    h.tree = tree;
    h.kind = crown ? SurfaceKind::kCrown : SurfaceKind::kTrunk;
    h.normal = crown ? crownNormal(tr, o, d, Entry{t, from_side, inside})
                     : trunkNormal(tr, o, d, Entry{t, from_side, inside});
    return h;
  }
};

std::string_view toString(TreeKind kind) { return kind == TreeKind::kMesh ? "mesh" : "cone"; }

Result<TreeKind> parseTreeKind(std::string_view name) {
  if (name == "mesh") return TreeKind::kMesh;
  if (name == "cone") return TreeKind::kCone;
  return Status::invalid("unknown tree kind '" + std::string(name) + "' (mesh or cone)");
}

const TreeShape& treeShape(int index) {
  SCROLLGRID_CHECK(index >= 0 && index < kNumTreeShapes, "tree shape index out of range");
  return kShapes[index];
}

double Tree::radiusAtHeightM(double z_m) const {
  if (z_m < 0.0 || z_m > height_m) return 0.0;
  double r = trunk_radius_m;
  if (z_m >= crown_base_m) r = std::max(r, crown_radius_m * (height_m - z_m) / (height_m - crown_base_m));
  return r;
}

Status ForestParams::validate() const {
  std::ostringstream why;
  if (!std::isfinite(side_m) || side_m <= 0.0 || side_m > 1e4)
    why << "side_m must be in (0, 1e4], got " << side_m;
  else if (!std::isfinite(density_per_m2) || density_per_m2 < 0.0 || density_per_m2 > 2.0)
    why << "density_per_m2 must be in [0, 2], got " << density_per_m2;
  else if (!(min_scale > 0.0 && min_scale <= max_scale && max_scale <= 10.0))
    why << "scales must satisfy 0 < min_scale <= max_scale <= 10";
  else if (side_m * side_m * density_per_m2 > 1e6)
    why << "side_m^2 * density_per_m2 must be at most 1e6 trees";
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("forest params: " + s);
}

Result<Forest> Forest::generate(const ForestParams& params) {
  if (Status s = params.validate(); !s) return s;
  std::mt19937_64 rng(params.seed);
  std::uniform_real_distribution<double> pos(0.0, params.side_m);
  std::uniform_real_distribution<double> scale(params.min_scale, params.max_scale);
  std::uniform_int_distribution<int> shape(0, kNumTreeShapes - 1);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  const double mean_count = params.side_m * params.side_m * params.density_per_m2;
  int n = static_cast<int>(std::lround(mean_count));
  if (params.poisson_count) n = mean_count > 0.0 ? std::poisson_distribution<int>(mean_count)(rng) : 0;
  std::vector<Tree> trees;
  trees.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Tree t;
    t.position_m.x() = pos(rng);
    t.position_m.y() = pos(rng);
    t.scale = scale(rng);
    t.shape = shape(rng);
    t.yaw_rad = yaw(rng);
    if (params.trees == TreeKind::kMesh) {
      trees.push_back(t);
      continue;
    }
    const TreeShape& sh = kShapes[t.shape];
    t.trunk_radius_m = sh.trunk_radius_m * t.scale;
    t.height_m = sh.height_m * t.scale;
    t.crown_base_m = sh.crown_base_m * t.scale;
    t.crown_radius_m = sh.crown_radius_m * t.scale;
    trees.push_back(t);
  }
  if (params.trees == TreeKind::kMesh) return withMeshTrees(std::move(trees), params.side_m);
  return Forest(std::move(trees), params.side_m);
}

Forest::Forest(std::vector<Tree> trees, double side_m) : Forest(std::move(trees), side_m, nullptr, false) {}

Result<Forest> Forest::withMeshTrees(std::vector<Tree> trees, double side_m) {
  Result<std::shared_ptr<const TreeModels>> models = TreeModels::standard();
  if (!models) return models.status();
  std::vector<MeshInstance> instances;
  instances.reserve(trees.size());
  for (Tree& t : trees) {
    if (t.shape < 0 || t.shape >= kNumTreeModels || !(t.scale > 0.0) || !std::isfinite(t.scale) ||
        !t.position_m.allFinite() || !std::isfinite(t.yaw_rad)) {
      return Status::invalid(
          "mesh tree: needs a model index 0-5, a finite position and yaw and a positive scale");
    }
    const TreeModel& m = models.value()->model(t.shape);
    t.trunk_radius_m = m.trunk_radius_m * t.scale;
    t.height_m = m.height_m * t.scale;
    t.crown_base_m = m.crown_base_m * t.scale;
    t.crown_radius_m = m.max_radius_m * t.scale;
    instances.push_back({t.shape, t.position_m, t.yaw_rad, t.scale});
  }
  auto scene = std::make_shared<const MeshScene>(models.value(), std::move(instances));
  return Forest(std::move(trees), side_m, std::move(scene), false);
}

Forest Forest::fromOctomap(const OctomapWorld& world, const Eigen::Vector2d& offset_m, double side_m) {
  std::vector<Aabb> boxes;
  boxes.reserve(world.occupied.size());
  const Eigen::Vector3d shift(offset_m.x(), offset_m.y(), 0.0);
  for (const Box& b : world.occupied) boxes.push_back(Aabb{b.min_m + shift, b.max_m + shift});
  auto scene = std::make_shared<const MeshScene>(nullptr, std::vector<MeshInstance>{}, std::move(boxes));
  return Forest({}, side_m, std::move(scene), true);
}

Forest Forest::withTrees(std::vector<Tree> trees) const {
  if (!meshes_) return Forest(std::move(trees), side_m_);
  SCROLLGRID_CHECK(!octomap_, "an OctoMap world has no trees to replace");
  std::vector<MeshInstance> instances;
  instances.reserve(trees.size());
  for (const Tree& t : trees) instances.push_back({t.shape, t.position_m, t.yaw_rad, t.scale});
  auto scene = std::make_shared<const MeshScene>(meshes_->sharedModels(), std::move(instances));
  return Forest(std::move(trees), side_m_, std::move(scene), false);
}

Forest Forest::shifted(const Eigen::Vector2d& offset_m) const {
  if (octomap_) {
    std::vector<Aabb> boxes = meshes_->boxes();
    const Eigen::Vector3d d(offset_m.x(), offset_m.y(), 0.0);
    for (Aabb& b : boxes) b.lo += d, b.hi += d;
    auto scene = std::make_shared<const MeshScene>(nullptr, std::vector<MeshInstance>{}, std::move(boxes));
    return Forest({}, side_m_, std::move(scene), true);
  }
  std::vector<Tree> trees = trees_;
  for (Tree& t : trees) t.position_m += offset_m;
  return withTrees(std::move(trees));
}

Forest::Forest(std::vector<Tree> trees, double side_m, std::shared_ptr<const MeshScene> meshes, bool octomap)
    : trees_(std::move(trees)), side_m_(side_m), meshes_(std::move(meshes)), octomap_(octomap) {
  for (const Tree& t : trees_) {
    SCROLLGRID_CHECK(t.trunk_radius_m > 0.0 && t.height_m > 0.0 && t.crown_base_m >= 0.0 &&
                         t.crown_base_m < t.height_m && t.crown_radius_m >= 0.0 && t.position_m.allFinite(),
                     "tree geometry must be finite with 0 <= crown base < height and positive radii");
  }
  buildIndex();
}

void Forest::buildIndex() {
  max_height_m_ = 0.0;
  cells_x_ = cells_y_ = 0;
  trunk_start_.clear();
  crown_start_.clear();
  trunk_items_.clear();
  crown_items_.clear();
  cell_bounds_.clear();
  if (meshes_) {  // the scene's BVH is the index
    if (!meshes_->bounds().empty()) max_height_m_ = std::max(0.0, meshes_->bounds().hi.z());
    return;
  }
  if (trees_.empty()) return;
  Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
  for (const Tree& t : trees_) {
    const double reach = std::max(t.trunk_radius_m, t.crown_radius_m);
    lo = lo.cwiseMin(t.position_m - Eigen::Vector2d::Constant(reach));
    hi = hi.cwiseMax(t.position_m + Eigen::Vector2d::Constant(reach));
    max_height_m_ = std::max(max_height_m_, t.height_m);
  }
  // 1.5 m cells (measured fastest for camera rays at 1 m altitude among 1-4 m), larger for huge extents so
  // the index stays small.
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  cell_m_ = std::max(1.5, extent / 2048.0);
  grid_min_m_ = lo;
  cells_x_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_m_)));
  cells_y_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_m_)));
  const std::size_t num_cells = static_cast<std::size_t>(cells_x_) * cells_y_;
  cell_bounds_.assign(num_cells, CellBounds{-kInf, kInf, -kInf});
  std::vector<std::vector<std::uint32_t>> trunks(num_cells);
  std::vector<std::vector<CrownItem>> crowns(num_cells);
  // Calls add(cell) for each cell that the disc of the given radius around tree t overlaps.
  auto forCells = [&](const Tree& t, double radius, auto&& add) {
    const auto cellOf = [&](double v, double v0, int n) {
      return std::clamp(static_cast<int>(std::floor((v - v0) / cell_m_)), 0, n - 1);
    };
    const int x0 = cellOf(t.position_m.x() - radius, lo.x(), cells_x_);
    const int x1 = cellOf(t.position_m.x() + radius, lo.x(), cells_x_);
    const int y0 = cellOf(t.position_m.y() - radius, lo.y(), cells_y_);
    const int y1 = cellOf(t.position_m.y() + radius, lo.y(), cells_y_);
    for (int ix = x0; ix <= x1; ++ix) {
      for (int iy = y0; iy <= y1; ++iy) {
        // Keep only cells the disc overlaps (closest point of the cell to the centre within the radius).
        const Eigen::Vector2d cmin = lo + cell_m_ * Eigen::Vector2d(ix, iy);
        const Eigen::Vector2d closest =
            t.position_m.cwiseMax(cmin).cwiseMin(cmin + Eigen::Vector2d::Constant(cell_m_));
        if ((closest - t.position_m).squaredNorm() > radius * radius * (1.0 + 1e-9) + 1e-12) continue;
        add(static_cast<std::size_t>(iy) * cells_x_ + ix);
      }
    }
  };
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const Tree& t = trees_[i];
    const auto index = static_cast<std::uint32_t>(i);
    forCells(t, t.trunk_radius_m, [&](std::size_t c) {
      trunks[c].push_back(index);
      cell_bounds_[c].trunk_top_m = std::max(cell_bounds_[c].trunk_top_m, t.height_m);
    });
    if (t.crown_radius_m <= 0.0) continue;
    forCells(t, t.crown_radius_m, [&](std::size_t c) {
      crowns[c].push_back(CrownItem{t.crown_base_m, t.height_m, crownSlope(t), index});
      cell_bounds_[c].crown_lo_m = std::min(cell_bounds_[c].crown_lo_m, t.crown_base_m);
      cell_bounds_[c].crown_hi_m = std::max(cell_bounds_[c].crown_hi_m, t.height_m);
    });
  }
  auto flatten = [num_cells](const auto& lists, std::vector<std::uint32_t>& start, auto& items) {
    start.resize(num_cells + 1);
    start[0] = 0;
    for (std::size_t c = 0; c < num_cells; ++c) {
      start[c + 1] = start[c] + static_cast<std::uint32_t>(lists[c].size());
    }
    items.reserve(start.back());
    for (const auto& l : lists) items.insert(items.end(), l.begin(), l.end());
  };
  // Crowns by ascending base (then tree), so that a ray stops scanning a cell at the first base above it.
  for (auto& l : crowns) {
    std::sort(l.begin(), l.end(), [](const CrownItem& a, const CrownItem& b) {
      return a.base_m < b.base_m || (a.base_m == b.base_m && a.tree < b.tree);
    });
  }
  flatten(trunks, trunk_start_, trunk_items_);
  flatten(crowns, crown_start_, crown_items_);
}

double Forest::clearanceM(const Point3& p) const {
  if (meshes_) return meshes_->distanceM(p);
  double best = kInf;
  for (const Tree& t : trees_) best = std::min(best, treeClearance(t, p));
  return best;
}

bool Forest::within(const Point3& p, double r_m) const {
  if (meshes_) return meshes_->distanceM(p, r_m) < r_m;
  for (const Tree& t : trees_)
    if (treeClearance(t, p) < r_m) return true;
  return false;
}

int Forest::nearestTree(const Point3& p) const {
  if (meshes_) {
    int nearest = -1;
    meshes_->distanceM(p, kInf, &nearest);
    return nearest;
  }
  int best = -1;
  double best_d = kInf;
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const double d = treeClearance(trees_[i], p);
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  return best;
}

namespace {

// The hit on a mesh scene, unless the ground comes first (the ground wins ties).
std::optional<RayHit> sceneOrGround(const std::optional<SceneHit>& h, const std::optional<RayHit>& ground) {
  if (!h || (ground && ground->t_m <= h->t_m)) return ground;
  RayHit out;
  out.t_m = h->t_m;
  out.tree = h->instance;
  // Model surfaces are bark (trunk) or needles (branches); OctoMap leaves are foliage.
  out.kind = h->bark ? SurfaceKind::kTrunk : SurfaceKind::kCrown;
  out.normal = h->normal;
  return out;
}

}  // namespace

std::optional<RayHit> Forest::raycastHitBruteForce(const Point3& origin, const Point3& dir,
                                                   double max_range_m) const {
  const std::optional<RayHit> ground = hitGround(origin, dir, max_range_m);
  if (meshes_) {
    if (ground && ground->t_m == 0.0) return ground;
    return sceneOrGround(meshes_->raycastBruteForce(origin, dir, ground ? ground->t_m : max_range_m), ground);
  }
  PartHit best = PartHit::start(ground, max_range_m);
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    for (const bool crown : {false, true}) {
      const std::optional<Entry> e = crown ? crownEntry(trees_[i], crownSlope(trees_[i]), origin, dir, best.t)
                                           : trunkEntry(trees_[i], origin, dir, best.t);
      if (!e) continue;
      if (const PartHit h{e->t, static_cast<int>(i), crown, e->from_a, e->inside}; h.before(best)) best = h;
    }
  }
  if (!best.isTree()) return ground;
  return best.toRayHit(trees_[static_cast<std::size_t>(best.tree)], origin, dir);
}

std::optional<double> Forest::raycast(const Point3& o, const Point3& d, double max_range_m) const {
  const std::optional<RayHit> ground = hitGround(o, d, max_range_m);
  if (ground && ground->t_m == 0.0) return 0.0;
  if (meshes_) {
    const std::optional<RayHit> h = raycastHit(o, d, max_range_m);
    return h ? std::optional<double>(h->t_m) : std::nullopt;
  }
  PartHit best = PartHit::start(ground, max_range_m);
  nearestTreePart(o, d, best);
  if (best.isTree()) return best.t;
  if (ground) return ground->t_m;
  return std::nullopt;
}

std::optional<RayHit> Forest::raycastHit(const Point3& o, const Point3& d, double max_range_m) const {
  const std::optional<RayHit> ground = hitGround(o, d, max_range_m);
  if (ground && ground->t_m == 0.0) return ground;
  if (meshes_) return sceneOrGround(meshes_->raycast(o, d, ground ? ground->t_m : max_range_m), ground);
  PartHit best = PartHit::start(ground, max_range_m);
  nearestTreePart(o, d, best);
  if (!best.isTree()) return ground;
  return best.toRayHit(trees_[static_cast<std::size_t>(best.tree)], o, d);
}

void Forest::raycastHits(const Point3& origin, const Point3* dirs, std::size_t n, double max_range_m,
                         std::optional<RayHit>* out) const {
  if (!meshes_) {
    for (std::size_t k = 0; k < n; ++k) out[k] = raycastHit(origin, dirs[k], max_range_m);
    return;
  }
  constexpr std::size_t kChunk = 64;
  std::optional<RayHit> ground[kChunk];
  double t_max[kChunk];
  std::optional<SceneHit> hits[kChunk];
  for (std::size_t begin = 0; begin < n; begin += kChunk) {
    const std::size_t count = std::min(kChunk, n - begin);
    for (std::size_t k = 0; k < count; ++k) {
      ground[k] = hitGround(origin, dirs[begin + k], max_range_m);
      t_max[k] = ground[k] ? ground[k]->t_m : max_range_m;
    }
    if (ground[0] && ground[0]->t_m == 0.0) {  // below the ground: every ray starts inside it
      for (std::size_t k = 0; k < count; ++k) out[begin + k] = ground[k];
      continue;
    }
    meshes_->raycastMany(origin, dirs + begin, t_max, count, hits);
    for (std::size_t k = 0; k < count; ++k) out[begin + k] = sceneOrGround(hits[k], ground[k]);
  }
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> Forest::sectionAt(double z_m) const {
  if (!meshes_) return {};
  return meshes_->sectionAt(z_m);
}

void Forest::nearestTreePart(const Point3& o, const Point3& d, PartHit& result) const {
  if (trees_.empty()) return;
  PartHit best = result;  // a local copy the compiler can keep in registers
  // Reciprocals of the direction (0 along axes it is parallel to), so that clipping and the DDA need no
  // divisions. These only bound where to look; the hits are computed exactly as in the brute force.
  double inv_d[3];
  for (int a = 0; a < 3; ++a) inv_d[a] = std::abs(d[a]) < 1e-15 ? 0.0 : 1.0 / d[a];
  // The part of the ray below the tallest tree and inside the index's box.
  double t_lo = 0.0, t_hi = best.t;
  auto clip = [&](int a, double lo, double hi) {  // to where coordinate a lies in [lo, hi]
    if (inv_d[a] == 0.0) {
      if (o[a] < lo || o[a] > hi) t_lo = kInf;
      return;
    }
    const double t0 = (lo - o[a]) * inv_d[a], t1 = (hi - o[a]) * inv_d[a];
    t_lo = std::max(t_lo, std::min(t0, t1));
    t_hi = std::min(t_hi, std::max(t0, t1));
  };
  clip(2, -kInf, max_height_m_);
  for (int a = 0; a < 2; ++a)
    clip(a, grid_min_m_[a], grid_min_m_[a] + cell_m_ * (a == 0 ? cells_x_ : cells_y_));
  if (t_lo > t_hi) return;
  // 2D DDA over the cells the ray crosses, nearest first.
  int cell[2], step[2];
  double t_next[2], t_delta[2];
  const int dims[2] = {cells_x_, cells_y_};
  for (int a = 0; a < 2; ++a) {
    // Truncation is floor here: the start lies in the grid's box up to rounding.
    const double start = o[a] + t_lo * d[a];
    cell[a] = std::clamp(static_cast<int>((start - grid_min_m_[a]) / cell_m_), 0, dims[a] - 1);
    step[a] = inv_d[a] > 0.0 ? 1 : inv_d[a] < 0.0 ? -1 : 0;
    if (step[a] == 0) {
      t_delta[a] = t_next[a] = kInf;
    } else {
      t_delta[a] = cell_m_ * std::abs(inv_d[a]);
      t_next[a] = (grid_min_m_[a] + (cell[a] + (step[a] > 0 ? 1 : 0)) * cell_m_ - o[a]) * inv_d[a];
    }
  }
  // Cheap conservative rejects before the exact tests: the squared distance from a tree's axis to the ray's
  // line in the xy plane against the square of the part's widest radius within the ray's reach. The margin
  // (relative to the magnitudes involved, far above rounding) keeps grazing hits for the exact test.
  const Eigen::Vector2d dxy = d.head<2>();
  const double a_xy = dxy.squaredNorm();
  const double inv_a_xy = a_xy > 0.0 ? 1.0 / a_xy : 0.0;
  auto farFromAxis = [&](const Tree& tr, double radius_m) {
    const Eigen::Vector2d oc = o.head<2>() - tr.position_m;
    const double oc2 = oc.squaredNorm(), b = oc.dot(dxy);
    const double r2 = radius_m * radius_m;
    return oc2 - b * b * inv_a_xy > r2 + 1e-9 * (1.0 + oc2 + r2);
  };
  // A crown spans several cells: test it once per ray (mailbox). Per thread, so const queries stay
  // thread-safe; the stamp is unique per call, so forests can share the buffer. Trunks span few cells and
  // their reject is cheap, so they are simply tested again (the same hit, which does not replace itself).
  thread_local std::vector<std::uint64_t> tested;
  thread_local std::uint64_t stamp = 0;
  if (tested.size() < trees_.size()) tested.resize(trees_.size(), 0);
  ++stamp;
  // The ray's heights inside a cell are widened by this margin against rounding in the cell's t range.
  constexpr double kZMargin = 1e-6;
  double t_in = t_lo;  // where the ray enters the current cell
  while (true) {
    const std::size_t c = static_cast<std::size_t>(cell[1]) * cells_x_ + cell[0];
    const int axis = t_next[0] < t_next[1] ? 0 : 1;
    const double t_exit = t_next[axis];
    // The heights of the ray within this cell, as far as a hit can still matter.
    const double t_out = std::min({t_exit, t_hi, best.t});
    const double z_in = o.z() + t_in * d.z(), z_out = o.z() + t_out * d.z();
    const double z_lo = std::min(z_in, z_out) - kZMargin, z_hi = std::max(z_in, z_out) + kZMargin;
    const CellBounds& bounds = cell_bounds_[c];
    if (z_lo <= bounds.trunk_top_m) {
      for (std::uint32_t k = trunk_start_[c]; k < trunk_start_[c + 1]; ++k) {
        const std::uint32_t i = trunk_items_[k];
        const Tree& tr = trees_[i];
        if (farFromAxis(tr, tr.trunk_radius_m)) continue;
        if (const std::optional<Entry> e = trunkEntry(tr, o, d, best.t)) {
          if (const PartHit h{e->t, static_cast<int>(i), false, e->from_a, e->inside}; h.before(best))
            best = h;
        }
      }
    }
    if (z_hi >= bounds.crown_lo_m && z_lo <= bounds.crown_hi_m) {
      for (std::uint32_t k = crown_start_[c]; k < crown_start_[c + 1]; ++k) {
        const CrownItem& item = crown_items_[k];
        // Out of this crown's heights here (and so are the rest of the cell's crowns when below its base);
        // the ray may still meet it in another cell, so no mailbox mark.
        if (z_hi < item.base_m) break;
        if (z_lo > item.top_m) continue;
        const std::uint32_t i = item.tree;
        if (tested[i] == stamp) continue;
        tested[i] = stamp;
        const Tree& tr = trees_[i];
        // The crown's radius is largest at the lowest height that the ray reaches in it before the best hit.
        const double z_min = std::max(tr.crown_base_m, d.z() > 0.0 ? o.z() : o.z() + best.t * d.z());
        if (farFromAxis(tr, item.slope * std::max(0.0, tr.height_m - z_min))) continue;
        if (const std::optional<Entry> e = crownEntry(tr, item.slope, o, d, best.t)) {
          if (const PartHit h{e->t, static_cast<int>(i), true, e->from_a, e->inside}; h.before(best))
            best = h;
        }
      }
    }
    // Every point before best.t lies in a cell visited already: no nearer hit can follow.
    if (t_exit >= best.t || t_exit > t_hi) break;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= dims[axis]) break;
    t_next[axis] += t_delta[axis];
    t_in = t_exit;
  }
  result = best;
}

}  // namespace scrollgrid::sim
