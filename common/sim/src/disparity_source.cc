#include "scrollgrid/sim/disparity_source.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "scrollgrid/sim/camera.h"

namespace scrollgrid::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void maskOutsideFov(std::vector<float>& d, const occupancy::StereoCameraModel& camera) {
  for (int v = 0; v < camera.height_px; ++v) {
    for (int u = 0; u < camera.width_px; ++u) {
      if (!insideSensorFov(camera, u, v)) d[static_cast<std::size_t>(v) * camera.width_px + u] = kNaN;
    }
  }
}

}  // namespace

std::string_view toString(DisparityMode mode) {
  switch (mode) {
    case DisparityMode::kIdeal:
      return "ideal";
    case DisparityMode::kSgbm:
      return "sgbm";
    case DisparityMode::kNoisy:
      return "noisy";
  }
  return "?";
}

Result<DisparityMode> parseDisparityMode(std::string_view name) {
  if (name == "ideal") return DisparityMode::kIdeal;
  if (name == "sgbm") return DisparityMode::kSgbm;
  if (name == "noisy") return DisparityMode::kNoisy;
  return Status::invalid("camera mode must be ideal, sgbm or noisy, got '" + std::string(name) + "'");
}

std::string_view toString(PixelClass c) {
  switch (c) {
    case PixelClass::kOutsideFov:
      return "outside_fov";
    case PixelClass::kLeftBorder:
      return "left_border";
    case PixelClass::kNoTruth:
      return "no_truth";
    case PixelClass::kTooNear:
      return "too_near";
    case PixelClass::kOccluded:
      return "occluded";
    case PixelClass::kEdge:
      return "edge";
    case PixelClass::kInterior:
      return "interior";
  }
  return "?";
}

double grossThresholdPx(double core_sigma_px) { return std::max(3.0 * core_sigma_px, 0.2); }

bool insideSensorFov(const occupancy::StereoCameraModel& camera, int u, int v) {
  const double s = ViSensor::kFocalPx / camera.focal_px;
  const double x = (u - camera.cx_px) * s + (ViSensor::kWidthPx - 1) / 2.0;
  const double y = (v - camera.cy_px) * s + (ViSensor::kHeightPx - 1) / 2.0;
  return x >= -0.5 && x <= ViSensor::kWidthPx - 0.5 && y >= -0.5 && y <= ViSensor::kHeightPx - 0.5;
}

PixelBox sensorFovBox(const occupancy::StereoCameraModel& camera, int margin_px) {
  PixelBox box{camera.width_px, 0, camera.height_px, 0};
  for (int v = 0; v < camera.height_px; ++v) {
    for (int u = 0; u < camera.width_px; ++u) {
      if (!insideSensorFov(camera, u, v)) continue;
      box.u_begin = std::min(box.u_begin, u);
      box.u_end = std::max(box.u_end, u + 1);
      box.v_begin = std::min(box.v_begin, v);
      box.v_end = std::max(box.v_end, v + 1);
    }
  }
  if (box.u_begin >= box.u_end) return PixelBox{};  // nothing inside
  box.u_begin = std::max(box.u_begin - margin_px, 0);
  box.u_end = std::min(box.u_end + margin_px, camera.width_px);
  box.v_begin = std::max(box.v_begin - margin_px, 0);
  box.v_end = std::min(box.v_end + margin_px, camera.height_px);
  return box;
}

std::vector<PixelClass> classifyPixels(std::span<const float> truth,
                                       const occupancy::StereoCameraModel& camera,
                                       const PixelClassParams& params) {
  const int w = camera.width_px, h = camera.height_px;
  SCROLLGRID_CHECK(truth.size() == static_cast<std::size_t>(w) * h, "truth size does not match the camera");
  auto at = [&](int u, int v) { return truth[static_cast<std::size_t>(v) * w + u]; };
  auto seen = [&](float d) { return std::isfinite(d) && d >= camera.min_disparity_px; };
  std::vector<PixelClass> out(truth.size(), PixelClass::kInterior);
  // right_min[u] = min over k > u of (k - d(k)) among seen pixels of the row: where the nearest surface to
  // the right of u lands in the right image.
  std::vector<double> right_min(static_cast<std::size_t>(w));
  for (int v = 0; v < h; ++v) {
    double running = std::numeric_limits<double>::infinity();
    for (int u = w - 1; u >= 0; --u) {
      right_min[static_cast<std::size_t>(u)] = running;
      const float d = at(u, v);
      if (seen(d)) running = std::min(running, u - static_cast<double>(d));
    }
    for (int u = 0; u < w; ++u) {
      PixelClass& c = out[static_cast<std::size_t>(v) * w + u];
      const float d = at(u, v);
      if (params.mask_outside_sensor_fov && !insideSensorFov(camera, u, v)) {
        c = PixelClass::kOutsideFov;
      } else if (u < params.left_border_columns) {
        c = PixelClass::kLeftBorder;
      } else if (!seen(d)) {
        c = PixelClass::kNoTruth;
      } else if (d > camera.max_disparity_px) {
        c = PixelClass::kTooNear;
      } else {
        // Occluded in the right view: a pixel to the right lands left of this one's match (u - d).
        const bool occluded = u - d < -0.5 || right_min[static_cast<std::size_t>(u)] < u - d;
        bool edge = false;
        for (int dv = -1; dv <= 1 && !edge; ++dv) {
          for (int du = -1; du <= 1 && !edge; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || uu >= w || vv < 0 || vv >= h) continue;
            const float dn = at(uu, vv);
            edge = !seen(dn) || std::abs(dn - d) > params.edge_threshold_px;
          }
        }
        c = occluded ? PixelClass::kOccluded : edge ? PixelClass::kEdge : PixelClass::kInterior;
      }
    }
  }
  return out;
}

