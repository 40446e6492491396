#include "scrollgrid/sim/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scrollgrid::sim {

namespace {
// Body FLU: x forward, y left, z up. Optical: z = forward, x = -left (right), y = -up (down).
Eigen::Matrix3d bodyRotationOptical() {
  Eigen::Matrix3d body_R_optical;
  body_R_optical.col(0) = Eigen::Vector3d(0, -1, 0);
  body_R_optical.col(1) = Eigen::Vector3d(0, 0, -1);
  body_R_optical.col(2) = Eigen::Vector3d(1, 0, 0);
  return body_R_optical;
}
}  // namespace

Eigen::Isometry3d cameraPoseFromBody(const Eigen::Isometry3d& world_T_body, double pitch_down_rad,
                                     double forward_offset_m) {
  Eigen::Isometry3d body_T_camera = Eigen::Isometry3d::Identity();
  body_T_camera.linear() =
      Eigen::AngleAxisd(pitch_down_rad, Eigen::Vector3d::UnitY()).toRotationMatrix() * bodyRotationOptical();
  body_T_camera.translation() = Eigen::Vector3d(forward_offset_m, 0, 0);
  return world_T_body * body_T_camera;
}

Eigen::Isometry3d cameraPose(const Point3& body_position_m, double body_yaw_rad, double pitch_down_rad,
                             double forward_offset_m) {
  const Eigen::Matrix3d body_R_optical = bodyRotationOptical();
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(pitch_down_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(body_yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = yaw * pitch * body_R_optical;
  t.translation() = body_position_m + yaw * Eigen::Vector3d(forward_offset_m, 0, 0);
  return t;
}

std::vector<float> renderIdealDisparity(const Forest& forest, const occupancy::StereoCameraModel& camera,
                                        const Eigen::Isometry3d& world_T_camera, double max_range_m,
                                        const std::optional<PixelBox>& only) {
  std::vector<float> out(static_cast<std::size_t>(camera.width_px) * camera.height_px,
                         std::numeric_limits<float>::quiet_NaN());
  const Eigen::Matrix3d r = world_T_camera.linear();
  const Point3 origin = world_T_camera.translation();
  const double fb = camera.focal_px * camera.baseline_m;
  const PixelBox box = only.value_or(PixelBox{0, camera.width_px, 0, camera.height_px});
  const int u0 = std::max(box.u_begin, 0), u1 = std::min(box.u_end, camera.width_px);
  std::vector<Point3> dirs(static_cast<std::size_t>(std::max(0, u1 - u0)));
  std::vector<double> norms(dirs.size());
  std::vector<std::optional<RayHit>> hits(dirs.size());
  for (int v = std::max(box.v_begin, 0); v < std::min(box.v_end, camera.height_px); ++v) {
    // A row's rays at once (packets on mesh trees).
    for (int u = u0; u < u1; ++u) {
      const Eigen::Vector3d ray((u - camera.cx_px) / camera.focal_px, (v - camera.cy_px) / camera.focal_px,
                                1.0);
      const std::size_t k = static_cast<std::size_t>(u - u0);
      norms[k] = ray.norm();
      dirs[k] = r * (ray / norms[k]);
    }
    forest.raycastHits(origin, dirs.data(), dirs.size(), max_range_m, hits.data());
    for (int u = u0; u < u1; ++u) {
      const std::size_t k = static_cast<std::size_t>(u - u0);
      if (!hits[k] || hits[k]->t_m <= 0.0) continue;
      const double depth = hits[k]->t_m / norms[k];  // along the optical axis
      out[static_cast<std::size_t>(v) * camera.width_px + u] = static_cast<float>(fb / depth);
    }
  }
  return out;
}

occupancy::StereoCameraModel thesisDisparityCamera() {
  occupancy::StereoCameraModel c;
  c.width_px = 160;
  c.height_px = 120;
  c.focal_px = 448.1 * 160.0 / 752.0;
  c.baseline_m = 0.11;
  c.cx_px = 79.5;
  c.cy_px = 59.5;
  c.min_disparity_px = 0.25;
  c.max_disparity_px = 64.0 * 160.0 / 752.0;  // 64 disparities at full resolution
  return c;
}

}  // namespace scrollgrid::sim
