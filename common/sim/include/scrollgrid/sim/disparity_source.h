#pragma once
// The stereo camera of the simulator behind one interface, in three modes (docs/SIMULATOR.md):
// - kIdeal: the true disparity f B / depth at 160x120, for tests.
// - kSgbm: a textured stereo pair rendered at the VI-Sensor resolution (or a fraction of it), matched by
//   OpenCV StereoSGBM, downsampled to 160x120 as in the thesis.
// - kNoisy: the true disparity with the errors and invalid pixels of kSgbm drawn from a per-pixel model
//   calibrated against kSgbm (disparity_calibration.h); 16x (376 px) to 80x (752 px) faster, for campaigns.
// Every mode returns the thesis's 160x120 image (thesisDisparityCamera(): f = 448.1 / 4.7 px, so the
// 80 deg horizontal FOV is kept), with NaN for invalid pixels.

#include <array>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "scrollgrid/base/status.h"
#include "scrollgrid/occupancy/camera.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/sgbm.h"
#include "scrollgrid/sim/stereo_renderer.h"

namespace scrollgrid::sim {

enum class DisparityMode { kIdeal, kSgbm, kNoisy };
std::string_view toString(DisparityMode mode);
Result<DisparityMode> parseDisparityMode(std::string_view name);  // "ideal", "sgbm", "noisy"

struct DisparityImage {
  std::vector<float> disparity_px;  // row-major, NaN invalid
  occupancy::StereoCameraModel camera;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  // The mapper's view of this image (it refers to disparity_px: keep the image alive while it is used).
  occupancy::DisparityFrame frame() const { return {disparity_px, camera, world_T_camera}; }
};

// What a pixel of the 160x120 image sees, from the true disparity; the noisy model draws its errors per
// class.
enum class PixelClass : std::uint8_t {
  kOutsideFov,  // outside the VI-Sensor's image (the 160x120 image is taller than 752x480 at 1/4.7)
  kLeftBorder,  // within SGBM's search range of the left border: never matched
  kNoTruth,     // nothing within range (sky, or farther than the minimum disparity allows)
  kTooNear,     // nearer than the minimum range (true disparity above the maximum)
  kOccluded,    // seen by the left camera only
  kEdge,        // within one pixel of a depth discontinuity
  kInterior,    // everything else
};
inline constexpr int kNumPixelClasses = 7;
std::string_view toString(PixelClass c);

struct PixelClassParams {
  bool mask_outside_sensor_fov = true;
  int left_border_columns =
      14;  // 64 / 4.7 (and 32 / 2.35): columns whose footprint lies left of SGBM's range
  double edge_threshold_px = 0.5;  // a neighbour differing by more is a discontinuity
};

// The class of every pixel of `truth` (true disparity in camera's pixels, NaN where nothing is seen).
std::vector<PixelClass> classifyPixels(std::span<const float> truth,
                                       const occupancy::StereoCameraModel& camera,
                                       const PixelClassParams& params);
// True where the centre of pixel (u, v) of `camera` projects inside the VI-Sensor's 752x480 image.
bool insideSensorFov(const occupancy::StereoCameraModel& camera, int u, int v);
// The smallest box holding every pixel inside the sensor's field of view, grown by margin_px on each side
// and clipped to the image: the pixels worth casting when those outside are masked (a margin of one keeps
// the neighbours that the edge classes and the noisy model's foreground read). Empty when none is inside.
PixelBox sensorFovBox(const occupancy::StereoCameraModel& camera, int margin_px);

// Quantiles at 5, 25, 50, 75 and 95 % of a distribution; sample() draws from the piecewise-linear inverse
// CDF through them (constant below 5 % and above 95 %).
struct Quantiles5 {
  std::array<double, 5> q{1.0, 1.0, 1.0, 1.0, 1.0};
  double sample(double u01) const;
};

// How SGBM treats a pixel of one class (160x120 px), relative to its true disparity d.
struct ClassErrorModel {
  double invalid = 0.0;  // probability of an invalid pixel (kNoTruth: of no spurious disparity)
  double bias_px = 0.0;  // core error: d + bias + N(0, sigma)
  double sigma_px = 0.0;
  double outlier = 0.0;  // probability a valid pixel is a gross error instead (grossThresholdPx() from
                         // the core)
  double fatten = 0.0;   // of the gross errors at pixels whose 3x3 neighbourhood holds a nearer surface (by
                         // more than the gross threshold), the share that take that surface's disparity plus
                         // kInterior's core noise: SGBM's foreground fattening at edges and occlusions
  // The other gross errors: measured - d in px. kTooNear: measured / max disparity (SGBM cannot report
  // more than its range). kNoTruth: the spurious disparity in px.
  Quantiles5 gross{{0.0, 0.0, 0.0, 0.0, 0.0}};
};

// An error farther than this from a class's core median is gross: max(3 core sigmas, 0.2 px).
double grossThresholdPx(double core_sigma_px);

// The noisy camera's per-pixel model: classify the true disparity, then draw each pixel from its class's
// model. kOutsideFov is always invalid. fitNoisyParams() fits it to SGBM; calibrated() holds the numbers of
// docs/SIMULATOR.md.
struct NoisyDisparityParams {
  std::array<ClassErrorModel, kNumPixelClasses> model{};
  PixelClassParams classes;
  ClassErrorModel& of(PixelClass c) { return model[static_cast<std::size_t>(c)]; }
  const ClassErrorModel& of(PixelClass c) const { return model[static_cast<std::size_t>(c)]; }
  Status validate() const;
  // Fitted to the SGBM mode at render width 752 (the VI-Sensor, the default: the noisy mode costs the same
  // whatever it imitates) or 376 (the SGBM mode's default), docs/SIMULATOR.md.
  static NoisyDisparityParams calibrated(int sgbm_width_px = 752);
};

struct DisparityCameraConfig {
  DisparityMode mode = DisparityMode::kNoisy;
  // kSgbm: render width of the pair. 376 (half the VI-Sensor) by default: 32 disparities keep the 0.77 m
  // minimum range, the 160x120 output is still oversampled 2.35x, and a pair costs ~1/5 of 752x480's time
  // (docs/SIMULATOR.md); 752 is the faithful sensor.
  int sgbm_width_px = 376;
  StereoRenderParams render;  // its width_px is replaced by sgbm_width_px
  SgbmParams sgbm;
  double downsample_min_valid_fraction = 0.5;
  NoisyDisparityParams noisy = NoisyDisparityParams::calibrated();
  bool mask_outside_sensor_fov = true;  // kIdeal too, so all modes see the same field of view
  std::uint64_t seed = 1;               // pixel noise (kSgbm) and error draws (kNoisy)
  Status validate() const;
};

class DisparitySource {
 public:
  virtual ~DisparitySource() = default;
  // The disparity image seen by the left camera at world_T_camera (optical frame).
  virtual DisparityImage render(const Eigen::Isometry3d& world_T_camera) = 0;
  virtual DisparityMode mode() const = 0;
  const occupancy::StereoCameraModel& camera() const { return camera_; }

