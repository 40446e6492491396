// Mesh forests and OctoMap worlds: the scene's BVH queries against brute force, the forest's queries on
// top of them, and the generator placing forest_gen's models.

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <random>

#include <gtest/gtest.h>

#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mesh_scene.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/octomap_world.h"
#include "support/random.h"

namespace scrollgrid::sim {
namespace {

using Eigen::Vector3d;

Forest smallMeshForest(std::uint64_t seed = 5) {
  ForestParams p;
  p.side_m = 12.0;
  p.density_per_m2 = 0.2;  // 29 trees
  p.seed = seed;
  Result<Forest> f = Forest::generate(p);
  SCROLLGRID_CHECK(f.isOk(), f.status().message().c_str());
  return std::move(f).value();
}

Vector3d randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  return Vector3d(n(rng), n(rng), n(rng)).normalized();
}

TEST(MeshForest, GeneratedTreesAreTheModelsAtTheirScale) {
  ForestParams p;
  p.seed = 9;
  const Result<Forest> sut = Forest::generate(p);
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  ASSERT_EQ(sut.value().kind(), TreeKind::kMesh);
  ASSERT_EQ(sut.value().trees().size(), 250u);
  const TreeModels& models = sut.value().meshScene()->models();
  int per_model[kNumTreeModels] = {};
  for (const Tree& t : sut.value().trees()) {
    ASSERT_GE(t.shape, 0);
    ASSERT_LT(t.shape, kNumTreeModels);
    ++per_model[t.shape];
    EXPECT_GE(t.scale, 0.3);
    EXPECT_LE(t.scale, 1.0);
    EXPECT_NEAR(t.height_m, models.model(t.shape).height_m * t.scale, 1e-12);
    EXPECT_NEAR(t.crown_radius_m, models.model(t.shape).max_radius_m * t.scale, 1e-12);
  }
  for (int k = 0; k < kNumTreeModels; ++k) EXPECT_GT(per_model[k], 20) << "model " << k;
}

TEST(MeshForest, SameSeedPlacesConeAndMeshTreesAlike) {
  ForestParams p;
  p.seed = 4;
  const Forest mesh = Forest::generate(p).value();
  p.trees = TreeKind::kCone;
  const Forest cone = Forest::generate(p).value();
  ASSERT_EQ(mesh.trees().size(), cone.trees().size());
  for (std::size_t i = 0; i < mesh.trees().size(); ++i) {
    EXPECT_EQ(mesh.trees()[i].position_m, cone.trees()[i].position_m);
    EXPECT_EQ(mesh.trees()[i].scale, cone.trees()[i].scale);
  }
  EXPECT_EQ(cone.kind(), TreeKind::kCone);
  EXPECT_EQ(cone.meshScene(), nullptr);
}

// Rays on trees are cast in single precision (Embree), the brute force in double: the hits agree to
// 1e-4 m, and a ray that one of them sees grazing an edge and the other misses is rare.
TEST(MeshForest, RaycastEqualsBruteForce) {
  const Forest sut = smallMeshForest();
  std::mt19937_64 rng = test::seededRng(81);
  std::uniform_real_distribution<double> xy(-2.0, 14.0), z(0.2, 4.0);
  int tree_hits = 0, bark = 0, grazes = 0;
  constexpr int kRays = 3000;
  for (int i = 0; i < kRays; ++i) {
    const Vector3d o(xy(rng), xy(rng), z(rng));
    Vector3d d = randomUnit(rng);
    if (i % 2 == 0) d.z() *= 0.2, d.normalize();  // mostly level rays, as the camera's
    const std::optional<RayHit> a = sut.raycastHit(o, d, 20.0), b = sut.raycastHitBruteForce(o, d, 20.0);
    ASSERT_EQ(sut.raycast(o, d, 20.0).has_value(), a.has_value()) << "ray " << i;
    if (a.has_value() != b.has_value() ||
        (a && b && a->tree != b->tree && std::abs(a->t_m - b->t_m) > 1e-4)) {
      // Only where the two disagree about a graze: the one that hit found a point on a surface.
      const std::optional<RayHit>& hit = a ? a : b;
      ASSERT_LT(sut.clearanceM(o + hit->t_m * d), 1e-4) << "ray " << i;
      ++grazes;
      continue;
    }
    if (!a) continue;
    ASSERT_NEAR(a->t_m, b->t_m, 1e-4) << "ray " << i;
    ASSERT_EQ(sut.raycast(o, d, 20.0).value(), a->t_m) << "ray " << i;
    if (a->tree >= 0) {
      ++tree_hits;
      bark += a->kind == SurfaceKind::kTrunk;
      ASSERT_LT(sut.clearanceM(o + a->t_m * d), 1e-4) << "the hit lies on the tree, ray " << i;
      ASSERT_LE(a->normal.dot(d), 0.0) << "ray " << i;
      ASSERT_NEAR(a->normal.norm(), 1.0, 1e-9) << "ray " << i;
    }
  }
  EXPECT_GT(tree_hits, 600);
  EXPECT_GT(bark, 20);
  EXPECT_LE(grazes, kRays / 200);
}

TEST(MeshForest, ClearanceEqualsBruteForce) {
  const Forest sut = smallMeshForest();
  std::mt19937_64 rng = test::seededRng(82);
  std::uniform_real_distribution<double> xy(-1.0, 13.0), z(0.0, 5.0);
  for (int i = 0; i < 600; ++i) {
    const Vector3d p(xy(rng), xy(rng), z(rng));
    int nearest_bf = -1;
    const double ref = sut.meshScene()->distanceBruteForceM(p, &nearest_bf);
    ASSERT_EQ(sut.clearanceM(p), ref) << std::setprecision(17) << "point " << i;
    ASSERT_EQ(sut.nearestTree(p), nearest_bf) << "point " << i;
    for (double r : {0.1, 0.35, 1.0}) ASSERT_EQ(sut.within(p, r), ref < r) << "point " << i << " r " << r;
  }
}

TEST(MeshForest, SectionLiesOnTheTreesAtItsHeight) {
  const Forest sut = smallMeshForest();
  for (double z : {0.5, 1.0, 2.5}) {
    const auto section = sut.sectionAt(z);
    ASSERT_GT(section.size(), 50u) << "z " << z;
    for (const auto& [a, b] : section) {
      for (const Eigen::Vector2d& e : {a, b, Eigen::Vector2d(0.5 * (a + b))})
        ASSERT_LT(sut.clearanceM(Vector3d(e.x(), e.y(), z)), 1e-6) << "z " << z;
    }
    // Every trunk is cut at 0.5 m.
    if (z == 0.5) {
      for (const Tree& t : sut.trees()) {
        const bool cut = std::any_of(section.begin(), section.end(), [&](const auto& s) {
          return (s.first - t.position_m).norm() < 2.0 * t.trunk_radius_m;
        });
        EXPECT_TRUE(cut) << "tree at " << t.position_m.transpose();
      }
    }
  }
  Forest cone = Forest::generate([] {
                  ForestParams p;
                  p.trees = TreeKind::kCone;
                  return p;
                }())
                    .value();
  EXPECT_TRUE(cone.sectionAt(1.0).empty());
}

TEST(MeshForest, WithTreesKeepsTheKindAndTheModels) {
  const Forest forest = smallMeshForest();
  std::vector<Tree> some(forest.trees().begin(), forest.trees().begin() + 3);
  const Forest sut = forest.withTrees(some);
  ASSERT_EQ(sut.kind(), TreeKind::kMesh);
  EXPECT_EQ(&sut.meshScene()->models(), &forest.meshScene()->models());
  EXPECT_EQ(sut.trees().size(), 3u);
  const Vector3d p(some[0].position_m.x(), some[0].position_m.y(), 0.5);
  EXPECT_LT(sut.clearanceM(p), some[0].trunk_radius_m * 2.0);
}

TEST(MeshForest, BadTreesAreRefused) {
  Tree t;
  t.shape = 6;
  EXPECT_FALSE(Forest::withMeshTrees({t}, 10.0).isOk());
  t.shape = 0;
  t.scale = 0.0;
  const Result<Forest> sut = Forest::withMeshTrees({t}, 10.0);
  ASSERT_FALSE(sut.isOk());
  EXPECT_NE(sut.status().message().find("positive scale"), std::string::npos) << sut.status().message();
}

TEST(MeshForest, PassageSearchRunsOnMeshes) {
  const Forest forest = smallMeshForest(7);
  MissionParams mp;
  mp.min_clearance_m = 1.0;
  const Result<Mission> m = makeMission(forest, mp);
  ASSERT_TRUE(m.isOk()) << m.status().message();
  PassageParams pp;
  pp.lateral_margin_m = 3.0;
  ASSERT_TRUE(hasPassage(forest, m.value(), pp).isOk());
  // A vehicle as wide as the forest has none.
  pp.radius_m = 6.0;
  EXPECT_FALSE(hasPassage(forest, m.value(), pp).value());
}

// Reference ray-box entry by sampling the slabs' six planes.
TEST(BoxQueries, MatchReferencesOnRandomCases) {
  std::mt19937_64 rng = test::seededRng(83);
  std::uniform_real_distribution<double> u(-2.0, 2.0), e(0.05, 1.0);
  for (int i = 0; i < 3000; ++i) {
    Aabb box;
    const Vector3d c(u(rng), u(rng), u(rng));
    const Vector3d half(e(rng), e(rng), e(rng));
    box.lo = c - half, box.hi = c + half;
    const Vector3d p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    // Signed distance: outside the Euclidean norm of the excess, inside minus the nearest face.
    const Vector3d q = (p - c).cwiseAbs() - half;
    const double ref = q.maxCoeff() > 0.0 ? q.cwiseMax(0.0).norm() : q.maxCoeff();
    ASSERT_NEAR(boxSignedDistance(box, p), ref, 1e-12) << "case " << i;
    const Vector3d d = randomUnit(rng);
    const std::optional<SceneHit> h = rayBox(box, p, d, 6.0);
    // The reference: march the ray at 1e-4 m and take the first sample inside.
    double first = -1.0;
    for (double t = 0.0; t <= 6.0; t += 1e-4) {
      if (boxSignedDistance(box, p + t * d) <= 0.0) {
        first = t;
        break;
      }
    }
    if (first < 0.0) {
      // A graze the march may step over.
      if (h) {
        ASSERT_LT(boxSignedDistance(box, p + h->t_m * d), 1e-9);
      }
      continue;
    }
    ASSERT_TRUE(h.has_value()) << "case " << i;
    ASSERT_NEAR(h->t_m, first, 1.1e-4) << "case " << i;
  }
}

TEST(OctomapForest, QueriesEqualBruteForceAndAreSignedInside) {
  OctomapWorld w;
  std::mt19937_64 rng = test::seededRng(84);
  std::uniform_int_distribution<int> cell(0, 49);
  for (int i = 0; i < 400; ++i) {
    const Vector3d lo(0.1 * cell(rng) - 2.5, 0.1 * cell(rng) - 2.5, 0.1 * cell(rng));
    w.occupied.push_back({lo, lo + Vector3d::Constant(0.1)});
  }
  w.bounds = {Vector3d(-2.5, -2.5, 0.0), Vector3d(2.5, 2.5, 5.0)};
  const Forest sut = Forest::fromOctomap(w, Eigen::Vector2d(2.5, 2.5), 5.0);
  EXPECT_TRUE(sut.isOctomap());
  EXPECT_TRUE(sut.trees().empty());
  std::uniform_real_distribution<double> xy(-1.0, 6.0), z(0.05, 5.0);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vector3d o(xy(rng), xy(rng), z(rng));
    const Vector3d d = randomUnit(rng);
    const std::optional<RayHit> a = sut.raycastHit(o, d, 10.0), b = sut.raycastHitBruteForce(o, d, 10.0);
    ASSERT_EQ(a.has_value(), b.has_value()) << "ray " << i;
    if (a) {
      ASSERT_EQ(a->t_m, b->t_m) << "ray " << i;
      hits += a->kind != SurfaceKind::kGround;
    }
    ASSERT_EQ(sut.clearanceM(o), sut.meshScene()->distanceBruteForceM(o)) << "point " << i;
  }
  EXPECT_GT(hits, 60);
  // Moved, the leaves move with it.
  const Forest moved = sut.shifted(Eigen::Vector2d(3.0, -1.0));
  for (int i = 0; i < 50; ++i) {
    const Vector3d p(xy(rng), xy(rng), z(rng));
    ASSERT_NEAR(moved.clearanceM(p + Vector3d(3.0, -1.0, 0.0)), sut.clearanceM(p), 1e-12) << "point " << i;
  }
  // Inside a leaf the clearance is negative and a ray starts with a hit at 0.
  const Box& b = w.occupied.front();
  const Vector3d inside = 0.5 * (b.min_m + b.max_m) + Vector3d(2.5, 2.5, 0.0);
  EXPECT_LT(sut.clearanceM(inside), 0.0);
  EXPECT_EQ(sut.raycast(inside, Vector3d::UnitX(), 10.0).value(), 0.0);
}

}  // namespace
}  // namespace scrollgrid::sim
