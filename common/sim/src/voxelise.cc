#include "scrollgrid/sim/voxelise.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "scrollgrid/base/check.h"

namespace scrollgrid::sim {
namespace {

// A bounding box's coordinate within this many cells of a cell boundary still reaches the cell beyond, so
// that the exact tests (which compute the cell's box from its centre) see every cell they could accept.
constexpr double kRangeSlackCells = 1e-9;
// Scene boxes are solids: they count where they overlap a cell (or a segment) by more than this many cells,
// so that an OctoMap leaf aligned with the grid does not spill into its neighbours through rounding.
constexpr double kBoxOverlapCells = 1e-6;
// layerOccupiedShare: a height within this many cells of a layer boundary lies on it (as occupiedAreaShare:
// 0.6 / 0.1 is 5.999999999999999 in double).
constexpr double kOnBoundaryCells = 1e-6;

struct Grid {
  Eigen::Vector3d min_m;
  double cell_m;
  Eigen::Vector3i n;
  std::size_t size() const { return static_cast<std::size_t>(n.x()) * n.y() * n.z(); }
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(n.x()) * (j + static_cast<std::size_t>(n.y()) * k);
  }
  Eigen::Vector3d centre(int i, int j, int k) const {
    return min_m + Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) * cell_m;
  }
  // The closed region the cells cover (up to min + n cell, past box.max_m when the extent is not whole).
  Aabb extent() const { return Aabb{min_m, min_m + n.cast<double>() * cell_m}; }
};

Grid makeGrid(const Box& box, double cell_m) { return Grid{box.min_m, cell_m, voxeliseDims(box, cell_m)}; }

// Cells [lo, hi] (inclusive, per axis) whose closed boxes meet the closed box b; false when none.
bool cellsMeeting(const Grid& g, const Aabb& b, int lo[3], int hi[3]) {
  for (int a = 0; a < 3; ++a) {
    const double u0 = (b.lo[a] - g.min_m[a]) / g.cell_m, u1 = (b.hi[a] - g.min_m[a]) / g.cell_m;
    // Cell i's box is [i, i + 1] in cell units: it meets [u0, u1] when i >= u0 - 1 and i <= u1.
    const double first = std::max(0.0, std::ceil(u0 - kRangeSlackCells) - 1.0);
    const double last = std::min(static_cast<double>(g.n[a] - 1), std::floor(u1 + kRangeSlackCells));
    if (!(first <= last)) return false;
    lo[a] = static_cast<int>(first), hi[a] = static_cast<int>(last);
  }
  return true;
}

bool meets(const Aabb& a, const Aabb& b) {
  return (a.lo.array() <= b.hi.array()).all() && (b.lo.array() <= a.hi.array()).all();
}

// Calls visit(world triangle) for every triangle of the scene's instances whose bounding box meets region.
template <class Visit>
void forEachWorldTriangle(const MeshScene& scene, const Aabb& region, Visit&& visit) {
  for (const MeshInstance& in : scene.instances()) {
    const TriangleMesh& mesh = scene.models().model(in.model).mesh;
    const double c = std::cos(in.yaw_rad), s = std::sin(in.yaw_rad), scale = in.scale;
    const double x = in.position_m.x(), y = in.position_m.y();
    // As MeshScene places a model point m: Rz(yaw) (s m) + (x, y, 0).
    const auto toWorld = [&](const Eigen::Vector3d& m) {
      const double mx = m.x() * scale, my = m.y() * scale;
      return Eigen::Vector3d(c * mx - s * my + x, s * mx + c * my + y, m.z() * scale);
    };
    const Aabb& mb = mesh.bounds();
    Aabb world;
    for (int k = 0; k < 8; ++k) {
      world.grow(toWorld(Eigen::Vector3d((k & 1) ? mb.hi.x() : mb.lo.x(), (k & 2) ? mb.hi.y() : mb.lo.y(),
                                         (k & 4) ? mb.hi.z() : mb.lo.z())));
    }
    if (!meets(world, region)) continue;
    // The rotation is about z: a triangle's world heights are its model heights times the scale, which
    // rejects the triangles above or below the region before they are moved.
    const double z_lo = region.lo.z() / scale, z_hi = region.hi.z() / scale;
    for (const Triangle& t : mesh.triangles()) {
      if (std::max({t.a.z(), t.b.z(), t.c.z()}) < z_lo || std::min({t.a.z(), t.b.z(), t.c.z()}) > z_hi)
        continue;
      const Triangle w{toWorld(t.a), toWorld(t.b), toWorld(t.c)};
      if (meets(w.box(), region)) visit(w);
    }
  }
}

