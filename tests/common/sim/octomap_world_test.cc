// OctoMap .bt worlds: forest_gen's shared octomaps (leaf counts, bounds, the README's occupied-area row),
// random trees written by octomap and read back (against the tree's own leaves and search()), the dense
// voxelisation, and every kind of bad file refused with the file's name and the reason.

#include "scrollgrid/sim/octomap_world.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include "support/random.h"

#ifndef SCROLLGRID_FOREST_GEN_DIR
#error "SCROLLGRID_FOREST_GEN_DIR (tests/CMakeLists.txt) must name common/sim/data/forest_gen"
#endif

namespace scrollgrid::sim {
namespace {

namespace fs = std::filesystem;

constexpr int kMaps = 10;
constexpr int kDegenerateMap = 6;  // forest6.bt: every leaf occupied (README)

std::string mapPath(int index) {
  return std::string(SCROLLGRID_FOREST_GEN_DIR) + "/octomaps/forest" + std::to_string(index) + ".bt";
}

std::string readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void writeBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

// A box in whole cells of res: {min x, y, z, max x, y, z}, for exact comparisons of box sets.
using CellBox = std::array<long long, 6>;

CellBox cellBox(const Box& b, double res) {
  CellBox c;
  for (int a = 0; a < 3; ++a) {
    c[a] = std::llround(b.min_m[a] / res);
    c[a + 3] = std::llround(b.max_m[a] / res);
  }
  return c;
}

bool inAnyBox(const std::vector<Box>& boxes, const Eigen::Vector3d& p) {
  return std::any_of(boxes.begin(), boxes.end(), [&](const Box& b) { return b.contains(p); });
}

// A temporary directory per test, removed afterwards.
class OctomapFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("scrollgrid_octomap_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------------
// forest_gen's octomaps

// What the files contain (checked here): 0.1 m leaves; bounds exactly [-5, 5] x [-5, 5] x [0, 5] m in
// every map (forest6 too); 176 k-203 k leaves of which 74 k-88 k occupied; occupied leaves at depth 16
// (0.1 m), 15 (0.2 m) and 14 (0.4 m).
TEST(OctomapWorldRead, ForestGenMapsHavePlausibleLeavesBoundsAndResolution) {
  for (int m = 0; m < kMaps; ++m) {
    if (m == kDegenerateMap) continue;
    const Result<OctomapWorld> sut = readOctomap(mapPath(m));
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    const OctomapWorld& w = sut.value();
    EXPECT_DOUBLE_EQ(w.resolution_m, 0.1) << "forest" << m;
    EXPECT_GT(w.leaves, 100'000u) << "forest" << m;
    EXPECT_LT(w.leaves, 300'000u) << "forest" << m;
    EXPECT_GT(w.occupied.size(), 50'000u) << "forest" << m;
    EXPECT_LT(w.occupied.size(), w.leaves / 2) << "forest" << m;
    const double eps = 1e-9;
    EXPECT_NEAR(w.bounds.min_m.x(), -5.0, eps) << "forest" << m;
    EXPECT_NEAR(w.bounds.min_m.y(), -5.0, eps) << "forest" << m;
    EXPECT_NEAR(w.bounds.min_m.z(), 0.0, eps) << "forest" << m;
    EXPECT_NEAR(w.bounds.max_m.x(), 5.0, eps) << "forest" << m;
    EXPECT_NEAR(w.bounds.max_m.y(), 5.0, eps) << "forest" << m;
    EXPECT_NEAR(w.bounds.max_m.z(), 5.0, eps) << "forest" << m;
    for (std::size_t i = 0; i < w.occupied.size(); ++i) {
      const Box& b = w.occupied[i];
      const Eigen::Vector3d edge = b.max_m - b.min_m;
      ASSERT_TRUE((b.min_m.array() >= w.bounds.min_m.array() - eps).all() &&
                  (b.max_m.array() <= w.bounds.max_m.array() + eps).all())
          << "forest" << m << " box " << i << " outside the bounds";
      ASSERT_NEAR(edge.x(), edge.y(), eps) << "forest" << m << " box " << i;
      ASSERT_NEAR(edge.x(), edge.z(), eps) << "forest" << m << " box " << i;
      const double cells = edge.x() / w.resolution_m;  // 1, 2 or 4 here
      ASSERT_TRUE(std::abs(cells - 1.0) < eps || std::abs(cells - 2.0) < eps || std::abs(cells - 4.0) < eps)
          << "forest" << m << " box " << i << " is " << cells << " cells wide";
    }
  }
}

TEST(OctomapWorldRead, BoundsAreTheTreesMetricMinAndMax) {
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(mapPath(0)));
  double lo[3], hi[3];
  tree.getMetricMin(lo[0], lo[1], lo[2]);
  tree.getMetricMax(hi[0], hi[1], hi[2]);
  const OctomapWorld sut = readOctomap(mapPath(0)).value();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sut.bounds.min_m[a], lo[a], 1e-5) << "axis " << a;
    EXPECT_NEAR(sut.bounds.max_m[a], hi[a], 1e-5) << "axis " << a;
  }
  EXPECT_EQ(sut.leaves, tree.getNumLeafNodes());
}

TEST(OctomapWorldRead, DegenerateForest6IsReadAsAllOccupied) {
  const Result<OctomapWorld> sut = readOctomap(mapPath(kDegenerateMap));
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  EXPECT_EQ(sut.value().occupied.size(), sut.value().leaves);
  for (double z_m : {0.6, 1.0, 3.0}) EXPECT_DOUBLE_EQ(occupiedAreaShare(sut.value(), z_m), 1.0) << z_m;
}

// The README's row "the 10 m worlds here at 0.2 trees/m^2 (0.1 m octomaps, mean of 9)". The heights lie on
// layer boundaries; the layer around h is the two voxels touching h (see occupiedAreaShare): the voxel
// above alone gives 2.9 / 4.5 / 9.2 / 14.9 / 24.0 %, the one below alone 2.7 / 3.7 / 8.3 / 14.0 / 23.3 %.
TEST(OctomapAreaShare, MeanOfNineMapsReproducesForestGenReadme) {
  const std::array<double, 5> heights_m = {0.6, 1.0, 1.5, 2.0, 3.0};
  const std::array<double, 5> readme_percent = {3.0, 5.2, 12.7, 21.6, 36.7};
  std::array<double, 5> mean{};
  int maps = 0;
  std::printf("occupied area %% at     0.6 m  1.0 m  1.5 m  2.0 m  3.0 m\n");
  for (int m = 0; m < kMaps; ++m) {
    if (m == kDegenerateMap) continue;
    const OctomapWorld w = readOctomap(mapPath(m)).value();
    std::printf("  forest%d           ", m);
    for (std::size_t h = 0; h < heights_m.size(); ++h) {
      const double percent = 100.0 * occupiedAreaShare(w, heights_m[h]);
      std::printf(" %6.2f", percent);
      mean[h] += percent;
    }
    std::printf("\n");
    ++maps;
  }
  ASSERT_EQ(maps, 9);
  std::printf("  mean of 9         ");
  for (std::size_t h = 0; h < heights_m.size(); ++h) std::printf(" %6.2f", mean[h] / maps);
  std::printf("\n  README            ");
  for (double r : readme_percent) std::printf(" %6.1f", r);
  std::printf("\n");
  for (std::size_t h = 0; h < heights_m.size(); ++h)
    EXPECT_NEAR(mean[h] / maps, readme_percent[h], 0.5) << "at " << heights_m[h] << " m";
}

TEST(OctomapAreaShare, HeightInsideALayerUsesThatLayerOnly) {
  OctomapWorld sut;
  sut.resolution_m = 0.1;
  sut.bounds = Box{{0.0, 0.0, 0.0}, {1.0, 1.0, 1.0}};
  sut.occupied = {Box{{0.0, 0.0, 0.5}, {0.5, 0.2, 0.6}}};  // 10 of the 100 cells, layer 0.5-0.6 m
  EXPECT_NEAR(occupiedAreaShare(sut, 0.55), 0.10, 1e-12);
  EXPECT_NEAR(occupiedAreaShare(sut, 0.5), 0.10, 1e-12);  // boundary: layers 0.4-0.5 and 0.5-0.6
  EXPECT_NEAR(occupiedAreaShare(sut, 0.6), 0.10, 1e-12);  // boundary: layers 0.5-0.6 and 0.6-0.7
  EXPECT_EQ(occupiedAreaShare(sut, 0.45), 0.0);
  EXPECT_EQ(occupiedAreaShare(sut, 0.65), 0.0);
  sut.occupied.push_back(Box{{0.5, 0.5, 0.6}, {1.0, 1.0, 0.7}});  // 25 cells one layer up
  EXPECT_NEAR(occupiedAreaShare(sut, 0.6), 0.35, 1e-12);
  EXPECT_NEAR(occupiedAreaShare(sut, 0.55), 0.10, 1e-12);
  EXPECT_NEAR(occupiedAreaShare(sut, 0.65), 0.25, 1e-12);
}

// ---------------------------------------------------------------------------------------------------
// Oracle: random trees written by octomap, read back

// A random tree at 0.1 m around the origin (negative keys too): scattered voxels with random update
// sequences (some end near the threshold), solid occupied 0.8 m and 0.4 m blocks that prune into coarse
// leaves, and a free block.
octomap::OcTree randomTree(std::uint64_t salt) {
  std::mt19937_64 rng = test::seededRng(salt);
  octomap::OcTree tree(0.1);
  std::uniform_int_distribution<int> xy(-20, 19), z(-4, 15), updates(1, 3);
  std::bernoulli_distribution coin(0.5);
  const auto update = [&](int i, int j, int k, bool occupied) {
    tree.updateNode(octomap::point3d((i + 0.5f) * 0.1f, (j + 0.5f) * 0.1f, (k + 0.5f) * 0.1f), occupied);
  };
  for (int n = 0; n < 3000; ++n) {
    const int i = xy(rng), j = xy(rng), k = z(rng);
    for (int u = updates(rng); u > 0; --u) update(i, j, k, coin(rng));
  }
  const auto block = [&](int i0, int j0, int k0, int edge, bool occupied) {
    for (int i = 0; i < edge; ++i)
      for (int j = 0; j < edge; ++j)
        for (int k = 0; k < edge; ++k) update(i0 + i, j0 + j, k0 + k, occupied);
  };
  std::uniform_int_distribution<int> slot(-3, 2);
  block(8 * slot(rng), 8 * slot(rng), 8, 8, true);
  block(4 * slot(rng), 4 * slot(rng), 20, 4, true);
  block(-16, -16, -8, 4, true);
  block(24, 24, 24, 8, false);
  tree.updateInnerOccupancy();
  return tree;
}

TEST_F(OctomapFiles, OracleRandomTreesReadBackAsTheirOwnLeavesAndSearch) {
  for (std::uint64_t salt = 0; salt < 4; ++salt) {
    octomap::OcTree tree = randomTree(salt);
    const fs::path path = dir_ / ("random" + std::to_string(salt) + ".bt");
    ASSERT_TRUE(tree.writeBinary(path.string()));  // leaves the tree at maximum likelihood, pruned
    const Result<OctomapWorld> read = readOctomap(path.string());
    ASSERT_TRUE(read.isOk()) << read.status().message();
    const OctomapWorld& sut = read.value();
    const double res = 0.1;
    EXPECT_DOUBLE_EQ(sut.resolution_m, res);

    std::vector<CellBox> expected;
    std::size_t leaves = 0, coarse = 0;
    for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
      ++leaves;
      if (!tree.isNodeOccupied(*it)) continue;
      const octomap::point3d c = it.getCoordinate();
      const Eigen::Vector3d centre(c.x(), c.y(), c.z());
      const Eigen::Vector3d half = Eigen::Vector3d::Constant(it.getSize() / 2.0);
      expected.push_back(cellBox(Box{centre - half, centre + half}, res));
      coarse += it.getDepth() < 16 ? 1 : 0;
    }
    ASSERT_GT(coarse, 0u) << "the random tree should hold pruned coarse leaves";
    std::vector<CellBox> actual;
    for (const Box& b : sut.occupied) {
      for (int a = 0; a < 3; ++a) {  // boxes lie exactly on the voxel grid
        ASSERT_NEAR(b.min_m[a] / res, std::round(b.min_m[a] / res), 1e-9);
        ASSERT_NEAR(b.max_m[a] / res, std::round(b.max_m[a] / res), 1e-9);
      }
      actual.push_back(cellBox(b, res));
    }
    EXPECT_EQ(sut.leaves, leaves) << "salt " << salt;
    std::sort(expected.begin(), expected.end());
    std::sort(actual.begin(), actual.end());
    ASSERT_EQ(actual.size(), expected.size()) << "salt " << salt;
    for (std::size_t i = 0; i < actual.size(); ++i)
      ASSERT_EQ(actual[i], expected[i]) << "salt " << salt << " box " << i;

    // Random points (beyond the bounds too) against octree->search().
    std::mt19937_64 rng = test::seededRng(100 + salt);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Eigen::Vector3d lo = (sut.bounds.min_m.array() - 0.3).matrix();
    const Eigen::Vector3d hi = (sut.bounds.max_m.array() + 0.3).matrix();
    for (int n = 0; n < 20000; ++n) {
      const Eigen::Vector3d p = lo + (hi - lo).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      const octomap::OcTreeNode* node = tree.search(p.x(), p.y(), p.z());
      const bool occupied = node != nullptr && tree.isNodeOccupied(node);
      ASSERT_EQ(inAnyBox(sut.occupied, p), occupied)
          << "salt " << salt << " point " << n << " (" << p.transpose() << ")";
    }
  }
}

TEST(OctomapVoxelise, CellsAgreeWithSearchAtTheirCentres) {
  octomap::OcTree tree = randomTree(7);
  std::stringstream bt;
  ASSERT_TRUE(tree.writeBinary(bt));
  const OctomapWorld world = parseOctomap(bt.str(), "random7").value();
  for (double cell_m : {0.1, 0.05, 0.13}) {
    const Box box{(world.bounds.min_m.array() - 0.2).matrix(), (world.bounds.max_m.array() + 0.2).matrix()};
    const Eigen::Vector3i n = voxeliseDims(box, cell_m);
    const std::vector<std::uint8_t> sut = voxelise(world, box, cell_m);
    ASSERT_EQ(sut.size(), static_cast<std::size_t>(n.prod()));
    std::size_t ones = 0;
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const Eigen::Vector3d c = box.min_m + (Eigen::Vector3d(i, j, k).array() + 0.5).matrix() * cell_m;
          const octomap::OcTreeNode* node = tree.search(c.x(), c.y(), c.z());
          const bool occupied = node != nullptr && tree.isNodeOccupied(node);
          const std::uint8_t v = sut[static_cast<std::size_t>(i + n.x() * (j + n.y() * k))];
          ones += v;
          // 0.1 m cells from a box 0.2 m off the grid have their centres on the voxels' centres; the other
          // cell sizes can put a centre within rounding of a voxel face, where both answers are right.
          const bool on_face = ((c / 0.1).array() - (c / 0.1).array().round()).abs().minCoeff() < 1e-9;
          if (!on_face) {
            ASSERT_EQ(v, occupied ? 1 : 0) << cell_m << " m cell (" << i << ", " << j << ", " << k << ")";
          }
        }
    EXPECT_GT(ones, 0u) << cell_m;
  }
}

TEST(OctomapVoxelise, DimsAreCeilOfExtentOverCellAndIndexIsXFastest) {
  EXPECT_EQ(voxeliseDims(Box{{0, 0, 0}, {1.0, 0.5, 0.3}}, 0.1), Eigen::Vector3i(10, 5, 3));
  EXPECT_EQ(voxeliseDims(Box{{0, 0, 0}, {1.0, 0.5, 0.3}}, 0.3), Eigen::Vector3i(4, 2, 1));
  EXPECT_EQ(voxeliseDims(Box{{-5, -5, 0}, {5, 5, 5}}, 0.1), Eigen::Vector3i(100, 100, 50));
  EXPECT_EQ(voxeliseDims(Box{{1, 1, 1}, {1, 2, 0}}, 0.1), Eigen::Vector3i(0, 10, 0));
  OctomapWorld world;
  world.occupied = {Box{{0.2, 0.1, 0.0}, {0.3, 0.2, 0.1}}};  // the one cell (2, 1, 0) of the grid below
  const Box box{{0.0, 0.0, 0.0}, {0.4, 0.3, 0.2}};
  const std::vector<std::uint8_t> sut = voxelise(world, box, 0.1);
  ASSERT_EQ(sut.size(), 4u * 3u * 2u);
  for (std::size_t i = 0; i < sut.size(); ++i) EXPECT_EQ(sut[i], i == 2 + 4 * 1 ? 1 : 0) << "index " << i;
  EXPECT_TRUE(voxelise(world, Box{{0, 0, 0}, {0, 1, 1}}, 0.1).empty());
}

TEST(OctomapVoxelise, CoarseBoxesFillAllTheirCells) {
  OctomapWorld world;
  world.occupied = {Box{{-0.4, -0.4, 0.0}, {0.4, 0.4, 0.8}}};  // one pruned leaf of 8^3 voxels
  const std::vector<std::uint8_t> sut = voxelise(world, Box{{-1, -1, -1}, {1, 1, 1}}, 0.1);
  EXPECT_EQ(std::count(sut.begin(), sut.end(), 1), 8 * 8 * 8);
}

// The share against a dense reference: voxelise's 0.1 m cells of the layers touching z, or-ed.
double denseAreaShare(const OctomapWorld& world, double z_m) {
  const double res = world.resolution_m;
  const double u = z_m / res;
  std::vector<double> layers;
  if (std::abs(u - std::round(u)) < 1e-6) {
    layers = {std::round(u) - 1.0, std::round(u)};
  } else {
    layers = {std::floor(u)};
  }
  std::vector<std::uint8_t> any;
  for (double k : layers) {
    Box slice = world.bounds;
    slice.min_m.z() = k * res;
    slice.max_m.z() = (k + 1.0) * res;
    const std::vector<std::uint8_t> cells = voxelise(world, slice, res);
    if (any.empty()) any.assign(cells.size(), 0);
    for (std::size_t i = 0; i < cells.size(); ++i) any[i] |= cells[i];
  }
  if (any.empty()) return 0.0;
  return static_cast<double>(std::count(any.begin(), any.end(), 1)) / static_cast<double>(any.size());
}

TEST(OctomapAreaShare, AgreesWithDenseLayersOnRandomTreesAndForests) {
  for (std::uint64_t salt = 10; salt < 14; ++salt) {
    octomap::OcTree tree = randomTree(salt);
    std::stringstream bt;
    ASSERT_TRUE(tree.writeBinary(bt));
    const OctomapWorld world = parseOctomap(bt.str(), "random").value();
    for (int step = -6; step <= 34; ++step) {
      const double z_m = 0.05 * step;  // on layer boundaries and at layer centres
      const double sut = occupiedAreaShare(world, z_m);
      ASSERT_NEAR(sut, denseAreaShare(world, z_m), 1e-12) << "salt " << salt << " z " << z_m;
    }
  }
  const OctomapWorld forest = readOctomap(mapPath(0)).value();
  for (double z_m : {0.0, 0.6, 1.0, 1.04, 4.95, 5.0})
    EXPECT_NEAR(occupiedAreaShare(forest, z_m), denseAreaShare(forest, z_m), 1e-12) << z_m;
}

TEST(OctomapAreaShare, HugeCoarseLeafNeedsNoDenseGrid) {
  // A root whose child 0 is one occupied leaf: 3276.8 m wide at 0.1 m, 1.07e9 cells in xy.
  const std::string bt =
      "# Octomap OcTree binary file\nid OcTree\nsize 2\nres 0.1\ndata\n" + std::string("\x02\x00", 2);
  const OctomapWorld sut = parseOctomap(bt, "one leaf").value();
  EXPECT_DOUBLE_EQ(occupiedAreaShare(sut, -1.0), 1.0);
  EXPECT_DOUBLE_EQ(occupiedAreaShare(sut, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(occupiedAreaShare(sut, 0.0), 1.0);  // boundary: the layer below is occupied
}

// ---------------------------------------------------------------------------------------------------
// Bad input: one error naming the file and the reason, never a crash or a partial world

void expectRefused(const fs::path& path, const std::string& reason) {
  const Result<OctomapWorld> sut = readOctomap(path.string());
  ASSERT_FALSE(sut.isOk()) << path << " was read";
  EXPECT_NE(sut.status().message().find(path.string()), std::string::npos) << sut.status().message();
  EXPECT_NE(sut.status().message().find(reason), std::string::npos)
      << "'" << sut.status().message() << "' lacks '" << reason << "'";
}

// The bytes of forest0.bt with its header line `from` replaced by `to`.
std::string withHeaderLine(const std::string& from, const std::string& to) {
  std::string bytes = readBytes(mapPath(0));
  const std::size_t at = bytes.find("\n" + from + "\n");
  EXPECT_NE(at, std::string::npos) << from;
  return bytes.replace(at + 1, from.size(), to);
}

TEST_F(OctomapFiles, ReadFailsOnMissingFileAndDirectory) {
  expectRefused(dir_ / "absent.bt", "no such file");
  expectRefused(dir_, "is a directory");
}

TEST_F(OctomapFiles, ReadFailsOnGarbageAndEmptyFiles) {
  std::mt19937_64 rng = test::seededRng(5);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  writeBytes(dir_ / "garbage.bt", garbage);
  expectRefused(dir_ / "garbage.bt", "not an OctoMap .bt");
  writeBytes(dir_ / "text.bt", "hello\nworld\n");
  expectRefused(dir_ / "text.bt", "not an OctoMap .bt: the first line reads 'hello'");
  writeBytes(dir_ / "empty.bt", "");
  expectRefused(dir_ / "empty.bt", "empty");
}

TEST_F(OctomapFiles, ReadFailsOnEveryTruncation) {
  const std::string bytes = readBytes(mapPath(0));
  const std::size_t data = bytes.find("\ndata\n") + 6;
  std::vector<std::size_t> cuts = {1,
                                   10,
                                   28,
                                   29,
                                   60,
                                   90,
                                   data - 3,
                                   data - 1,
                                   data,
                                   data + 1,
                                   data + 2,
                                   bytes.size() / 2,
                                   bytes.size() - 2,
                                   bytes.size() - 1};
  for (std::size_t cut = 1; cut < bytes.size(); cut += 997) cuts.push_back(cut);
  for (std::size_t cut : cuts) {
    const fs::path path = dir_ / ("cut" + std::to_string(cut) + ".bt");
    writeBytes(path, bytes.substr(0, cut));
    SCOPED_TRACE("cut at byte " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    expectRefused(path, "truncated");
  }
}

TEST_F(OctomapFiles, ReadFailsOnTrailingBytesAndSizeMismatch) {
  writeBytes(dir_ / "trailing.bt", readBytes(mapPath(0)) + "xyz");
  expectRefused(dir_ / "trailing.bt", "3 unexpected bytes after");
  writeBytes(dir_ / "size.bt", withHeaderLine("size 223453", "size 223452"));
  expectRefused(dir_ / "size.bt", "size 223452 differs from the 223453 nodes");
  writeBytes(dir_ / "huge.bt", withHeaderLine("size 223453", "size 4000000000"));
  expectRefused(dir_ / "huge.bt", "needs more than");
  writeBytes(dir_ / "overflow.bt", withHeaderLine("size 223453", "size 99999999999"));
  expectRefused(dir_ / "overflow.bt", "is not a node count");
  writeBytes(dir_ / "negative.bt", withHeaderLine("size 223453", "size -1"));
  expectRefused(dir_ / "negative.bt", "is not a node count");
  writeBytes(dir_ / "zero.bt", withHeaderLine("size 223453", "size 0"));
  expectRefused(dir_ / "zero.bt", "empty (size 0)");
}

TEST_F(OctomapFiles, ReadFailsOnResolutionOutsideZeroToTen) {
  for (const std::string& res : std::vector<std::string>{"0", "-0.1", "10.5", "1e6", "nan", "inf"}) {
    const fs::path path = dir_ / ("res_" + res + ".bt");
    writeBytes(path, withHeaderLine("res 0.1", "res " + res));
    SCOPED_TRACE(res);
    expectRefused(path, "outside (0, 10] m");
  }
  writeBytes(dir_ / "res_text.bt", withHeaderLine("res 0.1", "res 0.1m"));
  expectRefused(dir_ / "res_text.bt", "is not a number");
  writeBytes(dir_ / "res_big.bt", withHeaderLine("res 0.1", "res 1e400"));
  expectRefused(dir_ / "res_big.bt", "is not a number");
  writeBytes(dir_ / "res_ten.bt", withHeaderLine("res 0.1", "res 10"));
  EXPECT_TRUE(readOctomap((dir_ / "res_ten.bt").string()).isOk()) << "10 m is inside (0, 10]";
}

TEST_F(OctomapFiles, ReadFailsOnOtFileAndOtherTreeTypes) {
  octomap::OcTree tree = randomTree(1);
  ASSERT_TRUE(tree.write((dir_ / "full.ot").string()));
  expectRefused(dir_ / "full.ot", "an OctoMap .ot (full-data) file");
  octomap::ColorOcTree color(0.1);
  color.updateNode(octomap::point3d(0.05f, 0.05f, 0.05f), true);
  ASSERT_TRUE(color.writeBinary((dir_ / "color.bt").string()));
  expectRefused(dir_ / "color.bt", "tree type 'ColorOcTree' is not OcTree");
  writeBytes(dir_ / "counting.bt", withHeaderLine("id OcTree", "id CountingOcTree"));
  expectRefused(dir_ / "counting.bt", "tree type 'CountingOcTree'");
}

TEST_F(OctomapFiles, ReadFailsOnMalformedHeaders) {
  writeBytes(dir_ / "no_id.bt", withHeaderLine("id OcTree", "# id removed"));
  expectRefused(dir_ / "no_id.bt", "no 'id' line");
  writeBytes(dir_ / "no_res.bt", withHeaderLine("res 0.1", "# res removed"));
  expectRefused(dir_ / "no_res.bt", "no 'res' line");
  writeBytes(dir_ / "no_size.bt", withHeaderLine("size 223453", "# size removed"));
  expectRefused(dir_ / "no_size.bt", "no 'size' line");
  writeBytes(dir_ / "unknown.bt", withHeaderLine("res 0.1", "resolution 0.1"));
  expectRefused(dir_ / "unknown.bt", "unknown header keyword 'resolution'");
  writeBytes(dir_ / "two_ids.bt", withHeaderLine("res 0.1", "res 0.1\nid OcTree"));
  expectRefused(dir_ / "two_ids.bt", "two 'id' lines");
  writeBytes(dir_ / "data_tail.bt", withHeaderLine("data", "data more"));
  expectRefused(dir_ / "data_tail.bt", "nothing may follow 'data'");
  // Comments and blank lines are allowed, as octomap allows them.
  writeBytes(dir_ / "comments.bt", withHeaderLine("res 0.1", "# a comment\n\nres 0.1"));
  EXPECT_TRUE(readOctomap((dir_ / "comments.bt").string()).isOk());
}

// Hand-made node streams that octomap itself would read without noticing anything wrong.
std::string btFile(std::uint64_t size, const std::string& data) {
  return "# Octomap OcTree binary file\nid OcTree\nsize " + std::to_string(size) + "\nres 0.1\ndata\n" + data;
}

TEST_F(OctomapFiles, ReadFailsOnCorruptNodeStreams) {
  // A chain of inner nodes, child 0 each (bits 1,1 = 0x03), one level deeper than the tree's 16.
  std::string chain;
  for (int d = 0; d < 16; ++d) chain += std::string("\x03\x00", 2);
  chain += std::string("\x02\x00", 2);  // an occupied leaf at depth 17
  writeBytes(dir_ / "deep.bt", btFile(18, chain));
  expectRefused(dir_ / "deep.bt", "deeper than the tree's 16 levels");
  writeBytes(dir_ / "childless.bt", btFile(2, std::string("\x03\x00\x00\x00", 4)));
  expectRefused(dir_ / "childless.bt", "has no children");
  writeBytes(dir_ / "free.bt", btFile(3, std::string("\x05\x00", 2)));  // two free leaves
  expectRefused(dir_ / "free.bt", "no occupied leaf (2 leaves, all free)");
  // The smallest valid tree: a root with one occupied child (bits 0,1), a leaf at depth 1: 3276.8 m wide.
  const Result<OctomapWorld> one = parseOctomap(btFile(2, std::string("\x02\x00", 2)), "one leaf");
  ASSERT_TRUE(one.isOk()) << one.status().message();
  EXPECT_EQ(one.value().occupied.size(), 1u);
  EXPECT_NEAR(one.value().occupied[0].max_m.x() - one.value().occupied[0].min_m.x(), 3276.8, 1e-9);
}

TEST(OctomapParse, ErrorsNameTheGivenName) {
  const Result<OctomapWorld> sut = parseOctomap("junk", "bytes from the wire");
  ASSERT_FALSE(sut.isOk());
  EXPECT_EQ(sut.status().message().rfind("octomap bytes from the wire: not an OctoMap .bt", 0), 0u)
      << sut.status().message();
}

TEST_F(OctomapFiles, ReadFailsOnTreeWithoutOccupiedLeaves) {
  octomap::OcTree tree(0.1);
  for (int i = 0; i < 10; ++i) tree.updateNode(octomap::point3d(0.1f * i, 0.0f, 0.0f), false);
  ASSERT_TRUE(tree.writeBinary((dir_ / "free.bt").string()));
  expectRefused(dir_ / "free.bt", "no occupied leaf");
}

}  // namespace
}  // namespace scrollgrid::sim
