#include "scrollgrid/sim/disparity_calibration.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "scrollgrid/sim/camera.h"

namespace scrollgrid::sim {
namespace {

constexpr double kQuantileAt[5] = {0.05, 0.25, 0.5, 0.75, 0.95};

double quantile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::ptrdiff_t>(std::clamp(q, 0.0, 1.0) * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

}  // namespace

ClassErrorModel summarise(const ClassErrorStats& s, PixelClass c) {
  ClassErrorModel m;
  m.invalid = s.pixels ? s.invalidFraction() : (c == PixelClass::kOutsideFov ? 1.0 : 0.0);
  if (c == PixelClass::kOutsideFov) m.invalid = 1.0;
  if (s.errors.empty()) return m;
  if (c == PixelClass::kNoTruth) {
    for (int i = 0; i < 5; ++i) m.gross.q[i] = quantile(s.errors, kQuantileAt[i]);
    return m;
  }
  if (c == PixelClass::kTooNear) {
    // Nearer than SGBM's search range: whatever it reports is a failure, so every valid pixel is gross.
    m.outlier = 1.0;
    for (int i = 0; i < 5; ++i) m.gross.q[i] = quantile(s.of_max, kQuantileAt[i]);
    return m;
  }
  const double median = quantile(s.errors, 0.5);
  std::vector<float> dev;
  dev.reserve(s.errors.size());
  for (float e : s.errors) dev.push_back(static_cast<float>(std::abs(e - median)));
  m.bias_px = median;
  m.sigma_px = 1.4826 * quantile(dev, 0.5);
  const double threshold = grossThresholdPx(m.sigma_px);
  long long gross = 0, fattened = 0, distinct = 0;
  std::vector<float> other;
  const bool fattens = c == PixelClass::kEdge || c == PixelClass::kOccluded;
  for (std::size_t i = 0; i < s.errors.size(); ++i) {
    if (std::abs(s.errors[i] - median) <= threshold) continue;
    ++gross;
    // Fattening needs a foreground that differs from the truth by a gross error (fg - truth = e - fg_e).
    const bool has_fg = fattens && s.errors[i] - s.fg_errors[i] > threshold;
    distinct += has_fg;
    if (has_fg && std::abs(s.fg_errors[i]) < 0.5) {
      ++fattened;
    } else {
      other.push_back(s.errors[i]);
    }
  }
  m.outlier = static_cast<double>(gross) / s.errors.size();
  m.fatten = distinct ? static_cast<double>(fattened) / distinct : 0.0;
  if (!other.empty()) {
    for (int i = 0; i < 5; ++i) m.gross.q[i] = quantile(other, kQuantileAt[i]);
  }
  return m;
}

void DisparityComparison::add(std::span<const float> truth, std::span<const PixelClass> classes,
                              std::span<const float> measured, const occupancy::StereoCameraModel& camera) {
  const int width_px = camera.width_px;
  SCROLLGRID_CHECK(truth.size() == classes.size() && truth.size() == measured.size() && width_px > 0 &&
                       truth.size() % static_cast<std::size_t>(width_px) == 0,
                   "truth, classes and measurement must be images of the same size");
  ++frames_;
  const int w = width_px, h = static_cast<int>(truth.size() / static_cast<std::size_t>(width_px));
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      const PixelClass c = classes[i];
      // Only kNoTruth (and kOutsideFov) pixels may lack a truth; a left-border one without is left out.
      if (c != PixelClass::kNoTruth && c != PixelClass::kOutsideFov && !std::isfinite(truth[i])) continue;
      ClassErrorStats& s = by_class_[static_cast<int>(c)];
      ++s.pixels;
      if (!std::isfinite(measured[i])) {
        ++s.invalid;
        continue;
      }
      if (c == PixelClass::kNoTruth || c == PixelClass::kOutsideFov) {
        s.errors.push_back(measured[i]);
        continue;
      }
      float fg = truth[i];
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, w - 1), vv = std::clamp(v + dv, 0, h - 1);
          const float t = truth[static_cast<std::size_t>(vv) * w + uu];
          if (std::isfinite(t)) fg = std::max(fg, t);
        }
      }
      s.errors.push_back(measured[i] - truth[i]);
      s.of_max.push_back(static_cast<float>(measured[i] / camera.max_disparity_px));
      s.fg_errors.push_back(measured[i] - fg);
    }
  }
}

