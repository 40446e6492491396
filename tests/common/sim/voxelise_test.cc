// Voxelisations of mesh worlds: the triangle-box separating-axis test against dense sampling, the axis
// segment test against Moller-Trumbore, the touched and segment voxelisations against all triangles x all
// cells, the flood fill against a naive relaxation, the generator rule on scenes with an enclosed hollow
// box and blocked seeds, cone trees against their clearance, and forest_gen's worlds against their
// octomaps (with Gazebo's own collision mesh of the models, which explains what separates them).

#include "scrollgrid/sim/voxelise.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <tinyxml2.h>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mesh_scene.h"
#include "scrollgrid/sim/octomap_world.h"
#include "scrollgrid/sim/world.h"
#include "support/random.h"

#ifndef SCROLLGRID_FOREST_GEN_DIR
#error "SCROLLGRID_FOREST_GEN_DIR (tests/CMakeLists.txt) must name common/sim/data/forest_gen"
#endif

namespace scrollgrid::sim {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using Grid = std::vector<std::uint8_t>;

// ---------------------------------------------------------------------------------------------------
// Naive references

// Cell (i, j, k) of the grid of voxeliseDims(box, cell_m), x fastest.
struct Cells {
  Box box;
  double cell_m;
  Vector3i n;
  Cells(const Box& b, double c) : box(b), cell_m(c), n(voxeliseDims(b, c)) {}
  std::size_t size() const { return static_cast<std::size_t>(n.prod()); }
  std::size_t index(int i, int j, int k) const {
    return i + n.x() * (j + static_cast<std::size_t>(n.y()) * k);
  }
  Vector3i cell(std::size_t idx) const {
    return Vector3i(static_cast<int>(idx % n.x()), static_cast<int>((idx / n.x()) % n.y()),
                    static_cast<int>(idx / (static_cast<std::size_t>(n.x()) * n.y())));
  }
  Vector3d centre(std::size_t idx) const {
    return box.min_m + (cell(idx).cast<double>().array() + 0.5).matrix() * cell_m;
  }
};

// Every triangle against every cell with the SAT.
Grid touchedBruteForce(const std::vector<Triangle>& tris, const Box& box, double cell_m) {
  const Cells c(box, cell_m);
  Grid g(c.size(), 0);
  const Vector3d half = Vector3d::Constant(0.5 * cell_m);
  for (std::size_t i = 0; i < g.size(); ++i)
    for (const Triangle& t : tris)
      if (triangleBoxOverlap(t, c.centre(i), half)) {
        g[i] = 1;
        break;
      }
  return g;
}

// Every triangle against every cell's three segments with Moller-Trumbore (rayTriangle: t in (0, t_max]);
// with the ground, the vertical segment reaching z = 0 as well.
bool segmentHitsBruteForce(const std::vector<Triangle>& tris, const Vector3d& centre, double cell_m,
                           bool ground = false) {
  if (ground && std::abs(centre.z()) <= 0.5 * cell_m * (1 + 1e-12)) return true;
  for (int a = 0; a < 3; ++a) {
    const Vector3d d = Vector3d::Unit(a);
    const Vector3d o = centre - 0.5 * cell_m * d;
    for (const Triangle& t : tris)
      if (rayTriangle(o, d, t, cell_m)) return true;
  }
  return false;
}

Grid segmentsBruteForce(const std::vector<Triangle>& tris, const Box& box, double cell_m,
                        bool ground = false) {
  const Cells c(box, cell_m);
  Grid g(c.size(), 0);
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = segmentHitsBruteForce(tris, c.centre(i), cell_m, ground);
  return g;
}

// Flood fill by relaxation: sweep until no free cell next to a reached one is left; then the free cells
// not reached become occupied.
Grid fillEnclosedNaive(Grid g, const Vector3i& n, const std::vector<Vector3i>& seeds) {
  std::vector<std::uint8_t> reached(g.size(), 0);
  const auto idx = [&](int i, int j, int k) { return i + n.x() * (j + static_cast<std::size_t>(n.y()) * k); };
  for (const Vector3i& s : seeds)
    if (g[idx(s.x(), s.y(), s.z())] == 0) reached[idx(s.x(), s.y(), s.z())] = 1;
  for (bool changed = true; changed;) {
    changed = false;
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const std::size_t c = idx(i, j, k);
          if (g[c] != 0 || reached[c]) continue;
          const bool next =
              (i > 0 && reached[idx(i - 1, j, k)]) || (i + 1 < n.x() && reached[idx(i + 1, j, k)]) ||
              (j > 0 && reached[idx(i, j - 1, k)]) || (j + 1 < n.y() && reached[idx(i, j + 1, k)]) ||
              (k > 0 && reached[idx(i, j, k - 1)]) || (k + 1 < n.z() && reached[idx(i, j, k + 1)]);
          if (next) reached[c] = 1, changed = true;
        }
  }
  for (std::size_t c = 0; c < g.size(); ++c)
    if (g[c] == 0 && !reached[c]) g[c] = 1;
  return g;
}

// The seeds as the plugin states them: the cells holding (box xy centre + cell / 2) at the top and the
// bottom layer's centre height.
std::vector<Vector3i> seedsNaive(const Box& box, double cell_m) {
  const Cells c(box, cell_m);
  const Vector3d centre = 0.5 * (box.min_m + box.max_m);
  std::vector<Vector3i> out;
  for (const double z : {box.min_m.z() + (c.n.z() - 0.5) * cell_m, box.min_m.z() + 0.5 * cell_m}) {
    const Vector3d p(centre.x() + 0.5 * cell_m, centre.y() + 0.5 * cell_m, z);
    out.push_back(((p - box.min_m) / cell_m).array().floor().cast<int>().matrix());
  }
  return out;
}

Grid generatorNaive(const std::vector<Triangle>& tris, const Box& box, double cell_m, bool ground = false) {
  return fillEnclosedNaive(segmentsBruteForce(tris, box, cell_m, ground), Cells(box, cell_m).n,
                           seedsNaive(box, cell_m));
}

// The rule without Gazebo's ground plane, for scenes that are only their triangles.
const GeneratorParams kNoGround{.ground_plane = false, .ground_z_m = 0.0};

// The first cell where two grids differ, for failure messages; "none" when equal.
std::string firstDifference(const Grid& a, const Grid& b, const Cells& c) {
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] != b[i]) {
      const Vector3i v = c.cell(i);
      return "cell (" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) +
             "): " + std::to_string(a[i]) + " vs " + std::to_string(b[i]);
    }
  return "none";
}

std::size_t countDifferences(const Grid& a, const Grid& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

std::size_t occupiedCount(const Grid& g) {
  return static_cast<std::size_t>(std::count(g.begin(), g.end(), 1));
}

// ---------------------------------------------------------------------------------------------------
// Scenes

Vector3d randomIn(std::mt19937_64& rng, const Vector3d& lo, const Vector3d& hi) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  return lo + (hi - lo).cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
}

