#pragma once
// Structured multiresolution Euclidean distance transform (thesis ch. 4), see docs/EDT.md.
//
// Squared distances in m^2, truncated at T^2, are kept per level in float grids with the occupancy's
// circular layout (grid::Geometry::levelIndex). The transform is separable: an L1 scan along z on the
// occupancy, then lower-envelope (Felzenszwalb-Huttenlocher) scans along x, then y. A scan line starts
// at some level k and runs through all level-k cells of its cross-section and, beyond the level-k
// window, through the coarser ancestors, so it crosses L - k levels; vertex positions, levels and
// indices are precomputed per axis and per k on every update. Lines are processed in groups, one per
// coarsest cross-section cell (finer lines in 2D Morton order); a group's results are merged by
// minimum in a small buffer and then written, so the passes run in place with bounded scratch.
//
// With one level this is an exact Felzenszwalb-Huttenlocher transform: the uniform baseline
// (uniform_baseline.h adds ewok's bounding-box update).

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/base/worker_pool.h"
#include "scrollgrid/edt/map_delta.h"
#include "scrollgrid/grid/box.h"
#include "scrollgrid/grid/geometry.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::edt {

struct EdtOptions {
  double truncation_m = 1.0;         // distances saturate here (the baseline's 1.0 m)
  bool unknown_is_obstacle = false;  // obstacles: occupied cells, and unknown ones too when true
  // Keep the per-axis grids (after z, after x) that the incremental update needs. Without them only
  // computeBatch is available and memory is one float grid.
  bool incremental = true;
  // Batch: scan only where an obstacle (then a finite distance) is within T along the scan axis; the
  // rest is T by construction. False scans every line in full (the plain algorithm, for comparison).
  bool sparse_batch = true;
  // Threads that share each pass (its rows of groups); 1 runs everything on the calling thread. The
  // results are the same for any number.
  int threads = 1;

  std::string invalidReason() const;
  Status validate() const;
};

// Distances in metres of every cell, occluded ones included (their value means nothing), in the
// documented state layout: per level, index (gx * dy + gy) * dz + gz with g = v - o^l.
struct DistanceState {
  grid::GridConfig config;
  grid::LevelOffsets offsets{};
  double truncation_m = 0.0;
  std::vector<float> distances_m;  // num_levels * dx * dy * dz
};

// ewok's bounding-box update of the uniform baseline (REFERENCE.md): the box of the flipped cells grown
// by floor(T / r) cells is recomputed. kFaithful reads only the occupancy inside the box, as ewok does,
// and misses nearer obstacles outside it; kCorrect also reads the T-margin around the box.
enum class EwokVariant : std::uint8_t { kFaithful, kCorrect };

struct UpdateStats {
  long long lines = 0;                       // line segments scanned, all passes
  long long vertices = 0;                    // line vertices gathered, all passes
  std::array<long long, 3> pass_vertices{};  // the same per pass (z, x, y)
  long long filled_blocks = 0;               // incremental: group blocks set to T^2 without a scan
  long long face_filled_blocks = 0;          // the same within T of the outer window's faces
  bool batch = false;                        // the update fell back to (or was) a full recompute
  std::array<double, 3> pass_ms{};           // wall time of the z, x and y passes
};

class MultiresEdt {
 public:
  static Result<MultiresEdt> create(const grid::GridConfig& config, const EdtOptions& options);

  const EdtOptions& options() const { return options_; }
  const grid::Geometry& geometry() const { return geometry_; }
  double truncationM() const { return options_.truncation_m; }
  bool initialised() const { return initialised_; }

  // Recomputes everything from the occupancy (its geometry is adopted). Errors if the grid's
  // configuration differs from this transform's.
  Status computeBatch(const occupancy::OccupancyGrid& grid);
  // Truncated incremental update (thesis 4.3) after the occupancy changed by delta since the last
  // computeBatch or update. Falls back to a batch (mask.full) when not initialised or when the delta's
  // scrolls do not lead from this transform's offsets to the grid's. Needs options().incremental.
  Result<ChangeMask> update(const occupancy::OccupancyGrid& grid, const MapDelta& delta);
  const UpdateStats& lastStats() const { return stats_; }
  // Uniform baseline only (one level, initialised, grid not scrolled since): ewok's box update with
  // Felzenszwalb-Huttenlocher passes z, y, x on the box (uniform_baseline.cc).
  Status ewokUpdate(const occupancy::OccupancyGrid& grid, std::span<const occupancy::CellChange> flipped,
                    EwokVariant variant);

