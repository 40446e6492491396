#pragma once
// Disparity images and the pinhole stereo camera model that turns them into points (optical frame:
// z forward, x right, y down).

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "scrollgrid/base/status.h"

namespace scrollgrid::occupancy {

struct StereoCameraModel {
  int width_px = 160;
  int height_px = 120;
  double focal_px = 112.0;  // of the image the disparity is expressed in
  double baseline_m = 0.11;
  double cx_px = 79.5;
  double cy_px = 59.5;
  double min_disparity_px = 0.5;   // smaller disparities (farther points) are invalid
  double max_disparity_px = 64.0;  // larger disparities (nearer points) are invalid

  Status validate() const;
  double depthM(float disparity_px) const { return focal_px * baseline_m / disparity_px; }
  bool isValidDisparity(float d) const {
    return d >= min_disparity_px && d <= max_disparity_px;
  }  // false for NaN
};

// A row-major disparity image (pixels) with its camera model and the camera pose world_T_camera.
struct DisparityFrame {
  std::span<const float> disparity_px;
  StereoCameraModel camera;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();

  Status validate() const;
};

// The isolated-disparity filter: a valid pixel stays only if at least min_support of its 8 neighbours are
// valid and within max(0.25 px, 10 %) of its disparity; the others become NaN in out (resized to the
// image). Removes the single-pixel gross errors of a matcher (a point in the air in front of a surface, a
// spurious match in the sky) and keeps lines one pixel wide but for their two end pixels. Returns how
// many pixels it removed. min_support 0 copies the image unchanged.
int filterIsolatedDisparities(std::span<const float> disparity_px, const StereoCameraModel& camera,
                              int min_support, std::vector<float>* out);

}  // namespace scrollgrid::occupancy
