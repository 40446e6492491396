#include "scrollgrid/occupancy/occupancy_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/grid/box.h"
#include "support/random.h"

namespace scrollgrid::occupancy {
namespace {

OccupancyGrid makeGrid(Index3 dims = {16, 16, 8}, int levels = 3, double r0 = 0.25) {
  return OccupancyGrid::create(OccupancyGridOptions::multires(dims, levels, r0)).value();
}

// Camera at the origin looking along +x (optical z = world x, optical x = -world y, optical y = -world z).
Eigen::Isometry3d lookAlongX(const Point3& at) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = Eigen::Vector3d(0, -1, 0);
  t.linear().col(1) = Eigen::Vector3d(0, 0, -1);
  t.linear().col(2) = Eigen::Vector3d(1, 0, 0);
  t.translation() = at;
  return t;
}

StereoCameraModel smallCamera() {
  StereoCameraModel c;
  c.width_px = 8;
  c.height_px = 6;
  c.focal_px = 8.0;
  c.baseline_m = 0.1;
  c.cx_px = 3.5;
  c.cy_px = 2.5;
  c.min_disparity_px = 0.01;
  c.max_disparity_px = 100.0;
  return c;
}

TEST(OccupancyGridTest, StartsUnknownWithOccludedCellsZero) {
  const OccupancyGrid g = makeGrid();
  const grid::Geometry& geo = g.geometry();
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const Index3& v) {
      ASSERT_EQ(g.value(l, v), geo.isActive(l, v) ? kUnknown : kOccludedValue) << "level " << l;
    });
  }
}

TEST(OccupancyGridTest, EachCellIsUpdatedOncePerImageAndAHitWins) {
  OccupancyGrid g = makeGrid();
  const Point3 origin(0.1, 0.1, 0.1);
  // Many rays end in the same cell, and others pass through it: one hit per image.
  const Point3 end(1.1, 0.1, 0.1);
  std::vector<Point3> points(10, end);
  points.push_back(Point3(2.6, 0.1, 0.1));  // passes through end's cell
  const UpdateReport r = g.integratePoints(origin, points).value();
  Index3 owner;
  const int level = g.ownerOf(grid::fineCellOf(end, g.geometry().finestCellInv()), &owner);
  EXPECT_EQ(g.value(level, owner), kUnknown + g.params().hit_steps);
  // The origin cell was missed by every ray, once.
  const Index3 o = g.geometry().cellOf(0, origin);
  EXPECT_EQ(g.value(0, o), kUnknown - g.params().miss_steps);
  EXPECT_EQ(r.rays, 11);
  // A second image updates again, once.
  (void)g.integratePoints(origin, points).value();
  EXPECT_EQ(g.value(level, owner), kUnknown + 2 * g.params().hit_steps);
  EXPECT_EQ(g.value(0, o), kUnknown - 2 * g.params().miss_steps);
}

TEST(OccupancyGridTest, ValuesStayWithinTheClamps) {
  OccupancyGrid g = makeGrid();
  const Point3 origin(0.1, 0.1, 0.1), end(1.1, 0.1, 0.1);
  for (int i = 0; i < 50; ++i) (void)g.integratePoints(origin, std::vector<Point3>{end}).value();
  EXPECT_EQ(g.valueAt(end), g.params().clamp_max);
  EXPECT_EQ(g.valueAt(origin), g.params().clamp_min);
}

TEST(OccupancyGridTest, FlippedListsExactlyTheCellsWhoseStateChanged) {
  auto rng = test::seededRng(11);
  std::uniform_real_distribution<double> coord(-9.0, 9.0);
  OccupancyGrid g = makeGrid();
  const Point3 origin(0.05, -0.1, 0.2);
  for (int image = 0; image < 20; ++image) {
    const GridState before = g.exportState();
    std::vector<Point3> points;
    for (int i = 0; i < 200; ++i) points.emplace_back(coord(rng), coord(rng), coord(rng) * 0.4);
    const UpdateReport r = g.integratePoints(origin, points).value();
    const GridState after = g.exportState();
    std::map<std::tuple<int, int, int, int>, std::uint8_t> reported;
    for (const CellChange& c : r.flipped) reported[{c.level, c.cell.x(), c.cell.y(), c.cell.z()}] = c.value;
    const grid::Geometry& geo = g.geometry();
    std::size_t k = 0, changed = 0;
    for (int l = 0; l < geo.numLevels(); ++l) {
      grid::forEachCell(grid::Box{Index3::Zero(), geo.dims()}, [&](const Index3& gi) {
        const Index3 v = geo.cellAtGrid(l, gi);
        const bool flipped = g.params().state(before.cells[k]) != g.params().state(after.cells[k]);
        const auto it = reported.find({l, v.x(), v.y(), v.z()});
        ASSERT_EQ(flipped, it != reported.end())
            << "image " << image << " level " << l << " cell " << v.transpose();
        if (flipped) {
          ASSERT_EQ(it->second, after.cells[k]);
          ++changed;
        }
        ++k;
      });
    }
    EXPECT_EQ(changed, r.flipped.size());
  }
}

