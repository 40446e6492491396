#include "scrollgrid/planning/distance_field.h"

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

}  // namespace scrollgrid::planning