// count triangles with corners near a random point in [lo, hi], of edges up to size_m.
std::vector<Triangle> randomTriangles(std::mt19937_64& rng, int count, const Vector3d& lo, const Vector3d& hi,
                                      double size_m) {
  std::vector<Triangle> out;
  const Vector3d s = Vector3d::Constant(size_m / 2);
  for (int i = 0; i < count; ++i) {
    const Vector3d p = randomIn(rng, lo, hi);
    out.push_back({randomIn(rng, p - s, p + s), randomIn(rng, p - s, p + s), randomIn(rng, p - s, p + s)});
  }
  return out;
}

// The closed surface of an axis-aligned box: 12 triangles.
std::vector<Triangle> boxSurface(const Vector3d& lo, const Vector3d& hi) {
  std::vector<Triangle> out;
  const auto corner = [&](int k) {
    return Vector3d((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  };
  // Faces as corner indices (a quad a b c d split along a-c).
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    out.push_back({corner(f[0]), corner(f[1]), corner(f[2])});
    out.push_back({corner(f[0]), corner(f[2]), corner(f[3])});
  }
  return out;
}

// A small triangle lying across the centre of the cell (i, j, k) in the plane z = centre z.
Triangle triangleThroughCentre(const Cells& c, int i, int j, int k) {
  const Vector3d p = c.box.min_m + Vector3d(i + 0.5, j + 0.5, k + 0.5) * c.cell_m;
  const double r = 0.3 * c.cell_m;
  return {p + Vector3d(-r, -r, 0.0), p + Vector3d(r * 1.3, -r * 0.7, 0.0),
          p + Vector3d(0.1 * r, r * 1.1, 0.0)};
}

std::shared_ptr<const TreeModels> models() {
  Result<std::shared_ptr<const TreeModels>> m = TreeModels::standard();
  SCROLLGRID_CHECK(m.isOk(), m.status().message().c_str());
  return m.value();
}

// Two turned, scaled trees whose trunks stand in [0, 2]^2 (the models' feet at the origin).
MeshScene twoTrees() { return MeshScene(models(), {{0, {0.7, 0.8}, 0.9, 0.8}, {4, {1.4, 1.3}, -2.1, 0.45}}); }

// The scene's triangles moved to the world independently of voxelise.cc (Eigen's rotation).
std::vector<Triangle> worldTrianglesReference(const MeshScene& scene) {
  std::vector<Triangle> out;
  for (const MeshInstance& in : scene.instances()) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(in.yaw_rad, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d offset(in.position_m.x(), in.position_m.y(), 0.0);
    for (const Triangle& t : scene.models().model(in.model).mesh.triangles()) {
      out.push_back(
          {r * (in.scale * t.a) + offset, r * (in.scale * t.b) + offset, r * (in.scale * t.c) + offset});
    }
  }
  return out;
}

std::string forestGen(const std::string& rel) { return std::string(SCROLLGRID_FOREST_GEN_DIR) + "/" + rel; }

// ---------------------------------------------------------------------------------------------------
// triangleBoxOverlap

// A sample of the triangle on a barycentric grid of step 1 / n: every point of the triangle lies within
// max edge / n of a sample.
std::vector<Vector3d> sampleTriangle(const Triangle& t, int n) {
  std::vector<Vector3d> out;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = static_cast<double>(i) / n, v = static_cast<double>(j) / n;
      out.push_back(t.a + u * (t.b - t.a) + v * (t.c - t.a));
    }
  return out;
}

TEST(TriangleBoxOverlap, AgreesWithSamplingOnClearCases) {
  std::mt19937_64 rng = test::seededRng(1);
  std::uniform_real_distribution<double> half(0.02, 0.6), size(0.05, 3.0);
  constexpr int kCases = 20000, kSamples = 60;
  int overlaps = 0, separations = 0, unclear = 0;
  for (int c = 0; c < kCases; ++c) {
    const Vector3d centre = randomIn(rng, Vector3d::Constant(-1), Vector3d::Constant(1));
    const Vector3d h(half(rng), half(rng), half(rng));
    // Corners around a point near the box, so that overlaps and separations are both common.
    const Vector3d reach = h + Vector3d::Constant(0.4);
    const std::vector<Triangle> one = randomTriangles(rng, 1, centre - reach, centre + reach, size(rng));
    const Triangle& t = one[0];
    const Aabb inner{centre - h * (1 - 1e-9), centre + h * (1 - 1e-9)};
    const double max_edge = std::max({(t.b - t.a).norm(), (t.c - t.b).norm(), (t.a - t.c).norm()});
    double min_sq = std::numeric_limits<double>::infinity();
    for (const Vector3d& p : sampleTriangle(t, kSamples)) min_sq = std::min(min_sq, inner.squaredDistance(p));
    const bool sut = triangleBoxOverlap(t, centre, h);
    if (min_sq == 0.0) {
      ++overlaps;
      ASSERT_TRUE(sut) << "case " << c << ": a sample lies inside the box, SAT says apart; centre "
                       << centre.transpose() << " half " << h.transpose();
    } else if (std::sqrt(min_sq) > max_edge / kSamples * (1 + 1e-6) + 1e-9) {
      ++separations;
      ASSERT_FALSE(sut) << "case " << c << ": every point is " << std::sqrt(min_sq) - max_edge / kSamples
                        << " m away at least, SAT says overlap";
    } else {
      ++unclear;
    }
  }
  // Both kinds are well represented and few cases are left undecided by the sampling.
  EXPECT_GT(overlaps, kCases / 10);
  EXPECT_GT(separations, kCases / 10);
  EXPECT_LT(unclear, kCases / 20) << overlaps << " overlaps, " << separations << " separations";
}

