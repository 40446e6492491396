#pragma once
// Camera poses and ideal disparity images rendered by ray casting the true forest geometry.

#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "scrollgrid/occupancy/camera.h"
#include "scrollgrid/sim/forest.h"

namespace scrollgrid::sim {

// world_T_camera of an optical-frame camera (z forward, x right, y down) on a body at body_position_m with
// yaw body_yaw_rad, mounted forward_offset_m ahead of the body and pitched down pitch_down_rad.
Eigen::Isometry3d cameraPose(const Point3& body_position_m, double body_yaw_rad, double pitch_down_rad = 0.1,
                             double forward_offset_m = 0.1);

// world_T_camera of the same camera on a body with the full orientation world_T_body (FLU): the camera
// tilts with the vehicle's roll and pitch. Equals cameraPose() for a level body.
Eigen::Isometry3d cameraPoseFromBody(const Eigen::Isometry3d& world_T_body, double pitch_down_rad = 0.1,
                                     double forward_offset_m = 0.1);

// A rectangle of pixels: columns [u_begin, u_end), rows [v_begin, v_end).
struct PixelBox {
  int u_begin = 0, u_end = 0, v_begin = 0, v_end = 0;
};

// Disparity f * B / depth per pixel of `camera`; NaN where nothing lies within max_range_m (sky). With
// `only`, the pixels outside that box are not cast and stay NaN.
std::vector<float> renderIdealDisparity(const Forest& forest, const occupancy::StereoCameraModel& camera,
                                        const Eigen::Isometry3d& world_T_camera, double max_range_m,
                                        const std::optional<PixelBox>& only = std::nullopt);

// The 160x120 disparity camera of the thesis: the VI-Sensor (80 deg horizontal FOV, baseline 0.11 m)
// downsampled from 752x480, so f = 448.1 / 4.7 px. Square pixels keep the full horizontal FOV; the image
// is then taller than the sensor's (64 vs 56 deg), and rows 0-8 and 111-119 lie outside it
// (insideSensorFov() in disparity_source.h).
occupancy::StereoCameraModel thesisDisparityCamera();

}  // namespace scrollgrid::sim
