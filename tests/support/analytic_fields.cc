#include "support/analytic_fields.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace scrollgrid::test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Signed distance to an axis-aligned box and its gradient.
double boxDistance(const Box& b, const Eigen::Vector3d& p, Eigen::Vector3d* grad) {
  const Eigen::Vector3d centre = 0.5 * (b.lo_m + b.hi_m), half = 0.5 * (b.hi_m - b.lo_m);
  const Eigen::Vector3d q = (p - centre).cwiseAbs() - half;
  const Eigen::Vector3d outside = q.cwiseMax(0.0);
  const double out_norm = outside.norm();
  if (out_norm > 0.0) {
    if (grad != nullptr) {
      for (int a = 0; a < 3; ++a) (*grad)[a] = outside[a] / out_norm * (p[a] >= centre[a] ? 1.0 : -1.0);
    }
    return out_norm;
  }
  int axis = 0;  // inside: the nearest face
  q.maxCoeff(&axis);
  if (grad != nullptr) {
    grad->setZero();
    (*grad)[axis] = p[axis] >= centre[axis] ? 1.0 : -1.0;
  }
  return q[axis];
}

}  // namespace

AnalyticField::AnalyticField(double truncation_m, bool signed_inside)
    : truncation_m_(truncation_m), signed_inside_(signed_inside) {}

void AnalyticField::addCylinder(const Cylinder& c) {
  cylinders_.push_back(c);
  if (c.radius_m > max_radius_m_) {
    max_radius_m_ = c.radius_m;
    rebuildIndex();
    return;
  }
  const int bx = static_cast<int>(std::floor(c.centre_m.x() / bucket_m_));
  const int by = static_cast<int>(std::floor(c.centre_m.y() / bucket_m_));
  buckets_[bucketKey(bx, by)].push_back(static_cast<int>(cylinders_.size()) - 1);
}

void AnalyticField::rebuildIndex() {
  // A bucket is at least truncation + max radius wide, so the 3 x 3 buckets around a point hold every
  // cylinder whose surface is nearer than the truncation.
  bucket_m_ = std::max(1.0, (std::isfinite(truncation_m_) ? truncation_m_ : 1.0) + max_radius_m_);
  buckets_.clear();
  for (int i = 0; i < static_cast<int>(cylinders_.size()); ++i) {
    const int bx = static_cast<int>(std::floor(cylinders_[i].centre_m.x() / bucket_m_));
    const int by = static_cast<int>(std::floor(cylinders_[i].centre_m.y() / bucket_m_));
    buckets_[bucketKey(bx, by)].push_back(i);
  }
}

double AnalyticField::nearest(const Eigen::Vector3d& p, double limit_m, Eigen::Vector3d* gradient) const {
  double best = kInf;
  Eigen::Vector3d best_grad = Eigen::Vector3d::Zero();
  auto consider = [&](double d, const Eigen::Vector3d& g) {
    if (d < best) {
      best = d;
      best_grad = g;
    }
  };
  auto cylinder = [&](const Cylinder& c) {
    const Eigen::Vector2d r = p.head<2>() - c.centre_m;
    const double rn = r.norm();
    const Eigen::Vector3d g =
        rn > 0.0 ? Eigen::Vector3d(r.x() / rn, r.y() / rn, 0.0) : Eigen::Vector3d::UnitX();
    consider(rn - c.radius_m, g);
  };
  if (std::isfinite(limit_m) && bucket_m_ >= limit_m + max_radius_m_) {
    const int bx = static_cast<int>(std::floor(p.x() / bucket_m_));
    const int by = static_cast<int>(std::floor(p.y() / bucket_m_));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        const auto it = buckets_.find(bucketKey(bx + dx, by + dy));
        if (it == buckets_.end()) continue;
        for (const int i : it->second) cylinder(cylinders_[i]);
      }
  } else {
    for (const Cylinder& c : cylinders_) cylinder(c);
  }
  Eigen::Vector3d g;
  for (const Box& b : boxes_) {
    const double d = boxDistance(b, p, &g);
    consider(d, g);
  }
  for (const HalfSpace& h : half_spaces_) consider(h.normal.dot(p - h.point_m), h.normal);
  if (gradient != nullptr) *gradient = best_grad;
  return best;
}

double AnalyticField::signedDistance(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const {
  return nearest(p_m, kInf, gradient);
}

double AnalyticField::distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const {
  Eigen::Vector3d g;
  double d = nearest(p_m, truncation_m_, &g);
  if (d >= truncation_m_) {
    d = truncation_m_;
    g.setZero();
  } else if (d < 0.0 && !signed_inside_) {
    d = 0.0;
    g.setZero();
  }
  if (gradient != nullptr) *gradient = g;
  return d;
}

AnalyticField AnalyticField::withTruncation(double truncation_m, bool signed_inside) const {
  AnalyticField f(truncation_m, signed_inside);
  f.boxes_ = boxes_;
  f.half_spaces_ = half_spaces_;
  f.stamp_s_ = stamp_s_;
  f.cylinders_ = cylinders_;
  f.max_radius_m_ = max_radius_m_;
  f.rebuildIndex();
  return f;
}

double MapView::distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const {
  if (((p_m - centre_m_).cwiseAbs().array() > half_extent_m_.array()).any()) {
    if (gradient != nullptr) gradient->setZero();
    return inner_->truncationM();
  }
  return inner_->distanceAt(p_m, gradient);
}

AnalyticField makeWall(double x0_m, double thickness_m, double y0_m, double y1_m, double height_m,
                       double truncation_m, bool ground) {
  AnalyticField f(truncation_m);
  f.addBox(Box{Eigen::Vector3d(x0_m, y0_m, -1.0), Eigen::Vector3d(x0_m + thickness_m, y1_m, height_m)});
  if (ground) f.addHalfSpace(HalfSpace{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()});
  return f;
}

AnalyticField makeForestPatch(const ForestPatchParams& params) {
  AnalyticField f(params.truncation_m);
  std::mt19937_64 rng(params.seed);
  std::uniform_real_distribution<double> ux(params.x0_m, params.x1_m), uy(params.y0_m, params.y1_m);
  std::uniform_real_distribution<double> ur(params.min_radius_m, params.max_radius_m);
  const double area = (params.x1_m - params.x0_m) * (params.y1_m - params.y0_m);
  const int n = static_cast<int>(std::lround(area * params.density_per_m2));
  for (int i = 0; i < n; ++i) {
    // Draw all three numbers first so that the forest does not depend on the keep-clear points.
    const Cylinder c{Eigen::Vector2d(ux(rng), uy(rng)), ur(rng)};
    bool keep = true;
    for (const Eigen::Vector2d& q : params.keep_clear_m) {
      if ((c.centre_m - q).norm() - c.radius_m < params.keep_clear_radius_m) keep = false;
    }
    if (keep) f.addCylinder(c);
  }
  if (params.ground) f.addHalfSpace(HalfSpace{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()});
  return f;
}

}  // namespace scrollgrid::test
