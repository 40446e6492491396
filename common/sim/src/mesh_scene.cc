#include "scrollgrid/sim/mesh_scene.h"

#include <algorithm>
#include <cmath>

#include <embree3/rtcore.h>

namespace scrollgrid::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

double boxSignedDistance(const Aabb& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d outside = (box.lo - p).cwiseMax(p - box.hi);
  const double inside = outside.maxCoeff();
  if (inside <= 0.0) return inside;
  return outside.cwiseMax(0.0).norm();
}

std::optional<SceneHit> rayBox(const Aabb& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                               double t_max) {
  double t_enter = 0.0;
  int axis = -1;
  double t_exit = t_max;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < box.lo[a] || o[a] > box.hi[a]) return std::nullopt;
      continue;
    }
    double t0 = (box.lo[a] - o[a]) / d[a], t1 = (box.hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_enter) t_enter = t0, axis = a;
    t_exit = std::min(t_exit, t1);
    if (t_enter > t_exit) return std::nullopt;
  }
  SceneHit h;
  h.t_m = t_enter;
  if (axis < 0) {
    h.normal = -d;  // the origin lies inside
  } else {
    h.normal = Eigen::Vector3d::Zero();
    h.normal[axis] = d[axis] > 0.0 ? -1.0 : 1.0;
  }
  return h;
}

Eigen::Vector3d MeshScene::Placed::toModel(const Eigen::Vector3d& w) const {
  const Eigen::Vector3d r = w - offset;
  return Eigen::Vector3d(cos_yaw * r.x() + sin_yaw * r.y(), -sin_yaw * r.x() + cos_yaw * r.y(), r.z()) /
         scale;
}

Eigen::Vector3d MeshScene::Placed::dirToModel(const Eigen::Vector3d& w) const {
  return {cos_yaw * w.x() + sin_yaw * w.y(), -sin_yaw * w.x() + cos_yaw * w.y(), w.z()};
}

Eigen::Vector3d MeshScene::Placed::dirToWorld(const Eigen::Vector3d& m) const {
  return {cos_yaw * m.x() - sin_yaw * m.y(), sin_yaw * m.x() + cos_yaw * m.y(), m.z()};
}

MeshScene::MeshScene(std::shared_ptr<const TreeModels> models, std::vector<MeshInstance> instances,
                     std::vector<Aabb> boxes)
    : models_(std::move(models)), instances_(std::move(instances)), boxes_(std::move(boxes)) {
  SCROLLGRID_CHECK(models_ != nullptr || instances_.empty(), "a scene with tree instances needs the models");
  std::vector<Aabb> items;
  items.reserve(instances_.size() + boxes_.size());
  for (const MeshInstance& in : instances_) {
    SCROLLGRID_CHECK(
        in.scale > 0.0 && std::isfinite(in.scale) && in.position_m.allFinite() && std::isfinite(in.yaw_rad),
        "instances need a finite pose and a positive scale");
    const Placed pl{std::cos(in.yaw_rad), std::sin(in.yaw_rad), in.scale,
                    Eigen::Vector3d(in.position_m.x(), in.position_m.y(), 0.0)};
    placed_.push_back(pl);
    const Aabb& mb = models_->model(in.model).mesh.bounds();
    Aabb world;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner((k & 1) ? mb.hi.x() : mb.lo.x(), (k & 2) ? mb.hi.y() : mb.lo.y(),
                                   (k & 4) ? mb.hi.z() : mb.lo.z());
      world.grow(pl.dirToWorld(corner * in.scale) + pl.offset);
    }
    items.push_back(world);
  }
  for (const Aabb& b : boxes_) {
    SCROLLGRID_CHECK(!b.empty() && b.lo.allFinite() && b.hi.allFinite(),
                     "boxes must be finite and non-empty");
    items.push_back(b);
  }
  top_ = Bvh(items, 2);
}