TEST(OccupancyGridTest, UpdatesOnlyTouchActiveCells) {
  auto rng = test::seededRng(12);
  std::uniform_real_distribution<double> coord(-12.0, 12.0);
  OccupancyGrid g = makeGrid({8, 8, 8}, 4, 0.3);
  (void)g.scrollTo(Point3(1.0, -2.0, 0.5)).value();
  std::vector<Point3> points;
  for (int i = 0; i < 2000; ++i) points.emplace_back(coord(rng), coord(rng), coord(rng));
  (void)g.integratePoints(Point3(1.0, -2.0, 0.5), points).value();
  const grid::Geometry& geo = g.geometry();
  for (int l = 1; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::coveredBox(geo.offset(l - 1), geo.dims()),
                      [&](const Index3& v) { ASSERT_EQ(g.value(l, v), kOccludedValue) << "level " << l; });
  }
}

TEST(OccupancyGridTest, DisparityImageEqualsItsPointCloud) {
  OccupancyGrid a = makeGrid(), b = makeGrid();
  const StereoCameraModel cam = smallCamera();
  std::vector<float> disparity(static_cast<std::size_t>(cam.width_px * cam.height_px));
  auto rng = test::seededRng(13);
  std::uniform_real_distribution<float> d(0.02f, 2.0f);
  for (float& x : disparity) x = d(rng);
  disparity[3] = std::numeric_limits<float>::quiet_NaN();
  disparity[5] = 0.0f;
  disparity[7] = 1000.0f;  // beyond max_disparity_px
  const Eigen::Isometry3d pose = lookAlongX(Point3(0.1, 0.2, 0.3));
  const UpdateReport ra = a.integrateDisparity({disparity, cam, pose}).value();
  EXPECT_EQ(ra.skipped, 3);
  std::vector<Point3> points;
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      const float x = disparity[static_cast<std::size_t>(v * cam.width_px + u)];
      if (!cam.isValidDisparity(x)) continue;
      const double z = cam.depthM(x);
      points.push_back(pose *
                       Point3((u - cam.cx_px) * z / cam.focal_px, (v - cam.cy_px) * z / cam.focal_px, z));
    }
  }
  (void)b.integratePoints(pose.translation(), points).value();
  EXPECT_EQ(a.exportState().cells, b.exportState().cells);
}