  // --- cell values ---
  float squaredDistanceM2(int level, const Index3& cell) const {
    return dist_sq_[geometry_.levelIndex(level, cell)];
  }
  double distanceM(int level, const Index3& cell) const;
  std::span<const float> levelSquaredM2(int level) const {
    return {dist_sq_.data() + static_cast<std::size_t>(level) * geometry_.cellsPerLevel(),
            geometry_.cellsPerLevel()};
  }

  // --- queries (docs/EDT.md, "Queries") ---
  // Trilinear interpolation of distances over the 8 cell centres of the point's owner level around p;
  // a corner that is not active at that level takes the value of the owner cell of its centre. The
  // truncation distance (gradient zero) outside the outer window.
  double distanceAt(const Point3& p_m) const;
  double distanceAt(const Point3& p_m, Eigen::Vector3d* gradient) const;
  // A lower bound of the distance from p to the volume of the nearest occupied cell (a conservative
  // reading, docs/EDT.md "Lower bound"): distanceAt less sqrt(3)/2 (r_q + r_j + [j > 0] r_j), where r_q is
  // the cell of p's owner level (interpolation), j the finest level whose window holds the whole box of
  // half-width distanceAt(p) around p (the nearest obstacle's cell: its half-diagonal, and the
  // multiresolution error, zero when it lies in the finest level). Not below 0; 0 within a coarsest cell of
  // the outer window's faces and outside it (unknown); NaN for a non-finite p.
  double lowerBoundAt(const Point3& p_m) const;
  // Batch form; gradients may be empty (not computed), else the same size as points.
  void distancesAt(std::span<const Point3> points_m, std::span<double> distances_m,
                   std::span<Eigen::Vector3d> gradients) const;

  // --- state export / import (keyframes) ---
  DistanceState exportState() const;
  Status importState(const DistanceState& state);
  // Distance patches (distance_patch.h): the distances, in metres, of the blocks mask flags after an
  // update; and applying such a patch to a copy that holds the field before the update (its distances
  // only, as importState leaves it), with the offsets after the update.
  std::vector<float> exportPatch(const ChangeMask& mask) const;
  Status importPatch(const grid::LevelOffsets& offsets, const ChangeMask& mask,
                     std::span<const float> distances_m);

  std::size_t allocatedBytes() const;