double DisparityComparison::invalidFractionInFov() const {
  long long px = 0, inv = 0;
  for (int c = 0; c < kNumPixelClasses; ++c) {
    if (c == static_cast<int>(PixelClass::kOutsideFov)) continue;
    px += by_class_[c].pixels, inv += by_class_[c].invalid;
  }
  return px ? static_cast<double>(inv) / px : 0.0;
}

namespace {
constexpr PixelClass kWithTruth[] = {PixelClass::kLeftBorder, PixelClass::kTooNear, PixelClass::kOccluded,
                                     PixelClass::kEdge, PixelClass::kInterior};
}  // namespace

double DisparityComparison::meanAbsErrorPx() const {
  double sum = 0.0;
  long long n = 0;
  for (PixelClass c : kWithTruth) {
    for (float e : of(c).errors) sum += std::abs(e), ++n;
  }
  return n ? sum / n : 0.0;
}

double DisparityComparison::grossErrorFraction() const {
  long long bad = 0, n = 0;
  for (PixelClass c : kWithTruth) {
    for (float e : of(c).errors) bad += std::abs(e) > 1.0, ++n;
  }
  return n ? static_cast<double>(bad) / n : 0.0;
}

double DisparityComparison::spuriousFraction() const {
  const ClassErrorStats& s = of(PixelClass::kNoTruth);
  return s.pixels ? 1.0 - s.invalidFraction() : 0.0;
}

std::string DisparityComparison::table() const {
  long long total = 0;
  for (const auto& s : by_class_) total += s.pixels;
  std::string out;
  char line[320];
  std::snprintf(line, sizeof line, "%-12s %9s %6s %7s %7s %6s %6s %6s  %s\n", "class", "pixels", "share",
                "invalid", "bias", "sigma", "gross", "fatten",
                "gross error px (too_near: / max, no_truth: px) q5..q95");
  out += line;
  for (int c = 0; c < kNumPixelClasses; ++c) {
    const ClassErrorStats& s = by_class_[c];
    const ClassErrorModel m = summarise(s, static_cast<PixelClass>(c));
    std::snprintf(line, sizeof line,
                  "%-12s %9lld %6.3f %7.3f %7.3f %6.3f %6.3f %6.3f  %.2f/%.2f/%.2f/%.2f/%.2f\n",
                  std::string(toString(static_cast<PixelClass>(c))).c_str(), s.pixels,
                  total ? double(s.pixels) / total : 0.0, m.invalid, m.bias_px, m.sigma_px, m.outlier,
                  m.fatten, m.gross.q[0], m.gross.q[1], m.gross.q[2], m.gross.q[3], m.gross.q[4]);
    out += line;
  }
  std::snprintf(
      line, sizeof line,
      "frames %lld: invalid in FOV %.3f, mean |e| %.3f px, |e| > 1 px %.4f, spurious (no truth) %.3f\n",
      frames_, invalidFractionInFov(), meanAbsErrorPx(), grossErrorFraction(), spuriousFraction());
  out += line;
  return out;
}

NoisyDisparityParams fitNoisyParams(const DisparityComparison& sgbm, const PixelClassParams& classes) {
  NoisyDisparityParams p;
  p.classes = classes;
  for (int c = 0; c < kNumPixelClasses; ++c) {
    p.model[static_cast<std::size_t>(c)] =
        summarise(sgbm.of(static_cast<PixelClass>(c)), static_cast<PixelClass>(c));
  }
  return p;
}

Status CalibrationParams::validate() const {
  if (frames < 1 || frames_per_forest < 1) return Status::invalid("calibration: frames must be >= 1");
  if (Status s = forest.validate(); !s) return s;
  if (Status s = mission.validate(); !s) return s;
  if (Status s = camera.validate(); !s) return s;
  if (!(min_clearance_m >= 0.0)) return Status::invalid("calibration: min_clearance_m must be >= 0");
  return Status::ok();
}

