#include "scrollgrid/occupancy/raycast.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/random.h"
#include "support/raycast_reference.h"

namespace scrollgrid::occupancy {
namespace {

using grid::Geometry;
using grid::GridConfig;
using grid::Index3;
using grid::Point3;
using test::LevelCell;

constexpr RayCaster kAllCasters[] = {RayCaster::kFinestBresenham, RayCaster::kMultiresBresenham,
                                     RayCaster::kMultiresVoxelTraversal};
constexpr int kRandomRays = 4000;
// Cells touched within this distance (in finest cells) of a boundary may differ from the brute force.
constexpr double kBoundaryTolCells = 1e-9;

struct CastResult {
  std::vector<LevelCell> visited;
  bool end_inside = false;
  LevelCell end{-7, Index3(0, 0, 0)};
};

CastResult cast(const Geometry& geometry, RayCaster caster, const Point3& origin_m, const Point3& end_m) {
  CastResult r;
  int end_level = -7;
  Index3 end_cell(0, 0, 0);
  r.end_inside = castRay(
      geometry, caster, origin_m, end_m,
      [&](int level, const Index3& cell) {
        r.visited.push_back({level, cell});
      },
      &end_level, &end_cell);
  r.end = {end_level, end_cell};
  return r;
}

Geometry makeGeometry(const Index3& dims_cells, int num_levels, double finest_cell_m, const Index3& centre) {
  GridConfig config;
  config.dims_cells = dims_cells;
  config.num_levels = num_levels;
  config.finest_cell_m = finest_cell_m;
  Result<Geometry> created = Geometry::create(config);
  SCROLLGRID_CHECK(created.isOk(), created.status().message().c_str());
  Geometry geometry = std::move(created).value();
  geometry.setCentre(centre);
  return geometry;
}

LevelCell ownerOfPoint(const Geometry& geometry, const Point3& p_m) {
  const Index3 f = grid::fineCellOf(p_m, geometry.finestCellInv());
  const int l = geometry.ownerLevel(f);
  return {l, l >= 0 ? grid::parentOf(f, l) : f};
}

enum class EndKind {
  kInside,       // uniform in the outer window
  kAnywhere,     // uniform in a box 1.6 times the outer window: inside or clipped
  kAxisAligned,  // along one axis
  kPlanar,       // in an axis-aligned plane through the origin
  kDiagonal,     // along (+-1, +-1, +-1)
  kLattice,      // on a corner or centre of the finest lattice: ties for Bresenham and the traversal
  kZeroLength,   // end == origin
  kSameCell,     // end in the origin's finest cell
  kFar,  // 10^3 .. 10^7 m away (farther ends overflow grid::fineCellOf in the checks; see FarEnds below)
};
constexpr EndKind kAllEndKinds[] = {EndKind::kInside,     EndKind::kAnywhere, EndKind::kAxisAligned,
                                    EndKind::kPlanar,     EndKind::kDiagonal, EndKind::kLattice,
                                    EndKind::kZeroLength, EndKind::kSameCell, EndKind::kFar};

// One random grid and ray: dims 4..32, L = 1..4, centres anywhere (negative too), some cell sizes exact
// in binary so lattice points are exact.
struct Scenario {
  Geometry geometry;
  Point3 origin_m;
  Point3 end_m;
  int index = 0;

  std::string describe() const {
    std::ostringstream os;
    os << std::setprecision(17) << "scenario " << index << ": dims (" << geometry.dims().transpose() << ") L "
       << geometry.numLevels() << " cell " << geometry.finestCellM() << " m, centre ("
       << geometry.centreCell().transpose() << "), origin_m (" << origin_m.transpose() << "), end_m ("
       << end_m.transpose() << ")";
    return os.str();
  }
};

class ScenarioGenerator {
 public:
  explicit ScenarioGenerator(std::uint64_t salt) : rng_(test::seededRng(salt)) {}