TEST(OccupancyGridTest, BadInputIsRejectedAndLeavesTheGridUnchanged) {
  OccupancyGrid g = makeGrid();
  const GridState before = g.exportState();
  const StereoCameraModel cam = smallCamera();
  std::vector<float> disparity(static_cast<std::size_t>(cam.width_px * cam.height_px), 1.0f);
  const Eigen::Isometry3d pose = lookAlongX(Point3(0.1, 0.2, 0.3));

  std::vector<float> wrong_size(disparity.begin(), disparity.end() - 1);
  EXPECT_FALSE(g.integrateDisparity({wrong_size, cam, pose}).isOk());
  Eigen::Isometry3d nan_pose = pose;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(g.integrateDisparity({disparity, cam, nan_pose}).isOk());
  Eigen::Isometry3d inf_pose = pose;
  inf_pose.linear()(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(g.integrateDisparity({disparity, cam, inf_pose}).isOk());
  Eigen::Isometry3d skewed = pose;
  skewed.linear() *= 2.0;
  EXPECT_FALSE(g.integrateDisparity({disparity, cam, skewed}).isOk());
  for (auto breakIt : std::vector<void (*)(StereoCameraModel&)>{
           [](StereoCameraModel& c) { c.focal_px = 0; }, [](StereoCameraModel& c) { c.baseline_m = -1; },
           [](StereoCameraModel& c) { c.cx_px = std::nan(""); }, [](StereoCameraModel& c) { c.cy_px = -3; },
           [](StereoCameraModel& c) { c.min_disparity_px = 5, c.max_disparity_px = 4; },
           [](StereoCameraModel& c) { c.width_px = 0; }}) {
    StereoCameraModel bad = cam;
    breakIt(bad);
    const Result<UpdateReport> r = g.integrateDisparity({disparity, bad, pose});
    EXPECT_FALSE(r.isOk());
    EXPECT_FALSE(r.status().message().empty());
  }
  // A camera outside the finest level: the grid was not scrolled to it.
  EXPECT_FALSE(g.integrateDisparity({disparity, cam, lookAlongX(Point3(30, 0, 0))}).isOk());
  EXPECT_FALSE(g.integratePoints(Point3(std::nan(""), 0, 0), std::vector<Point3>{Point3(1, 1, 1)}).isOk());
  EXPECT_FALSE(g.scrollTo(Point3(0, std::numeric_limits<double>::infinity(), 0)).isOk());
  EXPECT_FALSE(g.scrollTo(Point3(1e12, 0, 0)).isOk());
  EXPECT_FALSE(g.setValue(3, Index3::Zero(), 200).isOk());
  EXPECT_FALSE(g.setValue(1, Index3::Zero(), 200).isOk());  // occluded by level 0
  EXPECT_EQ(g.exportState().cells, before.cells);
  EXPECT_EQ(g.geometry().centreCell(), Index3::Zero());
}

TEST(OccupancyGridTest, NonFinitePointsAreSkippedAndCounted) {
  OccupancyGrid g = makeGrid();
  const std::vector<Point3> points{Point3(1, 0, 0), Point3(std::nan(""), 0, 0),
                                   Point3(0, std::numeric_limits<double>::infinity(), 0)};
  const UpdateReport r = g.integratePoints(Point3(0.1, 0.1, 0.1), points).value();
  EXPECT_EQ(r.rays, 1);
  EXPECT_EQ(r.skipped, 2);
}

TEST(OccupancyGridTest, PointsBeyondTheGridGiveFreeRaysOnly) {
  OccupancyGrid g = makeGrid({8, 8, 8}, 2, 0.5);
  const Point3 origin(0.1, 0.1, 0.1);
  const UpdateReport r = g.integratePoints(origin, std::vector<Point3>{Point3(100.0, 0.1, 0.1)}).value();
  EXPECT_GT(r.cells_updated, 0);
  const grid::Geometry& geo = g.geometry();
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()),
                      [&](const Index3& v) { ASSERT_NE(g.state(l, v), CellState::kOccupied); });
  }
  // The last cell before the outer boundary along the ray is free.
  EXPECT_EQ(g.params().state(g.valueAt(Point3(geo.outerHiM().x() - 0.01, 0.1, 0.1))), CellState::kFree);
}

// A point beyond max_hit_range_m clears its ray up to that range and marks nothing occupied; the cells
// beyond stay unknown; a point within range is a hit as without the range.
TEST(OccupancyGridTest, PointsBeyondTheHitRangeClearTheirRayUpToItOnly) {
  OccupancyGridOptions o = OccupancyGridOptions::multires({32, 32, 16}, 2, 0.25);
  o.max_hit_range_m = 3.0;
  OccupancyGrid g = OccupancyGrid::create(o).value();
  const Point3 origin(0.1, 0.1, 0.1);
  (void)g.integratePoints(origin, std::vector<Point3>{Point3(6.1, 0.1, 0.1), Point3(0.1, 2.1, 0.1)}).value();
  const auto state = [&](const Point3& p) { return g.params().state(g.valueAt(p)); };
  EXPECT_EQ(state(Point3(2.9, 0.1, 0.1)), CellState::kFree);      // before the range along +x
  EXPECT_EQ(state(Point3(3.6, 0.1, 0.1)), CellState::kUnknown);   // beyond it
  EXPECT_EQ(state(Point3(6.1, 0.1, 0.1)), CellState::kUnknown);   // the far point itself
  EXPECT_EQ(state(Point3(0.1, 2.1, 0.1)), CellState::kOccupied);  // 2 m: within range
  o.max_hit_range_m = -1.0;
  EXPECT_FALSE(OccupancyGrid::create(o).isOk());
  o.max_hit_range_m = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(OccupancyGrid::create(o).isOk());
}