 private:
  // Per axis and per starting level k: the vertices of a line, sorted by position along the axis.
  struct LineTemplate {
    std::vector<std::int8_t> level;
    std::vector<std::uint32_t> a_mem;    // level base + wrapped scan-axis part of the memory index
    std::vector<std::uint32_t> a_pad;    // the same in the padded per-axis grids (padded())
    std::vector<std::uint32_t> a_grid;   // v - o^j along the scan axis: index into a slab or local row
    std::vector<std::int32_t> a_coarse;  // coarsest-level world coordinate along the scan axis
    std::vector<double> pos_m;           // cell centre along the scan axis, from the outer window's low edge
    // Runs of consecutive vertices of one level: [run_begin[r], run_begin[r + 1]) at run_level[r].
    std::vector<int> run_begin;
    std::vector<int> run_level;
    // Vertices a line of this level writes (docs/EDT.md, "Sharing"): within T of its level's window;
    // for a virtual line (a covered cross-section) also farther than T from the finer window.
    int own_lo = 0, own_hi = 0;
    int virt_lo[2] = {0, 0}, virt_hi[2] = {0, 0};
    // coarse_begin[c]: the first vertex whose coarsest cell is c or later (c from the outer window's low
    // edge, 0..d); [reach_lo[i], reach_hi[i]): the vertices within T of vertex i.
    std::vector<int> coarse_begin;
    std::vector<int> reach_lo, reach_hi;
  };
  struct Line {
    int level = 0;
    bool own = true;   // false: a virtual line of a covered cross-section, for its far cells
    bool leaf = true;  // no finer lines below: its own-level cells are written directly, not merged
    // Bit j (> level): the first line of its level and kind (own) below its level-j ancestor, which
    // resets and writes that ancestor's cells for all of them (the others' ranges are the same).
    std::uint8_t writes_ancestor = 0;
    std::array<std::uint32_t, grid::kMaxLevels> cross_mem{};    // wrapped cross part per level >= level
    std::array<std::uint32_t, grid::kMaxLevels> cross_pad{};    // the same in the padded per-axis grids
    std::array<std::uint32_t, grid::kMaxLevels> cross_slab{};   // slab row start per level >= level
    std::array<std::uint32_t, grid::kMaxLevels> cross_local{};  // row start in local_ (batch x, y passes)
  };
  // Packs of a group (envelope passes): W = 4 (or 2) leaf lines of one level at the same cross b and
  // at cross c (z) W m .. W m + W - 1, whose cells are adjacent in memory, so that processInterval
  // scans them together, one vertex of all W at a time (collectLines).
  struct Pack {
    int level;
    int width;
    std::array<int, 4> lines;
  };
  // What a thread needs to run groups of a pass: the current group's lines and buffers, and what it
  // found for after the pass (finite_ blocks touched, change-mask blocks, counts).
  struct Worker {
    std::vector<Line> lines;   // lines of the current group, Morton order (sized for the largest group)
    std::vector<float> slab;   // merge buffer of the current group
    std::vector<float> local;  // one coarse cross row of the grid, scan axis contiguous (dense batch)
    std::vector<double> env_pos, env_f, env_z, env_ep, env_ef, env_eg;  // envelope scratch
    std::vector<double> l1_fw;                                          // L1 scratch
    std::vector<Pack> packs;
    std::vector<std::uint8_t> in_pack;  // per line: 1 in a pack
    std::vector<int> pack_cell;  // collectLines' scratch: per level below the coarsest, the line of each
                                 // cross cell of the group (from pack_cell_base_)
    std::vector<double> pack_f;  // the pack's inputs, W lanes per vertex
    std::vector<std::uint8_t> changed_a;  // coarse scan-axis cells that changed in the current group
    std::vector<std::uint8_t> finite_a;   // the same with a finite output
    std::vector<std::uint8_t> marks;      // dilated indicator column of the current group
    std::array<std::vector<std::uint32_t>, 2> finite_touched;  // blocks whose finite_ bits 1-2 to clear
    std::vector<std::uint32_t> block_list;                     // blocks newly in the change mask
    UpdateStats stats;                                         // counts only, added to stats_ after each pass
    std::size_t allocatedBytes() const;
  };
  MultiresEdt(const grid::Geometry& geometry, const EdtOptions& options);

  void adoptGeometry(const grid::LevelOffsets& offsets);
  // The line templates of the passes whose scan axis is flagged in `axes`.
  void buildTemplates(std::array<bool, 3> axes = {true, true, true});
  void buildObstacleTable(const occupancy::OccupancyParams& params);
  int collectLines(Worker& wk, int pass, int gb, int gc);
  // Runs one pass over all groups (sparse == false) or over the coarse intervals marked in
  // indicator_[pass], which it consumes (leaves zero). Changed outputs mark pass + 1 (the change mask
  // after the last pass, when mark_mask_).
  void runPass(int pass, const std::uint8_t* occupancy, const float* in, float* out, bool sparse,
               bool compare);
  // Marks the coarsest cells holding an obstacle cell of any level in indicator_[0], dilated along z.
  void markObstacleBlocks(const std::uint8_t* occupancy);
  // Sets every slot of every level inside coarsest cell `block` to T^2 in a per-axis grid.
  void fillBlock(const Index3& block, float* out);
  // Scans the lines of group (gb, gc) for the outputs in coarse cells [a0, a1] along the scan axis
  // whose positions (LineTemplate::pos_m) are in [outputs[0], outputs[1]], reading inputs within T of
  // them, only in coarse cells [inputs[0], inputs[1]] (the others are known to be T^2). fill: every
  // input is T^2; the outputs are set to T^2 without a scan.
  void processInterval(Worker& wk, int pass, int num_lines, int gb, int gc, int a0, int a1,
                       std::array<int, 2> inputs, std::array<double, 2> outputs,
                       const std::uint8_t* occupancy, const float* in, float* out, bool compare, bool local,
                       bool fill);
  // Batch x and y passes: copies the cells of coarse cross row gb between a grid and wk.local, where the
  // scan axis is contiguous (level-major, then cross b, cross c, scan axis).
  void copyRow(int pass, int gb, const float* from, float* to, bool to_local);
  // Marks coarsest cell `coarse` (world coordinates; ignored outside the window) for pass 0-2, or in
  // the change mask (pass 3, listed in wk.block_list). Atomic when several threads run a pass.
  void mark(Worker& wk, int pass, const Index3& coarse);
  // mark() for every coarsest cell of a box (world coordinates, clipped to the window), every pass and
  // the change mask; on the calling thread.
  void markBlocks(const grid::Box& box);
  // finite_ bookkeeping: a written block's flag; the end of an update; a full rebuild (dense batch).
  void setFinite(Worker& wk, int pass, std::size_t block, bool finite);
  void endUpdateFinite();
  void rebuildFinite();
  void markDirtyFromScroll(const ScrollStep& step);
  // Index in the per-axis grids dz_sq_, dzx_sq_ of a levelIndex slot (or of its part along some axes):
  // every x row (dy * dz cells of one level) is followed by kRowPadFloats unused floats, so that the
  // cells of an x line (stride dy * dz floats, a multiple of 4 KB for the usual sizes) do not all fall
  // into one L1 cache set.
  std::size_t padded(std::size_t slot) const { return slot + slot / row_cells_ * row_pad_; }
  float cornerValue(int level, const Index3& cell) const;
  // The state layout (exportState): f(row, z_wrap, dz) for every (level, x, y) grid row in order, with
  // row + z_wrap[z] the slot in dist_sq_ of grid cell z of the row.
  template <class F>
  void forEachStateRow(F&& f) const;