// Marks the cells (not yet marked) of g whose boxes meet the triangle's bounding box and pass test(centre).
template <class Test>
void markTriangleCells(const Grid& g, const Triangle& tri, std::vector<std::uint8_t>& grid, Test&& test) {
  int lo[3], hi[3];
  if (!cellsMeeting(g, tri.box(), lo, hi)) return;
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) {
        std::uint8_t& cell = grid[g.index(i, j, k)];
        if (cell == 0 && test(g.centre(i, j, k))) cell = 1;
      }
}

void markTouched(const Grid& g, const Triangle& tri, std::vector<std::uint8_t>& grid) {
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * g.cell_m);
  markTriangleCells(g, tri, grid, [&](const Eigen::Vector3d& c) { return triangleBoxOverlap(tri, c, half); });
}

void markSegments(const Grid& g, const Triangle& tri, std::vector<std::uint8_t>& grid) {
  const double half = 0.5 * g.cell_m;
  markTriangleCells(g, tri, grid, [&](const Eigen::Vector3d& c) {
    return axisSegmentHitsTriangle(tri, c, 0, half) || axisSegmentHitsTriangle(tri, c, 1, half) ||
           axisSegmentHitsTriangle(tri, c, 2, half);
  });
}

// Scene boxes (solids). test(lo, hi of the cell's box) decides a candidate cell.
template <class Test>
void markBoxCells(const Grid& g, const Aabb& b, std::vector<std::uint8_t>& grid, Test&& test) {
  int lo[3], hi[3];
  if (!cellsMeeting(g, b, lo, hi)) return;
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * g.cell_m);
  for (int k = lo[2]; k <= hi[2]; ++k)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int i = lo[0]; i <= hi[0]; ++i) {
        std::uint8_t& cell = grid[g.index(i, j, k)];
        const Eigen::Vector3d c = g.centre(i, j, k);
        if (cell == 0 && test(c - half, c + half)) cell = 1;
      }
}

void markBoxTouched(const Grid& g, const Aabb& b, std::vector<std::uint8_t>& grid) {
  const double eps = kBoxOverlapCells * g.cell_m;
  markBoxCells(g, b, grid, [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    return (lo.array() < b.hi.array() - eps).all() && (hi.array() > b.lo.array() + eps).all();
  });
}

void markBoxSegments(const Grid& g, const Aabb& b, std::vector<std::uint8_t>& grid) {
  const double eps = kBoxOverlapCells * g.cell_m;
  markBoxCells(g, b, grid, [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const Eigen::Vector3d c = 0.5 * (lo + hi);
    // The segment along a: through the box's interior across the other two axes, overlapping it along a.
    for (int a = 0; a < 3; ++a) {
      bool hit = lo[a] < b.hi[a] - eps && hi[a] > b.lo[a] + eps;
      for (int o = 1; o < 3 && hit; ++o) {
        const int q = (a + o) % 3;
        hit = c[q] > b.lo[q] + eps && c[q] < b.hi[q] - eps;
      }
      if (hit) return true;
    }
    return false;
  });
}

