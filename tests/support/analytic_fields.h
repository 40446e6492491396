#pragma once
// Analytic distance fields for the planner's tests and benchmarks: unions of half-spaces (ground, a
// thick wall), boxes and vertical cylinders (a patch of forest), with the exact Euclidean distance to
// the union and its gradient, truncated like the EDT (1 m by default).

#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/planning/distance_field.h"

namespace scrollgrid::test {

struct Cylinder {  // vertical, infinite in z
  Eigen::Vector2d centre_m{0.0, 0.0};
  double radius_m = 0.3;
};

struct Box {
  Eigen::Vector3d lo_m{0.0, 0.0, 0.0};
  Eigen::Vector3d hi_m{0.0, 0.0, 0.0};
};

struct HalfSpace {  // the obstacle is {p : normal . (p - point) < 0}
  Eigen::Vector3d point_m{0.0, 0.0, 0.0};
  Eigen::Vector3d normal{0.0, 0.0, 1.0};  // unit, pointing into free space
};

class AnalyticField final : public planning::DistanceField {
 public:
  // truncation_m may be +inf (ground truth). signed_inside: negative distances inside obstacles instead
  // of 0 (the EDT is unsigned).
  explicit AnalyticField(double truncation_m = 1.0, bool signed_inside = false);

  void addCylinder(const Cylinder& c);
  void addBox(const Box& b) { boxes_.push_back(b); }
  void addHalfSpace(const HalfSpace& h) { half_spaces_.push_back(h); }
  void setStampS(double stamp_s) { stamp_s_ = stamp_s; }

  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override;
  double truncationM() const override { return truncation_m_; }
  double stampS() const override { return stamp_s_; }

  // Signed distance to the union (negative inside), not truncated: the ground truth.
  double signedDistance(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient = nullptr) const;
  // The same geometry with another truncation / sign convention.
  AnalyticField withTruncation(double truncation_m, bool signed_inside = false) const;

  const std::vector<Cylinder>& cylinders() const { return cylinders_; }

 private:
  // Signed distance over the primitives that can be nearer than limit_m (all when limit is inf).
  double nearest(const Eigen::Vector3d& p_m, double limit_m, Eigen::Vector3d* gradient) const;
  std::int64_t bucketKey(int bx, int by) const {
    return (static_cast<std::int64_t>(bx) << 32) ^ static_cast<std::uint32_t>(by);
  }
  void rebuildIndex();

  double truncation_m_;
  bool signed_inside_;
  double stamp_s_ = 0.0;
  std::vector<Cylinder> cylinders_;
  std::vector<Box> boxes_;
  std::vector<HalfSpace> half_spaces_;
  double max_radius_m_ = 0.0;
  double bucket_m_ = 2.0;
  std::unordered_map<std::int64_t, std::vector<int>> buckets_;
};

// A decorator for the planner's view: the inner field seen through a box centred on a moving point (the
// extent of a grid that scrolls with the vehicle; outside: the truncation distance), with a stamp.
class MapView final : public planning::DistanceField {
 public:
  explicit MapView(const planning::DistanceField& inner) : inner_(&inner) {}
  // half_extent_m all +inf (default): no window.
  void setWindow(const Eigen::Vector3d& centre_m, const Eigen::Vector3d& half_extent_m) {
    centre_m_ = centre_m;
    half_extent_m_ = half_extent_m;
  }
  void setStampS(double stamp_s) { stamp_s_ = stamp_s; }

  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override;
  double truncationM() const override { return inner_->truncationM(); }
  double stampS() const override { return stamp_s_; }

 private:
  const planning::DistanceField* inner_;
  Eigen::Vector3d centre_m_{0.0, 0.0, 0.0};
  Eigen::Vector3d half_extent_m_{std::numeric_limits<double>::infinity(),
                                 std::numeric_limits<double>::infinity(),
                                 std::numeric_limits<double>::infinity()};
  double stamp_s_ = 0.0;
};

// A thick wall: the box [x0, x0 + thickness] x [y0, y1] x [0, height], plus a ground plane at z = 0.
AnalyticField makeWall(double x0_m, double thickness_m, double y0_m, double y1_m, double height_m,
                       double truncation_m = 1.0, bool ground = true);

// A patch of forest: round(area * density) cylinders, centres uniform over [x0, x1] x [y0, y1], radii
// uniform in [min_radius, max_radius] (REFERENCE.md: mean obstacle radius 0.46 m at 1 m flight height),
// none whose surface comes within keep_clear_radius_m of a keep_clear point; a ground plane at z = 0.
struct ForestPatchParams {
  double x0_m = 0.0, x1_m = 30.0, y0_m = -8.0, y1_m = 8.0;
  double density_per_m2 = 0.1;
  double min_radius_m = 0.2, max_radius_m = 0.7;
  std::vector<Eigen::Vector2d> keep_clear_m;
  double keep_clear_radius_m = 1.5;
  bool ground = true;
  double truncation_m = 1.0;
  std::uint64_t seed = 1;
};
AnalyticField makeForestPatch(const ForestPatchParams& params);

}  // namespace scrollgrid::test
