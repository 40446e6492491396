#include "scrollgrid/sim/forest.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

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

// The trunk: the solid cylinder rho <= r, 0 <= z <= h (lateral surface and both caps).
std::optional<RayHit> hitTrunk(const Tree& tr, const Point3& o, const Point3& d, double t_max) {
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
  const std::optional<Entry> e = enter(lateral, z, t_max);
  if (!e) return std::nullopt;
  RayHit h;
  h.t_m = e->t;
  h.kind = SurfaceKind::kTrunk;
  if (e->inside) {
    h.normal = -d;
  } else if (e->from_a) {
    const Eigen::Vector2d radial = (oc + e->t * dxy) / tr.trunk_radius_m;
    h.normal = Point3(radial.x(), radial.y(), 0.0);
  } else {
    h.normal = Point3(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);  // top cap from above, bottom cap from below
  }
  return h;
}

// The crown: the solid cone rho <= k (h - z), zb <= z <= h with k = R / (h - zb) (lateral surface and base
// disc). It is convex, so the ray meets it in one interval: the slab [zb, h] intersected with the set where
// the quadratic |oc + t d_xy|^2 - k^2 (h - z(t))^2 <= 0 (both nappes of the double cone; only the lower one
// reaches into the slab).
std::optional<RayHit> hitCrown(const Tree& tr, const Point3& o, const Point3& d, double t_max) {
  if (tr.crown_radius_m <= 0.0) return std::nullopt;
  const Interval z = slab(o.z(), d.z(), tr.crown_base_m, tr.height_m);
  if (z.empty() || z.lo > t_max || z.hi < 0.0) return std::nullopt;
  const double k = tr.crown_radius_m / (tr.height_m - tr.crown_base_m);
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
  if (!best) return std::nullopt;
  RayHit h;
  h.t_m = best->t;
  h.kind = SurfaceKind::kCrown;
  if (best->inside) {
    h.normal = -d;
  } else if (best->from_a) {
    const Eigen::Vector2d rel = oc + best->t * dxy;
    const double rho = rel.norm();
    const Eigen::Vector2d radial =
        rho > 1e-12 ? Eigen::Vector2d(rel / rho) : Eigen::Vector2d(-dxy.normalized());
    h.normal = Point3(radial.x(), radial.y(), k).normalized();
  } else {
    h.normal = Point3(0.0, 0.0, d.z() < 0.0 ? 1.0 : -1.0);  // the base disc (or the apex point)
  }
  return h;
}

std::optional<RayHit> hitTree(const Tree& tr, int index, const Point3& o, const Point3& d, double t_max) {
  // Cheap rejects: the ray stays out of the tree's height range, or passes its axis farther than its reach.
  const Interval z = slab(o.z(), d.z(), 0.0, tr.height_m);
  if (z.lo > t_max || z.hi < 0.0 || z.empty()) return std::nullopt;
  const Eigen::Vector2d oc = o.head<2>() - tr.position_m;
  const Eigen::Vector2d dxy = d.head<2>();
  const double a = dxy.squaredNorm();
  const double reach = std::max(tr.trunk_radius_m, tr.crown_radius_m);
  const double closest2 = a > 1e-18 ? oc.squaredNorm() - std::pow(oc.dot(dxy), 2) / a : oc.squaredNorm();
  if (closest2 > reach * reach * (1.0 + 1e-12) + 1e-12) return std::nullopt;
  std::optional<RayHit> best = hitTrunk(tr, o, d, t_max);
  if (best) t_max = best->t_m;
  if (std::optional<RayHit> crown = hitCrown(tr, o, d, t_max); crown && (!best || crown->t_m < best->t_m)) {
    best = crown;
  }
  if (best) best->tree = index;
  return best;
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
    const TreeShape& sh = kShapes[t.shape];
    t.trunk_radius_m = sh.trunk_radius_m * t.scale;
    t.height_m = sh.height_m * t.scale;
    t.crown_base_m = sh.crown_base_m * t.scale;
    t.crown_radius_m = sh.crown_radius_m * t.scale;
    trees.push_back(t);
  }
  return Forest(std::move(trees), params.side_m);
}