std::optional<SceneHit> MeshScene::hitItem(std::uint32_t i, const Eigen::Vector3d& o,
                                           const Eigen::Vector3d& d, double t_max) const {
  if (i >= instances_.size()) {
    std::optional<SceneHit> h = rayBox(boxes_[i - instances_.size()], o, d, t_max);
    if (h) h->instance = -1;
    return h;
  }
  const Placed& pl = placed_[i];
  const TreeModel& model = models_->model(instances_[i].model);
  const Eigen::Vector3d ol = pl.toModel(o), dl = pl.dirToModel(d);
  const double t_local = t_max / pl.scale;
  const std::optional<MeshHit> h = model.mesh.raycastBruteForce(ol, dl, t_local);
  if (!h) return std::nullopt;
  SceneHit out;
  out.t_m = h->t_m * pl.scale;
  out.instance = static_cast<int>(i);
  out.bark = model.bark[h->triangle] != 0;
  out.normal = pl.dirToWorld(h->normal);
  return out;
}

namespace {

// One Embree device for the process (its thread pool builds the scenes; queries run on the callers'
// threads). Never released: it lives as long as the process.
RTCDevice embreeDevice() {
  static RTCDevice device = [] {
    RTCDevice d = rtcNewDevice("threads=1,set_affinity=0");
    SCROLLGRID_CHECK(d != nullptr, "Embree: cannot create a device");
    return d;
  }();
  return device;
}

}  // namespace

// Embree's scene: every instance's triangles in world coordinates, one geometry, in instance order.
struct MeshScene::RayScene {
  RTCScene scene = nullptr;
  std::vector<unsigned> first_triangle;  // instance i holds triangles [first[i], first[i + 1])
  // The instance and model triangle of a triangle of the scene.
  std::pair<std::size_t, unsigned> locate(unsigned prim) const {
    const auto it = std::upper_bound(first_triangle.begin(), first_triangle.end(), prim);
    const auto i = static_cast<std::size_t>(it - first_triangle.begin()) - 1;
    return {i, prim - first_triangle[i]};
  }
  RayScene() = default;
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;
  ~RayScene() {
    if (scene != nullptr) rtcReleaseScene(scene);
  }
};

const MeshScene::RayScene& MeshScene::rayScene() const {
  std::call_once(ray_scene_once_, [this] {
    auto rs = std::make_shared<RayScene>();
    RTCDevice device = embreeDevice();
    rs->scene = rtcNewScene(device);
    std::size_t total = 0;
    rs->first_triangle.reserve(instances_.size() + 1);
    for (const MeshInstance& in : instances_) {
      rs->first_triangle.push_back(static_cast<unsigned>(total));
      total += models_->model(in.model).mesh.triangles().size();
    }
    rs->first_triangle.push_back(static_cast<unsigned>(total));
    if (total > 0) {
      // Every instance's triangles in world coordinates, one geometry: a flat BVH is tighter around the
      // trunks than instances of the models' BVHs would be. Embree's fast (Morton) build, as a flight
      // builds its forest once for 600-1500 frames: BM_MeshForestBuild (forest and scene) 227 ms.
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                            3 * sizeof(float), 3 * total));
      auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
          g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), total));
      std::size_t t = 0;
      for (std::size_t i = 0; i < instances_.size(); ++i) {
        const Placed& pl = placed_[i];
        for (const Triangle& tri : models_->model(instances_[i].model).mesh.triangles()) {
          const Eigen::Vector3d* corners[3] = {&tri.a, &tri.b, &tri.c};
          for (int c = 0; c < 3; ++c) {
            const Eigen::Vector3d w = pl.dirToWorld(*corners[c] * pl.scale) + pl.offset;
            for (int a = 0; a < 3; ++a) v[9 * t + 3 * c + a] = static_cast<float>(w[a]);
            idx[3 * t + c] = static_cast<unsigned>(3 * t + c);
          }
          ++t;
        }
      }
      rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_LOW);
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(rs->scene, g, 0);
      rtcReleaseGeometry(g);
    }
    rtcSetSceneBuildQuality(rs->scene, RTC_BUILD_QUALITY_LOW);
    rtcCommitScene(rs->scene);
    SCROLLGRID_CHECK(rtcGetDeviceError(device) == RTC_ERROR_NONE, "Embree: building the scene failed");
    ray_scene_ = std::move(rs);
  });
  return *ray_scene_;
}