  Scenario next() {
    static const Index3 kDims[] = {{16, 16, 8}, {8, 8, 8}, {4, 4, 4}, {8, 16, 4}, {32, 32, 16}, {4, 8, 16}};
    static const double kCellsM[] = {0.15, 0.1, 1.0, 0.25, 0.3};
    const Index3& dims = kDims[pick(std::size(kDims))];
    const int levels = 1 + static_cast<int>(pick(4));
    const double cell_m = kCellsM[pick(std::size(kCellsM))];
    const int spread = pick(5) == 0 ? 200000 : 400;
    const Index3 centre(uniformInt(-spread, spread), uniformInt(-spread, spread),
                        uniformInt(-spread, spread));
    Scenario s{makeGeometry(dims, levels, cell_m, centre), Point3::Zero(), Point3::Zero(), count_++};
    s.origin_m = randomOrigin(s.geometry);
    s.end_m = randomEnd(s.geometry, s.origin_m, kAllEndKinds[pick(std::size(kAllEndKinds))]);
    return s;
  }

 private:
  std::size_t pick(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng_); }
  int uniformInt(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  // Uniform in the fine window of a level, in finest-cell units, sometimes snapped to the lattice.
  Eigen::Vector3d randomInWindowCells(const Geometry& g, int level, double grow) {
    const Eigen::Vector3d lo = g.fineLo(level).cast<double>();
    const Eigen::Vector3d hi = g.fineHi(level).cast<double>();
    const Eigen::Vector3d mid = 0.5 * (lo + hi);
    const Eigen::Vector3d half = 0.5 * grow * (hi - lo);
    Eigen::Vector3d q;
    for (int a = 0; a < 3; ++a) q[a] = uniform(mid[a] - half[a], mid[a] + half[a]);
    const std::size_t snap = pick(5);
    if (snap == 0) q = q.array().floor();                   // lattice corner
    if (snap == 1) q = (q.array().floor() + 0.5).matrix();  // cell centre
    return q;
  }

  Point3 randomOrigin(const Geometry& g) {
    for (;;) {
      const Point3 p = randomInWindowCells(g, 0, 1.0) * g.finestCellM();
      if (g.ownerLevelOf(p) == 0) return p;  // rounding at the window's high faces can push it out
    }
  }

  Point3 randomDirection() {
    Point3 d;
    do {
      d = Point3(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
    } while (d.norm() < 1e-3 || d.norm() > 1.0);
    return d.normalized();
  }

  Point3 randomEnd(const Geometry& g, const Point3& origin_m, EndKind kind) {
    const double extent_m =
        (g.fineHi(g.coarsestLevel()) - g.fineLo(g.coarsestLevel())).cast<double>().maxCoeff() *
        g.finestCellM();
    const double r0 = g.finestCellM();
    switch (kind) {
      case EndKind::kInside:
        return randomInWindowCells(g, g.coarsestLevel(), 1.0) * r0;
      case EndKind::kAnywhere:
        return randomInWindowCells(g, g.coarsestLevel(), 1.6) * r0;
      case EndKind::kAxisAligned: {
        Point3 e = origin_m;
        e[static_cast<int>(pick(3))] += (pick(2) ? 1.0 : -1.0) * uniform(0.0, 1.2 * extent_m);
        return e;
      }
      case EndKind::kPlanar: {
        Point3 e = origin_m + randomDirection() * uniform(0.0, 1.2 * extent_m);
        const int a = static_cast<int>(pick(3));
        e[a] = origin_m[a];
        return e;
      }
      case EndKind::kDiagonal: {
        const Point3 d(pick(2) ? 1.0 : -1.0, pick(2) ? 1.0 : -1.0, pick(2) ? 1.0 : -1.0);
        return origin_m + d * uniform(0.0, 0.8 * extent_m);
      }
      case EndKind::kLattice: {
        Eigen::Vector3d q = randomInWindowCells(g, g.coarsestLevel(), 1.3).array().floor();
        if (pick(2)) q.array() += 0.5;
        return q * r0;
      }
      case EndKind::kZeroLength:
        return origin_m;
      case EndKind::kSameCell: {
        const Eigen::Vector3d f = grid::fineCellOf(origin_m, g.finestCellInv()).cast<double>();
        const Eigen::Vector3d q(f.x() + uniform(0.05, 0.95), f.y() + uniform(0.05, 0.95),
                                f.z() + uniform(0.05, 0.95));
        return q * r0;
      }
      case EndKind::kFar:
        return origin_m + randomDirection() * std::pow(10.0, uniform(3.0, 7.0));
    }
    return origin_m;
  }

  std::mt19937_64 rng_;
  int count_ = 0;
};

bool isOnOuterBoundary(const Geometry& g, const LevelCell& c) {
  if (c.level != g.coarsestLevel()) return false;
  const Index3& o = g.offset(c.level);
  for (int a = 0; a < 3; ++a) {
    if (c.cell[a] == o[a] || c.cell[a] == o[a] + g.dims()[a] - 1) return true;
  }
  return false;
}

// --- names ---------------------------------------------------------------------------------------

TEST(RaycastNames, ToStringAndParseRoundTrip) {
  for (RayCaster caster : kAllCasters) {
    const Result<RayCaster> parsed = parseRayCaster(toString(caster));
    ASSERT_TRUE(parsed.isOk()) << toString(caster);
    EXPECT_EQ(parsed.value(), caster);
  }
  EXPECT_EQ(toString(RayCaster::kFinestBresenham), "finest_bresenham");
  EXPECT_EQ(toString(RayCaster::kMultiresBresenham), "multires_bresenham");
  EXPECT_EQ(toString(RayCaster::kMultiresVoxelTraversal), "multires_voxel_traversal");
}

TEST(RaycastNames, ParseFailsOnUnknownNameAndListsValidOnes) {
  const Result<RayCaster> parsed = parseRayCaster("dda");
  ASSERT_FALSE(parsed.isOk());
  const std::string& why = parsed.status().message();
  EXPECT_NE(why.find("'dda'"), std::string::npos) << why;
  for (RayCaster caster : kAllCasters) EXPECT_NE(why.find(toString(caster)), std::string::npos) << why;
  EXPECT_FALSE(parseRayCaster("").isOk());
  EXPECT_FALSE(parseRayCaster("Finest_Bresenham").isOk());
}

// --- the reference itself ------------------------------------------------------------------------

TEST(RaycastReference, BresenhamLineRoundsHalvesTowardTheEnd) {
  using V = std::vector<Index3>;
  EXPECT_EQ(test::referenceBresenhamLine({0, 0, 0}, {2, 1, 0}), (V{{0, 0, 0}, {1, 1, 0}, {2, 1, 0}}));
  EXPECT_EQ(test::referenceBresenhamLine({2, 1, 0}, {0, 0, 0}), (V{{2, 1, 0}, {1, 0, 0}, {0, 0, 0}}));
  EXPECT_EQ(test::referenceBresenhamLine({0, 0, 0}, {-2, 0, -1}), (V{{0, 0, 0}, {-1, 0, -1}, {-2, 0, -1}}));
  EXPECT_EQ(test::referenceBresenhamLine({0, 0, 0}, {3, 1, 0}),
            (V{{0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {3, 1, 0}}));
  EXPECT_EQ(test::referenceBresenhamLine({5, -3, 7}, {5, -3, 7}), (V{{5, -3, 7}}));
  EXPECT_EQ(test::referenceBresenhamLine({0, 0, 0}, {0, 0, -3}),
            (V{{0, 0, 0}, {0, 0, -1}, {0, 0, -2}, {0, 0, -3}}));
}

// --- event times of the finest Bresenham at coarse levels ----------------------------------------

// Offset of a minor axis after i steps by the tie rule: floor((2 i d + n) / (2 n)).
std::int64_t minorOffset(std::int64_t i, std::int64_t d, std::int64_t n) { return (2 * i * d + n) / (2 * n); }

TEST(RaycastEvents, MinorAxisEventsMatchTheRoundingRule) {
  std::mt19937_64 rng = test::seededRng(15);
  auto uniform = [&](std::int64_t lo, std::int64_t hi) {
    return std::uniform_int_distribution<std::int64_t>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = static_cast<int>(uniform(1, trial % 2 ? 1 << 20 : 300));  // long rays need 64-bit times
    const int d = static_cast<int>(uniform(1, n));
    int level = static_cast<int>(uniform(0, 7));
    const int q0 = static_cast<int>(uniform(-100000, 100000));
    const std::int64_t i0 = uniform(0, n);
    const int q = q0 + static_cast<int>(minorOffset(i0, d, n));
    detail::MinorAxisEvents sut;
    sut.init(q, q0, d, n, level);
    std::int64_t boundary = ((static_cast<std::int64_t>(q) >> level) + 1) << level;
    for (int k = 0; k < 6; ++k) {
      // The first step at which the axis reaches `boundary`.
      const std::int64_t offset = boundary - q0;
      ASSERT_GE(minorOffset(sut.next, d, n), offset)
          << "n " << n << " d " << d << " level " << level << " k " << k;
      ASSERT_LT(minorOffset(sut.next - 1, d, n), offset)
          << "n " << n << " d " << d << " level " << level << " k " << k;
      if (k == 2 && level < 7) {
        // A coarser cell: the next boundary is this one when it is a multiple of the new size, else the next.
        if (((boundary >> level) & 1) != 0) {
          sut.advanceIf(true);
          boundary += std::int64_t{1} << level;
        }
        sut.doubleCellSize();
        ++level;
        continue;
      }
      sut.advanceIf(false);  // a no-op
      sut.advanceIf(true);
      boundary += std::int64_t{1} << level;
    }
    const int offset = static_cast<int>(uniform(1, d));
    const int t = detail::MinorAxisEvents::stepReaching(offset, d, n);
    ASSERT_GE(minorOffset(t, d, n), offset) << "n " << n << " d " << d;
    ASSERT_LT(minorOffset(t - 1, d, n), offset) << "n " << n << " d " << d;
  }
  EXPECT_EQ(detail::MinorAxisEvents::stepReaching(5, 0, 100), detail::MinorAxisEvents::kNever);
}

// --- A.1 finest-resolution Bresenham --------------------------------------------------------------

TEST(RaycastFinestBresenham, HandComputedRayOnUniformGrid) {
  const Geometry sut = makeGeometry({8, 8, 8}, 1, 1.0, {0, 0, 0});
  const CastResult r = cast(sut, RayCaster::kFinestBresenham, {0.5, 0.5, 0.5}, {3.5, 1.5, 0.5});
  EXPECT_EQ(r.visited, (std::vector<LevelCell>{{0, {0, 0, 0}}, {0, {1, 0, 0}}, {0, {2, 1, 0}}}))
      << test::toString(r.visited);
  EXPECT_TRUE(r.end_inside);
  EXPECT_EQ(r.end, (LevelCell{0, {3, 1, 0}}));
}

TEST(RaycastFinestBresenham, HandComputedRayCrossingIntoCoarserLevel) {
  // Level 0 holds fine x in [-2, 2), level 1 fine x in [-4, 4): fine cells 2 and 3 share coarse cell 1.
  const Geometry sut = makeGeometry({4, 4, 4}, 2, 1.0, {0, 0, 0});
  const CastResult r = cast(sut, RayCaster::kFinestBresenham, {0.5, 0.5, 0.5}, {3.5, 0.5, 0.5});
  EXPECT_EQ(r.visited, (std::vector<LevelCell>{{0, {0, 0, 0}}, {0, {1, 0, 0}}, {1, {1, 0, 0}}}))
      << test::toString(r.visited);
  EXPECT_TRUE(r.end_inside);
  EXPECT_EQ(r.end, (LevelCell{1, {1, 0, 0}}));
  // Clipped at x = 4: every fine cell to the boundary, the coarse cells once each.
  const CastResult clipped = cast(sut, RayCaster::kFinestBresenham, {0.5, 0.5, 0.5}, {40.5, 0.5, 0.5});
  EXPECT_EQ(clipped.visited, (std::vector<LevelCell>{{0, {0, 0, 0}}, {0, {1, 0, 0}}, {1, {1, 0, 0}}}))
      << test::toString(clipped.visited);
  EXPECT_FALSE(clipped.end_inside);
}

TEST(RaycastFineRay, EndpointsAreTheFinestCellsAndClippedEndTouchesTheExitPoint) {
  ScenarioGenerator gen(1);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const detail::FineRay ray = detail::fineRayOf(s.geometry, s.origin_m, s.end_m);
    const Index3 origin(ray.origin[0], ray.origin[1], ray.origin[2]);
    const Index3 end(ray.end[0], ray.end[1], ray.end[2]);
    ASSERT_EQ(origin, grid::fineCellOf(s.origin_m, s.geometry.finestCellInv())) << s.describe();
    ASSERT_EQ(ray.end_inside, s.geometry.ownerLevelOf(s.end_m) >= 0) << s.describe();
    ASSERT_GE(s.geometry.ownerLevel(end), 0) << s.describe() << " clipped end (" << end.transpose() << ")";
    if (ray.end_inside) {
      ASSERT_EQ(end, grid::fineCellOf(s.end_m, s.geometry.finestCellInv())) << s.describe();
      continue;
    }
    const Eigen::Vector3d exit = test::referenceOuterExitCells(s.geometry, s.origin_m, s.end_m);
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(exit[a], end[a] - 1e-6) << s.describe() << " axis " << a << " exit " << exit.transpose();
      ASSERT_LE(exit[a], end[a] + 1 + 1e-6) << s.describe() << " axis " << a << " exit " << exit.transpose();
    }
  }
}

TEST(RaycastFinestBresenham, MatchesBruteForceOwnerSequence) {
  ScenarioGenerator gen(2);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const detail::FineRay ray = detail::fineRayOf(s.geometry, s.origin_m, s.end_m);
    std::vector<Index3> line = test::referenceBresenhamLine(
        Index3(ray.origin[0], ray.origin[1], ray.origin[2]), Index3(ray.end[0], ray.end[1], ray.end[2]));
    if (ray.end_inside) line.pop_back();  // the end cell is the caller's hit
    const std::vector<LevelCell> expected = test::collapsedOwnerCells(s.geometry, line);

    const CastResult r = cast(s.geometry, RayCaster::kFinestBresenham, s.origin_m, s.end_m);
    ASSERT_EQ(r.visited, expected) << s.describe() << "\n got      " << test::toString(r.visited)
                                   << "\n expected " << test::toString(expected);
    ASSERT_EQ(r.end_inside, ray.end_inside) << s.describe();
    if (r.end_inside) {
      ASSERT_EQ(r.end, ownerOfPoint(s.geometry, s.end_m)) << s.describe();
    }
  }
}

TEST(RaycastFinestBresenham, MatchesBruteForceOnLargeGrid) {
  // Outer window 65536 x 32768 x 512 finest cells: event times need 64-bit arithmetic on long rays.
  const Geometry sut = makeGeometry({1024, 512, 8}, 7, 0.1, {-12345, 678, -9});
  std::mt19937_64 rng = test::seededRng(12);
  const Eigen::Vector3d lo0 = sut.fineLo(0).cast<double>();
  const Eigen::Vector3d hi0 = sut.fineHi(0).cast<double>();
  const Eigen::Vector3d lo = sut.fineLo(sut.coarsestLevel()).cast<double>();
  const Eigen::Vector3d hi = sut.fineHi(sut.coarsestLevel()).cast<double>();
  for (int i = 0; i < 60; ++i) {
    Eigen::Vector3d qo;
    Eigen::Vector3d qe;
    for (int a = 0; a < 3; ++a) {
      qo[a] = std::uniform_real_distribution<double>(lo0[a] + 0.01, hi0[a] - 0.01)(rng);
      const double span = hi[a] - lo[a];
      qe[a] = std::uniform_real_distribution<double>(lo[a] - 0.1 * span, hi[a] + 0.1 * span)(rng);
    }
    const Point3 origin_m = qo * sut.finestCellM();
    const Point3 end_m = qe * sut.finestCellM();
    if (sut.ownerLevelOf(origin_m) != 0) continue;
    const detail::FineRay ray = detail::fineRayOf(sut, origin_m, end_m);
    std::vector<Index3> line = test::referenceBresenhamLine(
        Index3(ray.origin[0], ray.origin[1], ray.origin[2]), Index3(ray.end[0], ray.end[1], ray.end[2]));
    if (ray.end_inside) line.pop_back();
    const std::vector<LevelCell> expected = test::collapsedOwnerCells(sut, line);
    const CastResult r = cast(sut, RayCaster::kFinestBresenham, origin_m, end_m);
    ASSERT_EQ(r.visited, expected) << "ray " << i << " from (" << qo.transpose() << ") to (" << qe.transpose()
                                   << ") cells";
    ASSERT_EQ(r.end_inside, ray.end_inside) << "ray " << i;
  }
}

TEST(RaycastFinestBresenham, DependsOnlyOnTheEndpointCells) {
  // The occupancy grid skips a ray whose end cell repeats its neighbour pixel's: that is exact only if the
  // visits are a function of the two finest cells.
  ScenarioGenerator gen(13);
  std::mt19937_64 rng = test::seededRng(14);
  std::uniform_real_distribution<double> in_cell(0.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 1000; ++i) {
    const Scenario s = gen.next();
    const double r0 = s.geometry.finestCellM();
    const Index3 fo = grid::fineCellOf(s.origin_m, s.geometry.finestCellInv());
    const Index3 fe = grid::fineCellOf(s.end_m, s.geometry.finestCellInv());
    const Point3 origin2_m =
        (fo.cast<double>() + Eigen::Vector3d(in_cell(rng), in_cell(rng), in_cell(rng))) * r0;
    const Point3 end2_m =
        (fe.cast<double>() + Eigen::Vector3d(in_cell(rng), in_cell(rng), in_cell(rng))) * r0;
    if (grid::fineCellOf(origin2_m, s.geometry.finestCellInv()) != fo ||
        grid::fineCellOf(end2_m, s.geometry.finestCellInv()) != fe || s.geometry.ownerLevelOf(s.end_m) < 0) {
      continue;  // rounded across a face, or a clipped ray (its exit point depends on the exact segment)
    }
    for (RayCaster caster : {RayCaster::kFinestBresenham, RayCaster::kMultiresBresenham}) {
      const CastResult a = cast(s.geometry, caster, s.origin_m, s.end_m);
      const CastResult b = cast(s.geometry, caster, origin2_m, end2_m);
      ASSERT_EQ(a.visited, b.visited) << s.describe() << " " << toString(caster);
      ASSERT_EQ(a.end, b.end) << s.describe() << " " << toString(caster);
    }
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

// --- A.3 multiresolution voxel traversal ----------------------------------------------------------

TEST(RaycastVoxelTraversal, VisitsExactlyTheOwnerCellsTheSegmentTouches) {
  ScenarioGenerator gen(3);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, RayCaster::kMultiresVoxelTraversal, s.origin_m, s.end_m);
    test::TouchedOwners ref =
        test::referenceTouchedOwners(s.geometry, s.origin_m, s.end_m, kBoundaryTolCells);
    const std::set<LevelCell> visited(r.visited.begin(), r.visited.end());
    ASSERT_EQ(visited.size(), r.visited.size())
        << s.describe() << " visits a cell twice " << test::toString(r.visited);
    if (r.end_inside) {
      ASSERT_EQ(visited.count(r.end), 0u) << s.describe() << " visits the end cell " << r.end;
      ref.must.erase(r.end);
    }
    for (const LevelCell& c : ref.must) {
      ASSERT_EQ(visited.count(c), 1u)
          << s.describe() << "\n misses " << c << "; got " << test::toString(r.visited);
    }
    for (const LevelCell& c : r.visited) {
      ASSERT_EQ(ref.may.count(c), 1u)
          << s.describe() << "\n visits untouched " << c << "; got " << test::toString(r.visited);
    }
    for (std::size_t k = 1; k < r.visited.size(); ++k) {
      ASSERT_TRUE(test::cellsTouch(r.visited[k - 1], r.visited[k]))
          << s.describe() << " jump at " << k << ": " << test::toString(r.visited);
    }
  }
}

TEST(RaycastVoxelTraversal, AxisAlignedRayAlongACellFaceVisitsTheUpperCells) {
  // A ray lying in the plane y = 1 belongs to the cells with y = 1 (cells are half-open).
  const Geometry sut = makeGeometry({8, 8, 8}, 1, 1.0, {0, 0, 0});
  const CastResult r = cast(sut, RayCaster::kMultiresVoxelTraversal, {0.5, 1.0, 0.5}, {2.5, 1.0, 0.5});
  EXPECT_EQ(r.visited, (std::vector<LevelCell>{{0, {0, 1, 0}}, {0, {1, 1, 0}}})) << test::toString(r.visited);
  EXPECT_EQ(r.end, (LevelCell{0, {2, 1, 0}}));
}

// --- A.2 multiresolution Bresenham ----------------------------------------------------------------

TEST(RaycastMultiresBresenham, VisitsActiveAdjacentCellsMonotoneInLevel) {
  ScenarioGenerator gen(4);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, RayCaster::kMultiresBresenham, s.origin_m, s.end_m);
    const std::set<LevelCell> visited(r.visited.begin(), r.visited.end());
    ASSERT_EQ(visited.size(), r.visited.size())
        << s.describe() << " visits a cell twice " << test::toString(r.visited);
    for (std::size_t k = 0; k < r.visited.size(); ++k) {
      const LevelCell& c = r.visited[k];
      ASSERT_TRUE(s.geometry.isActive(c.level, c.cell)) << s.describe() << " inactive " << c;
      if (k == 0) continue;
      const LevelCell& prev = r.visited[k - 1];
      ASSERT_TRUE(c.level == prev.level || c.level == prev.level + 1)
          << s.describe() << " level jump at " << k << ": " << test::toString(r.visited);
      ASSERT_TRUE(test::cellsTouch(prev, c))
          << s.describe() << " not adjacent at " << k << ": " << test::toString(r.visited);
    }
    if (r.end_inside && !r.visited.empty()) {
      ASSERT_EQ(visited.count(r.end), 0u) << s.describe() << " visits the end cell " << r.end;
      ASSERT_TRUE(test::cellsTouch(r.visited.back(), r.end))
          << s.describe() << " last " << r.visited.back() << " end " << r.end;
    }
  }
}