TEST(TriangleBoxOverlap, NamedCases) {
  const Vector3d o = Vector3d::Zero(), h = Vector3d::Ones();  // the box [-1, 1]^3
  // Inside the box.
  EXPECT_TRUE(triangleBoxOverlap({{0.1, 0.1, 0.1}, {0.5, 0.2, 0.0}, {0.0, 0.4, -0.3}}, o, h));
  // A big triangle through the box with every corner far outside (the plane cuts it).
  EXPECT_TRUE(triangleBoxOverlap({{-10, -10, 0.5}, {10, -10, 0.5}, {0, 20, 0.5}}, o, h));
  // Touching: a corner on a face, an edge along an edge of the box.
  EXPECT_TRUE(triangleBoxOverlap({{1.0, 0.2, 0.3}, {2.0, 0.2, 0.3}, {2.0, 0.5, 0.3}}, o, h));
  EXPECT_TRUE(triangleBoxOverlap({{1.0, 1.0, -3.0}, {1.0, 1.0, 3.0}, {2.0, 2.0, 0.0}}, o, h));
  // Just beyond a face.
  EXPECT_FALSE(triangleBoxOverlap({{1.0 + 1e-9, 0.2, 0.3}, {2.0, 0.2, 0.3}, {2.0, 0.5, 0.3}}, o, h));
  // The bounding boxes overlap and the plane cuts the box, but the triangle lies beyond x + y = 2.5 where
  // the box ends at x + y = 2: only the axis z x edge separates them.
  EXPECT_FALSE(triangleBoxOverlap({{0.5, 2.0, 0.0}, {2.0, 0.5, 0.0}, {2.5, 2.5, 0.0}}, o, h));
  // Its plane x + y + z = 3.5 misses the box (x + y + z <= 3) although the bounding boxes overlap.
  EXPECT_FALSE(triangleBoxOverlap({{5.5, -1.0, -1.0}, {-1.0, 5.5, -1.0}, {-1.0, -1.0, 5.5}}, o, h));
  // Degenerate triangles: a segment through the box, a point inside, a point outside.
  EXPECT_TRUE(triangleBoxOverlap({{-2, -2, -2}, {2, 2, 2}, {2, 2, 2}}, o, h));
  EXPECT_TRUE(triangleBoxOverlap({{0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}, {0.5, 0.5, 0.5}}, o, h));
  EXPECT_FALSE(triangleBoxOverlap({{1.5, 0.5, 0.5}, {1.5, 0.5, 0.5}, {1.5, 0.5, 0.5}}, o, h));
  // A segment on x + y = 2.4 passing beside the corner (1, 1) with its bounding box over the box.
  EXPECT_FALSE(triangleBoxOverlap({{2.4, 0.0, 0.0}, {0.0, 2.4, 0.0}, {0.0, 2.4, 0.0}}, o, h));
}

// ---------------------------------------------------------------------------------------------------
// axisSegmentHitsTriangle

TEST(AxisSegment, EqualsMollerTrumboreOnRandomCases) {
  std::mt19937_64 rng = test::seededRng(2);
  std::uniform_int_distribution<int> axis(0, 2);
  std::uniform_real_distribution<double> half(0.01, 0.5), u01(0.0, 1.0);
  int hits = 0;
  for (int c = 0; c < 200000; ++c) {
    const Triangle t = randomTriangles(rng, 1, Vector3d::Constant(-1), Vector3d::Constant(1), 1.5)[0];
    // Near a point of the triangle, so that about half the segments meet it.
    const Vector3d on = t.a + 0.5 * (t.b - t.a) * u01(rng) + 0.5 * (t.c - t.a) * u01(rng);
    const Vector3d centre = randomIn(rng, on - Vector3d::Constant(0.4), on + Vector3d::Constant(0.4));
    const int a = axis(rng);
    const double h = half(rng);
    const bool ref = rayTriangle(centre - h * Vector3d::Unit(a), Vector3d::Unit(a), t, 2 * h).has_value();
    const bool sut = axisSegmentHitsTriangle(t, centre, a, h);
    hits += ref;
    ASSERT_EQ(sut, ref) << "case " << c << " axis " << a << " centre " << centre.transpose() << " half " << h;
  }
  EXPECT_GT(hits, 15000);
}

TEST(AxisSegment, SharedEdgeIsMetByOneTriangleAtLeastAndParallelNever) {
  // A square split along its diagonal; lines along z through points of the diagonal.
  const Triangle lower{{0, 0, 0.5}, {1, 0, 0.5}, {1, 1, 0.5}}, upper{{0, 0, 0.5}, {1, 1, 0.5}, {0, 1, 0.5}};
  for (double s = 0.05; s < 1.0; s += 0.1) {
    const Vector3d c(s, s, 0.45);
    EXPECT_TRUE(axisSegmentHitsTriangle(lower, c, 2, 0.1) || axisSegmentHitsTriangle(upper, c, 2, 0.1)) << s;
  }
  // Segment ends: the plane z = 0.5 at exactly half a length away is met, a hair beyond is not.
  EXPECT_TRUE(axisSegmentHitsTriangle(lower, {0.7, 0.2, 0.25}, 2, 0.25));
  EXPECT_FALSE(axisSegmentHitsTriangle(lower, {0.7, 0.2, 0.25 - 1e-9}, 2, 0.25));
  // A triangle containing the axis direction.
  EXPECT_FALSE(axisSegmentHitsTriangle({{0, 0, 0}, {1, 0, 0}, {0, 0, 1}}, {0.2, 0.0, 0.2}, 2, 1.0));
}

// ---------------------------------------------------------------------------------------------------
// touched and segments against all triangles x all cells

TEST(VoxeliseTouched, EqualsBruteForceOnRandomTriangles) {
  std::mt19937_64 rng = test::seededRng(3);
  // 1.23 m is not a whole number of 0.1 m cells: the last cells reach past the box, as in voxelise.
  const Box box{Vector3d(-0.2, 0.1, 0.0), Vector3d(1.03, 1.1, 0.8)};
  for (int trial = 0; trial < 4; ++trial) {
    const std::vector<Triangle> tris =
        randomTriangles(rng, 150, Vector3d(-0.4, -0.1, -0.2), Vector3d(1.3, 1.3, 1.0), 0.05 + 0.2 * trial);
    const Grid sut = voxeliseTouched(tris, box, 0.1);
    const Grid ref = touchedBruteForce(tris, box, 0.1);
    ASSERT_EQ(sut.size(), 13u * 10u * 8u);
    EXPECT_EQ(countDifferences(sut, ref), 0u)
        << "trial " << trial << ", first at " << firstDifference(sut, ref, Cells(box, 0.1));
    EXPECT_GT(occupiedCount(ref), 20u) << "trial " << trial;
  }
}

TEST(VoxeliseTouched, TreeModelsInASceneEqualBruteForce) {
  const MeshScene scene = twoTrees();
  const Box box{Vector3d(0.2, 0.3, 0.0), Vector3d(1.8, 1.7, 0.9)};
  const Grid sut = voxeliseTouched(scene, box, 0.1);
  const Grid ref = touchedBruteForce(worldTrianglesReference(scene), box, 0.1);
  EXPECT_EQ(countDifferences(sut, ref), 0u) << firstDifference(sut, ref, Cells(box, 0.1));
  EXPECT_GT(occupiedCount(ref), 10u);
  // worldTriangles is the same placement.
  EXPECT_EQ(voxeliseTouched(worldTriangles(scene, box), box, 0.1), sut);
}

TEST(VoxeliseTouched, ForestAndItsSceneAgreeAndAnEmptySceneIsEmpty) {
  ForestParams p;
  p.side_m = 6.0;
  p.density_per_m2 = 0.3;
  p.seed = 12;
  const Forest forest = Forest::generate(p).value();
  const Box box{Vector3d::Zero(), Vector3d(6.0, 6.0, 1.0)};
  const Grid sut = voxeliseTouched(forest, box, 0.15);
  EXPECT_EQ(sut, voxeliseTouched(*forest.meshScene(), box, 0.15));
  EXPECT_GT(occupiedCount(sut), 0u);
  const Grid empty = voxeliseTouched(std::vector<Triangle>{}, box, 0.15);
  EXPECT_EQ(occupiedCount(empty), 0u);
  EXPECT_EQ(empty.size(), 40u * 40u * 7u);
}

