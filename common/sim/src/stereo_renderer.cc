#include "scrollgrid/sim/stereo_renderer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

namespace scrollgrid::sim {

PinholeCamera viSensorCamera(int width_px) {
  SCROLLGRID_CHECK(width_px >= 16 && width_px <= 4 * ViSensor::kWidthPx, "camera width out of range");
  const double s = static_cast<double>(width_px) / ViSensor::kWidthPx;
  PinholeCamera c;
  c.width_px = width_px;
  c.height_px = static_cast<int>(std::lround(ViSensor::kHeightPx * s));
  c.focal_px = ViSensor::kFocalPx * s;
  c.cx_px = (c.width_px - 1) / 2.0;
  c.cy_px = (c.height_px - 1) / 2.0;
  return c;
}

Status StereoRenderParams::validate() const {
  std::ostringstream why;
  if (width_px < 32 || width_px > 4 * ViSensor::kWidthPx)
    why << "width_px must be in [32, 3008], got " << width_px;
  else if (!(std::isfinite(baseline_m) && baseline_m > 0.0))
    why << "baseline_m must be positive";
  else if (!(std::isfinite(pixel_noise_sigma) && pixel_noise_sigma >= 0.0 && pixel_noise_sigma < 1.0))
    why << "pixel_noise_sigma must be in [0, 1), got " << pixel_noise_sigma;
  else if (!(std::isfinite(max_range_m) && max_range_m > 0.0))
    why << "max_range_m must be positive";
  else if (!(sun_direction.allFinite() && sun_direction.norm() > 1e-9))
    why << "sun_direction must be nonzero";
  else if (threads != 1 && threads != 2)
    why << "threads must be 1 or 2, got " << threads;
  else if (!(ambient >= 0.0 && ambient <= 1.0))
    why << "ambient must be in [0, 1]";
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("stereo render params: " + s);
}

Result<StereoRenderer> StereoRenderer::create(const Forest& forest, const StereoRenderParams& params) {
  if (Status s = params.validate(); !s) return s;
  return StereoRenderer(forest, params);
}

StereoRenderer::StereoRenderer(const Forest& forest, const StereoRenderParams& params)
    : forest_(&forest),
      params_(params),
      camera_(viSensorCamera(params.width_px)),
      sun_(params.sun_direction.normalized()),
      rng_(params.seed) {}

std::vector<float> StereoRenderer::radiance(const Eigen::Isometry3d& world_T_camera) const {
  const PinholeCamera& c = camera_;
  std::vector<float> out(static_cast<std::size_t>(c.width_px) * c.height_px);
  const Eigen::Matrix3d r = world_T_camera.linear();
  const Point3 origin = world_T_camera.translation();
  const double inv_f = 1.0 / c.focal_px;
  std::vector<Point3> dirs(static_cast<std::size_t>(c.width_px));
  std::vector<double> norms(dirs.size());
  std::vector<std::optional<RayHit>> hits(dirs.size());
  for (int v = 0; v < c.height_px; ++v) {
    // A row's rays at once (packets on mesh trees).
    for (int u = 0; u < c.width_px; ++u) {
      const Eigen::Vector3d ray((u - c.cx_px) * inv_f, (v - c.cy_px) * inv_f, 1.0);
      norms[static_cast<std::size_t>(u)] = ray.norm();
      dirs[static_cast<std::size_t>(u)] = r * (ray / norms[static_cast<std::size_t>(u)]);
    }
    forest_->raycastHits(origin, dirs.data(), dirs.size(), params_.max_range_m, hits.data());
    for (int u = 0; u < c.width_px; ++u) {
      const Eigen::Vector3d& dir = dirs[static_cast<std::size_t>(u)];
      const double norm = norms[static_cast<std::size_t>(u)];
      const std::optional<RayHit>& hit = hits[static_cast<std::size_t>(u)];
      double value;
      if (!hit) {
        value = skyRadiance(dir);
      } else {
        // Footprint: the surface length one pixel covers, stretched by the incidence angle.
        const double cos_incidence = std::max(std::abs(hit->normal.dot(dir)), 0.05);
        const double footprint = hit->t_m * inv_f * norm / cos_incidence;
        const Point3 p = origin + hit->t_m * dir;
        const double albedo = surfaceAlbedo(*forest_, *hit, p, footprint, params_.texture);
        const double light = params_.ambient + (1.0 - params_.ambient) * std::max(0.0, hit->normal.dot(sun_));
        value = albedo * light * 1.6;  // exposure: a sunlit mid-grey surface near 0.5
      }
      out[static_cast<std::size_t>(v) * c.width_px + u] = static_cast<float>(std::clamp(value, 0.0, 1.0));
    }
  }
  return out;
}

GreyImage StereoRenderer::quantise(const std::vector<float>& radiance) {
  GreyImage img;
  img.width_px = camera_.width_px;
  img.height_px = camera_.height_px;
  img.pixels.resize(radiance.size());
  std::normal_distribution<double> noise(0.0, params_.pixel_noise_sigma * 255.0);
  const bool noisy = params_.pixel_noise_sigma > 0.0;
  for (std::size_t i = 0; i < radiance.size(); ++i) {
    const double v = radiance[i] * 255.0 + (noisy ? noise(rng_) : 0.0);
    img.pixels[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  }
  return img;
}

StereoPair StereoRenderer::render(const Eigen::Isometry3d& world_T_left) {
  StereoPair pair;
  pair.camera = camera_;
  pair.baseline_m = params_.baseline_m;
  pair.world_T_left = world_T_left;
  Eigen::Isometry3d world_T_right = world_T_left * Eigen::Translation3d(params_.baseline_m, 0.0, 0.0);
  if (params_.threads == 2) {
    std::vector<float> right;
    std::thread worker([&] { right = radiance(world_T_right); });
    const std::vector<float> left = radiance(world_T_left);
    worker.join();
    pair.left = quantise(left);
    pair.right = quantise(right);
  } else {
    pair.left = quantise(radiance(world_T_left));
    pair.right = quantise(radiance(world_T_right));
  }
  return pair;
}

}  // namespace scrollgrid::sim