TEST(RaycastMultiresBresenham, HandComputedRayRestartsOnTheCoarserLattice) {
  // Level 0: fine x in [-2, 2); level 1: fine x in [-4, 4). From fine 0 the walk leaves level 0 at fine 2
  // and continues at its parent, level-1 cell 1, which is the end cell (fine 3).
  const Geometry sut = makeGeometry({4, 4, 4}, 2, 1.0, {0, 0, 0});
  const CastResult r = cast(sut, RayCaster::kMultiresBresenham, {0.5, 0.5, 0.5}, {3.5, 0.5, 0.5});
  EXPECT_EQ(r.visited, (std::vector<LevelCell>{{0, {0, 0, 0}}, {0, {1, 0, 0}}})) << test::toString(r.visited);
  EXPECT_TRUE(r.end_inside);
  EXPECT_EQ(r.end, (LevelCell{1, {1, 0, 0}}));
}

// --- properties of all three casters ---------------------------------------------------------------

class RaycastAllCasters : public ::testing::TestWithParam<RayCaster> {};

TEST_P(RaycastAllCasters, VisitsOnlyActiveCellsWithLevelsNeverDecreasing) {
  ScenarioGenerator gen(5);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, GetParam(), s.origin_m, s.end_m);
    for (std::size_t k = 0; k < r.visited.size(); ++k) {
      const LevelCell& c = r.visited[k];
      ASSERT_TRUE(c.level >= 0 && c.level < s.geometry.numLevels()) << s.describe() << " level of " << c;
      ASSERT_TRUE(s.geometry.isActive(c.level, c.cell)) << s.describe() << " inactive " << c;
      if (k > 0) {
        ASSERT_GE(c.level, r.visited[k - 1].level) << s.describe() << test::toString(r.visited);
      }
    }
  }
}