Forest::Forest(std::vector<Tree> trees, double side_m) : trees_(std::move(trees)), side_m_(side_m) {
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
  cell_start_.clear();
  cell_items_.clear();
  if (trees_.empty()) return;
  Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
  for (const Tree& t : trees_) {
    const double reach = std::max(t.trunk_radius_m, t.crown_radius_m);
    lo = lo.cwiseMin(t.position_m - Eigen::Vector2d::Constant(reach));
    hi = hi.cwiseMax(t.position_m + Eigen::Vector2d::Constant(reach));
    max_height_m_ = std::max(max_height_m_, t.height_m);
  }
  // About 2 m cells, fewer for huge extents so the index stays small.
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  cell_m_ = std::max(2.0, extent / 2048.0);
  grid_min_m_ = lo;
  cells_x_ = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_m_)));
  cells_y_ = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_m_)));
  const std::size_t num_cells = static_cast<std::size_t>(cells_x_) * cells_y_;
  std::vector<std::vector<std::uint32_t>> lists(num_cells);
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const Tree& t = trees_[i];
    const double reach = std::max(t.trunk_radius_m, t.crown_radius_m);
    const int x0 = std::clamp(static_cast<int>(std::floor((t.position_m.x() - reach - lo.x()) / cell_m_)), 0,
                              cells_x_ - 1);
    const int x1 = std::clamp(static_cast<int>(std::floor((t.position_m.x() + reach - lo.x()) / cell_m_)), 0,
                              cells_x_ - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor((t.position_m.y() - reach - lo.y()) / cell_m_)), 0,
                              cells_y_ - 1);
    const int y1 = std::clamp(static_cast<int>(std::floor((t.position_m.y() + reach - lo.y()) / cell_m_)), 0,
                              cells_y_ - 1);
    for (int ix = x0; ix <= x1; ++ix) {
      for (int iy = y0; iy <= y1; ++iy) {
        // Keep only cells the disc overlaps (closest point of the cell to the centre within reach).
        const Eigen::Vector2d cmin = lo + cell_m_ * Eigen::Vector2d(ix, iy);
        const Eigen::Vector2d closest =
            t.position_m.cwiseMax(cmin).cwiseMin(cmin + Eigen::Vector2d::Constant(cell_m_));
        if ((closest - t.position_m).squaredNorm() > reach * reach * (1.0 + 1e-9) + 1e-12) continue;
        lists[static_cast<std::size_t>(iy) * cells_x_ + ix].push_back(static_cast<std::uint32_t>(i));
      }
    }
  }
  cell_start_.resize(num_cells + 1);
  cell_start_[0] = 0;
  for (std::size_t c = 0; c < num_cells; ++c) {
    cell_start_[c + 1] = cell_start_[c] + static_cast<std::uint32_t>(lists[c].size());
  }
  cell_items_.reserve(cell_start_.back());
  for (const auto& l : lists) cell_items_.insert(cell_items_.end(), l.begin(), l.end());
}

double Forest::clearanceM(const Point3& p) const {
  double best = kInf;
  for (const Tree& t : trees_) best = std::min(best, treeClearance(t, p));
  return best;
}

int Forest::nearestTree(const Point3& p) const {
  int best = -1;
  double best_d = kInf;
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const double d = treeClearance(trees_[i], p);
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  return best;
}

std::optional<double> Forest::raycast(const Point3& origin, const Point3& dir, double max_range_m) const {
  const std::optional<RayHit> h = raycastHit(origin, dir, max_range_m);
  if (!h) return std::nullopt;
  return h->t_m;
}