// The ground plane: the layers whose vertical segments (centre +- cell / 2) reach z = ground_z_m.
void markGround(const Grid& g, const GeneratorParams& params, std::vector<std::uint8_t>& grid) {
  if (!params.ground_plane) return;
  const std::size_t layer = static_cast<std::size_t>(g.n.x()) * g.n.y();
  for (int k = 0; k < g.n.z(); ++k) {
    const double dz = std::abs(g.min_m.z() + (k + 0.5) * g.cell_m - params.ground_z_m);
    if (dz > 0.5 * g.cell_m * (1.0 + kRangeSlackCells)) continue;
    std::fill(grid.begin() + static_cast<std::ptrdiff_t>(k * layer),
              grid.begin() + static_cast<std::ptrdiff_t>((k + 1) * layer), std::uint8_t{1});
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Primitive tests

bool triangleBoxOverlap(const Triangle& tri, const Eigen::Vector3d& centre_m, const Eigen::Vector3d& half_m) {
  const Eigen::Vector3d v[3] = {tri.a - centre_m, tri.b - centre_m, tri.c - centre_m};
  const Eigen::Vector3d& h = half_m;
  // The box's face normals: the triangle's bounding box against the box.
  for (int a = 0; a < 3; ++a) {
    if (std::min({v[0][a], v[1][a], v[2][a]}) > h[a] || std::max({v[0][a], v[1][a], v[2][a]}) < -h[a]) {
      return false;
    }
  }
  // The nine axes e_a x edge.
  const Eigen::Vector3d edges[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  for (const Eigen::Vector3d& e : edges) {
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
      axis[(a + 1) % 3] = -e[(a + 2) % 3];
      axis[(a + 2) % 3] = e[(a + 1) % 3];
      const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
      const double r = h.dot(axis.cwiseAbs());
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  // The triangle's normal: the plane against the box.
  const Eigen::Vector3d n = edges[0].cross(edges[1]);
  return std::abs(n.dot(v[0])) <= h.dot(n.cwiseAbs());
}

bool axisSegmentHitsTriangle(const Triangle& tri, const Eigen::Vector3d& centre_m, int axis,
                             double half_length_m) {
  SCROLLGRID_DCHECK(axis >= 0 && axis < 3, "axisSegmentHitsTriangle: axis must be 0, 1 or 2");
  const int u = (axis + 1) % 3, w = (axis + 2) % 3;
  // The vertices in the plane across the axis, relative to the segment's line.
  const double x0 = tri.a[u] - centre_m[u], y0 = tri.a[w] - centre_m[w];
  const double x1 = tri.b[u] - centre_m[u], y1 = tri.b[w] - centre_m[w];
  const double x2 = tri.c[u] - centre_m[u], y2 = tri.c[w] - centre_m[w];
  // Edge functions of the line's point (the origin) against each edge, the weight of the opposite vertex.
  // An edge shared by two triangles gives exactly opposite values in both (the same two products,
  // subtracted the other way round), so a line through a mesh meets at least one of them.
  const double b0 = x1 * y2 - y1 * x2;
  const double b1 = x2 * y0 - y2 * x0;
  const double b2 = x0 * y1 - y0 * x1;
  if ((b0 < 0.0 || b1 < 0.0 || b2 < 0.0) && (b0 > 0.0 || b1 > 0.0 || b2 > 0.0)) return false;
  const double area = b0 + b1 + b2;
  if (area == 0.0) return false;
  const double t = (b0 * tri.a[axis] + b1 * tri.b[axis] + b2 * tri.c[axis]) / area;
  return std::abs(t - centre_m[axis]) <= half_length_m;
}

// ---------------------------------------------------------------------------------------------------
// Voxelisations

std::vector<Triangle> worldTriangles(const MeshScene& scene, const Box& region) {
  std::vector<Triangle> out;
  forEachWorldTriangle(scene, Aabb{region.min_m, region.max_m}, [&](const Triangle& t) { out.push_back(t); });
  return out;
}

std::vector<std::uint8_t> voxeliseTouched(const std::vector<Triangle>& triangles, const Box& box,
                                          double cell_m) {
  const Grid g = makeGrid(box, cell_m);
  std::vector<std::uint8_t> grid(g.size(), 0);
  if (grid.empty()) return grid;
  for (const Triangle& t : triangles) markTouched(g, t, grid);
  return grid;
}

std::vector<std::uint8_t> voxeliseTouched(const MeshScene& scene, const Box& box, double cell_m) {
  const Grid g = makeGrid(box, cell_m);
  std::vector<std::uint8_t> grid(g.size(), 0);
  if (grid.empty()) return grid;
  forEachWorldTriangle(scene, g.extent(), [&](const Triangle& t) { markTouched(g, t, grid); });
  for (const Aabb& b : scene.boxes()) markBoxTouched(g, b, grid);
  return grid;
}

std::vector<std::uint8_t> voxeliseTouched(const Forest& forest, const Box& box, double cell_m) {
  if (const MeshScene* scene = forest.meshScene()) return voxeliseTouched(*scene, box, cell_m);
  return voxeliseConeTrees(forest.trees(), box, cell_m);
}

std::vector<std::uint8_t> voxeliseConeTrees(const std::vector<Tree>& trees, const Box& box, double cell_m) {
  const Grid g = makeGrid(box, cell_m);
  std::vector<std::uint8_t> grid(g.size(), 0);
  if (grid.empty()) return grid;
  const double half = 0.5 * cell_m;
  for (const Tree& t : trees) {
    const double reach = std::max(t.trunk_radius_m, t.crown_radius_m);
    const Aabb bounds{Eigen::Vector3d(t.position_m.x() - reach, t.position_m.y() - reach, 0.0),
                      Eigen::Vector3d(t.position_m.x() + reach, t.position_m.y() + reach, t.height_m)};
    int lo[3], hi[3];
    if (!cellsMeeting(g, bounds, lo, hi)) continue;
    const double h = t.height_m, zb = t.crown_base_m;
    for (int k = lo[2]; k <= hi[2]; ++k) {
      const double zc = g.min_m.z() + (k + 0.5) * cell_m;
      const double z0 = zc - half, z1 = zc + half;
      // The widest section of the tree within the cell's heights: the trunk anywhere in [0, h], the crown
      // at the lowest height it shares with the cell.
      double r = -1.0;
      if (z0 <= h && z1 >= 0.0) r = t.trunk_radius_m;
      if (t.crown_radius_m > 0.0 && z0 <= h && z1 >= zb) {
        r = std::max(r, t.crown_radius_m * (h - std::max(z0, zb)) / (h - zb));
      }
      if (r < 0.0) continue;
      const double r_sq = r * r;
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const double yc = g.min_m.y() + (j + 0.5) * cell_m;
        const double dy = std::max(0.0, std::abs(t.position_m.y() - yc) - half);
        for (int i = lo[0]; i <= hi[0]; ++i) {
          const double xc = g.min_m.x() + (i + 0.5) * cell_m;
          const double dx = std::max(0.0, std::abs(t.position_m.x() - xc) - half);
          if (dx * dx + dy * dy <= r_sq) grid[g.index(i, j, k)] = 1;
        }
      }
    }
  }
  return grid;
}

std::vector<std::uint8_t> voxeliseSegments(const std::vector<Triangle>& triangles, const Box& box,
                                           double cell_m, const GeneratorParams& params) {
  const Grid g = makeGrid(box, cell_m);
  std::vector<std::uint8_t> grid(g.size(), 0);
  if (grid.empty()) return grid;
  markGround(g, params, grid);
  for (const Triangle& t : triangles) markSegments(g, t, grid);
  return grid;
}

std::vector<std::uint8_t> voxeliseSegments(const MeshScene& scene, const Box& box, double cell_m,
                                           const GeneratorParams& params) {
  const Grid g = makeGrid(box, cell_m);
  std::vector<std::uint8_t> grid(g.size(), 0);
  if (grid.empty()) return grid;
  markGround(g, params, grid);
  forEachWorldTriangle(scene, g.extent(), [&](const Triangle& t) { markSegments(g, t, grid); });
  for (const Aabb& b : scene.boxes()) markBoxSegments(g, b, grid);
  return grid;
}

std::array<Eigen::Vector3i, 2> generatorSeeds(const Box& box, double cell_m) {
  const Eigen::Vector3i n = voxeliseDims(box, cell_m);
  SCROLLGRID_CHECK((n.array() > 0).all(), "generatorSeeds: the box holds no cell");
  Eigen::Vector3i xy;
  for (int a = 0; a < 2; ++a) {
    const double u = std::floor((0.5 * (box.max_m[a] - box.min_m[a]) + 0.5 * cell_m) / cell_m);
    xy[a] = static_cast<int>(std::clamp(u, 0.0, static_cast<double>(n[a] - 1)));
  }
  return {Eigen::Vector3i(xy.x(), xy.y(), n.z() - 1), Eigen::Vector3i(xy.x(), xy.y(), 0)};
}

FloodFillStats fillEnclosed(std::vector<std::uint8_t>& grid, const Eigen::Vector3i& dims,
                            const std::array<Eigen::Vector3i, 2>& seeds) {
  const Grid g{Eigen::Vector3d::Zero(), 1.0, dims};
  SCROLLGRID_CHECK(grid.size() == g.size(), "fillEnclosed: the grid does not have dims' cells");
  constexpr std::uint8_t kReached = 2;
  FloodFillStats stats;
  std::vector<Eigen::Vector3i> stack;
  for (const Eigen::Vector3i& s : seeds) {
    SCROLLGRID_CHECK((s.array() >= 0).all() && (s.array() < dims.array()).all(),
                     "fillEnclosed: seed outside");
    std::uint8_t& cell = grid[g.index(s.x(), s.y(), s.z())];
    if (cell == 1) {
      ++stats.seeds_blocked;
    } else if (cell == 0) {
      cell = kReached, ++stats.reached;
      stack.push_back(s);
    }
  }
  static constexpr int kSteps[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  while (!stack.empty()) {
    const Eigen::Vector3i p = stack.back();
    stack.pop_back();
    for (const auto& step : kSteps) {
      const Eigen::Vector3i q(p.x() + step[0], p.y() + step[1], p.z() + step[2]);
      if ((q.array() < 0).any() || (q.array() >= dims.array()).any()) continue;
      std::uint8_t& cell = grid[g.index(q.x(), q.y(), q.z())];
      if (cell != 0) continue;
      cell = kReached, ++stats.reached;
      stack.push_back(q);
    }
  }
  for (std::uint8_t& cell : grid) {
    if (cell == 0) {
      cell = 1, ++stats.enclosed;
    } else if (cell == kReached) {
      cell = 0;
    }
  }
  return stats;
}

std::vector<std::uint8_t> voxeliseGeneratorRule(const std::vector<Triangle>& triangles, const Box& box,
                                                double cell_m, const GeneratorParams& params,
                                                FloodFillStats* stats) {
  std::vector<std::uint8_t> grid = voxeliseSegments(triangles, box, cell_m, params);
  if (grid.empty()) return grid;
  const FloodFillStats s = fillEnclosed(grid, voxeliseDims(box, cell_m), generatorSeeds(box, cell_m));
  if (stats) *stats = s;
  return grid;
}

std::vector<std::uint8_t> voxeliseGeneratorRule(const MeshScene& scene, const Box& box, double cell_m,
                                                const GeneratorParams& params, FloodFillStats* stats) {
  std::vector<std::uint8_t> grid = voxeliseSegments(scene, box, cell_m, params);
  if (grid.empty()) return grid;
  const FloodFillStats s = fillEnclosed(grid, voxeliseDims(box, cell_m), generatorSeeds(box, cell_m));
  if (stats) *stats = s;
  return grid;
}

// ---------------------------------------------------------------------------------------------------
// Comparisons

GridOverlap compareGrids(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  SCROLLGRID_CHECK(a.size() == b.size(), "compareGrids: the grids differ in size");
  GridOverlap o;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool x = a[i] != 0, y = b[i] != 0;
    o.a += x, o.b += y, o.both += x && y, o.either += x || y;
  }
  return o;
}

double gridIoU(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  return compareGrids(a, b).iou();
}

namespace {

// The layers [first, last] that stand for z_m by the rule, in cells from box.min_m.z().
void layersAt(const Box& box, double cell_m, double z_m, LayerRule rule, double* first, double* last) {
  const double u = (z_m - box.min_m.z()) / cell_m;
  const double nearest = std::round(u);
  const bool on_boundary = std::abs(u - nearest) <= kOnBoundaryCells;
  if (!on_boundary) {
    *first = *last = std::floor(u);
  } else {
    *first = rule == LayerRule::kContaining ? nearest : nearest - 1.0;
    *last = rule == LayerRule::kBelow ? nearest - 1.0 : nearest;
  }
}

}  // namespace

double layerOccupiedShare(const std::vector<std::uint8_t>& grid, const Box& box, double cell_m, double z_m,
                          LayerRule rule) {
  const Grid g = makeGrid(box, cell_m);
  SCROLLGRID_CHECK(grid.size() == g.size(), "layerOccupiedShare: the grid does not match the box");
  double first, last;
  layersAt(box, cell_m, z_m, rule, &first, &last);
  first = std::max(first, 0.0);
  last = std::min(last, static_cast<double>(g.n.z() - 1));
  if (grid.empty() || first > last) return 0.0;
  std::size_t occupied = 0;
  for (int j = 0; j < g.n.y(); ++j)
    for (int i = 0; i < g.n.x(); ++i) {
      bool any = false;
      for (int k = static_cast<int>(first); k <= static_cast<int>(last) && !any; ++k)
        any = grid[g.index(i, j, k)];
      occupied += any;
    }
  return static_cast<double>(occupied) / (static_cast<double>(g.n.x()) * g.n.y());
}

double layerTopM(const Box& box, double cell_m, double max_height_m) {
  double first, last;
  layersAt(box, cell_m, max_height_m, LayerRule::kAround, &first, &last);
  return box.min_m.z() + (last + 1.0) * cell_m;
}

}  // namespace scrollgrid::sim
