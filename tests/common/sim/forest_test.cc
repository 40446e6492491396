// Forest generator statistics and the exact clearance and ray queries against brute force, on cone trees
// (mesh trees: mesh_forest_test.cc).

#include "scrollgrid/sim/forest.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "support/random.h"

namespace scrollgrid::sim {
namespace {

ForestParams bigForest(std::uint64_t seed = 3) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = 100.0;
  p.density_per_m2 = 0.5;  // 5000 trees: tight statistics
  p.seed = seed;
  return p;
}

TEST(ForestGenerate, CountIsRoundedAreaTimesDensity) {
  for (auto [side, density, expected] :
       {std::tuple{50.0, 0.1, 250}, {50.0, 0.05, 125}, {10.0, 0.123, 12}, {7.0, 0.0, 0}}) {
    ForestParams p;
    p.trees = TreeKind::kCone;
    p.side_m = side;
    p.density_per_m2 = density;
    const Result<Forest> sut = Forest::generate(p);
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    EXPECT_EQ(static_cast<int>(sut.value().trees().size()), expected) << side << " m at " << density;
  }
}

TEST(ForestGenerate, PoissonCountHasTheDensityAsMean) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = 20.0;
  p.density_per_m2 = 0.1;
  p.poisson_count = true;
  double sum = 0.0;
  bool varies = false;
  const int runs = 400;
  for (int s = 0; s < runs; ++s) {
    p.seed = 100 + s;
    const std::size_t n = Forest::generate(p).value().trees().size();
    sum += static_cast<double>(n);
    varies = varies || n != 40;
  }
  EXPECT_TRUE(varies);
  EXPECT_NEAR(sum / runs, 40.0, 4.0 * std::sqrt(40.0 / runs));  // 4 standard errors
}

TEST(ForestGenerate, PositionsAreUniformOverTheSquare) {
  const Forest sut = Forest::generate(bigForest()).value();
  const int bins = 10;
  std::vector<int> count(bins * bins, 0);
  for (const Tree& t : sut.trees()) {
    ASSERT_GE(t.position_m.x(), 0.0);
    ASSERT_LT(t.position_m.x(), 100.0);
    ASSERT_GE(t.position_m.y(), 0.0);
    ASSERT_LT(t.position_m.y(), 100.0);
    ++count[static_cast<int>(t.position_m.x() / 10.0) * bins + static_cast<int>(t.position_m.y() / 10.0)];
  }
  const double expected = 5000.0 / (bins * bins);
  double chi2 = 0.0;
  for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 148.0);  // 99 degrees of freedom: p = 0.001
}

TEST(ForestGenerate, ScalesAreUniformAndSixShapesAreUsedEqually) {
  const Forest sut = Forest::generate(bigForest()).value();
  std::vector<double> s;
  int per_shape[kNumTreeShapes] = {};
  for (const Tree& t : sut.trees()) {
    s.push_back(t.scale);
    ASSERT_GE(t.shape, 0);
    ASSERT_LT(t.shape, kNumTreeShapes);
    ++per_shape[t.shape];
    const TreeShape& sh = treeShape(t.shape);
    EXPECT_NEAR(t.trunk_radius_m, sh.trunk_radius_m * t.scale, 1e-12);
    EXPECT_NEAR(t.height_m, sh.height_m * t.scale, 1e-12);
    EXPECT_NEAR(t.crown_base_m, sh.crown_base_m * t.scale, 1e-12);
    EXPECT_NEAR(t.crown_radius_m, sh.crown_radius_m * t.scale, 1e-12);
  }
  std::sort(s.begin(), s.end());
  double ks = 0.0;  // Kolmogorov-Smirnov distance to U(0.3, 1)
  for (std::size_t i = 0; i < s.size(); ++i) {
    ASSERT_GE(s[i], 0.3);
    ASSERT_LE(s[i], 1.0);
    const double cdf = (s[i] - 0.3) / 0.7;
    ks = std::max({ks, std::abs(cdf - double(i) / s.size()), std::abs(cdf - double(i + 1) / s.size())});
  }
  EXPECT_LT(ks, 1.63 / std::sqrt(double(s.size())));  // p = 0.01
  const double expected = 5000.0 / kNumTreeShapes, sd = std::sqrt(expected * (1.0 - 1.0 / kNumTreeShapes));
  for (int k = 0; k < kNumTreeShapes; ++k) EXPECT_NEAR(per_shape[k], expected, 4.0 * sd) << "shape " << k;
}