double Quantiles5::sample(double u) const {
  static constexpr double kAt[5] = {0.05, 0.25, 0.5, 0.75, 0.95};
  if (u <= kAt[0]) return q[0];
  for (int i = 1; i < 5; ++i) {
    if (u <= kAt[i]) return q[i - 1] + (q[i] - q[i - 1]) * (u - kAt[i - 1]) / (kAt[i] - kAt[i - 1]);
  }
  return q[4];
}

Status NoisyDisparityParams::validate() const {
  for (int c = 0; c < kNumPixelClasses; ++c) {
    const ClassErrorModel& m = model[static_cast<std::size_t>(c)];
    bool ok = m.invalid >= 0.0 && m.invalid <= 1.0 && m.outlier >= 0.0 && m.outlier <= 1.0 &&
              m.fatten >= 0.0 && m.fatten <= 1.0 && std::isfinite(m.bias_px) && std::isfinite(m.sigma_px) &&
              m.sigma_px >= 0.0;
    for (int i = 0; i < 5; ++i)
      ok = ok && std::isfinite(m.gross.q[i]) && (i == 0 || m.gross.q[i] >= m.gross.q[i - 1]);
    if (!ok) {
      return Status::invalid("noisy disparity params: class " +
                             std::string(toString(static_cast<PixelClass>(c))) +
                             " needs probabilities in [0, 1], sigma >= 0 and increasing finite quantiles");
    }
  }
  if (!(classes.left_border_columns >= 0 && std::isfinite(classes.edge_threshold_px) &&
        classes.edge_threshold_px > 0.0)) {
    return Status::invalid("noisy disparity params: need left_border_columns >= 0 and edge_threshold_px > 0");
  }
  return Status::ok();
}

Status DisparityCameraConfig::validate() const {
  StereoRenderParams r = render;
  r.width_px = sgbm_width_px;
  if (Status s = r.validate(); !s) return s;
  if (Status s = sgbm.validate(); !s) return s;
  if (Status s = noisy.validate(); !s) return s;
  if (!(downsample_min_valid_fraction > 0.0 && downsample_min_valid_fraction <= 1.0))
    return Status::invalid("camera config: downsample_min_valid_fraction must be in (0, 1]");
  return Status::ok();
}

std::vector<float> trueDisparity(const Forest& forest, const occupancy::StereoCameraModel& camera,
                                 const Eigen::Isometry3d& world_T_camera,
                                 const std::optional<PixelBox>& only) {
  const double max_range = camera.focal_px * camera.baseline_m / camera.min_disparity_px;
  return renderIdealDisparity(forest, camera, world_T_camera, max_range, only);
}

IdealDisparitySource::IdealDisparitySource(const Forest& forest, bool mask_outside_sensor_fov)
    : forest_(&forest), mask_(mask_outside_sensor_fov) {
  camera_ = thesisDisparityCamera();
  if (mask_) cast_ = sensorFovBox(camera_, 0);
}

DisparityImage IdealDisparitySource::render(const Eigen::Isometry3d& world_T_camera) {
  DisparityImage img;
  img.camera = camera_;
  img.world_T_camera = world_T_camera;
  img.disparity_px = trueDisparity(*forest_, camera_, world_T_camera, cast_);
  if (mask_) maskOutsideFov(img.disparity_px, camera_);
  return img;
}

namespace {
StereoRenderParams withWidth(StereoRenderParams p, int width_px, std::uint64_t seed) {
  p.width_px = width_px;
  p.seed = seed;
  return p;
}
}  // namespace

SgbmDisparitySource::SgbmDisparitySource(const Forest& forest, const DisparityCameraConfig& config)
    : renderer_(StereoRenderer::create(forest, withWidth(config.render, config.sgbm_width_px, config.seed))
                    .value()),
      sgbm_(config.sgbm),
      min_valid_fraction_(config.downsample_min_valid_fraction),
      mask_(config.mask_outside_sensor_fov) {
  camera_ = thesisDisparityCamera();
}

DisparityImage SgbmDisparitySource::render(const Eigen::Isometry3d& world_T_camera) {
  auto t0 = std::chrono::steady_clock::now();
  pair_ = renderer_.render(world_T_camera);
  timing_.render_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  full_ = sgbmDisparity(pair_, sgbm_);
  timing_.match_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  DisparityImage img;
  img.camera = camera_;
  img.world_T_camera = world_T_camera;
  // The rendered image covers exactly the sensor's field of view, so pixels outside it come out NaN anyway.
  img.disparity_px = thesisImageFromSgbm(full_, pair_.camera, min_valid_fraction_, mask_);
  timing_.downsample_ms = msSince(t0);
  return img;
}

