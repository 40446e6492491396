#include "scrollgrid/sim/tree_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

namespace scrollgrid::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

Aabb Triangle::box() const {
  Aabb b;
  b.grow(a), b.grow(this->b), b.grow(c);
  return b;
}

std::optional<double> rayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Triangle& tri,
                                  double t_max) {
  // Moller-Trumbore, two-sided.
  const Eigen::Vector3d e1 = tri.b - tri.a, e2 = tri.c - tri.a;
  const Eigen::Vector3d pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (std::abs(det) < 1e-300) return std::nullopt;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - tri.a;
  const double u = s.dot(pv) * inv;
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = e2.dot(q) * inv;
  if (!(t > 0.0) || t > t_max) return std::nullopt;
  return t;
}

double pointTriangleSquaredDistance(const Eigen::Vector3d& p, const Triangle& tri) {
  // The closest point by Voronoi regions of the corners, edges and face (Ericson, Real-Time Collision
  // Detection, 5.1.5).
  const Eigen::Vector3d &a = tri.a, &b = tri.b, &c = tri.c;
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    return (p - (a + v * ab)).squaredNorm();
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    return (p - (a + w * ac)).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (p - (b + w * (c - b))).squaredNorm();
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0.0)) {
    // A degenerate (zero-area) triangle: the nearest of its edges.
    auto seg = [&](const Eigen::Vector3d& s0, const Eigen::Vector3d& s1) {
      const Eigen::Vector3d e = s1 - s0;
      const double len_sq = e.squaredNorm();
      const double u = len_sq > 0.0 ? std::clamp((p - s0).dot(e) / len_sq, 0.0, 1.0) : 0.0;
      return (p - (s0 + u * e)).squaredNorm();
    };
    return std::min({seg(a, b), seg(b, c), seg(c, a)});
  }
  const double v = vb / denom, w = vc / denom;
  return (p - (a + v * ab + w * ac)).squaredNorm();
}

TriangleMesh::TriangleMesh(std::vector<Triangle> triangles) : triangles_(std::move(triangles)) {
  std::vector<Aabb> boxes;
  boxes.reserve(triangles_.size());
  for (const Triangle& t : triangles_) {
    SCROLLGRID_CHECK(t.a.allFinite() && t.b.allFinite() && t.c.allFinite(), "mesh vertices must be finite");
    boxes.push_back(t.box());
    bounds_.grow(boxes.back());
  }
  bvh_ = Bvh(boxes);
}

MeshHit TriangleMesh::hitAt(double t, std::uint32_t tri, const Eigen::Vector3d& d) const {
  const Triangle& tr = triangles_[tri];
  Eigen::Vector3d n = (tr.b - tr.a).cross(tr.c - tr.a);
  const double len = n.norm();
  n = len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d(-d.normalized());
  if (n.dot(d) > 0.0) n = -n;
  return {t, tri, n};
}

std::optional<MeshHit> TriangleMesh::raycastBruteForce(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                       double t_max) const {
  std::uint32_t best = ~0u;
  double best_t = t_max;
  for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
    const std::optional<double> t = rayTriangle(o, d, triangles_[i], best_t);
    if (t && (*t < best_t || best == ~0u)) best_t = *t, best = i;
  }
  if (best == ~0u) return std::nullopt;
  return hitAt(best_t, best, d);
}

double TriangleMesh::distanceM(const Eigen::Vector3d& p, double max_m) const {
  const double start = max_m == kInf ? kInf : max_m * max_m;
  bool found = false;
  const double best_sq = bvh_.nearest(p, start, [&](std::uint32_t i, double& best) {
    const double d = pointTriangleSquaredDistance(p, triangles_[i]);
    if (d < best) best = d, found = true;
  });
  return found ? std::sqrt(best_sq) : kInf;
}

bool TriangleMesh::within(const Eigen::Vector3d& p, double r_m) const {
  bool found = false;
  bvh_.nearest(p, r_m * r_m, [&](std::uint32_t i, double& best) {
    if (pointTriangleSquaredDistance(p, triangles_[i]) <= r_m * r_m) found = true, best = 0.0;
  });
  return found;
}

double TriangleMesh::distanceBruteForceM(const Eigen::Vector3d& p) const {
  double best = kInf;
  for (const Triangle& t : triangles_) best = std::min(best, pointTriangleSquaredDistance(p, t));
  return std::sqrt(best);
}