// The disparity path (with its skipping of rays to the same end cell) and the point path agree with a
// hit range too, on random images whose points lie on both sides of it.
TEST(OccupancyGridTest, DisparityImageEqualsItsPointCloudWithAHitRange) {
  for (int seed = 0; seed < 20; ++seed) {
    SCOPED_TRACE(seed);
    OccupancyGridOptions o = OccupancyGridOptions::multires({16, 16, 8}, 3, 0.25);
    o.max_hit_range_m = 2.5;
    OccupancyGrid a = OccupancyGrid::create(o).value(), b = OccupancyGrid::create(o).value();
    StereoCameraModel cam = smallCamera();
    cam.width_px = 24;
    cam.height_px = 16;
    cam.focal_px = 24.0;
    cam.cx_px = 11.5;
    cam.cy_px = 7.5;
    std::vector<float> disparity(static_cast<std::size_t>(cam.width_px * cam.height_px));
    auto rng = test::seededRng(500 + seed);
    std::uniform_real_distribution<float> d(0.3f, 6.0f);  // depths 0.4-8 m, the range at 0.96 px
    for (float& x : disparity) x = d(rng);
    // Neighbouring pixels ending in the same cells: runs of equal disparity.
    for (std::size_t i = 1; i < disparity.size(); i += 3) disparity[i] = disparity[i - 1];
    const Eigen::Isometry3d pose = lookAlongX(Point3(0.1, 0.2, 0.3));
    (void)a.integrateDisparity({disparity, cam, pose}).value();
    std::vector<Point3> points;
    for (int v = 0; v < cam.height_px; ++v) {
      for (int u = 0; u < cam.width_px; ++u) {
        const double z = cam.depthM(disparity[static_cast<std::size_t>(v * cam.width_px + u)]);
        points.push_back(pose *
                         Point3((u - cam.cx_px) * z / cam.focal_px, (v - cam.cy_px) * z / cam.focal_px, z));
      }
    }
    (void)b.integratePoints(pose.translation(), points).value();
    ASSERT_EQ(a.exportState().cells, b.exportState().cells);
  }
}

// The filter by its definition, pixel by pixel.
std::vector<float> isolatedFilterReference(const std::vector<float>& d, const StereoCameraModel& cam,
                                           int min_support) {
  std::vector<float> out = d;
  const int w = cam.width_px, h = cam.height_px;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float x = d[v * w + u];
      if (!cam.isValidDisparity(x) || min_support == 0) continue;
      int agree = 0;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int nu = u + du, nv = v + dv;
          if ((du == 0 && dv == 0) || nu < 0 || nv < 0 || nu >= w || nv >= h) continue;
          const float n = d[nv * w + nu];
          agree += cam.isValidDisparity(n) && std::abs(n - x) <= std::max(0.25f, 0.1f * x);
        }
      }
      if (agree < min_support) out[v * w + u] = std::numeric_limits<float>::quiet_NaN();
    }
  }
  return out;
}

void expectSameImage(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE((std::isnan(a[i]) && std::isnan(b[i])) || a[i] == b[i]) << "pixel " << i;
  }
}

TEST(IsolatedDisparityFilter, EqualsItsDefinitionOnRandomImages) {
  StereoCameraModel cam = smallCamera();
  cam.width_px = 20;
  cam.height_px = 14;
  cam.min_disparity_px = 0.25;
  cam.max_disparity_px = 13.6;
  for (int seed = 0; seed < 60; ++seed) {
    SCOPED_TRACE(seed);
    auto rng = test::seededRng(900 + seed);
    std::uniform_real_distribution<float> d(0.0f, 14.0f), u01(0.0f, 1.0f);
    std::vector<float> image(static_cast<std::size_t>(cam.width_px * cam.height_px));
    // Patches of one disparity with noise, NaN holes, and scattered outliers.
    const float base = d(rng);
    for (float& x : image) {
      const float r = u01(rng);
      x = r < 0.1f ? std::numeric_limits<float>::quiet_NaN()
                   : (r < 0.3f ? d(rng) : base + 0.2f * (u01(rng) - 0.5f));
    }
    for (const int support : {0, 1, 2, 3, 8}) {
      std::vector<float> out;
      const int removed = filterIsolatedDisparities(image, cam, support, &out);
      const std::vector<float> want = isolatedFilterReference(image, cam, support);
      expectSameImage(out, want);
      int dropped = 0;
      for (std::size_t i = 0; i < image.size(); ++i) dropped += !std::isnan(image[i]) && std::isnan(want[i]);
      EXPECT_EQ(removed, dropped);
    }
  }
}

