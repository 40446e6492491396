#pragma once
// A bounding-volume hierarchy over axis-aligned boxes: the spatial index of the triangle meshes, of the
// instanced trees of a mesh forest and of an OctoMap's occupied leaves. It knows only boxes; what a leaf
// holds (triangles, instances, voxels) is tested by the caller's callback, so one index serves them all.
// Built with binned surface-area splits; queried for the first hit along a ray and for the nearest item to
// a point, both visiting the nearer child first and pruning by the best result so far.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace scrollgrid::sim {

struct Aabb {
  Eigen::Vector3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity()};
  Eigen::Vector3d hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()};
  void grow(const Eigen::Vector3d& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); }
  void grow(const Aabb& b) { lo = lo.cwiseMin(b.lo), hi = hi.cwiseMax(b.hi); }
  bool empty() const { return !(lo.array() <= hi.array()).all(); }
  double area() const;
  // Squared distance from p to the box (0 inside).
  double squaredDistance(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    return d.squaredNorm();
  }
  // The parameter interval [t0, t1] of the ray inside the box clipped to [0, t_max]; false when empty.
  // inv_dir is Bvh::inverse(dir): finite, so that a ray in a face's plane gives no NaN.
  bool clip(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_dir, double t_max, double* t0,
            double* t1) const {
    double lo_t = 0.0, hi_t = t_max;
    for (int a = 0; a < 3; ++a) {
      const double ta = (lo[a] - o[a]) * inv_dir[a], tb = (hi[a] - o[a]) * inv_dir[a];
      lo_t = std::max(lo_t, std::min(ta, tb));
      hi_t = std::min(hi_t, std::max(ta, tb));
    }
    *t0 = lo_t, *t1 = hi_t;
    return lo_t <= hi_t;
  }
};

class Bvh {
 public:
  Bvh() = default;
  // Indexes the boxes; items are referred to by their index into `boxes`.
  explicit Bvh(const std::vector<Aabb>& boxes, int max_leaf_items = 4);

  // 1 / d per component, with zero components replaced by a tiny number of their sign: the slab test stays
  // exact for the other axes and never meets 0 * inf.
  static Eigen::Vector3d inverse(const Eigen::Vector3d& d) {
    Eigen::Vector3d inv;
    for (int a = 0; a < 3; ++a) inv[a] = 1.0 / (d[a] != 0.0 ? d[a] : std::copysign(1e-300, d[a]));
    return inv;
  }

  bool empty() const { return nodes_.empty(); }
  const Aabb& bounds() const { return nodes_.front().box; }
  std::size_t nodeCount() const { return nodes_.size(); }

  // Visits the leaves whose boxes the ray [0, t_max] enters, nearer first; hit(item, t_max) tests one item
  // and lowers t_max (a reference) when the item is hit sooner. Returns the final t_max.
  template <class Hit>
  double raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max, Hit&& hit) const;

  // Visits the leaves that may hold an item nearer to p than sqrt(best_sq); near(item, best_sq) tests one
  // item and lowers best_sq (a reference) when it is nearer. Returns the final best_sq.
  template <class Near>
  double nearest(const Eigen::Vector3d& p, double best_sq, Near&& near) const;

 private:
  struct Node {
    Aabb box;
    std::uint32_t first = 0;  // leaf: first entry of items_; inner: index of the second child
    std::uint32_t count = 0;  // leaf: number of items; inner: 0 (the first child follows the node)
  };
  std::vector<Node> nodes_;
  std::vector<std::uint32_t> items_;
};

template <class Hit>
double Bvh::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max, Hit&& hit) const {
  if (nodes_.empty()) return t_max;
  const Eigen::Vector3d inv = inverse(d);
  double t0, t1;
  if (!nodes_[0].box.clip(o, inv, t_max, &t0, &t1)) return t_max;
  struct Entry {
    std::uint32_t node;
    double t_enter;
  };
  Entry stack[64];
  int top = 0;
  stack[top++] = {0, t0};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.t_enter > t_max) continue;
    const Node& n = nodes_[e.node];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) hit(items_[i], t_max);
      continue;
    }
    const std::uint32_t a = e.node + 1, b = n.first;
    double ta0, ta1, tb0, tb1;
    const bool ha = nodes_[a].box.clip(o, inv, t_max, &ta0, &ta1);
    const bool hb = nodes_[b].box.clip(o, inv, t_max, &tb0, &tb1);
    if (ha && hb) {
      // The nearer child is popped first.
      if (ta0 <= tb0) {
        stack[top++] = {b, tb0}, stack[top++] = {a, ta0};
      } else {
        stack[top++] = {a, ta0}, stack[top++] = {b, tb0};
      }
    } else if (ha) {
      stack[top++] = {a, ta0};
    } else if (hb) {
      stack[top++] = {b, tb0};
    }
  }
  return t_max;
}

template <class Near>
double Bvh::nearest(const Eigen::Vector3d& p, double best_sq, Near&& near) const {
  if (nodes_.empty()) return best_sq;
  struct Entry {
    std::uint32_t node;
    double d_sq;
  };
  Entry stack[64];
  int top = 0;
  stack[top++] = {0, nodes_[0].box.squaredDistance(p)};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.d_sq >= best_sq) continue;
    const Node& n = nodes_[e.node];
    if (n.count > 0) {
      for (std::uint32_t i = n.first; i < n.first + n.count; ++i) near(items_[i], best_sq);
      continue;
    }
    const std::uint32_t a = e.node + 1, b = n.first;
    const double da = nodes_[a].box.squaredDistance(p), db = nodes_[b].box.squaredDistance(p);
    if (da <= db) {
      if (db < best_sq) stack[top++] = {b, db};
      if (da < best_sq) stack[top++] = {a, da};
    } else {
      if (da < best_sq) stack[top++] = {a, da};
      if (db < best_sq) stack[top++] = {b, db};
    }
  }
  return best_sq;
}

}  // namespace scrollgrid::sim