 protected:
  occupancy::StereoCameraModel camera_;
};

// The SGBM disparity of a pair at its resolution (sgbmDisparity) made the thesis's 160x120 image
// (thesisDisparityCamera()): downsampled, and masked outside the VI-Sensor's field of view when asked. The
// sgbm mode and the stereo service (services/stereo) both end with this.
std::vector<float> thesisImageFromSgbm(std::span<const float> full, const PinholeCamera& pair_camera,
                                       double min_valid_fraction, bool mask_outside_sensor_fov);

// The forest must outlive the source.
Result<std::unique_ptr<DisparitySource>> makeDisparitySource(const Forest& forest,
                                                             const DisparityCameraConfig& config);

// The true disparity at camera's pixels: renderIdealDisparity limited to the camera's disparity range (and
// to the pixels of `only`, NaN elsewhere).
std::vector<float> trueDisparity(const Forest& forest, const occupancy::StereoCameraModel& camera,
                                 const Eigen::Isometry3d& world_T_camera,
                                 const std::optional<PixelBox>& only = std::nullopt);

class IdealDisparitySource final : public DisparitySource {
 public:
  IdealDisparitySource(const Forest& forest, bool mask_outside_sensor_fov);
  DisparityImage render(const Eigen::Isometry3d& world_T_camera) override;
  DisparityMode mode() const override { return DisparityMode::kIdeal; }

 private:
  const Forest* forest_;
  bool mask_;
  std::optional<PixelBox> cast_;  // the sensor's view when the rest is masked
};

class SgbmDisparitySource final : public DisparitySource {
 public:
  struct Timing {
    double render_ms = 0.0, match_ms = 0.0, downsample_ms = 0.0;
  };
  SgbmDisparitySource(const Forest& forest, const DisparityCameraConfig& config);
  DisparityImage render(const Eigen::Isometry3d& world_T_camera) override;
  DisparityMode mode() const override { return DisparityMode::kSgbm; }
  const Timing& lastTiming() const { return timing_; }
  const StereoPair& lastPair() const { return pair_; }                   // the pair behind the last image
  const std::vector<float>& lastFullDisparity() const { return full_; }  // SGBM at the pair's resolution

 private:
  StereoRenderer renderer_;
  SgbmParams sgbm_;
  double min_valid_fraction_;
  bool mask_;
  Timing timing_;
  StereoPair pair_;
  std::vector<float> full_;
};

class NoisyDisparitySource final : public DisparitySource {
 public:
  NoisyDisparitySource(const Forest& forest, const NoisyDisparityParams& params, std::uint64_t seed);
  DisparityImage render(const Eigen::Isometry3d& world_T_camera) override;
  DisparityMode mode() const override { return DisparityMode::kNoisy; }
  // The model applied to a given true disparity image (tests and calibration).
  std::vector<float> corrupt(std::span<const float> truth);

 private:
  // One draw of pixel (u, v) of class c from its model (possibly out of range).
  double draw(int u, int v, PixelClass c, std::span<const float> truth,
              std::uniform_real_distribution<double>& unit, std::normal_distribution<double>& gauss);

  const Forest* forest_;
  NoisyDisparityParams params_;
  std::mt19937_64 rng_;
  std::optional<PixelBox> cast_;  // the pixels whose truth corrupt() reads, when the rest are masked
};

}  // namespace scrollgrid::sim
