// Distance patches: a copy of the field kept up to date from the patches of the change masks alone
// equals the transform after every update (so the masks miss no changed cell and the patch order is the
// same on both sides); malformed patches are rejected and leave the copy unchanged.

#include "scrollgrid/edt/distance_patch.h"

#include <optional>

#include <gtest/gtest.h>

#include "edt_test_util.h"

namespace scrollgrid::edt {
namespace {

using testing::kOcc;
using testing::makeEdt;
using testing::makeGrid;

// Active cells of the copy equal the transform's (the only cells a query reads).
int countDifferences(const MultiresEdt& copy, const MultiresEdt& edt) {
  int differences = 0;
  test::forEachActiveCell(edt.geometry(), [&](int l, const Index3& v) {
    const float a = std::sqrt(copy.squaredDistanceM2(l, v)), b = std::sqrt(edt.squaredDistanceM2(l, v));
    if (std::abs(a - b) > 1e-6f) ++differences;
  });
  return differences;
}

// Applies to grid a random scroll (mostly small, sometimes a jump) and up to 8 random flips; returns them.
MapDelta randomStep(occupancy::OccupancyGrid* grid, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> step(-3, 3), jump(-30, 30), kind(0, 9), cell(0, 1 << 20);
  MapDelta delta;
  Index3 c0 = grid->geometry().centreCell();
  c0 += kind(rng) == 0 ? Index3(jump(rng), jump(rng), 0) : Index3(step(rng), step(rng), step(rng) / 2);
  delta.addScroll(grid->scrollToCentre(c0));
  for (int f = 0; f < 8; ++f) {
    const grid::Geometry& g = grid->geometry();
    const int l = cell(rng) % g.numLevels();
    const Index3 v =
        g.cellAtGrid(l, Index3(cell(rng) % g.dims().x(), cell(rng) % g.dims().y(), cell(rng) % g.dims().z()));
    if (!g.isActive(l, v)) continue;
    const std::uint8_t value = cell(rng) % 2 ? kOcc : testing::kFree;
    const occupancy::CellState before = grid->state(l, v);
    EXPECT_TRUE(grid->setValue(l, v, value).isOk());
    if (grid->state(l, v) != before) delta.changes.push_back({static_cast<std::int8_t>(l), v, value});
  }
  return delta;
}

// Per step, `parts` updates (each a random scroll and flips) whose masks are merged (ChangeMask::merge)
// and sent as one patch: the copy follows the transform.
void expectCopyFollows(int parts, std::uint64_t salt) {
  struct Case {
    Index3 dims;
    int levels;
  };
  const Case cases[] = {
      {Index3(16, 16, 8), 1}, {Index3(16, 16, 8), 2}, {Index3(16, 16, 8), 3}, {Index3(8, 8, 8), 4}};
  for (const Case& c : cases) {
    auto rng = test::seededRng(salt++);
    occupancy::OccupancyGrid grid = makeGrid(c.dims, c.levels, 0.15, Index3(2, -5, 1));
    testing::fillRandom(&grid, 0.03, 0.05, rng);
    MultiresEdt edt = makeEdt(grid);
    ASSERT_TRUE(edt.computeBatch(grid).isOk());
    MultiresEdt copy = makeEdt(grid);
    ASSERT_TRUE(copy.importState(edt.exportState()).isOk());
    for (int k = 0; k < 50; ++k) {
      std::optional<ChangeMask> merged;
      for (int part = 0; part < parts; ++part) {
        Result<ChangeMask> mask = edt.update(grid, randomStep(&grid, rng));
        ASSERT_TRUE(mask.isOk()) << mask.status().message();
        ASSERT_FALSE(mask.value().full);
        if (merged) mask.value().merge(*merged);
        merged = std::move(mask).value();
      }
      const std::vector<float> patch = edt.exportPatch(*merged);
      EXPECT_EQ(patch.size(), patchCellCount(edt.geometry(), *merged));
      ASSERT_TRUE(copy.importPatch(edt.geometry().offsets(), *merged, patch).isOk());
      ASSERT_EQ(countDifferences(copy, edt), 0) << "L=" << c.levels << " step " << k;
    }
  }
}

TEST(DistancePatch, CopyFollowsTheTransformThroughRandomFlipsAndScrolls) { expectCopyFollows(1, 700); }

// The EDT service's held runs (a scroll sent ahead, then the image's flips): merged masks, one patch.
TEST(DistancePatch, MergedMasksOfSeveralUpdatesMakeOnePatch) { expectCopyFollows(3, 720); }

TEST(DistancePatch, MergeKeepsBlocksInTheLaterWindowAndFullWins) {
  ChangeMask earlier, later;
  for (ChangeMask* m : {&earlier, &later}) {
    m->coarsest_level = 2;
    m->dims_cells = Index3(4, 3, 2);
    m->blocks.assign(24, 0);
  }
  earlier.coarse_offset = Index3(10, 20, 30);
  later.coarse_offset = Index3(11, 20, 29);  // the window moved +x and -z
  const auto index = [](const Index3& g) { return (g.x() * 3 + g.y()) * 2 + g.z(); };
  earlier.blocks[index(Index3(0, 1, 0))] = 1;  // block (10, 21, 30): left the window along x
  earlier.blocks[index(Index3(2, 2, 1))] = 1;  // block (12, 22, 31): left it along z
  earlier.blocks[index(Index3(3, 0, 0))] = 1;  // block (13, 20, 30): now at (2, 0, 1)
  later.blocks[index(Index3(0, 0, 0))] = 1;
  ChangeMask merged = later;
  merged.merge(earlier);
  EXPECT_EQ(merged.changedBlocks(), 2u);
  EXPECT_TRUE(merged.blocks[index(Index3(0, 0, 0))]);
  EXPECT_TRUE(merged.blocks[index(Index3(2, 0, 1))]);
  EXPECT_TRUE(merged.covers(2, Index3(13, 20, 30)));
  EXPECT_FALSE(merged.full);
  ChangeMask full = earlier;
  full.full = true;
  merged.merge(full);
  EXPECT_TRUE(merged.full);
  EXPECT_TRUE(merged.covers(0, Index3(44, 80, 116)));
  EXPECT_EQ(merged.changedBlocks(), 24u);
}

TEST(DistancePatch, DroppingAPatchLeavesTheCopyBehind) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 3, 0.15, Index3(0, 0, 0));
  auto rng = test::seededRng(9);
  testing::fillRandom(&grid, 0.03, 0.05, rng);
  MultiresEdt edt = makeEdt(grid), copy = makeEdt(grid);
  ASSERT_TRUE(edt.computeBatch(grid).isOk());
  ASSERT_TRUE(copy.importState(edt.exportState()).isOk());
  MapDelta delta;
  delta.addScroll(grid.scrollToCentre(Index3(3, 1, 0)));
  ASSERT_TRUE(grid.setValue(0, Index3(4, 2, 1), kOcc).isOk());
  delta.changes.push_back({0, Index3(4, 2, 1), kOcc});
  Result<ChangeMask> mask = edt.update(grid, delta);
  ASSERT_TRUE(mask.isOk());
  // Only the geometry, not the values: the copy differs (what a consumer must detect by sequence).
  ChangeMask nothing = mask.value();
  std::fill(nothing.blocks.begin(), nothing.blocks.end(), 0);
  ASSERT_TRUE(copy.importPatch(edt.geometry().offsets(), nothing, {}).isOk());
  EXPECT_GT(countDifferences(copy, edt), 0);
}