TEST(IsolatedDisparityFilter, KeepsOnePixelLinesAndDropsLonePixels) {
  StereoCameraModel cam = smallCamera();  // 8 x 6
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> image(48, nan);
  for (int v = 0; v < 6; ++v) image[v * 8 + 2] = 4.0f + 0.05f * v;  // a vertical line, one pixel wide
  image[1 * 8 + 6] = 1.0f;                                          // a lone pixel
  image[4 * 8 + 5] = 2.0f;                                          // a pair: one neighbour each
  image[4 * 8 + 6] = 2.1f;
  std::vector<float> out;
  // Support 2: the line stays but for its two end pixels (one neighbour each); the lone pixel and the pair
  // go.
  EXPECT_EQ(filterIsolatedDisparities(image, cam, 2, &out), 5);
  for (int v = 1; v < 5; ++v) EXPECT_EQ(out[v * 8 + 2], image[v * 8 + 2]) << v;
  EXPECT_TRUE(std::isnan(out[0 * 8 + 2]));
  EXPECT_TRUE(std::isnan(out[5 * 8 + 2]));
  EXPECT_TRUE(std::isnan(out[1 * 8 + 6]));
  EXPECT_TRUE(std::isnan(out[4 * 8 + 5]));
  EXPECT_TRUE(std::isnan(out[4 * 8 + 6]));
  // Support 1: only the lone pixel goes.
  EXPECT_EQ(filterIsolatedDisparities(image, cam, 1, &out), 1);
  EXPECT_TRUE(std::isnan(out[1 * 8 + 6]));
  EXPECT_EQ(out[0 * 8 + 2], image[0 * 8 + 2]);
}

// With disparity_min_support the grid integrates the filtered image.
TEST(OccupancyGridTest, DisparityMinSupportIntegratesTheFilteredImage) {
  OccupancyGridOptions o = OccupancyGridOptions::multires({16, 16, 8}, 3, 0.25);
  o.disparity_min_support = 2;
  OccupancyGrid a = OccupancyGrid::create(o).value(), b = makeGrid();
  const StereoCameraModel cam = smallCamera();
  std::vector<float> image(48);
  auto rng = test::seededRng(77);
  std::uniform_real_distribution<float> d(0.5f, 2.0f);
  for (float& x : image) x = d(rng);
  const Eigen::Isometry3d pose = lookAlongX(Point3(0.1, 0.2, 0.3));
  const UpdateReport ra = a.integrateDisparity({image, cam, pose}).value();
  std::vector<float> filtered;
  const int removed = filterIsolatedDisparities(image, cam, 2, &filtered);
  ASSERT_GT(removed, 0);
  const UpdateReport rb = b.integrateDisparity({filtered, cam, pose}).value();
  EXPECT_EQ(ra.isolated, removed);
  EXPECT_EQ(ra.skipped, rb.skipped);
  EXPECT_EQ(a.exportState().cells, b.exportState().cells);
  o.disparity_min_support = 9;
  EXPECT_FALSE(OccupancyGrid::create(o).isOk());
}