TEST(VoxeliseSegments, EqualsBruteForceOnRandomTriangles) {
  std::mt19937_64 rng = test::seededRng(4);
  const Box box{Vector3d(0.0, 0.0, 0.0), Vector3d(1.0, 0.9, 0.75)};
  for (int trial = 0; trial < 4; ++trial) {
    const std::vector<Triangle> tris =
        randomTriangles(rng, 120, Vector3d(-0.2, -0.2, -0.2), Vector3d(1.2, 1.1, 1.0), 0.15 + 0.2 * trial);
    const Grid sut = voxeliseSegments(tris, box, 0.1, kNoGround);
    const Grid ref = segmentsBruteForce(tris, box, 0.1);
    EXPECT_EQ(countDifferences(sut, ref), 0u)
        << "trial " << trial << ", first at " << firstDifference(sut, ref, Cells(box, 0.1));
    EXPECT_GT(occupiedCount(ref), 10u);
    // A segment lies in its cell: every cell the rule marks is touched.
    const Grid touched = voxeliseTouched(tris, box, 0.1);
    for (std::size_t i = 0; i < sut.size(); ++i) ASSERT_TRUE(!sut[i] || touched[i]) << "cell " << i;
  }
}

TEST(VoxeliseSegments, TreeModelsInASceneEqualTheScenesRaycast) {
  // The scene's own BVH raycast along each segment is the oracle of the placement and the segment test.
  const MeshScene scene = twoTrees();
  const Box box{Vector3d(-0.5, -0.5, 0.0), Vector3d(2.5, 2.5, 2.0)};
  const double cell = 0.1;
  const Grid sut = voxeliseSegments(scene, box, cell, kNoGround);
  const Cells c(box, cell);
  Grid ref(c.size(), 0);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    for (int a = 0; a < 3 && !ref[i]; ++a) {
      const Vector3d d = Vector3d::Unit(a);
      ref[i] = scene.raycast(c.centre(i) - 0.5 * cell * d, d, cell).has_value();
    }
  }
  EXPECT_EQ(countDifferences(sut, ref), 0u) << firstDifference(sut, ref, c);
  EXPECT_GT(occupiedCount(ref), 100u);
}

// ---------------------------------------------------------------------------------------------------
// Flood fill and the generator rule

TEST(FillEnclosed, EqualsNaiveRelaxationOnRandomGrids) {
  std::mt19937_64 rng = test::seededRng(5);
  std::uniform_int_distribution<int> dim(1, 9);
  std::uniform_real_distribution<double> density(0.0, 0.7), u(0.0, 1.0);
  for (int c = 0; c < 500; ++c) {
    const Vector3i n(dim(rng), dim(rng), dim(rng));
    Grid g(static_cast<std::size_t>(n.prod()));
    const double p = density(rng);
    for (auto& v : g) v = u(rng) < p;
    std::array<Vector3i, 2> seeds;
    for (auto& s : seeds) {
      for (int a = 0; a < 3; ++a) s[a] = std::uniform_int_distribution<int>(0, n[a] - 1)(rng);
    }
    const Grid ref = fillEnclosedNaive(g, n, {seeds[0], seeds[1]});
    Grid sut = g;
    const FloodFillStats stats = fillEnclosed(sut, n, seeds);
    ASSERT_EQ(sut, ref) << "case " << c << " dims " << n.transpose() << " first at "
                        << firstDifference(sut, ref, Cells(Box{Vector3d::Zero(), n.cast<double>()}, 1.0));
    const std::size_t before = occupiedCount(g), after = occupiedCount(sut);
    EXPECT_EQ(stats.enclosed, after - before) << "case " << c;
    EXPECT_EQ(stats.reached, g.size() - after) << "case " << c;
  }
}

TEST(FillEnclosed, EmptyGridIsAllReachedAndFullGridBlocksBothSeeds) {
  const Vector3i n(4, 3, 5);
  Grid empty(60, 0), full(60, 1);
  const std::array<Vector3i, 2> seeds{Vector3i(2, 1, 4), Vector3i(2, 1, 0)};
  const FloodFillStats e = fillEnclosed(empty, n, seeds);
  EXPECT_EQ(occupiedCount(empty), 0u);
  EXPECT_EQ(e.reached, 60u);
  EXPECT_EQ(e.seeds_blocked, 0);
  const FloodFillStats f = fillEnclosed(full, n, seeds);
  EXPECT_EQ(occupiedCount(full), 60u);
  EXPECT_EQ(f.seeds_blocked, 2);
  EXPECT_EQ(f.enclosed, 0u);
}

TEST(GeneratorSeeds, AreTheCellsAtTheBoxCentrePlusHalfACellTopAndBottom) {
  // forest_gen's box: [-5, 5]^2 x [0, 5] at 0.1 m: x = y = 0.05, z = 4.95 and 0.05.
  const Box gen{Vector3d(-5, -5, 0), Vector3d(5, 5, 5)};
  const std::array<Vector3i, 2> sut = generatorSeeds(gen, 0.1);
  EXPECT_EQ(sut[0], Vector3i(50, 50, 49));
  EXPECT_EQ(sut[1], Vector3i(50, 50, 0));
  const Box odd{Vector3d(0, 0, 0), Vector3d(50, 50, 5)};  // 334 x 334 x 34 cells of 0.15 m
  EXPECT_EQ(generatorSeeds(odd, 0.15)[0], seedsNaive(odd, 0.15)[0]);
  EXPECT_EQ(generatorSeeds(odd, 0.15)[1], seedsNaive(odd, 0.15)[1]);
}

// The grid [0, 1]^2 x [0, 1] at 0.1 m (seeds at (5, 5, 9) and (5, 5, 0)) with a closed hollow box
// whose faces lie between cell centres: the 5 x 4 x 5 cells whose centres lie inside it are enclosed.
const Box kUnitBox{Vector3d::Zero(), Vector3d::Ones()};
const Vector3d kHollowLo(0.23, 0.21, 0.14), kHollowHi(0.67, 0.64, 0.58);