TEST(DistancePatch, RejectsMalformedPatches) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 2, 0.15, Index3(0, 0, 0));
  MultiresEdt edt = makeEdt(grid), copy = makeEdt(grid);
  ASSERT_TRUE(edt.computeBatch(grid).isOk());
  ASSERT_TRUE(copy.importState(edt.exportState()).isOk());
  MapDelta delta;
  ASSERT_TRUE(grid.setValue(0, Index3(1, 1, 1), kOcc).isOk());
  delta.changes.push_back({0, Index3(1, 1, 1), kOcc});
  Result<ChangeMask> mask = edt.update(grid, delta);
  ASSERT_TRUE(mask.isOk());
  std::vector<float> patch = edt.exportPatch(mask.value());
  ASSERT_FALSE(patch.empty());
  const grid::LevelOffsets& o = edt.geometry().offsets();
  const DistanceState before = copy.exportState();

  std::vector<float> short_patch(patch.begin(), patch.end() - 1);
  EXPECT_FALSE(copy.importPatch(o, mask.value(), short_patch).isOk());
  std::vector<float> nan_patch = patch;
  nan_patch[0] = std::nanf("");
  EXPECT_FALSE(copy.importPatch(o, mask.value(), nan_patch).isOk());
  std::vector<float> negative = patch;
  negative.back() = -1.0f;
  EXPECT_FALSE(copy.importPatch(o, mask.value(), negative).isOk());
  ChangeMask full = mask.value();
  full.full = true;
  EXPECT_FALSE(copy.importPatch(o, full, patch).isOk());
  ChangeMask shifted = mask.value();
  shifted.coarse_offset.x() += 1;
  EXPECT_FALSE(copy.importPatch(o, shifted, patch).isOk());
  grid::LevelOffsets skewed = o;
  skewed[1].y() += 3;  // not centred on one cell
  EXPECT_FALSE(copy.importPatch(skewed, mask.value(), patch).isOk());
  EXPECT_EQ(copy.exportState().distances_m, before.distances_m);
  EXPECT_TRUE(copy.importPatch(o, mask.value(), patch).isOk());
}

}  // namespace
}  // namespace scrollgrid::edt