Result<CalibrationResult> calibrateNoisyModel(const CalibrationParams& params) {
  if (Status s = params.validate(); !s) return s;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  };
  CalibrationResult r;
  std::mt19937_64 rng(params.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const occupancy::StereoCameraModel camera = thesisDisparityCamera();
  PixelClassParams classes = params.camera.noisy.classes;
  classes.mask_outside_sensor_fov = params.camera.mask_outside_sensor_fov;
  struct View {
    int forest;
    Eigen::Isometry3d pose;
  };
  std::vector<Forest> forests;
  std::vector<View> views;
  // Views along the mission line of each forest, where the vehicle would fly: within the forest, near the
  // flight altitude, heading roughly towards the goal.
  for (int k = 0; k < params.frames; ++k) {
    const int f = k / params.frames_per_forest;
    if (f >= static_cast<int>(forests.size())) {
      ForestParams fp = params.forest;
      fp.seed = params.forest.seed + static_cast<std::uint64_t>(f);
      Result<Forest> made = Forest::generate(fp);
      if (!made) return made.status();
      forests.push_back(std::move(made).value());
    }
    const Forest& forest = forests.back();
    MissionParams mp = params.mission;
    mp.seed = params.mission.seed + static_cast<std::uint64_t>(f);
    Result<Mission> mission = makeMission(forest, mp);
    if (!mission) return mission.status();
    Point3 p;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 1000) return Status::invalid("calibration: no view pose with clearance found");
      const double x = -3.0 + unit(rng) * (forest.sideM() - 2.0);
      p = Point3(x, mission.value().start_m.y() + (unit(rng) - 0.5) * 4.0,
                 mission.value().start_m.z() + (unit(rng) - 0.5) * 0.4);
      if (forest.clearanceM(p) >= params.min_clearance_m) break;
    }
    const double yaw = mission.value().headingRad() + (unit(rng) - 0.5) * 0.6;
    views.push_back({f, cameraPose(p, yaw, ViSensor::kPitchDownRad, ViSensor::kForwardOffsetM)});
  }
  DisparityCameraConfig sgbm_config = params.camera;
  sgbm_config.mode = DisparityMode::kSgbm;
  std::vector<std::vector<float>> truths;
  std::vector<std::vector<PixelClass>> truth_classes;
  for (const View& view : views) {
    const Forest& forest = forests[static_cast<std::size_t>(view.forest)];
    const auto t0 = Clock::now();
    std::vector<float> truth = trueDisparity(forest, camera, view.pose);
    r.ideal_ms += ms(t0);
    std::vector<PixelClass> cls = classifyPixels(truth, camera, classes);
    sgbm_config.seed = params.camera.seed + truths.size();
    SgbmDisparitySource sgbm(forest, sgbm_config);
    const DisparityImage measured = sgbm.render(view.pose);
    r.sgbm_render_ms += sgbm.lastTiming().render_ms;
    r.sgbm_match_ms += sgbm.lastTiming().match_ms;
    r.sgbm_downsample_ms += sgbm.lastTiming().downsample_ms;
    r.sgbm.add(truth, cls, measured.disparity_px, camera);
    truths.push_back(std::move(truth));
    truth_classes.push_back(std::move(cls));
  }
  r.fitted = fitNoisyParams(r.sgbm, classes);
  for (std::size_t k = 0; k < views.size(); ++k) {
    const Forest& forest = forests[static_cast<std::size_t>(views[k].forest)];
    NoisyDisparitySource noisy(forest, r.fitted, params.camera.seed + 1000 + k);
    const auto t0 = Clock::now();
    const DisparityImage img = noisy.render(views[k].pose);
    r.noisy_ms += ms(t0);
    r.noisy.add(truths[k], truth_classes[k], img.disparity_px, camera);
    NoisyDisparityParams preset = params.camera.noisy;
    preset.classes = classes;
    NoisyDisparitySource with_preset(forest, preset, params.camera.seed + 2000 + k);
    r.preset.add(truths[k], truth_classes[k], with_preset.render(views[k].pose).disparity_px, camera);
  }
  const double n = static_cast<double>(views.size());
  r.sgbm_render_ms /= n, r.sgbm_match_ms /= n, r.sgbm_downsample_ms /= n, r.noisy_ms /= n, r.ideal_ms /= n;
  return r;
}

