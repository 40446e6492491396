#include "scrollgrid/planning/distance_field.h"

#include <algorithm>
#include <cmath>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {

void DistanceField::distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                                std::span<Eigen::Vector3d> gradients) const {
  SCROLLGRID_CHECK(distances_m.size() == points_m.size(), "distancesAt: distances size differs from points");
  SCROLLGRID_CHECK(gradients.empty() || gradients.size() == points_m.size(),
                   "distancesAt: gradients neither empty nor the size of points");
  if (gradients.empty()) {
    for (std::size_t i = 0; i < points_m.size(); ++i) distances_m[i] = distanceAt(points_m[i], nullptr);
  } else {
    for (std::size_t i = 0; i < points_m.size(); ++i) distances_m[i] = distanceAt(points_m[i], &gradients[i]);
  }
}

double DistanceField::seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                                        const FreeAnyway& /*free_anyway*/) const {
  const double d = distanceAt(p_m, nullptr);
  return std::isnan(d) ? 0.0 : std::max(0.0, std::min(d, radius_m));
}

void CeilingField::apply(const Eigen::Vector3d& p_m, double* d, Eigen::Vector3d* gradient) const {
  const double below = std::max(0.0, ceiling_z_m_ - p_m.z());
  if (below >= *d || below >= inner_->truncationM()) return;
  *d = below;
  if (gradient != nullptr)
    *gradient = below > 0.0 ? Eigen::Vector3d(0.0, 0.0, -1.0) : Eigen::Vector3d::Zero();
}

double CeilingField::distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const {
  double d = inner_->distanceAt(p_m, gradient);
  apply(p_m, &d, gradient);
  return d;
}

double CeilingField::seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                                       const FreeAnyway& free_anyway) const {
  return std::min(inner_->seenFreeDistanceM(p_m, radius_m, free_anyway),
                  std::max(0.0, ceiling_z_m_ - p_m.z()));
}

void CeilingField::distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                               std::span<Eigen::Vector3d> gradients) const {
  inner_->distancesAt(points_m, distances_m, gradients);
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    apply(points_m[i], &distances_m[i], gradients.empty() ? nullptr : &gradients[i]);
  }
}

}  // namespace scrollgrid::planning