// hit_guard: an image updates every cell as without it, except the unknown cells next to a hit end cell
// (among its 26 neighbours in its level) that hold no hit end of their own: they stay unknown. Checked
// against that definition (the rays' cells from castRay) on random clouds over random earlier states.
TEST(OccupancyGridTest, HitGuardEqualsItsDefinitionOnRandomClouds) {
  for (int seed = 0; seed < 30; ++seed) {
    SCOPED_TRACE(seed);
    auto rng = test::seededRng(900 + seed);
    OccupancyGridOptions o = OccupancyGridOptions::multires({16, 16, 8}, 3, 0.25);
    OccupancyGrid plain = OccupancyGrid::create(o).value();
    o.hit_guard = true;
    OccupancyGrid guarded = OccupancyGrid::create(o).value();
    const grid::Geometry& geo = plain.geometry();
    const Point3 lo = geo.outerLoM(), hi = geo.outerHiM();
    std::uniform_real_distribution<double> ux(lo.x() - 1.0, hi.x() + 1.0), uy(lo.y() - 1.0, hi.y() + 1.0),
        uz(lo.z() - 1.0, hi.z() + 1.0), near(-1.5, 1.5);
    const auto cloud = [&](int n) {
      std::vector<Point3> points;
      for (int k = 0; k < n; ++k) {
        // Half the points in a cluster (a surface's hits lie next to each other), half anywhere.
        points.push_back(k % 2 ? Point3(ux(rng), uy(rng), uz(rng))
                               : Point3(2.0 + 0.3 * near(rng), near(rng), 0.5 * near(rng)));
      }
      return points;
    };
    const Point3 origin(0.1, 0.2, 0.3);
    // Earlier images, the same for both grids (without the guard), give cells of every state.
    for (int k = 0; k < 3; ++k) {
      const std::vector<Point3> before = cloud(40);
      ASSERT_TRUE(plain.integratePoints(origin, before).isOk());
      ASSERT_TRUE(guarded.importState(plain.exportState()).isOk());
    }
    const OccupancyGrid prior = plain;
    const std::vector<Point3> points = cloud(60);
    (void)plain.integratePoints(origin, points).value();
    const UpdateReport r = guarded.integratePoints(origin, points).value();

    std::map<std::pair<int, std::array<int, 3>>, bool> hit;  // (level, cell) -> is a hit end cell
    for (const Point3& p : points) {
      int level = -1;
      Index3 cell;
      if (castRay(
              geo, o.caster, origin, p, [](int, const Index3&) {}, &level, &cell)) {
        hit[{level, {cell.x(), cell.y(), cell.z()}}] = true;
      }
    }
    std::set<std::pair<int, std::array<int, 3>>> held;
    for (const auto& [key, unused] : hit) {
      const auto& [level, c] = key;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const Index3 n(c[0] + dx, c[1] + dy, c[2] + dz);
            const std::pair<int, std::array<int, 3>> nk{level, {n.x(), n.y(), n.z()}};
            if (geo.isInside(level, n) && !hit.contains(nk) && prior.state(level, n) == CellState::kUnknown)
              held.insert(nk);
          }
    }
    ASSERT_FALSE(held.empty());
    int changed_by_guard = 0;
    for (int l = 0; l < geo.numLevels(); ++l) {
      grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const Index3& v) {
        const bool is_held = held.contains({l, {v.x(), v.y(), v.z()}});
        const std::uint8_t expected = is_held ? prior.value(l, v) : plain.value(l, v);
        ASSERT_EQ(guarded.value(l, v), expected) << "level " << l << " cell " << v.transpose();
        if (is_held && plain.value(l, v) != prior.value(l, v)) ++changed_by_guard;
      });
    }
    EXPECT_GT(changed_by_guard, 0);  // the guard held cells a miss would have changed
    EXPECT_EQ(r.guarded, static_cast<int>(held.size()));
  }
}

// A horizontal card seen nearly edge-on from below, as a fir's branch from flight height: the rays that
// end further along the card pass through the cells it lies in. Without the guard they clear some of
// its cells within 3 m of the camera; with it less than half as many.
TEST(OccupancyGridTest, HitGuardKeepsACardSeenEdgeOn) {
  StereoCameraModel cam;  // 160x120, f = 112 px
  const double card_z = 0.63, cell = 0.15;
  const double card_x0 = 1.0, card_x1 = 4.0, card_half_y = 0.5, wall_x = 4.6;
  const auto run = [&](bool hit_guard, int* free_cells, int* card_cells) {
    OccupancyGridOptions o = OccupancyGridOptions::multires({64, 64, 32}, 1, cell);
    o.hit_guard = hit_guard;
    OccupancyGrid g = OccupancyGrid::create(o).value();
    std::vector<float> disparity(static_cast<std::size_t>(cam.width_px * cam.height_px));
    Point3 at(0.0, 0.0, 0.45);
    for (int frame = 0; frame < 10; ++frame, at.x() += 0.05) {
      const Eigen::Isometry3d pose = lookAlongX(at);
      for (int v = 0; v < cam.height_px; ++v) {
        for (int u = 0; u < cam.width_px; ++u) {
          const Eigen::Vector3d ray_c((u - cam.cx_px) / cam.focal_px, (v - cam.cy_px) / cam.focal_px, 1.0);
          const Eigen::Vector3d d = pose.linear() * ray_c;  // optical depth 1 along it
          double t = (wall_x - at.x()) / d.x();             // a wall behind the card
          if (d.z() > 0.0) {
            const double tc = (card_z - at.z()) / d.z();
            const Point3 p = at + tc * d;
            if (p.x() >= card_x0 && p.x() <= card_x1 && std::abs(p.y()) <= card_half_y && tc < t) t = tc;
          }
          disparity[static_cast<std::size_t>(v * cam.width_px + u)] =
              static_cast<float>(cam.focal_px * cam.baseline_m / t);
        }
      }
      ASSERT_TRUE(g.integrateDisparity({disparity, cam, pose}).isOk());
    }
    *free_cells = *card_cells = 0;
    for (double x = card_x0 + 0.5 * cell; x < at.x() + 3.0; x += cell) {
      for (double y = -card_half_y + 0.5 * cell; y < card_half_y; y += cell) {
        ++*card_cells;
        if (g.params().state(g.valueAt(Point3(x, y, card_z))) == CellState::kFree) ++*free_cells;
      }
    }
  };
  int free_plain = 0, free_guarded = 0, cells = 0;
  run(false, &free_plain, &cells);
  run(true, &free_guarded, &cells);
  EXPECT_GT(cells, 50);
  // Cells hit once and then missed in later images while no neighbour was hit still clear (7 when written).
  EXPECT_GT(free_plain, 0) << "the card's cells cleared without the guard (21 of 119 when written)";
  EXPECT_LE(2 * free_guarded, free_plain) << free_guarded << " of " << cells << " card cells free";
}