std::optional<SceneHit> MeshScene::treeHit(unsigned prim, const Eigen::Vector3d& world_normal, double t_m,
                                           const Eigen::Vector3d& d) const {
  const auto [instance, triangle] = rayScene().locate(prim);
  if (instance >= instances_.size()) return std::nullopt;
  SceneHit h;
  h.t_m = t_m;
  h.instance = static_cast<int>(instance);
  h.bark = models_->model(instances_[instance].model).bark[triangle] != 0;
  Eigen::Vector3d n = world_normal;
  const double len = n.norm();
  n = len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d(-d);
  h.normal = n.dot(d) > 0.0 ? Eigen::Vector3d(-n) : n;
  return h;
}

void MeshScene::boxHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
                       std::optional<SceneHit>* best) const {
  if (boxes_.empty()) return;
  const auto n = static_cast<std::uint32_t>(instances_.size());
  top_.raycast(o, d, *best ? (*best)->t_m : t_max, [&](std::uint32_t i, double& t_lim) {
    if (i < n) return;
    const std::optional<SceneHit> h = hitItem(i, o, d, t_lim);
    if (h && (!*best || h->t_m < (*best)->t_m)) *best = h, t_lim = h->t_m;
  });
}

std::optional<SceneHit> MeshScene::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                           double t_max) const {
  std::optional<SceneHit> best;
  if (!instances_.empty()) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = static_cast<float>(o.x()), rh.ray.org_y = static_cast<float>(o.y());
    rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x()), rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = static_cast<float>(std::min(t_max, 1e30));
    rh.ray.time = 0.0f;
    rh.ray.mask = ~0u;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rayScene().scene, &context, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      best = treeHit(rh.hit.primID, Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z),
                     std::min<double>(rh.ray.tfar, t_max), d);
    }
  }
  boxHit(o, d, t_max, &best);
  return best;
}

void MeshScene::raycastMany(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* t_max,
                            std::size_t n, std::optional<SceneHit>* out) const {
  constexpr std::size_t kPacket = 16;
  for (std::size_t begin = 0; begin < n; begin += kPacket) {
    const std::size_t count = std::min(kPacket, n - begin);
    for (std::size_t k = 0; k < count; ++k) out[begin + k].reset();
    if (!instances_.empty()) {
      alignas(64) int valid[kPacket];
      alignas(64) RTCRayHit16 rh;
      for (std::size_t k = 0; k < kPacket; ++k) {
        const bool on = k < count;
        valid[k] = on ? -1 : 0;
        const Eigen::Vector3d& d = dirs[begin + (on ? k : 0)];
        rh.ray.org_x[k] = static_cast<float>(o.x()), rh.ray.org_y[k] = static_cast<float>(o.y());
        rh.ray.org_z[k] = static_cast<float>(o.z());
        rh.ray.dir_x[k] = static_cast<float>(d.x()), rh.ray.dir_y[k] = static_cast<float>(d.y());
        rh.ray.dir_z[k] = static_cast<float>(d.z());
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = on ? static_cast<float>(std::min(t_max[begin + k], 1e30)) : 0.0f;
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = ~0u;
        rh.ray.id[k] = static_cast<unsigned>(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
      }
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      rtcIntersect16(valid, rayScene().scene, &context, &rh);
      for (std::size_t k = 0; k < count; ++k) {
        if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
        out[begin + k] =
            treeHit(rh.hit.primID[k], Eigen::Vector3d(rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k]),
                    std::min<double>(rh.ray.tfar[k], t_max[begin + k]), dirs[begin + k]);
      }
    }
    for (std::size_t k = 0; k < count; ++k) boxHit(o, dirs[begin + k], t_max[begin + k], &out[begin + k]);
  }
}

