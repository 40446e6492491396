#pragma once
// The planner's view (planning::DistanceField) of a multiresolution EDT: the seam between the map and
// the planner, used by the in-process flight and by the planner service over its distance-grid mirror.

#include <span>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/planning/distance_field.h"

namespace scrollgrid::flight {

class EdtField final : public planning::DistanceField {
 public:
  // The EDT must outlive the field. stamp_s: acquisition time of the newest image the EDT reflects.
  explicit EdtField(const edt::MultiresEdt& edt, double stamp_s = kUnknownStamp)
      : edt_(&edt), stamp_s_(stamp_s) {}

  void setStampS(double stamp_s) { stamp_s_ = stamp_s; }

  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override {
    return edt_->distanceAt(p_m, gradient);
  }
  void distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                   std::span<Eigen::Vector3d> gradients) const override {
    edt_->distancesAt(points_m, distances_m, gradients);
  }
  double truncationM() const override { return edt_->truncationM(); }
  double stampS() const override { return stamp_s_; }

 private:
  const edt::MultiresEdt* edt_;
  double stamp_s_;
};

}  // namespace scrollgrid::flight