// Distance from p to the axis-aligned box [lo, hi].
double boxDistance(const Point3& p, const Point3& lo, const Point3& hi) {
  return (lo - p).cwiseMax(p - hi).cwiseMax(0.0).norm();
}

// The brute-force reference of unseenDistanceM: every active cell of every level that is not free, at its
// own finest cells (those no finer level holds), and the space outside the
// outer window.
double bruteUnseenDistance(const OccupancyGrid& g, const Point3& p, double radius,
                           const std::function<bool(const Point3&)>& free_anyway) {
  const grid::Geometry& geo = g.geometry();
  double best = radius;
  for (int l = 0; l < geo.numLevels(); ++l) {
    const Index3 o = geo.offset(l);
    for (int x = 0; x < geo.dims().x(); ++x)
      for (int y = 0; y < geo.dims().y(); ++y)
        for (int z = 0; z < geo.dims().z(); ++z) {
          const Index3 v = o + Index3(x, y, z);
          if (!geo.isActive(l, v)) continue;
          const CellState s = g.state(l, v);
          if (s == CellState::kFree) continue;
          // v's own finest cells: those the finer level holds are not v's (a partly covered cell).
          const int n = 1 << l;
          const double r0 = geo.finestCellM();
          for (int i = 0; i < n; ++i)
            for (int j = 0; j < n; ++j)
              for (int k = 0; k < n; ++k) {
                const Index3 f = grid::firstChildOf(v, l) + Index3(i, j, k);
                if (geo.ownerLevel(f) != l) continue;
                const Point3 flo = f.cast<double>() * r0;
                if (s == CellState::kUnknown && free_anyway && free_anyway(flo + Point3::Constant(0.5 * r0)))
                  continue;
                best = std::min(best, boxDistance(p, flo, flo + Point3::Constant(r0)));
              }
        }
  }
  const int top = geo.coarsestLevel();
  const Point3 wlo = geo.offset(top).cast<double>() * geo.cellSizeM(top);
  const Point3 whi = wlo + geo.dims().cast<double>() * geo.cellSizeM(top);
  const double inside = std::min((p - wlo).minCoeff(), (whi - p).minCoeff());
  return std::min(best, std::max(0.0, inside));
}