TEST(ForestGenerate, ShapesStayInsideTheReferenceRanges) {
  for (int k = 0; k < kNumTreeShapes; ++k) {
    const TreeShape& sh = treeShape(k);
    EXPECT_GE(sh.height_m, 9.5);
    EXPECT_LE(sh.height_m, 14.8);
    EXPECT_GE(sh.trunk_radius_m, 0.21);
    EXPECT_LE(sh.trunk_radius_m, 0.41);
    EXPECT_GE(sh.crown_base_m, 1.4);
    EXPECT_LE(sh.crown_base_m, 3.7);
    EXPECT_GE(sh.crown_radius_m, 2.5);
    EXPECT_LE(sh.crown_radius_m, 5.3);
  }
}

// REFERENCE.md: forest_gen's mean obstacle radius is 0.25 / 0.46 / 0.87 m at 0.5 / 1.0 / 1.5 m height.
TEST(ForestGenerate, MeanObstacleRadiusAtFlightHeightsMatchesForestGen) {
  const Forest sut = Forest::generate(bigForest(11)).value();
  for (auto [z, expected] : {std::pair{0.5, 0.25}, {1.0, 0.46}, {1.5, 0.87}}) {
    double sum = 0.0;
    for (const Tree& t : sut.trees()) sum += t.radiusAtHeightM(z);
    EXPECT_NEAR(sum / sut.trees().size(), expected, 0.06 * expected) << "at " << z << " m";
  }
}

TEST(ForestGenerate, SameSeedSameForestOtherSeedOtherForest) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.seed = 42;
  const Forest a = Forest::generate(p).value(), b = Forest::generate(p).value();
  p.seed = 43;
  const Forest c = Forest::generate(p).value();
  ASSERT_EQ(a.trees().size(), b.trees().size());
  for (std::size_t i = 0; i < a.trees().size(); ++i) {
    EXPECT_EQ(a.trees()[i].position_m, b.trees()[i].position_m);
    EXPECT_EQ(a.trees()[i].scale, b.trees()[i].scale);
    EXPECT_EQ(a.trees()[i].shape, b.trees()[i].shape);
  }
  EXPECT_NE(a.trees()[0].position_m, c.trees()[0].position_m);
}

TEST(ForestGenerate, RejectsBadParams) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = -1.0;
  EXPECT_FALSE(Forest::generate(p).isOk());
  p = {};
  p.density_per_m2 = std::nan("");
  EXPECT_FALSE(Forest::generate(p).isOk());
  p = {};
  p.min_scale = 0.9;
  p.max_scale = 0.5;
  EXPECT_FALSE(Forest::generate(p).isOk());
}

// A hand-made tree: trunk radius 0.3 m to 10 m, crown from 2 m with radius 3 m (k = 3 / 8 per metre below
// the apex), so the trunk pokes out of the cone above z = 9.2 m and its top cap is exposed.
Tree handTree(double x = 0.0, double y = 0.0) {
  Tree t;
  t.position_m = {x, y};
  t.trunk_radius_m = 0.3;
  t.height_m = 10.0;
  t.crown_base_m = 2.0;
  t.crown_radius_m = 3.0;
  return t;
}

bool insideTree(const Tree& t, const Point3& p) {
  const double rho = (p.head<2>() - t.position_m).norm();
  const bool trunk = rho <= t.trunk_radius_m && p.z() >= 0.0 && p.z() <= t.height_m;
  const bool crown = p.z() >= t.crown_base_m && p.z() <= t.height_m &&
                     rho <= t.crown_radius_m * (t.height_m - p.z()) / (t.height_m - t.crown_base_m);
  return trunk || crown;
}

