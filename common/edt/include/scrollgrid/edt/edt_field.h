#pragma once
// The planner's view (planning::DistanceField) of a multiresolution EDT: the seam between the map and
// the planner, used by the in-process flight and by the planner service over its distance-grid mirror.
// Header-only, in its own target (scrollgrid::edt_field, common/edt/CMakeLists.txt), so that the EDT
// itself does not depend on planning.

#include <span>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/planning/distance_field.h"

namespace scrollgrid::edt {

class EdtField final : public planning::DistanceField {
 public:
  // The EDT must outlive the field. stamp_s: acquisition time of the newest image the EDT reflects.
  explicit EdtField(const MultiresEdt& edt, double stamp_s = kUnknownStamp) : edt_(&edt), stamp_s_(stamp_s) {}

  void setStampS(double stamp_s) { stamp_s_ = stamp_s; }
  // The occupancy the EDT was computed from, for seenFreeDistanceM (it must outlive the field); without
  // one nothing counts as seen free, so a planner with a safe stop commits no motion.
  void setOccupancy(const occupancy::OccupancyGrid* grid) { grid_ = grid; }

  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override {
    return edt_->distanceAt(p_m, gradient);
  }
  void distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                   std::span<Eigen::Vector3d> gradients) const override {
    edt_->distancesAt(points_m, distances_m, gradients);
  }
  // Against the occupancy itself, exact on the cells' volumes (the EDT between cell centres may read too
  // far next to coarse cells: docs/EDT.md, "Lower bound").
  double seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                           const FreeAnyway& free_anyway) const override {
    return grid_ != nullptr ? grid_->unseenDistanceM(p_m, radius_m, free_anyway) : 0.0;
  }
  double truncationM() const override { return edt_->truncationM(); }
  double stampS() const override { return stamp_s_; }

 private:
  const MultiresEdt* edt_;
  double stamp_s_;
  const occupancy::OccupancyGrid* grid_ = nullptr;
};

}  // namespace scrollgrid::edt