std::optional<SceneHit> MeshScene::raycastBruteForce(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                     double t_max) const {
  std::optional<SceneHit> best;
  const auto n = static_cast<std::uint32_t>(instances_.size() + boxes_.size());
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::optional<SceneHit> h = hitItem(i, o, d, best ? best->t_m : t_max);
    if (h && (!best || h->t_m < best->t_m)) best = h;
  }
  return best;
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> MeshScene::sectionAt(double z_m) const {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> out;
  for (const Aabb& b : boxes_) {
    if (z_m < b.lo.z() || z_m >= b.hi.z()) continue;
    const Eigen::Vector2d c[4] = {
        {b.lo.x(), b.lo.y()}, {b.hi.x(), b.lo.y()}, {b.hi.x(), b.hi.y()}, {b.lo.x(), b.hi.y()}};
    for (int k = 0; k < 4; ++k) out.emplace_back(c[k], c[(k + 1) % 4]);
  }
  for (std::size_t i = 0; i < instances_.size(); ++i) {
    const Placed& pl = placed_[i];
    const double zl = z_m / pl.scale;  // the plane in the model's frame
    for (const Triangle& t : models_->model(instances_[i].model).mesh.triangles()) {
      const Eigen::Vector3d* v[3] = {&t.a, &t.b, &t.c};
      // The points where the triangle's edges cross the plane.
      Eigen::Vector2d cut[2];
      int n = 0;
      for (int k = 0; k < 3 && n < 2; ++k) {
        const Eigen::Vector3d &p = *v[k], &q = *v[(k + 1) % 3];
        if ((p.z() < zl) == (q.z() < zl)) continue;
        const double f = (zl - p.z()) / (q.z() - p.z());
        cut[n++] = (pl.dirToWorld(pl.scale * (p + f * (q - p))) + pl.offset).head<2>();
      }
      if (n == 2) out.emplace_back(cut[0], cut[1]);
    }
  }
  return out;
}

double MeshScene::itemDistanceM(std::uint32_t i, const Eigen::Vector3d& p, double max_m,
                                bool brute_force) const {
  if (i >= instances_.size()) return boxSignedDistance(boxes_[i - instances_.size()], p);
  const Placed& pl = placed_[i];
  const TriangleMesh& mesh = models_->model(instances_[i].model).mesh;
  const Eigen::Vector3d pm = pl.toModel(p);
  return pl.scale * (brute_force ? mesh.distanceBruteForceM(pm) : mesh.distanceM(pm, max_m / pl.scale));
}

double MeshScene::distanceM(const Eigen::Vector3d& p, double max_m, int* nearest) const {
  double best = max_m;
  int best_item = -1;
  // The BVH prunes by squared distance, so a negative (inside a box) best stops the search at once: no
  // other item can be nearer than inside.
  top_.nearest(p, max_m == kInf ? kInf : max_m * max_m, [&](std::uint32_t i, double& best_sq) {
    const double d = itemDistanceM(i, p, best, false);
    if (d < best) {
      best = d, best_item = static_cast<int>(i);
      best_sq = d <= 0.0 ? 0.0 : d * d;
    }
  });
  if (nearest != nullptr)
    *nearest = best_item >= 0 && best_item < static_cast<int>(instances_.size()) ? best_item : -1;
  return best;
}

double MeshScene::distanceBruteForceM(const Eigen::Vector3d& p, int* nearest) const {
  double best = kInf;
  int best_item = -1;
  const auto n = static_cast<std::uint32_t>(instances_.size() + boxes_.size());
  for (std::uint32_t i = 0; i < n; ++i) {
    const double d = itemDistanceM(i, p, kInf, true);
    if (d < best) best = d, best_item = static_cast<int>(i);
  }
  if (nearest != nullptr)
    *nearest = best_item >= 0 && best_item < static_cast<int>(instances_.size()) ? best_item : -1;
  return best;
}

}  // namespace scrollgrid::sim
