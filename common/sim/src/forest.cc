#include "scrollgrid/sim/forest.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>

namespace scrollgrid::sim {
namespace {

// Six tree shapes at scale 1 spanning REFERENCE.md's ranges: height 9.5-14.8 m, trunk radius 0.21-0.41 m,
// crown base 1.4-3.7 m, crown radius 2.5-5.3 m.
struct Shape {
  double height_m, trunk_radius_m, crown_base_m, crown_radius_m;
};
constexpr Shape kShapes[6] = {
    {9.5, 0.21, 1.4, 2.5}, {10.6, 0.25, 2.0, 3.1}, {11.7, 0.29, 2.5, 3.6},
    {12.7, 0.33, 3.0, 4.2}, {13.8, 0.37, 3.3, 4.7}, {14.8, 0.41, 3.7, 5.3},
};

// Smallest t in (0, t_max] where the ray o + t d enters the infinite vertical cylinder of radius r about c.
std::optional<double> hitCylinder(const Eigen::Vector2d& c, double r, const Point3& o, const Point3& d, double z_lo,
                                  double z_hi, double t_max) {
  const Eigen::Vector2d oc = o.head<2>() - c;
  const Eigen::Vector2d dd = d.head<2>();
  const double a = dd.squaredNorm();
  const double b = oc.dot(dd);
  const double cc = oc.squaredNorm() - r * r;
  if (cc <= 0.0) {  // inside the infinite cylinder already
    const double z = o.z();
    if (z >= z_lo && z <= z_hi) return 0.0;
  }
  if (a < 1e-18) return std::nullopt;
  const double disc = b * b - a * cc;
  if (disc < 0.0) return std::nullopt;
  const double t = (-b - std::sqrt(disc)) / a;
  if (t < 0.0 || t > t_max) return std::nullopt;
  const double z = o.z() + t * d.z();
  if (z < z_lo || z > z_hi) return std::nullopt;
  return t;
}

// Crown: the solid cone with apex at height h and radius R at base height zb, as {rho <= R (h - z) / (h - zb)}.
// Sampled exactly by solving the quadratic for the lateral surface, plus the base disc.
std::optional<double> hitCone(const Tree& tr, const Point3& o, const Point3& d, double t_max) {
  const double k = tr.crown_radius_m / (tr.height_m - tr.crown_base_m);  // radius per metre below the apex
  const Eigen::Vector2d oc = o.head<2>() - tr.position_m;
  const double hz = tr.height_m - o.z();  // apex height above the origin
  // rho^2 = k^2 (h - z)^2 with z = o.z + t d.z:  |oc + t d_xy|^2 - k^2 (hz - t dz)^2 = 0
  const double a = d.head<2>().squaredNorm() - k * k * d.z() * d.z();
  const double b = oc.dot(d.head<2>()) + k * k * hz * d.z();
  const double c = oc.squaredNorm() - k * k * hz * hz;
  auto inside = [&](double t) {
    const Point3 p = o + t * d;
    if (p.z() < tr.crown_base_m || p.z() > tr.height_m) return false;
    return (p.head<2>() - tr.position_m).norm() <= k * (tr.height_m - p.z()) + 1e-9;
  };
  if (inside(0.0)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  if (std::abs(a) > 1e-15) {
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      for (double t : {(-b - s) / a, (-b + s) / a}) {
        if (t >= 0.0 && t <= t_max && t < best && inside(t)) best = t;
      }
    }
  }
  if (std::abs(d.z()) > 1e-15) {  // base disc
    const double t = (tr.crown_base_m - o.z()) / d.z();
    if (t >= 0.0 && t <= t_max && t < best) {
      const Point3 p = o + t * d;
      if ((p.head<2>() - tr.position_m).norm() <= tr.crown_radius_m) best = t;
    }
  }
  if (std::isinf(best)) return std::nullopt;
  return best;
}

}  // namespace

Status ForestParams::validate() const {
  std::ostringstream why;
  if (!std::isfinite(side_m) || side_m <= 0.0 || side_m > 1e4) why << "side_m must be in (0, 1e4], got " << side_m;
  else if (!std::isfinite(density_per_m2) || density_per_m2 < 0.0 || density_per_m2 > 2.0)
    why << "density_per_m2 must be in [0, 2], got " << density_per_m2;
  else if (!(min_scale > 0.0 && min_scale <= max_scale && max_scale <= 10.0))
    why << "scales must satisfy 0 < min_scale <= max_scale <= 10";
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("forest params: " + s);
}

Result<Forest> Forest::generate(const ForestParams& params) {
  if (Status s = params.validate(); !s) return s;
  std::mt19937_64 rng(params.seed);
  std::uniform_real_distribution<double> pos(0.0, params.side_m);
  std::uniform_real_distribution<double> scale(params.min_scale, params.max_scale);
  std::uniform_int_distribution<int> shape(0, 5);
  const int n = static_cast<int>(std::lround(params.side_m * params.side_m * params.density_per_m2));
  std::vector<Tree> trees;
  trees.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Tree t;
    t.position_m = {pos(rng), pos(rng)};
    const double s = scale(rng);
    const Shape& sh = kShapes[shape(rng)];
    t.trunk_radius_m = sh.trunk_radius_m * s;
    t.height_m = sh.height_m * s;
    t.crown_base_m = sh.crown_base_m * s;
    t.crown_radius_m = sh.crown_radius_m * s;
    trees.push_back(t);
  }
  return Forest(std::move(trees), params.side_m);
}