TEST(GeneratorRule, FillsAnEnclosedHollowBoxLikeTheNaiveRule) {
  const std::vector<Triangle> tris = boxSurface(kHollowLo, kHollowHi);
  FloodFillStats stats;
  const Grid sut = voxeliseGeneratorRule(tris, kUnitBox, 0.1, kNoGround, &stats);
  const Grid ref = generatorNaive(tris, kUnitBox, 0.1);
  const Cells c(kUnitBox, 0.1);
  EXPECT_EQ(countDifferences(sut, ref), 0u) << firstDifference(sut, ref, c);
  // The centres inside the hollow box: x 0.25 .. 0.65, y 0.25 .. 0.55, z 0.15 .. 0.55; the faces' cells
  // (segments crossing a face) are the shell around them.
  const Grid touched = voxeliseTouched(tris, kUnitBox, 0.1);
  std::size_t interior = 0;
  for (std::size_t i = 0; i < sut.size(); ++i) {
    const Vector3d p = c.centre(i);
    const bool inside = (p.array() > kHollowLo.array()).all() && (p.array() < kHollowHi.array()).all();
    if (!inside) continue;
    ++interior;
    EXPECT_EQ(sut[i], 1) << "interior cell " << c.cell(i).transpose() << " not filled";
  }
  EXPECT_EQ(interior, 5u * 4u * 5u);
  EXPECT_GT(stats.enclosed, 0u);
  EXPECT_EQ(stats.seeds_blocked, 0);
  // Touched marks only the shell: the innermost cell stays free there and the outside stays free in both.
  EXPECT_EQ(touched[c.index(4, 4, 3)], 0);
  EXPECT_EQ(sut[c.index(4, 4, 3)], 1);
  EXPECT_EQ(sut[c.index(9, 9, 9)], 0);
}

TEST(GeneratorRule, ASeedInAnOccupiedCellFillsNothingFromThere) {
  const Cells c(kUnitBox, 0.1);
  std::vector<Triangle> tris = boxSurface(kHollowLo, kHollowHi);
  tris.push_back(triangleThroughCentre(c, 5, 5, 9));  // the top seed's cell
  FloodFillStats stats;
  const Grid sut = voxeliseGeneratorRule(tris, kUnitBox, 0.1, kNoGround, &stats);
  EXPECT_EQ(stats.seeds_blocked, 1);
  EXPECT_EQ(countDifferences(sut, generatorNaive(tris, kUnitBox, 0.1)), 0u);
  EXPECT_EQ(sut[c.index(9, 9, 9)], 0);  // reached from the bottom seed
  // Both seeds blocked: everything becomes occupied (forest_gen's forest6.bt).
  tris.push_back(triangleThroughCentre(c, 5, 5, 0));
  const Grid all = voxeliseGeneratorRule(tris, kUnitBox, 0.1, kNoGround, &stats);
  EXPECT_EQ(stats.seeds_blocked, 2);
  EXPECT_EQ(occupiedCount(all), all.size());
  EXPECT_EQ(all, generatorNaive(tris, kUnitBox, 0.1));
}

TEST(GeneratorRule, AWallAcrossTheBoxEnclosesTheSideWithoutASeed) {
  // A wall at x = 0.33 spanning the whole box (and beyond): the side x < 0.33 holds no seed, so the
  // generator fills it; the wall touches the box's border on four sides.
  // (Its diagonal edge passes no cell centre's x line, so that Moller-Trumbore is not asked for a tie.)
  const std::vector<Triangle> tris = {{{0.33, -1, -1.3}, {0.33, 2, -1.3}, {0.33, 2, 2.2}},
                                      {{0.33, -1, -1.3}, {0.33, 2, 2.2}, {0.33, -1, 2.2}}};
  const Grid sut = voxeliseGeneratorRule(tris, kUnitBox, 0.1, kNoGround);
  const Cells c(kUnitBox, 0.1);
  EXPECT_EQ(countDifferences(sut, generatorNaive(tris, kUnitBox, 0.1)), 0u);
  EXPECT_EQ(occupiedCount(sut), 4u * 100u);  // x cells 0..2 filled, 3 the wall (centre 0.35: its x segment)
  EXPECT_EQ(sut[c.index(4, 0, 0)], 0);
}

TEST(GeneratorRule, RandomScenesWithAHollowBoxEqualTheNaiveRule) {
  std::mt19937_64 rng = test::seededRng(6);
  const Box box{Vector3d(0, 0, 0), Vector3d(1.0, 1.0, 0.8)};
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Triangle> tris = boxSurface(kHollowLo, Vector3d(0.67, 0.64, 0.48));
    const std::vector<Triangle> more =
        randomTriangles(rng, 40 + 40 * trial, Vector3d(-0.1, -0.1, -0.1), Vector3d(1.1, 1.1, 0.9), 0.3);
    tris.insert(tris.end(), more.begin(), more.end());
    for (const bool ground : {false, true}) {
      FloodFillStats stats;
      const Grid sut = voxeliseGeneratorRule(tris, box, 0.1, GeneratorParams{.ground_plane = ground}, &stats);
      const Grid ref = generatorNaive(tris, box, 0.1, ground);
      EXPECT_EQ(countDifferences(sut, ref), 0u) << "trial " << trial << " ground " << ground << ", first at "
                                                << firstDifference(sut, ref, Cells(box, 0.1));
      EXPECT_GT(stats.enclosed, 0u) << "trial " << trial;
    }
  }
}

TEST(GeneratorRule, TheGroundPlaneFillsTheLayerReachingItAndBlocksTheBottomSeed) {
  // A box from z = 0: the bottom layer's vertical segments end on the ground.
  FloodFillStats stats;
  const Grid sut = voxeliseGeneratorRule(std::vector<Triangle>{}, kUnitBox, 0.1, {}, &stats);
  const Cells c(kUnitBox, 0.1);
  EXPECT_EQ(occupiedCount(sut), 100u);
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) ASSERT_EQ(sut[c.index(i, j, 0)], 1) << i << ", " << j;
  EXPECT_EQ(stats.seeds_blocked, 1);
  EXPECT_EQ(stats.enclosed, 0u);
  // A box reaching below the ground: the layer around z = 0 is the floor, the bottom seed fills below it.
  const Box below{Vector3d(0, 0, -0.25), Vector3d(1, 1, 0.75)};
  const Grid floor = voxeliseGeneratorRule(std::vector<Triangle>{}, below, 0.1, {}, &stats);
  const Cells cb(below, 0.1);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(floor[cb.index(3, 4, k)], k == 2 ? 1 : 0) << "layer " << k;
  EXPECT_EQ(stats.seeds_blocked, 0);
  EXPECT_EQ(floor, generatorNaive({}, below, 0.1, true));
  // A box above the ground does not see it.
  const Box above{Vector3d(0, 0, 0.1), Vector3d(1, 1, 1.1)};
  EXPECT_EQ(occupiedCount(voxeliseGeneratorRule(std::vector<Triangle>{}, above, 0.1)), 0u);
}

TEST(GeneratorRule, SceneAndItsWorldTrianglesAgree) {
  const MeshScene scene = twoTrees();
  const Box box{Vector3d(-1, -1, 0), Vector3d(3, 3, 2)};
  EXPECT_EQ(voxeliseGeneratorRule(scene, box, 0.1),
            voxeliseGeneratorRule(worldTriangles(scene, box), box, 0.1));
}

// ---------------------------------------------------------------------------------------------------
// Cone trees

