#include "scrollgrid/occupancy/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace scrollgrid::occupancy {
namespace {
bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

Status StereoCameraModel::validate() const {
  std::ostringstream why;
  if (width_px < 1 || height_px < 1 || width_px > 8192 || height_px > 8192) {
    why << "image size must be in [1, 8192] px, got " << width_px << "x" << height_px;
  } else if (!finitePositive(focal_px)) {
    why << "focal_px must be positive and finite, got " << focal_px;
  } else if (!finitePositive(baseline_m)) {
    why << "baseline_m must be positive and finite, got " << baseline_m;
  } else if (!std::isfinite(cx_px) || !std::isfinite(cy_px) || cx_px < 0 || cy_px < 0 || cx_px > width_px ||
             cy_px > height_px) {
    why << "principal point (" << cx_px << ", " << cy_px << ") px must lie inside the " << width_px << "x"
        << height_px << " image";
  } else if (!finitePositive(min_disparity_px) || !finitePositive(max_disparity_px) ||
             min_disparity_px >= max_disparity_px) {
    why << "disparity range must satisfy 0 < min < max, got [" << min_disparity_px << ", " << max_disparity_px
        << "] px";
  }
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("camera model: " + s);
}

Status DisparityFrame::validate() const {
  if (Status s = camera.validate(); !s) return s;
  const std::size_t expected =
      static_cast<std::size_t>(camera.width_px) * static_cast<std::size_t>(camera.height_px);
  if (disparity_px.size() != expected) {
    std::ostringstream why;
    why << "disparity image has " << disparity_px.size() << " pixels, the camera model says "
        << camera.width_px << "x" << camera.height_px << " = " << expected;
    return Status::invalid(why.str());
  }
  if (!world_T_camera.matrix().allFinite()) return Status::invalid("camera pose is not finite");
  const Eigen::Matrix3d r = world_T_camera.linear();
  if (!(r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
    return Status::invalid("camera pose rotation is not orthonormal");
  }
  return Status::ok();
}

int filterIsolatedDisparities(std::span<const float> disparity_px, const StereoCameraModel& camera,
                              int min_support, std::vector<float>* out) {
  constexpr float kTolerancePx = 0.25f, kToleranceRelative = 0.1f;
  const int w = camera.width_px, h = camera.height_px;
  out->assign(disparity_px.begin(), disparity_px.end());
  if (min_support <= 0) return 0;
  int removed = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float d = disparity_px[static_cast<std::size_t>(v) * w + u];
      if (!camera.isValidDisparity(d)) continue;
      const float tolerance = std::max(kTolerancePx, kToleranceRelative * d);
      int support = 0;
      for (int dv = -1; dv <= 1 && support < min_support; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int nu = u + du, nv = v + dv;
          if ((du == 0 && dv == 0) || nu < 0 || nv < 0 || nu >= w || nv >= h) continue;
          const float n = disparity_px[static_cast<std::size_t>(nv) * w + nu];
          if (camera.isValidDisparity(n) && std::abs(n - d) <= tolerance) ++support;
        }
      }
      if (support < min_support) {
        (*out)[static_cast<std::size_t>(v) * w + u] = std::numeric_limits<float>::quiet_NaN();
        ++removed;
      }
    }
  }
  return removed;
}

}  // namespace scrollgrid::occupancy
