#pragma once
// Conversion between the core's types (or plain structs of this file, where the core has no type of its
// own: stereo pairs, odometry) and the pipeline's messages (proto/scrollgrid/messages.proto), and the
// validation of everything received: a decoder returns an error naming the first problem (sizes,
// dimensions, ranges, NaN or infinite values, unknown names) and never a half-filled value. Bulk arrays are
// inline here; the services move them through shared memory (BulkRef) when peers share a host.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "scrollgrid/base/status.h"
#include "scrollgrid/edt/map_delta.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/occupancy/camera.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::messages {

// --- header ---
void fillHeader(msg::Header* h, std::int64_t stamp_ns, std::uint64_t seq, const std::string& frame_id,
                const std::string& source);
// A header is valid with a positive stamp, a sequence number from 1 and a known frame.
Status validateHeader(const msg::Header& h);
// The next stamp of a stream whose last one was last_ns (0: none yet): not before it (reordered in
// time) and at most max_ahead_s after it (a stamp from the future).
Status validateStampAfter(std::int64_t stamp_ns, std::int64_t last_ns, double max_ahead_s = 10.0);

// --- geometry ---
void toProto(const grid::GridConfig& c, msg::GridConfig* out);
Result<grid::GridConfig> fromProto(const msg::GridConfig& c);
void toProto(const Eigen::Isometry3d& pose, msg::Pose* out);
Result<Eigen::Isometry3d> fromProto(const msg::Pose& pose);

// --- disparity ---
struct DisparityData {
  std::vector<float> disparity_px;  // NaN invalid
  occupancy::StereoCameraModel camera;
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
};
void toProto(const occupancy::StereoCameraModel& c, msg::CameraModel* out);
Result<occupancy::StereoCameraModel> fromProto(const msg::CameraModel& c);
void toProto(const DisparityData& d, msg::Disparity* out);  // inline pixels
// Pixels from the message (inline) or from `bulk` when the message names shared memory.
Result<DisparityData> fromProto(const msg::Disparity& m, const std::vector<std::uint8_t>* bulk = nullptr);

// --- stereo pairs ---
// A rectified grey stereo pair: both cameras have the same pinhole intrinsics, the right one sits
// baseline_m along the left's +x.
struct StereoPairData {
  int width_px = 0;
  int height_px = 0;
  double focal_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double baseline_m = 0.0;
  Eigen::Isometry3d world_T_left = Eigen::Isometry3d::Identity();
  std::vector<std::uint8_t> left_u8, right_u8;  // row-major, width_px * height_px each
};
// The camera model carries the pair's pinhole camera and baseline (its disparity range is unused: 0).
void toProto(const StereoPairData& p, msg::StereoPair* out);  // inline pixels
// Pixels from the message (inline) or from `bulk` (left then right) when the message names shared memory.
Result<StereoPairData> fromProto(const msg::StereoPair& m, const std::vector<std::uint8_t>* bulk = nullptr);

// --- odometry ---
struct OdometryData {
  double time_s = 0.0;  // the header's stamp (toProto leaves the header to fillHeader)
  Eigen::Vector3d position_m{0.0, 0.0, 0.0};
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // world_R_body
  Eigen::Vector3d velocity_m_s{0.0, 0.0, 0.0};                      // world frame
  Eigen::Vector3d angular_velocity_rad_s{0.0, 0.0, 0.0};            // body frame
};
void toProto(const OdometryData& o, msg::Odometry* out);
Result<OdometryData> fromProto(const msg::Odometry& m);

// --- map deltas and keyframes ---
void toProto(const edt::MapDelta& d, int num_levels, msg::MapDelta* out);
// Checks the delta against the receiver's grid configuration.
Result<edt::MapDelta> fromProto(const msg::MapDelta& m, const grid::GridConfig& expected);
void toProto(const occupancy::GridState& s, msg::MapKeyframe* out);  // inline cells
Result<occupancy::GridState> fromProto(const msg::MapKeyframe& m,
                                       const std::vector<std::uint8_t>* bulk = nullptr);

// --- distance field ---
struct EdtFrame {
  edt::DistanceState state;  // distances in metres: all cells, or the patch of mask
  edt::ChangeMask mask;
  bool patch = false;  // state.distances_m holds the patch of mask (edt/distance_patch.h)
};
void toProto(const EdtFrame& f, msg::EdtUpdate* out);  // inline distances
Result<EdtFrame> fromProto(const msg::EdtUpdate& m, const std::vector<std::uint8_t>* bulk = nullptr);

// --- goal ---
struct GoalData {
  Eigen::Vector3d start_m{0.0, 0.0, 0.0};
  Eigen::Vector3d goal_m{0.0, 0.0, 0.0};
  double speed_m_s = 1.0;  // of the straight-line reference
  double max_velocity_m_s = 2.0;
  double start_time_s = 0.0;  // when the reference leaves the start
};
void toProto(const GoalData& g, msg::Goal* out);
Result<GoalData> fromProto(const msg::Goal& m);

// --- trajectories ---
// What the controller flies from a planner tick on: a uniform B-spline (order, dt_s, the time of its first
// control point's knot, at least `order` points) that replaces the controller's points from its start on
// (planning::CommittedTrajectory::update); reset: the planner re-initialised, a new spline starts.
struct TrajectoryUpdate {
  std::string planner;
  int order = 6;
  double dt_s = 0.5;
  double start_time_s = 0.0;
  std::vector<Eigen::Vector3d> control_points_m;
  bool reset = false;
  std::string fallback = "none";
  double planned_clearance_m = 0.0;
  std::optional<Eigen::Vector3d> look_at_m;  // planning::TickReport::look_at_m
};
void toProto(const TrajectoryUpdate& t, msg::Trajectory* out);
Result<TrajectoryUpdate> fromProto(const msg::Trajectory& m);

// Nanoseconds <-> seconds on the pipeline's clock.
inline std::int64_t toNs(double s) { return static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)); }
inline double toS(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace scrollgrid::messages