TEST(VoxeliseConeTrees, EveryMarkedCellMeetsTheSolidAndNoSampledHitIsMissed) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = 6.0;
  p.density_per_m2 = 0.2;
  p.seed = 21;
  const Forest forest = Forest::generate(p).value();
  const Box box{Vector3d(0, 0, 0), Vector3d(6, 6, 3.3)};
  const double cell = 0.15, half = 0.5 * cell;
  const Grid sut = voxeliseTouched(forest, box, cell);
  EXPECT_EQ(sut, voxeliseConeTrees(forest.trees(), box, cell));
  const Cells c(box, cell);
  std::size_t marked = 0, sampled = 0, over = 0;
  for (std::size_t i = 0; i < sut.size(); ++i) {
    const Vector3d centre = c.centre(i);
    // The over-estimate: a cell meeting the solid has its centre within half a diagonal of it.
    const bool near = forest.clearanceM(centre) <= std::sqrt(3.0) * half + 1e-9;
    over += near;
    if (sut[i]) {
      ++marked;
      ASSERT_TRUE(near) << "cell " << c.cell(i).transpose();
      // A witness: some tree's solid reaches a point of the cell. Its closest point of the cell's rectangle
      // to the axis at the lowest height the cell shares with the trunk or the crown lies inside it.
      bool witnessed = false;
      for (const Tree& t : forest.trees()) {
        const Eigen::Vector2d q = t.position_m.cwiseMax(centre.head<2>() - Eigen::Vector2d::Constant(half))
                                      .cwiseMin(centre.head<2>() + Eigen::Vector2d::Constant(half));
        for (const double z :
             {std::max(centre.z() - half, 0.0), std::max(centre.z() - half, t.crown_base_m)}) {
          if (z > centre.z() + half) continue;
          const Vector3d w(q.x(), q.y(), z);
          witnessed = witnessed || forest.clearanceM(w) <= 1e-9;
        }
      }
      ASSERT_TRUE(witnessed) << "cell " << c.cell(i).transpose() << " marked without a point in a tree";
    } else {
      // 5 x 5 x 5 points over the closed cell: none inside a tree.
      for (int s = 0; s < 125; ++s) {
        const Vector3d w = centre + Vector3d(s % 5 - 2, (s / 5) % 5 - 2, s / 25 - 2) * (half / 2);
        if (forest.clearanceM(w) < 0.0) {
          ++sampled;
          ADD_FAILURE() << "cell " << c.cell(i).transpose() << " unmarked but holds " << w.transpose();
          break;
        }
      }
    }
  }
  EXPECT_EQ(sampled, 0u);
  EXPECT_GT(marked, 500u);
  // How much the half-diagonal rule over-estimates here (a few tens of per cent at 0.15 m).
  EXPECT_GT(over, marked);
}

// ---------------------------------------------------------------------------------------------------
// Layers and comparisons

TEST(LayerOccupiedShare, EqualsOccupiedAreaShareOnForestGenOctomaps) {
  const Result<OctomapWorld> map = readOctomap(forestGen("octomaps/forest0.bt"));
  ASSERT_TRUE(map.isOk()) << map.status().message();
  const OctomapWorld& w = map.value();
  const Grid g = voxelise(w, w.bounds, w.resolution_m);
  for (const double h : {0.6, 1.0, 1.5, 2.0, 3.0, 0.05, 4.99}) {
    EXPECT_DOUBLE_EQ(layerOccupiedShare(g, w.bounds, w.resolution_m, h), occupiedAreaShare(w, h))
        << h << " m";
  }
}

TEST(LayerOccupiedShare, ReadsOneLayerOrBothBesideABoundary) {
  const Box box{Vector3d(0, 0, 1.0), Vector3d(0.4, 0.2, 1.6)};  // 2 x 1 x 3 cells of 0.2 m from z = 1
  Grid g(6, 0);
  g[0 + 2 * 0] = 1;  // (0, 0, 0): layer [1.0, 1.2]
  g[1 + 2 * 1] = 1;  // (1, 0, 1): layer [1.2, 1.4]
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.1), 0.5);
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.3), 0.5);
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.2), 1.0);  // on the boundary: both layers
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.5), 0.0);
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.0), 0.5);  // the bottom boundary: the layer above only
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 0.5), 0.0);  // below the grid
  // One layer: above or below the boundary; the same as kAround off a boundary.
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.2, LayerRule::kContaining), 0.5);
  EXPECT_EQ(layerOccupiedShare(g, box, 0.2, 1.2 + 1e-3, LayerRule::kContaining),
            layerOccupiedShare(g, box, 0.2, 1.3, LayerRule::kAround));
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.4, LayerRule::kContaining), 0.0);  // layer 2
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.4, LayerRule::kBelow), 0.5);       // layer 1
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.1, LayerRule::kBelow), 0.5);
  EXPECT_DOUBLE_EQ(layerOccupiedShare(g, box, 0.2, 1.0, LayerRule::kBelow), 0.0);  // layer -1: none
  EXPECT_NEAR(layerTopM(Box{Vector3d::Zero(), Vector3d::Ones()}, 0.15, 3.0), 3.15, 1e-12);
  EXPECT_NEAR(layerTopM(Box{Vector3d::Zero(), Vector3d::Ones()}, 0.15, 2.0), 2.1, 1e-12);
}

TEST(CompareGrids, CountsAndIoU) {
  const GridOverlap o = compareGrids({1, 1, 0, 0, 1}, {1, 0, 1, 0, 1});
  EXPECT_EQ(o.a, 3u);
  EXPECT_EQ(o.b, 3u);
  EXPECT_EQ(o.both, 2u);
  EXPECT_EQ(o.either, 4u);
  EXPECT_DOUBLE_EQ(o.iou(), 0.5);
  EXPECT_DOUBLE_EQ(gridIoU({0, 0}, {0, 0}), 1.0);
}

// ---------------------------------------------------------------------------------------------------
// forest_gen's data

// The generator's collision geometry as Gazebo built it, for the tests that explain the IoU below.
// Gazebo's COLLADA loader (gazebo/common/ColladaLoader.cc) makes one submesh per <triangles> and per
// <lines> element (a geometry's triangles first, then its lines; child nodes before a node's own
// geometry), and ODE's trimesh (gazebo/physics/ode/ODEMesh.cc, via Mesh::FillArrays) reads the
// concatenated index buffer of all submeshes as triangles, three indices at a time. forest_gen's models
// are SketchUp exports whose edges are <lines> elements: in the collision mesh their end points become
// triangle corners, and a <lines> element of 2n indices, 2n not a multiple of 3, shifts the grouping of
// every submesh after it. (This reading of Gazebo's loader is our hypothesis; the test below measures how
// well it explains forest0.bt.) Corners in metres, the model's frame (the files are Z up).
struct ColladaStreams {
  std::vector<Triangle> triangles;  // the <triangles> alone, grouped within their elements
  std::vector<Triangle> gazebo;     // every corner of the stream in Gazebo's order, grouped by three
};