std::string presetSource(const NoisyDisparityParams& p) {
  std::string out;
  char line[256];
  for (int c = 0; c < kNumPixelClasses; ++c) {
    const ClassErrorModel& m = p.model[static_cast<std::size_t>(c)];
    std::snprintf(
        line, sizeof line, "      {%.4f, %.4f, %.4f, %.4f, %.4f, {{%.3f, %.3f, %.3f, %.3f, %.3f}}},  // %s\n",
        m.invalid, m.bias_px, m.sigma_px, m.outlier, m.fatten, m.gross.q[0], m.gross.q[1], m.gross.q[2],
        m.gross.q[3], m.gross.q[4], std::string(toString(static_cast<PixelClass>(c))).c_str());
    out += line;
  }
  return out;
}

NoisyDisparityParams NoisyDisparityParams::calibrated(int sgbm_width_px) {
  // calibrateNoisyModel() over 60 views of 12 forests (seeds 1-12, 0.1 trees/m^2, views at 1.0 +- 0.2 m
  // within 2 m of the mission line, >= 0.6 m from trees), SGBM at the given render width: docs/SIMULATOR.md.
  // Per class: invalid, bias px, core sigma px, gross share, fattening share, gross quantiles.
  static const std::array<ClassErrorModel, kNumPixelClasses> kFit752 = {{
      {1.0000, 0.0000, 0.0000, 0.0000, 0.0000, {{0.000, 0.000, 0.000, 0.000, 0.000}}},     // outside_fov
      {1.0000, 0.0000, 0.0000, 0.0000, 0.0000, {{0.000, 0.000, 0.000, 0.000, 0.000}}},     // left_border
      {0.3498, 0.0000, 0.0000, 0.0000, 0.0000, {{0.426, 0.798, 1.090, 1.516, 2.633}}},     // no_truth
      {0.5511, 0.0000, 0.0000, 1.0000, 0.0000, {{0.142, 0.720, 0.930, 0.984, 0.984}}},     // too_near
      {0.6768, 1.7360, 1.1495, 0.0945, 0.6146, {{5.316, 5.809, 6.823, 8.231, 10.201}}},    // occluded
      {0.0716, 0.0110, 0.1261, 0.2280, 0.7284, {{-2.266, -0.776, -0.419, 0.705, 2.648}}},  // edge
      {0.0071, -0.0143, 0.0604, 0.0723, 0.0000, {{-0.418, -0.250, 0.225, 0.335, 0.653}}},  // interior
  }};
  static const std::array<ClassErrorModel, kNumPixelClasses> kFit376 = {{
      {1.0000, 0.0000, 0.0000, 0.0000, 0.0000, {{0.000, 0.000, 0.000, 0.000, 0.000}}},      // outside_fov
      {0.9370, -0.1169, 0.2209, 0.0980, 0.0000, {{-7.595, -1.371, -0.797, 0.965, 3.262}}},  // left_border
      {0.1828, 0.0000, 0.0000, 0.0000, 0.0000, {{0.426, 0.851, 1.277, 1.822, 3.045}}},      // no_truth
      {0.3638, 0.0000, 0.0000, 1.0000, 0.0000, {{0.125, 0.457, 0.843, 0.969, 0.969}}},      // too_near
      {0.4779, 1.8805, 1.3807, 0.0806, 0.6452, {{6.197, 6.819, 7.649, 8.484, 9.752}}},      // occluded
      {0.0506, 0.0295, 0.3157, 0.1585, 0.7209, {{-3.580, -1.395, 1.069, 1.784, 3.952}}},    // edge
      {0.0078, -0.0210, 0.1162, 0.0791, 0.0000, {{-0.753, -0.431, 0.398, 0.608, 1.216}}},   // interior
  }};
  SCROLLGRID_CHECK(sgbm_width_px == 752 || sgbm_width_px == 376,
                   "presets exist for render widths 752 and 376");
  NoisyDisparityParams p;
  p.model = sgbm_width_px == 752 ? kFit752 : kFit376;
  return p;
}

}  // namespace scrollgrid::sim