TEST(OccupancyGridTest, UnseenDistanceEqualsBruteForceOnRandomGrids) {
  auto rng = test::seededRng(41);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int cases = 0, bounded = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int levels = 1 + trial % 3;
    OccupancyGrid g = makeGrid({8, 8, 8}, levels, 0.2);
    g.scrollToCentre(Index3(trial % 5 - 2, trial % 3 - 1, trial % 7 - 3));  // off the origin
    const grid::Geometry& geo = g.geometry();
    // Random states: mostly free, some unknown, a few occupied.
    const double p_unknown = 0.05 + 0.1 * unit(rng), p_occupied = 0.02 + 0.05 * unit(rng);
    for (int l = 0; l < levels; ++l)
      for (int x = 0; x < 8; ++x)
        for (int y = 0; y < 8; ++y)
          for (int z = 0; z < 8; ++z) {
            const Index3 v = geo.offset(l) + Index3(x, y, z);
            if (!geo.isActive(l, v)) continue;
            const double u = unit(rng);
            const std::uint8_t value = u < p_occupied ? 200 : u < p_occupied + p_unknown ? kUnknown : 40;
            ASSERT_TRUE(g.setValue(l, v, value));
          }
    const Point3 wlo = geo.offset(levels - 1).cast<double>() * geo.cellSizeM(levels - 1);
    const Point3 extent = Point3::Constant(8 * geo.cellSizeM(levels - 1));
    const Point3 ball_centre = wlo + 0.5 * extent;
    // An exempt ball (a take-off volume) inside the outer window: the reference need not exempt outside.
    const double ball_radius = (0.2 + 0.2 * unit(rng)) * extent.x();
    const std::function<bool(const Point3&)> in_ball = [&](const Point3& q) {
      return (q - ball_centre).norm() <= ball_radius;
    };
    for (int i = 0; i < 50; ++i) {
      // Points over the window and a little beyond it, radii up to a few finest cells.
      const Point3 p =
          wlo - 0.1 * extent + Point3(unit(rng), unit(rng), unit(rng)).cwiseProduct(1.2 * extent);
      const double radius = 1.0 * unit(rng);
      for (const auto* exempt : {static_cast<const std::function<bool(const Point3&)>*>(nullptr), &in_ball}) {
        const std::function<bool(const Point3&)> none;
        const auto& f = exempt != nullptr ? *exempt : none;
        const double got = g.unseenDistanceM(p, radius, f);
        const double want = bruteUnseenDistance(g, p, radius, f);
        ASSERT_NEAR(got, want, 1e-9) << "trial " << trial << " point " << p.transpose() << " radius "
                                     << radius;
        ++cases;
        bounded += got < radius ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(cases, 24 * 50 * 2);
  EXPECT_GT(bounded, cases / 4);  // the cases are not all trivially clear
  EXPECT_LT(bounded, cases);      // nor all blocked
}

TEST(OccupancyGridTest, UnseenDistanceEdgeCases) {
  OccupancyGrid g = makeGrid({8, 8, 8}, 2, 0.2);
  // All unknown: 0 everywhere (p lies in an unknown cell), radius 0 gives 0.
  EXPECT_EQ(g.unseenDistanceM(Point3(0.1, 0.1, 0.1), 0.5), 0.0);
  EXPECT_EQ(g.unseenDistanceM(Point3(0.1, 0.1, 0.1), 0.0), 0.0);
  // Everything exempt: the radius.
  const std::function<bool(const Point3&)> all = [](const Point3&) { return true; };
  EXPECT_DOUBLE_EQ(g.unseenDistanceM(Point3(0.1, 0.1, 0.1), 0.5, all), 0.5);
  // An occupied cell is never exempt: a hit 0.3 m beside p along x.
  const Index3 hit = grid::fineCellOf(Point3(0.5, 0.1, 0.1), g.geometry().finestCellInv());
  ASSERT_TRUE(g.setValue(0, hit, 200));
  EXPECT_NEAR(g.unseenDistanceM(Point3(0.1, 0.1, 0.1), 0.5, all), 0.3, 1e-12);
  // Non-finite input and negative radii: 0 (nothing is vouched for).
  EXPECT_EQ(g.unseenDistanceM(Point3(std::nan(""), 0, 0), 0.5, all), 0.0);
  EXPECT_EQ(g.unseenDistanceM(Point3(0.1, 0.1, 0.1), -1.0, all), 0.0);
}

TEST(OccupancyGridTest, UniformBaselineUsesEwokThresholds) {
  OccupancyGrid g = OccupancyGrid::create(OccupancyGridOptions::uniformBaseline(16, 0.15)).value();
  EXPECT_EQ(g.geometry().numLevels(), 1);
  const Point3 origin(0.01, 0.01, 0.01), end(0.9, 0.01, 0.01);
  (void)g.integratePoints(origin, std::vector<Point3>{end}).value();
  // One hit is log-odds 0.85, not > 0.85: still unknown in ewok's classification.
  EXPECT_EQ(g.params().state(g.valueAt(end)), CellState::kUnknown);
  (void)g.integratePoints(origin, std::vector<Point3>{end}).value();
  EXPECT_EQ(g.params().state(g.valueAt(end)), CellState::kOccupied);
  // One miss is -0.4, not < -0.4; two misses are free.
  EXPECT_EQ(g.params().state(g.valueAt(Point3(0.3, 0.01, 0.01))), CellState::kFree);
}

TEST(OccupancyGridTest, MultiresolutionRejectsThresholdsAwayFrom128) {
  OccupancyGridOptions o = OccupancyGridOptions::multires({16, 16, 8}, 3, 0.15);
  o.params = OccupancyParams::ewokBaseline();
  EXPECT_FALSE(OccupancyGrid::create(o).isOk());
  o.params = OccupancyParams::multires();
  o.params.clamp_min = 130;
  EXPECT_FALSE(OccupancyGrid::create(o).isOk());
}

}  // namespace
}  // namespace scrollgrid::occupancy