std::vector<double> numbers(const tinyxml2::XMLElement* e) {
  std::vector<double> v;
  std::istringstream in(e && e->GetText() ? e->GetText() : "");
  for (double x; in >> x;) v.push_back(x);
  return v;
}

class ColladaReader {
 public:
  bool read(const std::string& path, ColladaStreams* out) {
    if (doc_.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) return false;
    const tinyxml2::XMLElement* root = doc_.RootElement();
    index(root);
    if (const auto* asset = root->FirstChildElement("asset"))
      if (const auto* unit = asset->FirstChildElement("unit")) meter_ = unit->DoubleAttribute("meter", 1.0);
    const auto* scenes = root->FirstChildElement("library_visual_scenes");
    if (!scenes || !scenes->FirstChildElement("visual_scene")) return false;
    for (const auto* n = scenes->FirstChildElement("visual_scene")->FirstChildElement("node"); n;
         n = n->NextSiblingElement("node"))
      node(n, Eigen::Matrix4d::Identity());
    for (std::size_t i = 0; i + 2 < stream_.size(); i += 3)
      out->gazebo.push_back({stream_[i], stream_[i + 1], stream_[i + 2]});
    out->triangles = std::move(triangles_);
    return !out->triangles.empty();
  }

 private:
  void index(const tinyxml2::XMLElement* e) {
    if (const char* id = e->Attribute("id")) ids_[id] = e;
    for (const auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) index(c);
  }
  const tinyxml2::XMLElement* ref(const char* url) const {
    if (!url) return nullptr;
    const auto it = ids_.find(url[0] == '#' ? url + 1 : url);
    return it == ids_.end() ? nullptr : it->second;
  }
  void node(const tinyxml2::XMLElement* n, const Eigen::Matrix4d& parent) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (const auto* matrix = n->FirstChildElement("matrix")) {
      const std::vector<double> f = numbers(matrix);
      for (int i = 0; i < 16 && i < static_cast<int>(f.size()); ++i) m(i / 4, i % 4) = f[i];
    }
    const Eigen::Matrix4d t = parent * m;
    for (const auto* c = n->FirstChildElement("node"); c; c = c->NextSiblingElement("node")) node(c, t);
    for (const auto* c = n->FirstChildElement("instance_node"); c; c = c->NextSiblingElement("instance_node"))
      if (const auto* r = ref(c->Attribute("url"))) node(r, t);
    for (const auto* c = n->FirstChildElement("instance_geometry"); c;
         c = c->NextSiblingElement("instance_geometry")) {
      const auto* g = ref(c->Attribute("url"));
      const auto* mesh = g ? g->FirstChildElement("mesh") : nullptr;
      if (!mesh) continue;
      for (const auto* e = mesh->FirstChildElement("triangles"); e; e = e->NextSiblingElement("triangles"))
        primitive(e, t, true);
      for (const auto* e = mesh->FirstChildElement("lines"); e; e = e->NextSiblingElement("lines"))
        primitive(e, t, false);
    }
  }
  // The corners of one <triangles> or <lines> element, appended to the stream.
  void primitive(const tinyxml2::XMLElement* e, const Eigen::Matrix4d& t, bool triangles) {
    int stride = 0, vertex_offset = 0;
    const tinyxml2::XMLElement* vertices = nullptr;
    for (const auto* in = e->FirstChildElement("input"); in; in = in->NextSiblingElement("input")) {
      stride = std::max(stride, in->IntAttribute("offset") + 1);
      if (std::string(in->Attribute("semantic")) == "VERTEX") {
        vertices = ref(in->Attribute("source"));
        vertex_offset = in->IntAttribute("offset");
      }
    }
    const tinyxml2::XMLElement* source = nullptr;
    for (const auto* in = vertices ? vertices->FirstChildElement("input") : nullptr; in;
         in = in->NextSiblingElement("input"))
      if (std::string(in->Attribute("semantic")) == "POSITION") source = ref(in->Attribute("source"));
    if (!source) return;
    const std::vector<double> xyz = numbers(source->FirstChildElement("float_array"));
    const std::vector<double> p = numbers(e->FirstChildElement("p"));
    std::vector<Vector3d> corners;
    for (std::size_t i = vertex_offset; i < p.size(); i += stride) {
      const auto k = static_cast<std::size_t>(p[i]) * 3;
      if (k + 2 >= xyz.size()) return;
      corners.push_back((t * Eigen::Vector4d(xyz[k], xyz[k + 1], xyz[k + 2], 1.0)).head<3>() * meter_);
    }
    stream_.insert(stream_.end(), corners.begin(), corners.end());
    if (!triangles) return;
    for (std::size_t i = 0; i + 2 < corners.size(); i += 3)
      triangles_.push_back({corners[i], corners[i + 1], corners[i + 2]});
  }

  tinyxml2::XMLDocument doc_;
  std::map<std::string, const tinyxml2::XMLElement*> ids_;
  double meter_ = 1.0;
  std::vector<Vector3d> stream_;
  std::vector<Triangle> triangles_;
};

// Model-frame triangles per model index, placed as the scene's instances are.
std::vector<Triangle> placeModels(const MeshScene& scene, const std::vector<std::vector<Triangle>>& models) {
  std::vector<Triangle> out;
  for (const MeshInstance& in : scene.instances()) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(in.yaw_rad, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d offset(in.position_m.x(), in.position_m.y(), 0.0);
    for (const Triangle& t : models[in.model])
      out.push_back(
          {r * (in.scale * t.a) + offset, r * (in.scale * t.b) + offset, r * (in.scale * t.c) + offset});
  }
  return out;
}

struct ForestGenWorld {
  OctomapWorld map;
  Forest forest;
  Box box;  // the .bt's box moved by +side / 2 into the forest's frame
  Grid bt;  // the .bt voxelised over its own box
};

ForestGenWorld forestGenWorld(int k) {
  const std::string name = "forest" + std::to_string(k);
  Result<OctomapWorld> map = readOctomap(forestGen("octomaps/" + name + ".bt"));
  SCROLLGRID_CHECK(map.isOk(), map.status().message().c_str());
  Result<Forest> world = loadWorld(forestGen("worlds/" + name + ".world"));
  SCROLLGRID_CHECK(world.isOk(), world.status().message().c_str());
  const OctomapWorld& w = map.value();
  Box box = w.bounds;
  const double shift = world.value().sideM() / 2.0;
  box.min_m.head<2>().array() += shift;
  box.max_m.head<2>().array() += shift;
  Grid bt = voxelise(w, w.bounds, w.resolution_m);
  return {std::move(map).value(), std::move(world).value(), box, std::move(bt)};
}