// Points on the tree's surface about `spacing` apart: trunk side and both caps, crown side and base disc;
// points of one part's surface inside the other part are not on the union's surface and are left out.
std::vector<Point3> surfaceSamples(const Tree& t, double spacing) {
  std::vector<Point3> out;
  const Eigen::Vector2d c = t.position_m;
  auto keep = [&](const Point3& p, bool on_trunk) {
    const double rho = (p.head<2>() - c).norm();
    const double eps = 1e-9;
    const bool in_trunk = rho < t.trunk_radius_m - eps && p.z() > eps && p.z() < t.height_m - eps;
    const bool in_crown = p.z() > t.crown_base_m + eps && p.z() < t.height_m - eps &&
                          rho < t.crown_radius_m * (t.height_m - p.z()) / (t.height_m - t.crown_base_m) - eps;
    if (on_trunk ? !in_crown : !in_trunk) out.push_back(p);
  };
  auto ring = [&](double r, double z, bool trunk) {
    const int n = std::max(1, static_cast<int>(std::ceil(2.0 * M_PI * r / spacing)));
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * M_PI * i / n;
      keep(Point3(c.x() + r * std::cos(a), c.y() + r * std::sin(a), z), trunk);
    }
  };
  for (double z = 0.0; z <= t.height_m + 1e-9; z += spacing) ring(t.trunk_radius_m, z, true);
  for (double r = 0.0; r <= t.trunk_radius_m + 1e-9; r += spacing)
    ring(r, 0.0, true), ring(r, t.height_m, true);
  const double slant = std::hypot(t.crown_radius_m, t.height_m - t.crown_base_m);
  for (double s = 0.0; s <= slant + 1e-9; s += spacing) {
    const double f = s / slant;
    ring(t.crown_radius_m * (1.0 - f), t.crown_base_m + f * (t.height_m - t.crown_base_m), false);
  }
  for (double r = 0.0; r <= t.crown_radius_m + 1e-9; r += spacing) ring(r, t.crown_base_m, false);
  return out;
}

TEST(ForestClearance, MatchesDenseSurfaceSampling) {
  const Tree tree = handTree(1.0, -2.0);
  const Forest sut({tree}, 10.0);
  const double spacing = 0.02;
  const std::vector<Point3> surface = surfaceSamples(tree, spacing);
  std::mt19937_64 rng = test::seededRng(1);
  std::uniform_real_distribution<double> ux(-3.5, 5.5), uy(-6.5, 2.5), uz(-0.5, 11.5);
  // Random points around the tree, plus points near the trunk's top cap, the apex and the crown's rim.
  std::vector<Point3> queries;
  for (int i = 0; i < 150; ++i) queries.emplace_back(ux(rng), uy(rng), uz(rng));
  std::uniform_real_distribution<double> small(-0.4, 0.4);
  for (int i = 0; i < 30; ++i) queries.emplace_back(1.0 + small(rng), -2.0 + small(rng), 10.0 + small(rng));
  for (int i = 0; i < 30; ++i) queries.emplace_back(4.0 + small(rng), -2.0 + small(rng), 2.0 + small(rng));
  for (const Point3& q : queries) {
    double brute = std::numeric_limits<double>::infinity();
    for (const Point3& s : surface) brute = std::min(brute, (s - q).norm());
    const double d = sut.clearanceM(q);
    if (insideTree(tree, q)) {
      // Inside the union, min of the parts' signed distances bounds the depth from below.
      EXPECT_LE(d, 1e-9) << q.transpose();
      EXPECT_LE(-d, brute + 1e-9) << q.transpose();
    } else {
      // The samples are at most spacing / sqrt(2) from any surface point, and never nearer than the surface.
      EXPECT_GE(d, -1e-9) << q.transpose();
      EXPECT_LE(d, brute + 1e-9) << q.transpose();
      EXPECT_GE(d, brute - spacing) << q.transpose() << " brute " << brute;
    }
  }
}

