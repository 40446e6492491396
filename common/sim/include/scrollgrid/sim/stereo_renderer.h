#pragma once
// Rendered grey stereo pairs of a forest, as the VI-Sensor of the thesis would see them: one ray per pixel
// against the true geometry, procedural textures (bark, foliage, ground, sky), Lambertian shading under a
// fixed sun, Gaussian pixel noise of sigma 0.007 of full scale, 8-bit.

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/texture.h"

namespace scrollgrid::sim {

// The RotorS VI-Sensor (REFERENCE.md).
struct ViSensor {
  static constexpr int kWidthPx = 752;
  static constexpr int kHeightPx = 480;
  static constexpr double kFocalPx = 448.1;  // horizontal FOV 80 deg
  static constexpr double kBaselineM = 0.11;
  static constexpr double kPixelNoiseSigma = 0.007;  // of full scale
  static constexpr int kNumDisparities = 64;         // minimum range f B / 64 = 0.77 m
  static constexpr double kPitchDownRad = 0.1;
  static constexpr double kForwardOffsetM = 0.1;
};

// A pinhole camera with square pixels (optical frame: z forward, x right, y down).
struct PinholeCamera {
  int width_px = ViSensor::kWidthPx;
  int height_px = ViSensor::kHeightPx;
  double focal_px = ViSensor::kFocalPx;
  double cx_px = (ViSensor::kWidthPx - 1) / 2.0;
  double cy_px = (ViSensor::kHeightPx - 1) / 2.0;
};

// The VI-Sensor's camera at width_px (height and focal length scaled with it, principal point centred).
PinholeCamera viSensorCamera(int width_px = ViSensor::kWidthPx);

struct GreyImage {
  int width_px = 0;
  int height_px = 0;
  std::vector<std::uint8_t> pixels;  // row-major
  std::uint8_t at(int u, int v) const { return pixels[static_cast<std::size_t>(v) * width_px + u]; }
};

struct StereoPair {
  GreyImage left, right;
  PinholeCamera camera;                      // both cameras (rectified, identical intrinsics)
  double baseline_m = ViSensor::kBaselineM;  // the right camera sits baseline_m along the left's +x
  Eigen::Isometry3d world_T_left = Eigen::Isometry3d::Identity();
};

struct StereoRenderParams {
  // Render width; height 480 / 752 of it. 752 is the VI-Sensor; 376 (half) is the default of the SGBM camera
  // mode (see DisparityCameraConfig).
  int width_px = ViSensor::kWidthPx;
  double baseline_m = ViSensor::kBaselineM;
  double pixel_noise_sigma = ViSensor::kPixelNoiseSigma;  // fraction of full scale (255), per pixel and image
  double max_range_m = 400.0;                             // beyond: sky
  Eigen::Vector3d sun_direction{0.35, 0.25, 0.9};         // towards the sun, normalised on use
  double ambient = 0.45;                                  // share of light that does not depend on the normal
  TextureParams texture;
  std::uint64_t seed = 1;  // of the pixel noise
  // 2: the right image is rendered on a second thread while this one renders the left (the same pair:
  // the noise is drawn afterwards, in order). The simulator process uses 2; campaigns, which fly one
  // flight per core, keep 1.
  int threads = 1;
  Status validate() const;
};

class StereoRenderer {
 public:
  // The forest must outlive the renderer.
  static Result<StereoRenderer> create(const Forest& forest, const StereoRenderParams& params);

  // The pair seen by the left camera at world_T_left; advances the pixel-noise generator.
  StereoPair render(const Eigen::Isometry3d& world_T_left);
  // One noise-free view as radiance in [0, 1] (tests; the pair adds noise and quantises).
  std::vector<float> radiance(const Eigen::Isometry3d& world_T_camera) const;
  const PinholeCamera& camera() const { return camera_; }
  const StereoRenderParams& params() const { return params_; }

 private:
  StereoRenderer(const Forest& forest, const StereoRenderParams& params);
  GreyImage quantise(const std::vector<float>& radiance);

  const Forest* forest_;
  StereoRenderParams params_;
  PinholeCamera camera_;
  Eigen::Vector3d sun_;
  std::mt19937_64 rng_;
};

}  // namespace scrollgrid::sim