TEST_P(RaycastAllCasters, EndInsideReportsTheOwnerOfTheEndPoint) {
  ScenarioGenerator gen(6);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, GetParam(), s.origin_m, s.end_m);
    const LevelCell owner = ownerOfPoint(s.geometry, s.end_m);
    ASSERT_EQ(r.end_inside, owner.level >= 0) << s.describe();
    if (r.end_inside) {
      ASSERT_EQ(r.end, owner) << s.describe();
    }
  }
}

TEST_P(RaycastAllCasters, OriginCellIsVisitedFirst) {
  ScenarioGenerator gen(7);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, GetParam(), s.origin_m, s.end_m);
    const LevelCell origin = ownerOfPoint(s.geometry, s.origin_m);
    ASSERT_EQ(origin.level, 0) << s.describe();
    if (r.end_inside && r.end == origin) {
      ASSERT_TRUE(r.visited.empty()) << s.describe() << test::toString(r.visited);
      continue;
    }
    ASSERT_FALSE(r.visited.empty()) << s.describe();
    ASSERT_EQ(r.visited.front(), origin) << s.describe() << test::toString(r.visited);
  }
}

TEST_P(RaycastAllCasters, ClippedRaysStayInsideAndReachTheOuterBoundary) {
  ScenarioGenerator gen(8);
  int clipped = 0;
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, GetParam(), s.origin_m, s.end_m);
    if (r.end_inside) continue;
    ++clipped;
    ASSERT_FALSE(r.visited.empty()) << s.describe();
    for (const LevelCell& c : r.visited) {
      ASSERT_TRUE(s.geometry.isInside(c.level, c.cell)) << s.describe() << " outside " << c;
    }
    const LevelCell& last = r.visited.back();
    ASSERT_TRUE(isOnOuterBoundary(s.geometry, last)) << s.describe() << " last " << last;
    // The last cell holds the point where the segment leaves the outer window.
    const Eigen::Vector3d exit = test::referenceOuterExitCells(s.geometry, s.origin_m, s.end_m);
    const Eigen::Vector3d lo = grid::firstChildOf(last.cell, last.level).cast<double>();
    const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(static_cast<double>(1 << last.level));
    for (int a = 0; a < 3; ++a) {
      ASSERT_TRUE(exit[a] >= lo[a] - 1e-6 && exit[a] <= hi[a] + 1e-6)
          << s.describe() << " last " << last << " exit (" << exit.transpose() << ")";
    }
  }
  EXPECT_GT(clipped, kRandomRays / 10);
}