TEST(ForestClearance, AboveTheTrunkTopIsTheHeightDifference) {
  const Forest sut({handTree()}, 10.0);
  EXPECT_NEAR(sut.clearanceM(Point3(0.1, 0.0, 10.7)), 0.7, 1e-12);              // straight above the top cap
  EXPECT_NEAR(sut.clearanceM(Point3(0.3 + 0.4, 0.0, 10.0 + 0.3)), 0.5, 1e-12);  // off the cap's rim
  EXPECT_NEAR(sut.clearanceM(Point3(1.0, 0.0, 1.0)), 0.7, 1e-12);  // beside the trunk, 1 m under the crown
  EXPECT_NEAR(sut.clearanceM(Point3(3.0, 0.0, 1.5)), 0.5, 1e-12);  // below the crown's rim
}

TEST(ForestClearance, NearestTreeIsTheOneWithLeastClearance) {
  const Forest sut({handTree(0, 0), handTree(20, 0), handTree(0, 20)}, 30.0);
  EXPECT_EQ(sut.nearestTree(Point3(18, 1, 1)), 1);
  EXPECT_EQ(sut.nearestTree(Point3(1, 17, 5)), 2);
  EXPECT_EQ(Forest({}, 10.0).nearestTree(Point3(0, 0, 0)), -1);
}

TEST(ForestRaycast, TrunkTopCapIsHitFromAbove) {
  const Forest sut({handTree()}, 10.0);
  const Point3 down(0, 0, -1);
  // Inside the trunk's radius the cap (z = 10) is met first; the cone there is narrower than the trunk.
  std::optional<RayHit> h = sut.raycastHit(Point3(0.25, 0.0, 12.0), down, 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t_m, 2.0, 1e-12);
  EXPECT_EQ(h->kind, SurfaceKind::kTrunk);
  EXPECT_NEAR(h->normal.z(), 1.0, 1e-12);
  // Just outside it the cone's side is: radius 0.35 m at z = 10 - 0.35 / 0.375.
  h = sut.raycastHit(Point3(0.35, 0.0, 12.0), down, 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t_m, 2.0 + 0.35 / 0.375, 1e-9);
  EXPECT_EQ(h->kind, SurfaceKind::kCrown);
  EXPECT_NEAR(h->normal.dot(Point3(1.0, 0.0, 0.375).normalized()), 1.0, 1e-9);
}

TEST(ForestRaycast, TrunkSideAboveTheConeAndCrownBaseDiscFromBelow) {
  const Forest sut({handTree()}, 10.0);
  // At z = 9.5 the cone's radius is 0.1875 m, so a horizontal ray meets the trunk's side.
  std::optional<RayHit> h = sut.raycastHit(Point3(-5.0, 0.0, 9.5), Point3(1, 0, 0), 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t_m, 5.0 - 0.3, 1e-9);
  EXPECT_EQ(h->kind, SurfaceKind::kTrunk);
  EXPECT_NEAR(h->normal.x(), -1.0, 1e-9);
  // Straight up under the crown: the base disc at 2 m.
  h = sut.raycastHit(Point3(1.0, 0.0, 1.0), Point3(0, 0, 1), 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t_m, 1.0, 1e-12);
  EXPECT_EQ(h->kind, SurfaceKind::kCrown);
  EXPECT_NEAR(h->normal.z(), -1.0, 1e-12);
  // Horizontal at 4 m: the cone's side at radius 0.375 * 6.
  h = sut.raycastHit(Point3(-10.0, 0.0, 4.0), Point3(1, 0, 0), 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t_m, 10.0 - 2.25, 1e-9);
}

TEST(ForestRaycast, GroundSkyRangeAndInside) {
  const Forest empty({}, 10.0);
  std::optional<double> t = empty.raycast(Point3(0, 0, 1), Point3(1, 0, -1).normalized(), 100.0);
  ASSERT_TRUE(t);
  EXPECT_NEAR(*t, std::sqrt(2.0), 1e-12);
  EXPECT_FALSE(empty.raycast(Point3(0, 0, 1), Point3(1, 0, 1).normalized(), 100.0));
  EXPECT_FALSE(empty.raycast(Point3(0, 0, 1), Point3(1, 0, -0.01).normalized(), 50.0));  // ground at 100 m
  const Forest one({handTree()}, 10.0);
  t = one.raycast(Point3(0.1, 0, 1), Point3(1, 0, 0), 100.0);  // inside the trunk
  ASSERT_TRUE(t);
  EXPECT_EQ(*t, 0.0);
}