std::vector<float> thesisImageFromSgbm(std::span<const float> full, const PinholeCamera& pair_camera,
                                       double min_valid_fraction, bool mask_outside_sensor_fov) {
  const occupancy::StereoCameraModel camera = thesisDisparityCamera();
  std::vector<float> out = downsampleDisparity(full, pair_camera, camera, min_valid_fraction);
  if (mask_outside_sensor_fov) maskOutsideFov(out, camera);
  return out;
}

NoisyDisparitySource::NoisyDisparitySource(const Forest& forest, const NoisyDisparityParams& params,
                                           std::uint64_t seed)
    : forest_(&forest), params_(params), rng_(seed) {
  camera_ = thesisDisparityCamera();
  if (params_.classes.mask_outside_sensor_fov) {
    // Full rows: the occlusion class reads everything to the right of a pixel in its row.
    cast_ = sensorFovBox(camera_, 1);
    cast_->u_begin = 0;
    cast_->u_end = camera_.width_px;
  }
}

DisparityImage NoisyDisparitySource::render(const Eigen::Isometry3d& world_T_camera) {
  DisparityImage img;
  img.camera = camera_;
  img.world_T_camera = world_T_camera;
  img.disparity_px = corrupt(trueDisparity(*forest_, camera_, world_T_camera, cast_));
  return img;
}

double NoisyDisparitySource::draw(int u, int v, PixelClass c, std::span<const float> truth,
                                  std::uniform_real_distribution<double>& unit,
                                  std::normal_distribution<double>& gauss) {
  const int w = camera_.width_px, h = camera_.height_px;
  const std::size_t i = static_cast<std::size_t>(v) * w + u;
  const ClassErrorModel& m = params_.of(c);
  if (c == PixelClass::kNoTruth) return m.gross.sample(unit(rng_));  // spurious, where nothing is in range
  if (unit(rng_) >= m.outlier) return truth[i] + m.bias_px + m.sigma_px * gauss(rng_);
  double fg = truth[i];  // the nearest surface around: the foreground at an edge
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = -1; du <= 1; ++du) {
      const int uu = std::clamp(u + du, 0, w - 1), vv = std::clamp(v + dv, 0, h - 1);
      const float dn = truth[static_cast<std::size_t>(vv) * w + uu];
      if (std::isfinite(dn)) fg = std::max(fg, static_cast<double>(dn));
    }
  }
  if (fg - truth[i] > grossThresholdPx(m.sigma_px) && unit(rng_) < m.fatten) {
    return fg + params_.of(PixelClass::kInterior).sigma_px * gauss(rng_);  // matched on the foreground
  }
  if (c == PixelClass::kTooNear) return camera_.max_disparity_px * m.gross.sample(unit(rng_));
  return truth[i] + m.gross.sample(unit(rng_));
}

std::vector<float> NoisyDisparitySource::corrupt(std::span<const float> truth) {
  const int w = camera_.width_px, h = camera_.height_px;
  const std::vector<PixelClass> classes = classifyPixels(truth, camera_, params_.classes);
  std::vector<float> out(truth.size(), kNaN);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const PixelClass c = classes[i];
      const ClassErrorModel& m = params_.of(c);
      if (c == PixelClass::kOutsideFov || !(c == PixelClass::kNoTruth || std::isfinite(truth[i]))) continue;
      if (unit(rng_) < m.invalid) continue;
      // The fitted invalid share already holds every way SGBM loses a pixel (including values it reports out
      // of range), so a draw out of range is drawn again rather than dropped.
      double d = 0.0;
      for (int attempt = 0; attempt < 8; ++attempt) {
        d = draw(u, v, c, truth, unit, gauss);
        if (camera_.isValidDisparity(static_cast<float>(d))) break;
      }
      out[i] = static_cast<float>(std::clamp(d, camera_.min_disparity_px, camera_.max_disparity_px));
    }
  }
  return out;
}

Result<std::unique_ptr<DisparitySource>> makeDisparitySource(const Forest& forest,
                                                             const DisparityCameraConfig& config) {
  if (Status s = config.validate(); !s) return s;
  std::unique_ptr<DisparitySource> out;
  switch (config.mode) {
    case DisparityMode::kIdeal:
      out = std::make_unique<IdealDisparitySource>(forest, config.mask_outside_sensor_fov);
      break;
    case DisparityMode::kSgbm:
      out = std::make_unique<SgbmDisparitySource>(forest, config);
      break;
    case DisparityMode::kNoisy: {
      NoisyDisparityParams p = config.noisy;
      p.classes.mask_outside_sensor_fov = config.mask_outside_sensor_fov;
      out = std::make_unique<NoisyDisparitySource>(forest, p, config.seed);
      break;
    }
  }
  return out;
}

}  // namespace scrollgrid::sim