// The .bt's own leaves as a scene of boxes: touched and the generator's segments give back exactly its
// voxelisation, and the generator rule reproduces the octomap: all of its free space is reached from our
// top seed (the bottom one lies in the ground's layer, occupied in every forest_gen octomap), so its
// flood fill started where ours does.
TEST(ForestGen, GeneratorRuleOnTheOctomapsOwnLeavesReproducesIt) {
  const Result<OctomapWorld> map = readOctomap(forestGen("octomaps/forest0.bt"));
  ASSERT_TRUE(map.isOk()) << map.status().message();
  const OctomapWorld& w = map.value();
  const Forest leaves = Forest::fromOctomap(w, Eigen::Vector2d::Zero(), 10.0);
  const Grid bt = voxelise(w, w.bounds, w.resolution_m);
  EXPECT_EQ(countDifferences(voxeliseTouched(leaves, w.bounds, w.resolution_m), bt), 0u);
  EXPECT_EQ(countDifferences(voxeliseSegments(*leaves.meshScene(), w.bounds, w.resolution_m), bt), 0u);
  FloodFillStats stats;
  const Grid sut = voxeliseGeneratorRule(*leaves.meshScene(), w.bounds, w.resolution_m, {}, &stats);
  EXPECT_EQ(countDifferences(sut, bt), 0u) << firstDifference(sut, bt, Cells(w.bounds, w.resolution_m));
  EXPECT_EQ(stats.enclosed, 0u);
  EXPECT_EQ(stats.seeds_blocked, 1);
  EXPECT_EQ(generatorSeeds(w.bounds, w.resolution_m)[1], Vector3i(50, 50, 0));
  const Cells c(w.bounds, w.resolution_m);
  for (int j = 0; j < c.n.y(); ++j)
    for (int i = 0; i < c.n.x(); ++i)
      ASSERT_EQ(bt[c.index(i, j, 0)], 1) << "forest0.bt's ground layer at " << i << ", " << j;
}

// forest6.bt is degenerate; its mesh world by the generator rule is too: the ground blocks the bottom
// seed and a tree's branches the top one (50, 50, 49), so nothing is reached and every cell is occupied.
TEST(ForestGen, Forest6sMeshesBlockBothSeedsLikeItsDegenerateOctomap) {
  const ForestGenWorld w = forestGenWorld(6);
  FloodFillStats stats;
  const Grid sut = voxeliseGeneratorRule(*w.forest.meshScene(), w.box, w.map.resolution_m, {}, &stats);
  EXPECT_EQ(stats.seeds_blocked, 2);
  EXPECT_EQ(occupiedCount(sut), sut.size());
  EXPECT_EQ(sut, w.bt);
}

// A discrepancy we cannot explain: in forest8 a crown triangle of a Tree3 (1.5 m^2, nearly horizontal,
// double-sided) crosses the top seed's vertical segment 7.6 mm above its lower end (z = 4.908 m), so our
// rule is degenerate, and it stays so with Gazebo's collision mesh as ColladaReader rebuilds it; yet
// forest8.bt holds that cell free and is not degenerate. The command (docs/results/geometry) reports
// forest8 apart.
TEST(ForestGen, Forest8sTopSeedIsBlockedInOurMeshesButFreeInItsOctomap) {
  const ForestGenWorld w = forestGenWorld(8);
  FloodFillStats stats;
  voxeliseGeneratorRule(*w.forest.meshScene(), w.box, w.map.resolution_m, {}, &stats);
  EXPECT_EQ(stats.seeds_blocked, 2);
  const Vector3i top = generatorSeeds(w.box, w.map.resolution_m)[0];
  EXPECT_EQ(top, Vector3i(50, 50, 49));
  EXPECT_EQ(w.bt[Cells(w.map.bounds, w.map.resolution_m).index(top.x(), top.y(), top.z())], 0);
  EXPECT_LT(occupiedCount(w.bt), w.bt.size() / 4);
}

// forest0's mesh world voxelised by the generator rule over forest0.bt's box against forest0.bt. The
// target was IoU >= 0.8; measured 0.773 (84 524 cells ours, 89 640 in the .bt, 75 957 in both). The
// trunks agree cell for cell (the layers below 1 m to 97-100 %); the difference is in the branches, at
// one cell from a surface: cells the .bt holds but no triangle of ours touches, mostly pockets between
// branches that the .bt encloses and ours leaves open. The next test shows the cause: Gazebo's
// collision mesh was not the models' triangles.
TEST(ForestGen, GeneratorRuleOnForest0sMeshesMatchesForest0bt) {
  const ForestGenWorld w = forestGenWorld(0);
  ASSERT_DOUBLE_EQ(w.box.min_m.x(), 0.0);  // [-5, 5] moved by side / 2 = 5 m
  const Grid sut = voxeliseGeneratorRule(*w.forest.meshScene(), w.box, w.map.resolution_m);
  const GridOverlap o = compareGrids(sut, w.bt);
  std::printf("forest0: generator rule %zu cells, .bt %zu, both %zu, IoU %.4f\n", o.a, o.b, o.both, o.iou());
  EXPECT_GE(o.iou(), 0.76) << o.a << " ours, " << o.b << " in the .bt, " << o.both << " in both";
  EXPECT_NEAR(static_cast<double>(o.a) / static_cast<double>(o.b), 0.94, 0.03);
}

// The same with the collision mesh Gazebo made of the models (ColladaReader above): IoU 0.885 (89 438
// cells against 89 640), while the reader's own <triangles> give exactly our models' voxelisation. The
// models' <lines> read as triangle corners account for most of what separated us from the octomap.
TEST(ForestGen, GazebosCollisionMeshOfTheLinesAndTrianglesExplainsTheRest) {
  const ForestGenWorld w = forestGenWorld(0);
  const MeshScene& scene = *w.forest.meshScene();
  std::vector<std::vector<Triangle>> triangles(kNumTreeModels), gazebo(kNumTreeModels);
  for (int m = 0; m < kNumTreeModels; ++m) {
    ColladaStreams streams;
    ColladaReader reader;
    ASSERT_TRUE(reader.read(forestGen("models_low_res/Tree" + std::to_string(m + 1) + ".dae"), &streams))
        << m;
    EXPECT_EQ(streams.triangles.size(), scene.models().model(m).mesh.triangles().size()) << "Tree" << m + 1;
    EXPECT_GT(streams.gazebo.size(), streams.triangles.size()) << "Tree" << m + 1;
    triangles[m] = std::move(streams.triangles);
    gazebo[m] = std::move(streams.gazebo);
  }
  const double res = w.map.resolution_m;
  const Grid ours = voxeliseGeneratorRule(scene, w.box, res);
  EXPECT_EQ(countDifferences(voxeliseGeneratorRule(placeModels(scene, triangles), w.box, res), ours), 0u);
  const GridOverlap o = compareGrids(voxeliseGeneratorRule(placeModels(scene, gazebo), w.box, res), w.bt);
  std::printf("forest0, Gazebo's collision mesh: %zu cells, .bt %zu, both %zu, IoU %.4f\n", o.a, o.b, o.both,
              o.iou());
  EXPECT_GE(o.iou(), 0.87);
}

}  // namespace
}  // namespace scrollgrid::sim