// Sphere tracing on the clearance (1-Lipschitz) as an independent oracle of the first hit.
std::optional<double> sphereTrace(const Forest& f, const Point3& o, const Point3& d, double max_t) {
  double t = 0.0;
  for (int i = 0; i < 200000 && t <= max_t; ++i) {
    const Point3 p = o + t * d;
    const double c = std::min(f.clearanceM(p), p.z());
    if (c < 1e-8) return t;
    t += c;
  }
  return std::nullopt;
}

TEST(ForestRaycast, MatchesSphereTracingAndTheBruteForceOverTrees) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = 30.0;
  p.density_per_m2 = 0.1;
  p.seed = 5;
  const Forest sut = Forest::generate(p).value();
  std::mt19937_64 rng = test::seededRng(2);
  std::uniform_real_distribution<double> ux(-5.0, 35.0), uz(0.05, 16.0);
  std::normal_distribution<double> g(0.0, 1.0);
  int hits = 0, crown_hits = 0, trunk_hits = 0;
  for (int i = 0; i < 1500; ++i) {
    Point3 o(ux(rng), ux(rng), uz(rng));
    if (sut.clearanceM(o) < 0.01) continue;
    Point3 d(g(rng), g(rng), 0.4 * g(rng));
    d.normalize();
    const double max_t = 60.0;
    const std::optional<RayHit> h = sut.raycastHit(o, d, max_t);
    const std::optional<RayHit> brute = sut.raycastHitBruteForce(o, d, max_t);
    const std::optional<double> traced = sphereTrace(sut, o, d, max_t);
    ASSERT_EQ(h.has_value(), brute.has_value()) << "ray " << i;
    if (h) {
      EXPECT_EQ(h->t_m, brute->t_m) << "ray " << i;
      EXPECT_EQ(h->tree, brute->tree) << "ray " << i;
      ++hits;
      crown_hits += h->kind == SurfaceKind::kCrown;
      trunk_hits += h->kind == SurfaceKind::kTrunk;
    }
    ASSERT_EQ(h.has_value(), traced.has_value())
        << "ray " << i << " from " << o.transpose() << " along " << d.transpose();
    if (h) {
      EXPECT_NEAR(h->t_m, *traced, 1e-5) << "ray " << i;
      // The reported normal faces the ray and the hit point lies on the surface.
      EXPECT_LE(h->normal.dot(d), 1e-9) << "ray " << i;
      const Point3 at = o + h->t_m * d;
      EXPECT_NEAR(std::min(sut.clearanceM(at), at.z()), 0.0, 1e-6) << "ray " << i;
    }
  }
  EXPECT_GT(hits, 500);
  EXPECT_GT(crown_hits, 100);
  EXPECT_GT(trunk_hits, 20);
}