std::optional<RayHit> Forest::raycastHitBruteForce(const Point3& origin, const Point3& dir,
                                                   double max_range_m) const {
  std::optional<RayHit> best = hitGround(origin, dir, max_range_m);
  double t_max = best ? best->t_m : max_range_m;
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    if (std::optional<RayHit> h = hitTree(trees_[i], static_cast<int>(i), origin, dir, t_max);
        h && (!best || h->t_m < best->t_m)) {
      best = h, t_max = h->t_m;
    }
  }
  return best;
}

std::optional<RayHit> Forest::raycastHit(const Point3& o, const Point3& d, double max_range_m) const {
  std::optional<RayHit> best = hitGround(o, d, max_range_m);
  if (best && best->t_m == 0.0) return best;
  double t_best = best ? best->t_m : max_range_m;
  if (trees_.empty()) return best;
  // The part of the ray below the tallest tree and inside the index's box.
  double t_lo = 0.0, t_hi = t_best;
  const Interval below = slab(o.z(), d.z(), -kInf, max_height_m_);
  t_lo = std::max(t_lo, below.lo);
  t_hi = std::min(t_hi, below.hi);
  const Eigen::Vector2d gmax = grid_min_m_ + cell_m_ * Eigen::Vector2d(cells_x_, cells_y_);
  for (int a = 0; a < 2; ++a) {
    const Interval s = slab(o[a], d[a], grid_min_m_[a], gmax[a]);
    t_lo = std::max(t_lo, s.lo);
    t_hi = std::min(t_hi, s.hi);
  }
  if (t_lo > t_hi) return best;
  // 2D DDA over the cells the ray crosses, nearest first.
  const Eigen::Vector2d start = o.head<2>() + t_lo * d.head<2>();
  int cell[2], step[2];
  double t_next[2], t_delta[2];
  const int dims[2] = {cells_x_, cells_y_};
  for (int a = 0; a < 2; ++a) {
    cell[a] = std::clamp(static_cast<int>(std::floor((start[a] - grid_min_m_[a]) / cell_m_)), 0, dims[a] - 1);
    if (d[a] > 1e-15) {
      step[a] = 1;
      t_delta[a] = cell_m_ / d[a];
      t_next[a] = (grid_min_m_[a] + (cell[a] + 1) * cell_m_ - o[a]) / d[a];
    } else if (d[a] < -1e-15) {
      step[a] = -1;
      t_delta[a] = -cell_m_ / d[a];
      t_next[a] = (grid_min_m_[a] + cell[a] * cell_m_ - o[a]) / d[a];
    } else {
      step[a] = 0;
      t_delta[a] = t_next[a] = kInf;
    }
  }
  // A tree spans several cells: test it once per ray (mailbox). Per thread, so const queries stay
  // thread-safe; the stamp is unique per call, so forests can share the buffer.
  thread_local std::vector<std::uint64_t> tested;
  thread_local std::uint64_t stamp = 0;
  if (tested.size() < trees_.size()) tested.resize(trees_.size(), 0);
  ++stamp;
  while (true) {
    const std::size_t c = static_cast<std::size_t>(cell[1]) * cells_x_ + cell[0];
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      const std::uint32_t i = cell_items_[k];
      if (tested[i] == stamp) continue;
      tested[i] = stamp;
      if (std::optional<RayHit> h = hitTree(trees_[i], static_cast<int>(i), o, d, t_best);
          h && (!best || h->t_m < best->t_m)) {
        best = h, t_best = h->t_m;
      }
    }
    const int axis = t_next[0] < t_next[1] ? 0 : 1;
    const double t_exit = t_next[axis];
    // Every point before t_best lies in a cell visited already: no nearer hit can follow.
    if (t_exit >= t_best || t_exit > t_hi) break;
    cell[axis] += step[axis];
    if (cell[axis] < 0 || cell[axis] >= dims[axis]) break;
    t_next[axis] += t_delta[axis];
  }
  return best;
}

}  // namespace scrollgrid::sim
