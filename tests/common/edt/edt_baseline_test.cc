// The uniform baseline (one level): exact Felzenszwalb-Huttenlocher, and ewok's bounding-box update.

#include <gtest/gtest.h>

#include "edt_test_util.h"

namespace scrollgrid::edt {
namespace {

using testing::kFree;
using testing::kOcc;

occupancy::OccupancyGrid baselineGrid() {
  auto grid = occupancy::OccupancyGrid::create(occupancy::OccupancyGridOptions::uniformBaseline(32, 0.15));
  SCROLLGRID_CHECK(grid.isOk(), grid.status().message().c_str());
  occupancy::OccupancyGrid g = std::move(grid).value();
  g.scrollToCentre(Index3(16, 16, 16));  // window [0, 4.8) m on every axis
  test::forEachActiveCell(g.geometry(), [&](int l, const Index3& v) { (void)g.setValue(l, v, kFree); });
  return g;
}

// REFERENCE.md: a wall at x = 2.0 m, then a blob at x = 0.8 m. At x = 1.7 m ewok's box update gives
// 0.875 m (it ignores the wall outside the box); the correct value is 0.325 m.
class WallThenBlob : public ::testing::TestWithParam<EwokVariant> {};

TEST_P(WallThenBlob, QueryAtSeventeenDecimetres) {
  occupancy::OccupancyGrid grid = baselineGrid();
  const grid::Geometry& g = grid.geometry();
  const int wall_x = g.cellOf(0, grid::Point3(2.0, 0, 0)).x();
  for (int y = 0; y < 32; ++y)
    for (int z = 0; z < 32; ++z) ASSERT_TRUE(grid.setValue(0, Index3(wall_x, y, z), kOcc).isOk());
  auto sut = MultiresEdt::create(g.config(), {});
  ASSERT_TRUE(sut.isOk());
  ASSERT_TRUE(sut.value().computeBatch(grid).isOk());

  const Index3 blob = g.cellOf(0, grid::Point3(0.8, 2.4, 2.4));
  ASSERT_TRUE(grid.setValue(0, blob, kOcc).isOk());
  const occupancy::CellChange flip{0, blob, kOcc};
  ASSERT_TRUE(sut.value().ewokUpdate(grid, std::span(&flip, 1), GetParam()).isOk());
  const grid::Point3 q(1.7, g.cellCentreM(0, blob).y(), g.cellCentreM(0, blob).z());
  const double want = GetParam() == EwokVariant::kFaithful ? 0.875 : 0.325;
  EXPECT_NEAR(sut.value().distanceAt(q), want, 1e-5);

  // The correct variant equals a batch recompute everywhere.
  if (GetParam() == EwokVariant::kCorrect) {
    auto batch = MultiresEdt::create(g.config(), {});
    ASSERT_TRUE(batch.value().computeBatch(grid).isOk());
    test::forEachActiveCell(g, [&](int l, const Index3& v) {
      ASSERT_NEAR(sut.value().distanceM(l, v), batch.value().distanceM(l, v), 1e-5) << testing::describe(v);
    });
  }
}

INSTANTIATE_TEST_SUITE_P(Ewok, WallThenBlob, ::testing::Values(EwokVariant::kFaithful, EwokVariant::kCorrect),
                         [](const auto& info) {
                           return info.param == EwokVariant::kFaithful ? "Faithful" : "Correct";
                         });

TEST(EwokUpdate, CorrectVariantMatchesBatchAfterRandomFlips) {
  occupancy::OccupancyGrid grid = baselineGrid();
  auto rng = test::seededRng(11);
  testing::fillRandom(&grid, 0.02, 0.0, rng);
  auto sut = MultiresEdt::create(grid.geometry().config(), {});
  ASSERT_TRUE(sut.value().computeBatch(grid).isOk());
  std::uniform_int_distribution<int> cell(0, 31);
  for (int round = 0; round < 20; ++round) {
    std::vector<occupancy::CellChange> flips;
    const Index3 centre(cell(rng), cell(rng), cell(rng));
    for (int i = 0; i < 5; ++i) {
      Index3 v = centre + Index3(cell(rng) % 5, cell(rng) % 5, cell(rng) % 5);
      v = v.cwiseMin(31);
      const std::uint8_t value = grid.value(0, v) == kOcc ? kFree : kOcc;
      ASSERT_TRUE(grid.setValue(0, v, value).isOk());
      flips.push_back({0, v, value});
    }
    ASSERT_TRUE(sut.value().ewokUpdate(grid, flips, EwokVariant::kCorrect).isOk());
    auto batch = MultiresEdt::create(grid.geometry().config(), {});
    ASSERT_TRUE(batch.value().computeBatch(grid).isOk());
    test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
      ASSERT_NEAR(sut.value().distanceM(l, v), batch.value().distanceM(l, v), 1e-5)
          << "round " << round << " cell " << testing::describe(v);
    });
  }
}

TEST(EwokUpdate, RejectsMultiresolution) {
  occupancy::OccupancyGrid grid = testing::makeGrid(Index3(8, 8, 8), 2, 0.15, Index3::Zero());
  auto sut = MultiresEdt::create(grid.geometry().config(), {});
  ASSERT_TRUE(sut.value().computeBatch(grid).isOk());
  EXPECT_FALSE(sut.value().ewokUpdate(grid, {}, EwokVariant::kCorrect).isOk());
}

}  // namespace
}  // namespace scrollgrid::edt