Result<std::vector<Triangle>> loadMeshFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Status::invalid("mesh " + path + ": no such file");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (scene == nullptr || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0)
    return Status::invalid("mesh " + path + ": cannot be read: " + importer.GetErrorString());
  std::vector<Triangle> out;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by the triangulation
      Eigen::Vector3d v[3];
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= mesh->mNumVertices)
          return Status::invalid("mesh " + path + ": a face refers to a vertex that does not exist");
        const aiVector3D& p = mesh->mVertices[face.mIndices[k]];
        // assimp hands the scene over Y up; the world is Z up: (x, y, z) -> (x, -z, y).
        v[k] = Eigen::Vector3d(p.x, -p.z, p.y);
        if (!v[k].allFinite()) return Status::invalid("mesh " + path + ": a vertex is not finite");
      }
      out.push_back({v[0], v[1], v[2]});
    }
  }
  if (out.empty()) return Status::invalid("mesh " + path + ": holds no triangles");
  return out;
}

namespace {

// The measurements of TreeModel from its triangles.
Result<TreeModel> measureModel(std::string name, std::vector<Triangle> tris, const std::string& path) {
  TreeModel m;
  m.name = std::move(name);
  std::vector<double> trunk;
  double z_min = kInf;
  for (const Triangle& t : tris) {
    for (const Eigen::Vector3d* v : {&t.a, &t.b, &t.c}) {
      m.height_m = std::max(m.height_m, v->z());
      z_min = std::min(z_min, v->z());
      const double rho = v->head<2>().norm();
      m.max_radius_m = std::max(m.max_radius_m, rho);
      if (v->z() <= 0.5) trunk.push_back(rho);
    }
  }
  if (trunk.empty() || !(m.height_m > 1.0) || std::abs(z_min) > 0.5)
    return Status::invalid("mesh " + path + ": not a tree standing on the origin (height " +
                           std::to_string(m.height_m) + " m, lowest point " + std::to_string(z_min) + " m)");
  std::nth_element(trunk.begin(), trunk.begin() + trunk.size() / 2, trunk.end());
  m.trunk_radius_m = trunk[trunk.size() / 2];
  m.crown_base_m = m.height_m;
  for (const Triangle& t : tris) {
    for (const Eigen::Vector3d* v : {&t.a, &t.b, &t.c})
      if (v->head<2>().norm() > 2.0 * m.trunk_radius_m) m.crown_base_m = std::min(m.crown_base_m, v->z());
  }
  m.bark.reserve(tris.size());
  for (const Triangle& t : tris) {
    const double rho = ((t.a + t.b + t.c) / 3.0).head<2>().norm();
    m.bark.push_back(rho <= 1.5 * m.trunk_radius_m ? 1 : 0);
  }
  m.mesh = TriangleMesh(std::move(tris));
  return m;
}

}  // namespace

Result<std::shared_ptr<const TreeModels>> TreeModels::load(const std::string& dir) {
  auto out = std::make_shared<TreeModels>();
  out->directory_ = dir;
  for (int i = 0; i < kNumTreeModels; ++i) {
    const std::string name = "Tree" + std::to_string(i + 1);
    const std::string path = (std::filesystem::path(dir) / (name + ".dae")).string();
    Result<std::vector<Triangle>> tris = loadMeshFile(path);
    if (!tris) return tris.status();
    Result<TreeModel> model = measureModel(name, std::move(tris).value(), path);
    if (!model) return model.status();
    out->models_.push_back(std::move(model).value());
  }
  return std::shared_ptr<const TreeModels>(std::move(out));
}

std::string TreeModels::standardDirectory() {
  if (const char* env = std::getenv("SCROLLGRID_TREE_MODELS"); env != nullptr && *env != '\0') return env;
  return SCROLLGRID_TREE_MODEL_DIR;
}

Result<std::shared_ptr<const TreeModels>> TreeModels::standard() {
  static std::mutex mutex;
  static std::optional<Result<std::shared_ptr<const TreeModels>>> cached;
  std::lock_guard<std::mutex> lock(mutex);
  if (!cached) cached = load(standardDirectory());
  return *cached;
}

const TreeModel& TreeModels::model(int index) const {
  SCROLLGRID_CHECK(index >= 0 && index < static_cast<int>(models_.size()), "tree model index out of range");
  return models_[static_cast<std::size_t>(index)];
}

}  // namespace scrollgrid::sim