// The index against testing every tree, hit for hit (distance, tree, kind and normal bit for bit), on rays
// the generic test leaves out: from inside trunks and crowns, from above the crowns, steeply up and down,
// along the ground, and in forests whose crowns are all above or below the rays, or narrower than trunks.
// Returns the number of crown hits.
int expectIndexMatchesBruteForce(const Forest& sut, std::uint64_t seed, double lo_m, double hi_m,
                                 double z_lo_m, double z_hi_m, int rays) {
  std::mt19937_64 rng = test::seededRng(seed);
  std::uniform_real_distribution<double> uxy(lo_m, hi_m), uz(z_lo_m, z_hi_m), u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  int hits = 0, inside = 0, crowns = 0;
  for (int i = 0; i < rays; ++i) {
    const Point3 o(uxy(rng), uxy(rng), uz(rng));
    Point3 d(g(rng), g(rng), g(rng));
    const double kind = u01(rng);
    if (kind < 0.2)
      d.z() = 0.0;  // level
    else if (kind < 0.3)
      d.head<2>() *= 0.01;  // steep
    else if (kind < 0.35)
      d = Point3(0.0, 0.0, d.z() < 0.0 ? -1.0 : 1.0);  // vertical
    d.normalize();
    const double max_t = u01(rng) < 0.5 ? 40.0 : 1e4;
    const std::optional<RayHit> h = sut.raycastHit(o, d, max_t);
    const std::optional<RayHit> brute = sut.raycastHitBruteForce(o, d, max_t);
    const std::optional<double> t = sut.raycast(o, d, max_t);
    EXPECT_EQ(h.has_value(), brute.has_value()) << "ray " << i;
    EXPECT_EQ(h.has_value(), t.has_value()) << "ray " << i;
    if (!h || !brute || !t) continue;
    ++hits;
    inside += h->t_m == 0.0;
    crowns += h->kind == SurfaceKind::kCrown;
    EXPECT_EQ(h->t_m, brute->t_m) << "ray " << i << " from " << o.transpose() << " along " << d.transpose();
    EXPECT_EQ(*t, h->t_m) << "ray " << i;
    EXPECT_EQ(h->tree, brute->tree) << "ray " << i;
    EXPECT_EQ(h->kind, brute->kind) << "ray " << i;
    EXPECT_EQ(h->normal, brute->normal) << "ray " << i;
  }
  EXPECT_GT(hits, rays / 3);  // the rest go to the sky
  if (z_lo_m < 3.0) {
    EXPECT_GT(inside, rays / 100);  // origins inside trees are part of the sample
  }
  return crowns;
}

TEST(ForestRaycast, IndexMatchesBruteForceFromAnywhere) {
  ForestParams p;
  p.trees = TreeKind::kCone;
  p.side_m = 40.0;
  p.density_per_m2 = 0.2;  // overlapping trees, so origins are often inside several
  p.seed = 9;
  const Forest sut = Forest::generate(p).value();
  EXPECT_GT(expectIndexMatchesBruteForce(sut, 21, -5.0, 45.0, 0.0, 2.0, 3000), 300);    // flight heights
  EXPECT_GT(expectIndexMatchesBruteForce(sut, 22, -5.0, 45.0, 2.0, 16.0, 3000), 300);   // in and above crowns
  EXPECT_GT(expectIndexMatchesBruteForce(sut, 23, -20.0, 60.0, 0.0, 30.0, 2000), 100);  // and from outside
}

TEST(ForestRaycast, IndexMatchesBruteForceWithCrownsAboveBelowOrNarrow) {
  std::mt19937_64 rng = test::seededRng(24);
  std::uniform_real_distribution<double> pos(0.0, 30.0), u01(0.0, 1.0);
  auto forest = [&](auto&& make) {
    std::vector<Tree> trees;
    for (int i = 0; i < 80; ++i) {
      Tree t = handTree(pos(rng), pos(rng));
      make(t);
      trees.push_back(t);
    }
    return Forest(std::move(trees), 30.0);
  };
  // Every crown above the rays' heights.
  const Forest high = forest([&](Tree& t) { t.crown_base_m = 6.0 + 2.0 * u01(rng); });
  EXPECT_GT(expectIndexMatchesBruteForce(high, 25, -2.0, 32.0, 0.2, 5.0, 2000), 100);
  // Low crowns and rays from above them, looking down on the forest.
  const Forest low = forest([&](Tree& t) {
    t.height_m = 3.0 + 2.0 * u01(rng);
    t.crown_base_m = 0.5 * u01(rng);
  });
  EXPECT_GT(expectIndexMatchesBruteForce(low, 26, -2.0, 32.0, 0.5, 12.0, 2000), 100);
  // Crowns narrower than the trunk or none at all.
  const Forest thin = forest([&](Tree& t) {
    t.trunk_radius_m = 0.5 + u01(rng);
    t.crown_radius_m = u01(rng) < 0.5 ? 0.0 : 0.5 * t.trunk_radius_m;
  });
  expectIndexMatchesBruteForce(thin, 27, -2.0, 32.0, 0.0, 12.0, 2000);
}

}  // namespace
}  // namespace scrollgrid::sim
