#include "scrollgrid/messages/codec.h"

#include <cmath>
#include <cstring>

#include "scrollgrid/edt/distance_patch.h"

namespace scrollgrid::messages {
namespace {

constexpr std::int64_t kMaxCellCoordinate = 1 << 28;  // |world cell index| of any level
constexpr std::size_t kMaxChanges = 1u << 24;
constexpr std::size_t kMaxScrolls = 1024;
constexpr int kMaxPoints = 4096;

// Positions (m) and velocities (m/s) must be finite and within 1000 km (m/s) of the origin: beyond, cell
// indices would overflow and nothing a vehicle does is meant.
constexpr double kMaxMagnitude = 1e6;
bool plausible(const msg::Vector3& v) {
  for (double x : {v.x(), v.y(), v.z()}) {
    if (!std::isfinite(x) || std::abs(x) > kMaxMagnitude) return false;
  }
  return true;
}

void toProto(const Eigen::Vector3d& v, msg::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
Eigen::Vector3d fromProto(const msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

std::size_t cellsOf(const grid::GridConfig& c) {
  return static_cast<std::size_t>(c.num_levels) * c.dims_cells.x() * c.dims_cells.y() * c.dims_cells.z();
}

void offsetsToProto(const grid::LevelOffsets& o, int levels,
                    google::protobuf::RepeatedField<std::int32_t>* out) {
  out->Clear();
  for (int l = 0; l < levels; ++l) {
    for (int a = 0; a < 3; ++a) out->Add(o[l][a]);
  }
}

Result<grid::LevelOffsets> offsetsFromProto(const google::protobuf::RepeatedField<std::int32_t>& in,
                                            int levels, const char* what) {
  if (in.size() != levels * 3) {
    return Status::invalid(std::string(what) + ": " + std::to_string(in.size()) + " offset values for " +
                           std::to_string(levels) + " levels (3 each)");
  }
  grid::LevelOffsets o{};
  for (int l = 0; l < levels; ++l) {
    for (int a = 0; a < 3; ++a) {
      const std::int32_t v = in.Get(l * 3 + a);
      if (std::abs(static_cast<std::int64_t>(v)) > kMaxCellCoordinate) {
        return Status::invalid(std::string(what) + ": offset out of range");
      }
      o[l][a] = v;
    }
  }
  return o;
}

bool sameConfig(const grid::GridConfig& a, const grid::GridConfig& b) {
  return a.num_levels == b.num_levels && a.dims_cells == b.dims_cells && a.finest_cell_m == b.finest_cell_m;
}

// Floats from a bulk payload (little-endian float32, the only host order supported).
Result<std::vector<float>> floatsFrom(const std::vector<std::uint8_t>& bytes, std::size_t expected,
                                      const char* what) {
  if (bytes.size() != expected * sizeof(float)) {
    return Status::invalid(std::string(what) + ": bulk payload of " + std::to_string(bytes.size()) +
                           " bytes, expected " + std::to_string(expected * sizeof(float)));
  }
  std::vector<float> v(expected);
  std::memcpy(v.data(), bytes.data(), bytes.size());
  return v;
}

}  // namespace

void fillHeader(msg::Header* h, std::int64_t stamp_ns, std::uint64_t seq, const std::string& frame_id,
                const std::string& source) {
  h->set_stamp_ns(stamp_ns);
  h->set_seq(seq);
  h->set_frame_id(frame_id);
  h->set_source(source);
}

Status validateHeader(const msg::Header& h) {
  if (h.stamp_ns() < 0) return Status::invalid("header: negative stamp");
  if (h.seq() == 0) return Status::invalid("header: sequence numbers start at 1");
  if (h.frame_id() != "world" && h.frame_id() != "body" && h.frame_id() != "camera") {
    return Status::invalid("header: unknown frame '" + h.frame_id().substr(0, 32) + "'");
  }
  return Status::ok();
}

Status validateStampAfter(std::int64_t stamp_ns, std::int64_t last_ns, double max_ahead_s) {
  if (last_ns == 0) return Status::ok();
  if (stamp_ns < last_ns) return Status::invalid("stamp before the last one (reordered in time)");
  if (static_cast<double>(stamp_ns - last_ns) > max_ahead_s * 1e9)
    return Status::invalid("stamp more than " + std::to_string(static_cast<int>(max_ahead_s)) +
                           " s after the last one (from the future)");
  return Status::ok();
}

void toProto(const grid::GridConfig& c, msg::GridConfig* out) {
  out->set_num_levels(static_cast<std::uint32_t>(c.num_levels));
  out->clear_dims_cells();
  for (int a = 0; a < 3; ++a) out->add_dims_cells(c.dims_cells[a]);
  out->set_finest_cell_m(c.finest_cell_m);
}

Result<grid::GridConfig> fromProto(const msg::GridConfig& c) {
  if (c.dims_cells_size() != 3) return Status::invalid("grid config: dims_cells must have 3 values");
  if (c.num_levels() > static_cast<std::uint32_t>(grid::kMaxLevels))
    return Status::invalid("grid config: too many levels");
  grid::GridConfig g;
  g.num_levels = static_cast<int>(c.num_levels());
  g.dims_cells = {c.dims_cells(0), c.dims_cells(1), c.dims_cells(2)};
  g.finest_cell_m = c.finest_cell_m();
  if (Status s = g.validate(); !s) return Status::invalid("grid config: " + s.message());
  return g;
}

void toProto(const Eigen::Isometry3d& pose, msg::Pose* out) {
  toProto(Eigen::Vector3d(pose.translation()), out->mutable_position_m());
  const Eigen::Quaterniond q(pose.rotation());
  out->mutable_orientation()->set_w(q.w());
  out->mutable_orientation()->set_x(q.x());
  out->mutable_orientation()->set_y(q.y());
  out->mutable_orientation()->set_z(q.z());
}

Result<Eigen::Isometry3d> fromProto(const msg::Pose& pose) {
  if (!pose.has_position_m() || !pose.has_orientation())
    return Status::invalid("pose: position and orientation required");
  if (!plausible(pose.position_m())) return Status::invalid("pose: position not finite or beyond 1e6 m");
  const msg::Quaternion& q = pose.orientation();
  const Eigen::Quaterniond e(q.w(), q.x(), q.y(), q.z());
  if (!e.coeffs().allFinite() || std::abs(e.norm() - 1.0) > 1e-3) {
    return Status::invalid("pose: orientation must be a unit quaternion");
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = e.normalized().toRotationMatrix();
  out.translation() = fromProto(pose.position_m());
  return out;
}

void toProto(const occupancy::StereoCameraModel& c, msg::CameraModel* out) {
  out->set_width_px(static_cast<std::uint32_t>(c.width_px));
  out->set_height_px(static_cast<std::uint32_t>(c.height_px));
  out->set_focal_px(c.focal_px);
  out->set_baseline_m(c.baseline_m);
  out->set_cx_px(c.cx_px);
  out->set_cy_px(c.cy_px);
  out->set_min_disparity_px(c.min_disparity_px);
  out->set_max_disparity_px(c.max_disparity_px);
}

Result<occupancy::StereoCameraModel> fromProto(const msg::CameraModel& m) {
  if (m.width_px() == 0 || m.height_px() == 0 || m.width_px() > 8192 || m.height_px() > 8192) {
    return Status::invalid("camera: image size must be in [1, 8192] pixels");
  }
  occupancy::StereoCameraModel c;
  c.width_px = static_cast<int>(m.width_px());
  c.height_px = static_cast<int>(m.height_px());
  c.focal_px = m.focal_px();
  c.baseline_m = m.baseline_m();
  c.cx_px = m.cx_px();
  c.cy_px = m.cy_px();
  c.min_disparity_px = m.min_disparity_px();
  c.max_disparity_px = m.max_disparity_px();
  if (Status s = c.validate(); !s) return Status::invalid("camera: " + s.message());
  return c;
}

void toProto(const DisparityData& d, msg::Disparity* out) {
  toProto(d.camera, out->mutable_camera());
  toProto(d.world_T_camera, out->mutable_world_t_camera());
  out->mutable_disparity_px()->Assign(d.disparity_px.begin(), d.disparity_px.end());
}

Result<DisparityData> fromProto(const msg::Disparity& m, const std::vector<std::uint8_t>* bulk) {
  if (Status s = validateHeader(m.header()); !s) return s;
  DisparityData d;
  Result<occupancy::StereoCameraModel> cam = fromProto(m.camera());
  if (!cam) return cam.status();
  d.camera = cam.value();
  Result<Eigen::Isometry3d> pose = fromProto(m.world_t_camera());
  if (!pose) return pose.status();
  d.world_T_camera = pose.value();
  const std::size_t n = static_cast<std::size_t>(d.camera.width_px) * d.camera.height_px;
  if (m.has_bulk()) {
    if (bulk == nullptr) return Status::invalid("disparity: names shared memory that was not read");
    Result<std::vector<float>> px = floatsFrom(*bulk, n, "disparity");
    if (!px) return px.status();
    d.disparity_px = std::move(px).value();
  } else {
    if (static_cast<std::size_t>(m.disparity_px_size()) != n) {
      return Status::invalid("disparity: " + std::to_string(m.disparity_px_size()) + " pixels for a " +
                             std::to_string(d.camera.width_px) + "x" + std::to_string(d.camera.height_px) +
                             " camera");
    }
    d.disparity_px.assign(m.disparity_px().begin(), m.disparity_px().end());
  }
  for (float v : d.disparity_px) {
    if (std::isinf(v) || v < 0.0f)
      return Status::invalid("disparity: infinite or negative pixel (NaN marks invalid)");
  }
  return d;
}

void toProto(const StereoPairData& p, msg::StereoPair* out) {
  msg::CameraModel* c = out->mutable_camera();
  c->set_width_px(static_cast<std::uint32_t>(p.width_px));
  c->set_height_px(static_cast<std::uint32_t>(p.height_px));
  c->set_focal_px(p.focal_px);
  c->set_baseline_m(p.baseline_m);
  c->set_cx_px(p.cx_px);
  c->set_cy_px(p.cy_px);
  c->set_min_disparity_px(0.0);
  c->set_max_disparity_px(0.0);
  toProto(p.world_T_left, out->mutable_world_t_camera());
  out->set_left_u8(std::string(p.left_u8.begin(), p.left_u8.end()));
  out->set_right_u8(std::string(p.right_u8.begin(), p.right_u8.end()));
}

Result<StereoPairData> fromProto(const msg::StereoPair& m, const std::vector<std::uint8_t>* bulk) {
  if (Status s = validateHeader(m.header()); !s) return s;
  const msg::CameraModel& c = m.camera();
  if (c.width_px() < 16 || c.height_px() < 16 || c.width_px() > 4096 || c.height_px() > 4096)
    return Status::invalid("stereo pair: image size must be in [16, 4096] pixels");
  if (!std::isfinite(c.focal_px()) || c.focal_px() <= 0.0 || c.focal_px() > 1e5)
    return Status::invalid("stereo pair: focal length must be in (0, 1e5] px");
  if (!std::isfinite(c.baseline_m()) || c.baseline_m() <= 0.0 || c.baseline_m() > 10.0)
    return Status::invalid("stereo pair: baseline must be in (0, 10] m");
  if (!std::isfinite(c.cx_px()) || !std::isfinite(c.cy_px()) || c.cx_px() < 0.0 || c.cy_px() < 0.0 ||
      c.cx_px() > c.width_px() || c.cy_px() > c.height_px())
    return Status::invalid("stereo pair: principal point outside the image");
  StereoPairData p;
  p.width_px = static_cast<int>(c.width_px());
  p.height_px = static_cast<int>(c.height_px());
  p.focal_px = c.focal_px();
  p.cx_px = c.cx_px();
  p.cy_px = c.cy_px();
  p.baseline_m = c.baseline_m();
  Result<Eigen::Isometry3d> pose = fromProto(m.world_t_camera());
  if (!pose) return pose.status();
  p.world_T_left = pose.value();
  const std::size_t n = static_cast<std::size_t>(c.width_px()) * c.height_px();
  if (m.has_bulk()) {
    if (bulk == nullptr) return Status::invalid("stereo pair: names shared memory that was not read");
    if (bulk->size() != 2 * n) {
      return Status::invalid("stereo pair: " + std::to_string(bulk->size()) +
                             " bytes in shared memory for two " + std::to_string(c.width_px()) + "x" +
                             std::to_string(c.height_px()) + " images");
    }
    p.left_u8.assign(bulk->begin(), bulk->begin() + static_cast<std::ptrdiff_t>(n));
    p.right_u8.assign(bulk->begin() + static_cast<std::ptrdiff_t>(n), bulk->end());
  } else {
    if (m.left_u8().size() != n || m.right_u8().size() != n)
      return Status::invalid("stereo pair: image sizes do not match the camera");
    p.left_u8.assign(m.left_u8().begin(), m.left_u8().end());
    p.right_u8.assign(m.right_u8().begin(), m.right_u8().end());
  }
  return p;
}

void toProto(const OdometryData& o, msg::Odometry* out) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = o.orientation.toRotationMatrix();
  pose.translation() = o.position_m;
  toProto(pose, out->mutable_world_t_body());
  toProto(o.velocity_m_s, out->mutable_velocity_m_s());
  toProto(o.angular_velocity_rad_s, out->mutable_angular_velocity_rad_s());
}

Result<OdometryData> fromProto(const msg::Odometry& m) {
  if (Status s = validateHeader(m.header()); !s) return s;
  Result<Eigen::Isometry3d> pose = fromProto(m.world_t_body());
  if (!pose) return pose.status();
  if (!plausible(m.velocity_m_s()) || !plausible(m.angular_velocity_rad_s())) {
    return Status::invalid("odometry: non-finite velocity");
  }
  OdometryData o;
  o.time_s = toS(m.header().stamp_ns());
  o.position_m = pose.value().translation();
  o.orientation = Eigen::Quaterniond(pose.value().rotation());
  o.velocity_m_s = fromProto(m.velocity_m_s());
  o.angular_velocity_rad_s = fromProto(m.angular_velocity_rad_s());
  return o;
}

void toProto(const edt::MapDelta& d, int num_levels, msg::MapDelta* out) {
  out->clear_scrolls();
  for (const edt::ScrollStep& s : d.scrolls) {
    msg::ScrollStep* p = out->add_scrolls();
    offsetsToProto(s.old_offsets, num_levels, p->mutable_old_offsets());
    offsetsToProto(s.new_offsets, num_levels, p->mutable_new_offsets());
  }
  out->clear_change_level();
  out->clear_change_xyz();
  std::string values;
  values.reserve(d.changes.size());
  for (const occupancy::CellChange& c : d.changes) {
    out->add_change_level(static_cast<std::uint32_t>(c.level));
    for (int a = 0; a < 3; ++a) out->add_change_xyz(c.cell[a]);
    values.push_back(static_cast<char>(c.value));
  }
  out->set_change_value(std::move(values));
}

Result<edt::MapDelta> fromProto(const msg::MapDelta& m, const grid::GridConfig& expected) {
  if (Status s = validateHeader(m.header()); !s) return s;
  Result<grid::GridConfig> config = fromProto(m.config());
  if (!config) return config.status();
  if (!sameConfig(config.value(), expected))
    return Status::invalid("map delta: grid configuration differs from ours");
  const int levels = expected.num_levels;
  if (static_cast<std::size_t>(m.scrolls_size()) > kMaxScrolls)
    return Status::invalid("map delta: too many scrolls");
  const std::size_t n = static_cast<std::size_t>(m.change_level_size());
  if (n > kMaxChanges) return Status::invalid("map delta: too many changes");
  if (static_cast<std::size_t>(m.change_xyz_size()) != 3 * n || m.change_value().size() != n) {
    return Status::invalid("map delta: change arrays of different lengths");
  }
  edt::MapDelta d;
  for (const msg::ScrollStep& s : m.scrolls()) {
    Result<grid::LevelOffsets> o = offsetsFromProto(s.old_offsets(), levels, "map delta scroll");
    Result<grid::LevelOffsets> nw = offsetsFromProto(s.new_offsets(), levels, "map delta scroll");
    if (!o) return o.status();
    if (!nw) return nw.status();
    d.scrolls.push_back({o.value(), nw.value()});
  }
  d.changes.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t level = m.change_level(static_cast<int>(i));
    if (level >= static_cast<std::uint32_t>(levels))
      return Status::invalid("map delta: change at a level we do not have");
    occupancy::CellChange& c = d.changes[i];
    c.level = static_cast<std::int8_t>(level);
    for (int a = 0; a < 3; ++a) {
      const std::int32_t v = m.change_xyz(static_cast<int>(3 * i) + a);
      if (std::abs(static_cast<std::int64_t>(v)) > kMaxCellCoordinate)
        return Status::invalid("map delta: cell out of range");
      c.cell[a] = v;
    }
    c.value = static_cast<std::uint8_t>(m.change_value()[i]);
  }
  return d;
}

void toProto(const occupancy::GridState& s, msg::MapKeyframe* out) {
  toProto(s.config, out->mutable_config());
  offsetsToProto(s.offsets, s.config.num_levels, out->mutable_offsets());
  out->set_cells(std::string(s.cells.begin(), s.cells.end()));
}

Result<occupancy::GridState> fromProto(const msg::MapKeyframe& m, const std::vector<std::uint8_t>* bulk) {
  if (Status s = validateHeader(m.header()); !s) return s;
  Result<grid::GridConfig> config = fromProto(m.config());
  if (!config) return config.status();
  occupancy::GridState s;
  s.config = config.value();
  Result<grid::LevelOffsets> o = offsetsFromProto(m.offsets(), s.config.num_levels, "keyframe");
  if (!o) return o.status();
  s.offsets = o.value();
  const std::size_t n = cellsOf(s.config);
  if (m.has_bulk()) {
    if (bulk == nullptr) return Status::invalid("keyframe: names shared memory that was not read");
    if (bulk->size() != n) return Status::invalid("keyframe: bulk payload of the wrong size");
    s.cells = *bulk;
  } else {
    if (m.cells().size() != n) {
      return Status::invalid("keyframe: " + std::to_string(m.cells().size()) + " cells, expected " +
                             std::to_string(n));
    }
    s.cells.assign(m.cells().begin(), m.cells().end());
  }
  return s;
}

void toProto(const EdtFrame& f, msg::EdtUpdate* out) {
  toProto(f.state.config, out->mutable_config());
  offsetsToProto(f.state.offsets, f.state.config.num_levels, out->mutable_offsets());
  out->set_truncation_m(f.state.truncation_m);
  out->set_full(f.mask.full);
  out->clear_dims_blocks();
  out->clear_coarse_offset();
  for (int a = 0; a < 3; ++a) {
    out->add_dims_blocks(f.mask.dims_cells[a]);
    out->add_coarse_offset(f.mask.coarse_offset[a]);
  }
  out->set_changed_blocks(std::string(f.mask.blocks.begin(), f.mask.blocks.end()));
  out->mutable_distances_m()->Assign(f.state.distances_m.begin(), f.state.distances_m.end());
  out->set_patch(f.patch);
}

Result<EdtFrame> fromProto(const msg::EdtUpdate& m, const std::vector<std::uint8_t>* bulk) {
  if (Status s = validateHeader(m.header()); !s) return s;
  Result<grid::GridConfig> config = fromProto(m.config());
  if (!config) return config.status();
  EdtFrame f;
  f.state.config = config.value();
  Result<grid::LevelOffsets> o = offsetsFromProto(m.offsets(), f.state.config.num_levels, "EDT update");
  if (!o) return o.status();
  f.state.offsets = o.value();
  if (!std::isfinite(m.truncation_m()) || m.truncation_m() <= 0.0 || m.truncation_m() > 100.0) {
    return Status::invalid("EDT update: truncation must be in (0, 100] m");
  }
  f.state.truncation_m = m.truncation_m();
  f.mask.full = m.full();
  f.mask.coarsest_level = f.state.config.num_levels - 1;
  if (m.dims_blocks_size() != 3 || m.coarse_offset_size() != 3)
    return Status::invalid("EDT update: mask geometry");
  for (int a = 0; a < 3; ++a) {
    f.mask.dims_cells[a] = m.dims_blocks(a);
    f.mask.coarse_offset[a] = m.coarse_offset(a);
  }
  if (f.mask.dims_cells != f.state.config.dims_cells ||
      f.mask.coarse_offset != f.state.offsets[f.mask.coarsest_level]) {
    return Status::invalid("EDT update: change mask does not match the grid");
  }
  const std::size_t blocks = static_cast<std::size_t>(f.mask.dims_cells.prod());
  if (m.changed_blocks().size() != blocks)
    return Status::invalid("EDT update: change mask of the wrong size");
  f.mask.blocks.assign(m.changed_blocks().begin(), m.changed_blocks().end());
  f.patch = m.patch();
  std::size_t n = cellsOf(f.state.config);
  if (f.patch) {
    if (f.mask.full) return Status::invalid("EDT update: a patch of a full change mask");
    Result<grid::Geometry> g = grid::Geometry::create(f.state.config);
    if (!g) return g.status();
    g.value().setCentre(f.state.offsets[0] + f.state.config.dims_cells / 2);
    for (int l = 0; l < f.state.config.num_levels; ++l) {
      if (g.value().offset(l) != f.state.offsets[l])
        return Status::invalid("EDT update: offsets are not centred");
    }
    n = edt::patchCellCount(g.value(), f.mask);
  }
  if (m.has_bulk()) {
    if (bulk == nullptr) return Status::invalid("EDT update: names shared memory that was not read");
    Result<std::vector<float>> d = floatsFrom(*bulk, n, "EDT update");
    if (!d) return d.status();
    f.state.distances_m = std::move(d).value();
  } else {
    if (static_cast<std::size_t>(m.distances_m_size()) != n)
      return Status::invalid("EDT update: wrong number of distances");
    f.state.distances_m.assign(m.distances_m().begin(), m.distances_m().end());
  }
  return f;
}

void toProto(const GoalData& g, msg::Goal* out) {
  toProto(g.start_m, out->mutable_start_m());
  toProto(g.goal_m, out->mutable_goal_m());
  out->set_speed_m_s(g.speed_m_s);
  out->set_max_velocity_m_s(g.max_velocity_m_s);
  out->set_start_time_ns(toNs(g.start_time_s));
}

Result<GoalData> fromProto(const msg::Goal& m) {
  if (Status s = validateHeader(m.header()); !s) return s;
  if (!m.has_start_m() || !m.has_goal_m() || !plausible(m.start_m()) || !plausible(m.goal_m())) {
    return Status::invalid("goal: start and goal must be finite and within 1e6 m");
  }
  const auto speed = [](double v) { return std::isfinite(v) && v > 0.0 && v <= 20.0; };
  if (!speed(m.speed_m_s()) || !speed(m.max_velocity_m_s())) {
    return Status::invalid("goal: reference speed and maximum velocity must be in (0, 20] m/s");
  }
  return GoalData{fromProto(m.start_m()), fromProto(m.goal_m()), m.speed_m_s(), m.max_velocity_m_s(),
                  toS(m.start_time_ns())};
}

void toProto(const TrajectoryUpdate& t, msg::Trajectory* out) {
  out->set_planner(t.planner);
  out->set_order(static_cast<std::uint32_t>(t.order));
  out->set_dt_s(t.dt_s);
  out->set_start_time_ns(toNs(t.start_time_s));
  out->clear_control_points_m();
  for (const Eigen::Vector3d& p : t.control_points_m) toProto(p, out->add_control_points_m());
  out->set_reset(t.reset);
  out->set_fallback(t.fallback);
  out->set_planned_clearance_m(t.planned_clearance_m);
  if (t.look_at_m) {
    toProto(*t.look_at_m, out->mutable_look_at_m());
  } else {
    out->clear_look_at_m();
  }
}

Result<TrajectoryUpdate> fromProto(const msg::Trajectory& m) {
  if (Status s = validateHeader(m.header()); !s) return s;
  TrajectoryUpdate t;
  if (m.order() < 2 || m.order() > 10) return Status::invalid("trajectory: spline order must be in [2, 10]");
  if (!std::isfinite(m.dt_s()) || m.dt_s() <= 0.0 || m.dt_s() > 10.0)
    return Status::invalid("trajectory: dt must be in (0, 10] s");
  if (m.start_time_ns() < 0) return Status::invalid("trajectory: negative start time");
  if (m.control_points_m_size() > kMaxPoints) return Status::invalid("trajectory: too many control points");
  if (m.control_points_m_size() < static_cast<int>(m.order()))
    return Status::invalid("trajectory: a spline needs at least `order` control points");
  t.planner = m.planner().substr(0, 64);
  t.order = static_cast<int>(m.order());
  t.dt_s = m.dt_s();
  t.start_time_s = toS(m.start_time_ns());
  for (const msg::Vector3& p : m.control_points_m()) {
    if (!plausible(p)) return Status::invalid("trajectory: control point not finite or beyond 1e6 m");
    t.control_points_m.push_back(fromProto(p));
  }
  t.reset = m.reset();
  t.fallback = m.fallback().substr(0, 32);
  t.planned_clearance_m = m.planned_clearance_m();
  if (m.has_look_at_m()) {
    if (!plausible(m.look_at_m()))
      return Status::invalid("trajectory: look-at point not finite or beyond 1e6 m");
    t.look_at_m = fromProto(m.look_at_m());
  }
  return t;
}

}  // namespace scrollgrid::messages