  grid::Geometry geometry_;
  EdtOptions options_;
  float trunc_sq_m2_ = 1.0f;
  std::array<int, 3> dilation_cells_{};  // ceil(T / coarsest cell) per axis (same for all)
  std::array<bool, 256> obstacle_{};
  bool initialised_ = false;
  bool axis_grids_valid_ = false;  // dz_sq_, dzx_sq_ match dist_sq_
  // During a sparse batch: outputs start at T^2 and finite outputs (not changed ones) mark the next pass.
  bool sparse_batch_run_ = false;
  UpdateStats stats_;

  std::vector<float> dist_sq_;  // final squared distances, all levels
  std::vector<float> dz_sq_;    // after the z pass (incremental; padded layout, see padded())
  std::vector<float> dzx_sq_;   // after the x pass (incremental; padded layout)
  std::size_t row_cells_ = 1;   // dy * dz
  std::size_t row_pad_ = 0;     // floats after each x row in dz_sq_, dzx_sq_

  std::array<std::array<LineTemplate, grid::kMaxLevels>, 3> templates_;
  std::array<std::array<std::uint32_t, grid::kMaxLevels>, 3> local_offset_{};  // per pass, per level
  std::array<int, grid::kMaxLevels> pack_cell_base_{};  // Worker::pack_cell, per level below the coarsest
  // The scratch of each thread that runs a pass (EdtOptions::threads), and the threads beyond the
  // calling one.
  std::vector<Worker> workers_;
  std::unique_ptr<WorkerPool> pool_;
  // Coarsest-level indicators (one bit per coarsest cell): which outputs of each pass to recompute,
  // per group column (index wrapped (b, c): b * d_c + c) indicator_words_[pass] 64-bit words along the
  // scan axis (bit: wrapped scan-axis index), so that reading a column touches one or two cache lines;
  // columns_ flags the marked group columns of each pass so that a pass visits only those. blocks_ and
  // block_list_ collect the change mask.
  std::array<std::vector<std::uint64_t>, 3> indicator_;
  std::array<int, 3> indicator_words_{};
  std::array<std::vector<std::uint8_t>, 3> columns_;
  std::vector<std::uint8_t> blocks_;  // the change mask's blocks; Worker::block_list lists them
  bool mark_mask_ = false;
  // Incremental: per block (wrapIndex order), whether the output of pass 0 (dz_sq_) or 1 (dzx_sq_) has a
  // finite value (< T^2) in any cell of the block (bit 0), and whether it had one before the current
  // update (bit 1, see setFinite). A pass whose inputs within T are T^2 in both can skip its scan.
  // Only with several levels: with one, a block is one cell and checking the flags costs about as much
  // as the scan they would save.
  bool track_finite_ = false;
  std::array<std::vector<std::uint8_t>, 2> finite_;
};

}  // namespace scrollgrid::edt