double Forest::clearanceM(const Point3& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Tree& t : trees_) {
    const double rho = (p.head<2>() - t.position_m).norm();
    // Trunk: a capped cylinder from the ground to the top.
    const double dz = std::max(-p.z(), p.z() - t.height_m);  // negative within the trunk's height
    const double dr = rho - t.trunk_radius_m;
    double d = (dr <= 0.0 && dz <= 0.0) ? std::max(dr, dz) : std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    // Crown: distance to the cone in the (rho, z) half-plane: a triangle (0, zb) (R, zb) (0, h).
    const double zb = t.crown_base_m, h = t.height_m, r = t.crown_radius_m;
    const Eigen::Vector2d q(rho, p.z());
    auto segDist = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const Eigen::Vector2d ab = b - a;
      const double u = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      return (q - (a + u * ab)).norm();
    };
    const double edge = std::min(segDist({0.0, zb}, {r, zb}), segDist({r, zb}, {0.0, h}));
    const bool inside_crown = p.z() >= zb && p.z() <= h && rho <= r * (h - p.z()) / (h - zb);
    d = std::min(d, inside_crown ? -edge : edge);
    best = std::min(best, d);
  }
  return best;
}

std::optional<double> Forest::raycast(const Point3& origin, const Point3& dir, double max_range_m) const {
  double best = max_range_m;
  bool hit = false;
  if (dir.z() < -1e-12) {
    const double t = -origin.z() / dir.z();
    if (t >= 0.0 && t <= best) best = t, hit = true;
  }
  for (const Tree& tr : trees_) {
    // Cheap reject: the ray's closest approach to the tree axis in xy is beyond the crown.
    const Eigen::Vector2d oc = tr.position_m - origin.head<2>();
    const double reach = std::max(tr.crown_radius_m, tr.trunk_radius_m);
    const Eigen::Vector2d dxy = dir.head<2>();
    const double dxy2 = dxy.squaredNorm();
    const double along = dxy2 > 0 ? std::clamp(oc.dot(dxy) / dxy2, 0.0, best) : 0.0;
    if ((oc - along * dxy).squaredNorm() > reach * reach) continue;
    if (auto t = hitCylinder(tr.position_m, tr.trunk_radius_m, origin, dir, 0.0, tr.height_m, best)) best = *t, hit = true;
    if (auto t = hitCone(tr, origin, dir, best)) best = *t, hit = true;
  }
  if (!hit) return std::nullopt;
  return best;
}

}  // namespace scrollgrid::sim