TEST_P(RaycastAllCasters, ZeroLengthAndSameCellRaysVisitNothingAndHitTheOriginCell) {
  ScenarioGenerator gen(9);
  std::mt19937_64 rng = test::seededRng(10);
  std::uniform_real_distribution<double> in_cell(0.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Scenario s = gen.next();
    const Index3 f = grid::fineCellOf(s.origin_m, s.geometry.finestCellInv());
    const Point3 same_cell_m =
        (f.cast<double>() + Eigen::Vector3d(in_cell(rng), in_cell(rng), in_cell(rng))) *
        s.geometry.finestCellM();
    for (const Point3& end_m : {s.origin_m, same_cell_m}) {
      if (grid::fineCellOf(end_m, s.geometry.finestCellInv()) != f) continue;  // rounded across a face
      const CastResult r = cast(s.geometry, GetParam(), s.origin_m, end_m);
      ASSERT_TRUE(r.end_inside) << s.describe();
      ASSERT_EQ(r.end, (LevelCell{0, f})) << s.describe();
      ASSERT_TRUE(r.visited.empty()) << s.describe() << test::toString(r.visited);
    }
  }
}

TEST_P(RaycastAllCasters, EveryVisitedCellLiesNearTheSegment) {
  // Bresenham rounds the endpoints and the line to the finest lattice, and the multiresolution walk to the
  // current level's lattice: a visited cell is within one of its own cells of the segment. The traversal
  // is exact (its own oracle above is tighter).
  ScenarioGenerator gen(11);
  for (int i = 0; i < kRandomRays; ++i) {
    const Scenario s = gen.next();
    const CastResult r = cast(s.geometry, GetParam(), s.origin_m, s.end_m);
    const double inv = s.geometry.finestCellInv();
    for (const LevelCell& c : r.visited) {
      const double size = static_cast<double>(1 << c.level);
      const double margin = GetParam() == RayCaster::kMultiresVoxelTraversal ? 1e-6 : size + 1.0;
      const Eigen::Vector3d lo = grid::firstChildOf(c.cell, c.level).cast<double>();
      const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(size);
      ASSERT_TRUE(
          test::segmentMeetsBox(s.origin_m * inv, s.end_m * inv, lo.array() - margin, hi.array() + margin))
          << s.describe() << " far cell " << c << test::toString(r.visited);
    }
  }
}

TEST_P(RaycastAllCasters, FarEndsAreClippedWithoutTrouble) {
  const Geometry sut = makeGeometry({64, 64, 32}, 3, 0.15, {-7, 3, 11});
  const Point3 origin_m = sut.cellCentreM(0, sut.centreCell());
  for (const double far_m : {1e3, 1e6, 1e9, 1e12}) {
    for (const Point3& dir :
         {Point3(1, 0, 0), Point3(-1, 0.3, 0.2), Point3(0.1, -0.2, -1), Point3(0, 0, 1)}) {
      const CastResult r = cast(sut, GetParam(), origin_m, origin_m + dir.normalized() * far_m);
      EXPECT_FALSE(r.end_inside);
      ASSERT_FALSE(r.visited.empty());
      EXPECT_TRUE(isOnOuterBoundary(sut, r.visited.back())) << far_m << " " << r.visited.back();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Casters, RaycastAllCasters, ::testing::ValuesIn(kAllCasters),
                         [](const ::testing::TestParamInfo<RayCaster>& info) {
                           return std::string(toString(info.param));
                         });

}  // namespace
}  // namespace scrollgrid::occupancy
