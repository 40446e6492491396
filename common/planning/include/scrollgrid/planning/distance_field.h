#pragma once
// The planner's read-only view of a distance field. The planner depends on nothing else of the map: an
// adapter from the EDT (or an analytic scene in tests) implements this interface.

#include <functional>
#include <limits>
#include <span>

#include <Eigen/Core>

namespace scrollgrid::planning {

class DistanceField {
 public:
  static constexpr double kUnknownStamp = std::numeric_limits<double>::quiet_NaN();

  virtual ~DistanceField() = default;

  // Distance in metres from p to the nearest obstacle, saturating at truncationM() (also where nothing
  // is mapped: unknown counts as free, as in the baseline); 0 inside an obstacle for an unsigned field,
  // negative for a signed one. When gradient is not null it receives d distance / d p (zero where the
  // value is saturated). Implementations must be safe to call concurrently from several threads.
  virtual double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const = 0;
  // Batch form: distances_m.size() == points_m.size(); gradients empty (not wanted) or the same size.
  // The default loops over distanceAt; an implementation may do better (one lock, cache locality).
  virtual void distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                           std::span<Eigen::Vector3d> gradients) const;
  // The saturation distance (the EDT's truncation), metres.
  virtual double truncationM() const = 0;
  // Unknown space the safe stop may count as free (the vehicle's own sphere, the take-off volume).
  using FreeAnyway = std::function<bool(const Eigen::Vector3d&)>;
  // The safe stop's reading (docs/PLANNING.md, "The safe stop"): the distance from p to the nearest space
  // within radius_m of it that the map has not seen free (an obstacle's volume, or unknown space where
  // free_anyway does not hold), radius_m when there is none, 0 for NaN. It never over-estimates. The
  // default, for an exact field that knows no unknown space (an analytic scene), is distanceAt capped.
  virtual double seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                                   const FreeAnyway& free_anyway) const;
  // Acquisition stamp, in seconds on the planner's clock, of the newest sensor data the field reflects;
  // kUnknownStamp (NaN) when the field does not know. The planner treats old or unknown stamps as stale.
  virtual double stampS() const { return kUnknownStamp; }
};

// A field with one more obstacle: the half-space above a horizontal ceiling (a flight ceiling), so
// that plans keep their clearance from it as from any obstacle. Distances and stamp otherwise those of
// the inner field, which must outlive this one.
class CeilingField final : public DistanceField {
 public:
  CeilingField(const DistanceField& inner, double ceiling_z_m) : inner_(&inner), ceiling_z_m_(ceiling_z_m) {}
  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override;
  void distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                   std::span<Eigen::Vector3d> gradients) const override;
  double seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                           const FreeAnyway& free_anyway) const override;
  double truncationM() const override { return inner_->truncationM(); }
  double stampS() const override { return inner_->stampS(); }

 private:
  // Lowers d (and its gradient) to the distance below the ceiling where that is nearer.
  void apply(const Eigen::Vector3d& p_m, double* d, Eigen::Vector3d* gradient) const;
  const DistanceField* inner_;
  double ceiling_z_m_;
};

}  // namespace scrollgrid::planning
