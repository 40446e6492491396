#include "scrollgrid/edt/multires_edt.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <sstream>

#include "scrollgrid/grid/box.h"

namespace scrollgrid::edt {
namespace {

bool sameConfig(const grid::GridConfig& x, const grid::GridConfig& y) {
  return x.num_levels == y.num_levels && x.dims_cells == y.dims_cells && x.finest_cell_m == y.finest_cell_m;
}

bool sameOffsets(const grid::LevelOffsets& x, const grid::LevelOffsets& y, int num_levels) {
  for (int l = 0; l < num_levels; ++l) {
    if (x[l] != y[l]) return false;
  }
  return true;
}

// The cells of a that are not in b, as at most six boxes.
int boxDifference(const grid::Box& a, const grid::Box& b, grid::Box* out) {
  if (a.empty()) return 0;
  const grid::Box i = a.intersect(b);
  if (i.empty()) {
    out[0] = a;
    return 1;
  }
  int n = 0;
  auto add = [&](const grid::Box& x) {
    if (!x.empty()) out[n++] = x;
  };
  add({a.lo, Index3(i.lo.x(), a.hi.y(), a.hi.z())});
  add({Index3(i.hi.x(), a.lo.y(), a.lo.z()), a.hi});
  add({Index3(i.lo.x(), a.lo.y(), a.lo.z()), Index3(i.hi.x(), i.lo.y(), a.hi.z())});
  add({Index3(i.lo.x(), i.hi.y(), a.lo.z()), Index3(i.hi.x(), a.hi.y(), a.hi.z())});
  add({Index3(i.lo.x(), i.lo.y(), a.lo.z()), Index3(i.hi.x(), i.hi.y(), i.lo.z())});
  add({Index3(i.lo.x(), i.lo.y(), i.hi.z()), Index3(i.hi.x(), i.hi.y(), a.hi.z())});
  return n;
}

}  // namespace

std::string EdtOptions::invalidReason() const {
  std::ostringstream why;
  if (!std::isfinite(truncation_m) || truncation_m <= 0.0) {
    why << "truncation_m must be a positive finite number, got " << truncation_m;
  } else if (truncation_m > 1e3) {
    why << "truncation_m must be at most 1000 m, got " << truncation_m;
  } else if (threads < 1 || threads > 64) {
    why << "threads must be 1 to 64, got " << threads;
  }
  return why.str();
}

Status EdtOptions::validate() const {
  const std::string why = invalidReason();
  return why.empty() ? Status::ok() : Status::invalid("edt options: " + why);
}

Result<MultiresEdt> MultiresEdt::create(const grid::GridConfig& config, const EdtOptions& options) {
  if (Status s = options.validate(); !s) return s;
  Result<grid::Geometry> geometry = grid::Geometry::create(config);
  if (!geometry) return geometry.status();
  return MultiresEdt(geometry.value(), options);
}

MultiresEdt::MultiresEdt(const grid::Geometry& geometry, const EdtOptions& options)
    : geometry_(geometry), options_(options) {
  const grid::Geometry& g = geometry_;
  trunc_sq_m2_ = static_cast<float>(options_.truncation_m * options_.truncation_m);
  const int top = g.coarsestLevel();
  const int dil = static_cast<int>(std::ceil(options_.truncation_m / g.cellSizeM(top) - 1e-9));
  dilation_cells_ = {dil, dil, dil};
  dist_sq_.assign(g.totalCells(), trunc_sq_m2_);
  const int cross[3][2] = {{0, 1}, {1, 2}, {0, 2}};
  const int scan_axis[3] = {2, 0, 1};
  for (int pass = 0; pass < 3; ++pass) {
    const std::size_t cols = static_cast<std::size_t>(g.dims()[cross[pass][0]]) * g.dims()[cross[pass][1]];
    columns_[pass].assign(cols, 0);
    indicator_words_[pass] = (g.dims()[scan_axis[pass]] + 63) / 64;
    indicator_[pass].assign(cols * static_cast<std::size_t>(indicator_words_[pass]), 0);
  }
  row_cells_ = static_cast<std::size_t>(g.dims().y()) * g.dims().z();
  if (options_.incremental) {
    row_pad_ = 16;  // one cache line
    const std::size_t padded_cells = padded(g.totalCells());
    dz_sq_.assign(padded_cells, trunc_sq_m2_);
    dzx_sq_.assign(padded_cells, trunc_sq_m2_);
    blocks_.assign(g.cellsPerLevel(), 0);
    track_finite_ = g.numLevels() > 1;
    for (auto& f : finite_) f.assign(track_finite_ ? g.cellsPerLevel() : 0, 0);
  }
  // Scratch bounds: a line has at most L * d vertices; a group has at most
  // sum_j min(2^(top-j), d_b) * min(2^(top-j), d_c) cross-section nodes, each a slab row of d_a floats.
  const Index3& d = g.dims();
  const int max_d = d.maxCoeff();
  std::size_t max_nodes = 0, max_lines = 0;
  for (const auto& bc : cross) {
    std::size_t nodes = 0;
    for (int j = 0; j <= top; ++j) {
      const long long side = 1LL << (top - j);
      nodes +=
          static_cast<std::size_t>(std::min<long long>(side, d[bc[0]]) * std::min<long long>(side, d[bc[1]]));
    }
    max_nodes = std::max(max_nodes, nodes);
    max_lines = std::max(max_lines, nodes);
  }
  // Local rows of the batch x and y passes: per level min(2^(top-j), d_b) rows of d_c * d_a cells.
  std::size_t max_local = 0;
  const int scan[3] = {2, 0, 1}, cb[3] = {0, 1, 0}, cc[3] = {1, 2, 2};
  for (int pass = 1; pass < 3; ++pass) {
    std::size_t off = 0;
    for (int j = 0; j <= top; ++j) {
      local_offset_[pass][j] = static_cast<std::uint32_t>(off);
      const long long rows = std::min<long long>(1LL << (top - j), d[cb[pass]]);
      off += static_cast<std::size_t>(rows) * static_cast<std::size_t>(d[cc[pass]]) *
             static_cast<std::size_t>(d[scan[pass]]);
    }
    max_local = std::max(max_local, off);
  }
  std::size_t pack_cells = 0;
  for (int j = 0; j < top; ++j) {
    pack_cell_base_[j] = static_cast<int>(pack_cells);
    pack_cells += std::size_t{1} << (2 * (top - j));
  }
  const std::size_t max_vertices =
      static_cast<std::size_t>(g.numLevels()) * static_cast<std::size_t>(max_d) + 2;
  workers_.resize(static_cast<std::size_t>(options_.threads));
  for (Worker& w : workers_) {
    w.slab.assign(max_nodes * static_cast<std::size_t>(max_d), trunc_sq_m2_);
    w.local.assign(max_local, trunc_sq_m2_);
    w.lines.resize(max_lines);
    w.in_pack.assign(max_lines, 0);
    w.packs.reserve(max_lines / 2);
    w.pack_cell.assign(pack_cells, -1);
    for (std::vector<double>* v : {&w.env_pos, &w.env_f, &w.env_ep, &w.env_ef, &w.env_eg, &w.l1_fw})
      v->resize(max_vertices);
    w.env_z.resize(max_vertices + 1);
    w.pack_f.resize(4 * max_vertices);
    w.changed_a.assign(static_cast<std::size_t>(max_d), 0);
    w.finite_a.assign(static_cast<std::size_t>(max_d), 0);
    w.marks.assign(static_cast<std::size_t>(max_d), 0);
  }
  if (options_.threads > 1) pool_ = std::make_unique<WorkerPool>(options_.threads);
  for (auto& per_pass : templates_) {
    for (int k = 0; k <= top; ++k) {
      LineTemplate& t = per_pass[k];
      t.level.reserve(max_vertices);
      t.a_mem.reserve(max_vertices);
      t.a_pad.reserve(max_vertices);
      t.coarse_begin.reserve(static_cast<std::size_t>(max_d) + 1);
      t.reach_lo.reserve(max_vertices);
      t.reach_hi.reserve(max_vertices);
      t.a_grid.reserve(max_vertices);
      t.a_coarse.reserve(max_vertices);
      t.pos_m.reserve(max_vertices);
    }
  }
  buildTemplates();
}

void MultiresEdt::adoptGeometry(const grid::LevelOffsets& offsets) {
  const grid::LevelOffsets before = geometry_.offsets();
  geometry_.setCentre(offsets[0] + geometry_.dims() / 2);
  // A pass's templates depend on the offsets along its scan axis only.
  std::array<bool, 3> moved{};
  for (int l = 0; l < geometry_.numLevels(); ++l) {
    for (int ax = 0; ax < 3; ++ax) moved[ax] = moved[ax] || before[l][ax] != geometry_.offset(l)[ax];
  }
  buildTemplates(moved);
}

void MultiresEdt::buildObstacleTable(const occupancy::OccupancyParams& params) {
  for (int v = 0; v < 256; ++v) {
    const occupancy::CellState s = params.state(static_cast<std::uint8_t>(v));
    obstacle_[v] = s == occupancy::CellState::kOccupied ||
                   (options_.unknown_is_obstacle && s == occupancy::CellState::kUnknown);
  }
}

Status MultiresEdt::computeBatch(const occupancy::OccupancyGrid& grid) {
  if (!sameConfig(grid.geometry().config(), geometry_.config())) {
    return Status::invalid("edt: the occupancy grid's configuration differs from the transform's");
  }
  stats_ = {};
  stats_.batch = true;
  if (!sameOffsets(grid.geometry().offsets(), geometry_.offsets(), geometry_.numLevels())) {
    adoptGeometry(grid.geometry().offsets());
  }
  buildObstacleTable(grid.params());
  const std::uint8_t* occ = grid.levelCells(0).data();
  float* out0 = options_.incremental ? dz_sq_.data() : dist_sq_.data();
  float* out1 = options_.incremental ? dzx_sq_.data() : dist_sq_.data();
  if (options_.sparse_batch) {
    // Everything starts at T^2; only blocks within T of an obstacle (then of a finite distance) along
    // the scan axis are scanned. In place when there is one grid.
    // The indicators are all zero here: every pass consumes its marks.
    for (std::vector<float>* v : {&dist_sq_, &dz_sq_, &dzx_sq_})
      std::fill(v->begin(), v->end(), trunc_sq_m2_);
    for (int pass = 0; pass < 2 && track_finite_; ++pass) {
      std::fill(finite_[pass].begin(), finite_[pass].end(), 0);
      for (Worker& w : workers_) w.finite_touched[pass].clear();
    }
    markObstacleBlocks(occ);
    sparse_batch_run_ = true;
    mark_mask_ = false;
    runPass(0, occ, nullptr, out0, true, true);
    runPass(1, nullptr, out0, out1, true, true);
    runPass(2, nullptr, out1, dist_sq_.data(), true, true);
    sparse_batch_run_ = false;
  } else {
    // Dense: every line in full; a group's inputs are all read before any of its outputs is written.
    runPass(0, occ, nullptr, out0, false, false);
    runPass(1, nullptr, out0, out1, false, false);
    runPass(2, nullptr, out1, dist_sq_.data(), false, false);
    if (track_finite_) rebuildFinite();
  }
  if (track_finite_) endUpdateFinite();
  initialised_ = true;
  axis_grids_valid_ = options_.incremental;
  return Status::ok();
}

void MultiresEdt::markDirtyFromScroll(const ScrollStep& step) {
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  grid::Box boxes[6];
  // To coarsest cells, grown by `grow` cells on every side (markBlocks clips them to the new outer
  // window).
  auto markBox = [&](const grid::Box& box, int level, int grow = 0) {
    const int s = top - level;
    markBlocks({Index3(grid::parentOf(box.lo, s).array() - grow),
                Index3(grid::parentOf(Index3(box.hi.array() - 1), s).array() + 1 + grow)});
  };
  for (int l = 0; l < g.numLevels(); ++l) {
    const grid::Box wo = grid::windowBox(step.old_offsets[l], d);
    const grid::Box wn = grid::windowBox(step.new_offsets[l], d);
    // Cells leaving the outer window take their obstacles with them: the blocks next to them (inside
    // the new window) are dirty too. Cells leaving a finer level stay inside, in dirty blocks.
    for (int n = boxDifference(wo, wn, boxes), i = 0; i < n; ++i) markBox(boxes[i], l, l == top ? 1 : 0);
    for (int n = boxDifference(wn, wo, boxes), i = 0; i < n; ++i) markBox(boxes[i], l);
    if (l == 0) continue;
    const grid::Box co = grid::coveredBox(step.old_offsets[l - 1], d).intersect(wo);
    const grid::Box cn = grid::coveredBox(step.new_offsets[l - 1], d).intersect(wn);
    for (int n = boxDifference(co, cn, boxes), i = 0; i < n; ++i) markBox(boxes[i], l);
    for (int n = boxDifference(cn, co, boxes), i = 0; i < n; ++i) markBox(boxes[i], l);
  }
}

Result<ChangeMask> MultiresEdt::update(const occupancy::OccupancyGrid& grid, const MapDelta& delta) {
  if (!options_.incremental) return Status::invalid("edt: update needs EdtOptions::incremental");
  if (!sameConfig(grid.geometry().config(), geometry_.config())) {
    return Status::invalid("edt: the occupancy grid's configuration differs from the transform's");
  }
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  ChangeMask mask;
  mask.coarsest_level = top;
  mask.dims_cells = g.dims();

  // The scrolls must lead from our offsets to the grid's; otherwise recompute everything.
  bool consistent = initialised_ && axis_grids_valid_;
  grid::LevelOffsets cur = g.offsets();
  for (const ScrollStep& step : delta.scrolls) {
    if (!sameOffsets(step.old_offsets, cur, g.numLevels())) consistent = false;
    cur = step.new_offsets;
  }
  if (!sameOffsets(cur, grid.geometry().offsets(), g.numLevels())) consistent = false;
  if (!consistent) {
    if (Status s = computeBatch(grid); !s) return s;
    mask.full = true;
    mask.coarse_offset = geometry_.offset(top);
    return mask;
  }

  stats_ = {};
  if (!delta.scrolls.empty()) adoptGeometry(grid.geometry().offsets());
  buildObstacleTable(grid.params());
  // The indicators are all zero here (every pass consumes its marks), and so is the change mask.
  // A scroll marks its dirty blocks (markDirtyFromScroll) for every pass and the change mask: outputs
  // within T along each scan axis of a dirty block may change.
  for (const ScrollStep& step : delta.scrolls) markDirtyFromScroll(step);
  for (const occupancy::CellChange& ch : delta.changes) {
    if (ch.level < 0 || ch.level >= g.numLevels()) continue;  // from outside: ignore bad levels
    mark(workers_[0], 0, grid::parentOf(ch.cell, top - ch.level));
  }
  const std::uint8_t* occ = grid.levelCells(0).data();
  mark_mask_ = true;
  runPass(0, occ, nullptr, dz_sq_.data(), true, true);
  runPass(1, nullptr, dz_sq_.data(), dzx_sq_.data(), true, true);
  runPass(2, nullptr, dzx_sq_.data(), dist_sq_.data(), true, true);
  mark_mask_ = false;
  if (track_finite_) endUpdateFinite();

  // The change mask in grid order, g = V - coarse_offset; blocks_ is left zero.
  const Index3& o = g.offset(top);
  const Index3& d = g.dims();
  mask.coarse_offset = o;
  mask.blocks.assign(g.cellsPerLevel(), 0);
  // wrapIndex: x, y, z bit fields (the dimensions are powers of two).
  const int z_bits = std::countr_zero(static_cast<unsigned>(d.z())),
            yz_bits = z_bits + std::countr_zero(static_cast<unsigned>(d.y()));
  for (Worker& worker : workers_) {
    for (const std::uint32_t w : worker.block_list) {
      const int wx = static_cast<int>(w >> yz_bits), wy = static_cast<int>((w >> z_bits) & (d.y() - 1)),
                wz = static_cast<int>(w & (d.z() - 1));
      const std::size_t gx = (wx - o.x()) & (d.x() - 1), gy = (wy - o.y()) & (d.y() - 1),
                        gz = (wz - o.z()) & (d.z() - 1);
      mask.blocks[(gx * d.y() + gy) * d.z() + gz] = 1;
      blocks_[w] = 0;
    }
    worker.block_list.clear();
  }
  return mask;
}

double MultiresEdt::distanceM(int level, const Index3& cell) const {
  return std::sqrt(static_cast<double>(squaredDistanceM2(level, cell)));
}

template <class F>
void MultiresEdt::forEachStateRow(F&& f) const {
  const Index3& d = geometry_.dims();
  std::vector<std::uint32_t> z_wrap(static_cast<std::size_t>(d.z()));
  for (int l = 0; l < geometry_.numLevels(); ++l) {
    const Index3& o = geometry_.offset(l);
    for (int z = 0; z < d.z(); ++z)
      z_wrap[static_cast<std::size_t>(z)] = static_cast<std::uint32_t>((o.z() + z) & (d.z() - 1));
    for (int x = 0; x < d.x(); ++x)
      for (int y = 0; y < d.y(); ++y) {
        // The row's slot with z wrapped to 0; z_wrap adds the wrapped z.
        const std::size_t base = geometry_.levelIndex(l, Index3(o.x() + x, o.y() + y, 0));
        f(dist_sq_.data() + base, z_wrap.data(), d.z());
      }
  }
}

DistanceState MultiresEdt::exportState() const {
  DistanceState s;
  s.config = geometry_.config();
  s.offsets = geometry_.offsets();
  s.truncation_m = options_.truncation_m;
  s.distances_m.resize(geometry_.totalCells());
  float* out = s.distances_m.data();
  forEachStateRow([&](const float* row_base, const std::uint32_t* z_wrap, int dz) {
    for (int z = 0; z < dz; ++z) *out++ = std::sqrt(row_base[z_wrap[z]]);
  });
  return s;
}

Status MultiresEdt::importState(const DistanceState& state) {
  if (!sameConfig(state.config, geometry_.config()))
    return Status::invalid("edt import: configuration differs");
  if (state.distances_m.size() != geometry_.totalCells()) return Status::invalid("edt import: wrong size");
  if (state.truncation_m != options_.truncation_m) return Status::invalid("edt import: truncation differs");
  const grid::LevelOffsets expected = geometry_.offsetsFor(state.offsets[0] + geometry_.dims() / 2);
  if (!sameOffsets(expected, state.offsets, geometry_.numLevels())) {
    return Status::invalid("edt import: offsets are not centred");
  }
  for (float v : state.distances_m) {
    if (!std::isfinite(v) || v < 0.0f)
      return Status::invalid("edt import: a distance is negative or not finite");
  }
  adoptGeometry(state.offsets);
  const float t = static_cast<float>(options_.truncation_m);
  const float* in = state.distances_m.data();
  forEachStateRow([&](const float* row_base, const std::uint32_t* z_wrap, int dz) {
    float* row = dist_sq_.data() + (row_base - dist_sq_.data());
    for (int z = 0; z < dz; ++z, ++in) {
      const float m = std::min(*in, t);
      row[z_wrap[z]] = m * m;
    }
  });
  // The per-axis grids are not part of a keyframe: the next update recomputes everything.
  initialised_ = false;
  return Status::ok();
}

std::size_t MultiresEdt::Worker::allocatedBytes() const {
  std::size_t n = (slab.capacity() + local.capacity()) * sizeof(float);
  for (const std::vector<double>* v : {&env_pos, &env_f, &env_z, &env_ep, &env_ef, &env_eg, &l1_fw, &pack_f})
    n += v->capacity() * sizeof(double);
  n += lines.capacity() * sizeof(Line) + packs.capacity() * sizeof(Pack) + pack_cell.capacity() * sizeof(int);
  n += in_pack.capacity() + changed_a.capacity() + finite_a.capacity() + marks.capacity();
  n += (finite_touched[0].capacity() + finite_touched[1].capacity() + block_list.capacity()) *
       sizeof(std::uint32_t);
  return n;
}

std::size_t MultiresEdt::allocatedBytes() const {
  std::size_t n = (dist_sq_.capacity() + dz_sq_.capacity() + dzx_sq_.capacity()) * sizeof(float);
  for (const Worker& w : workers_) n += w.allocatedBytes();
  for (const auto& ind : indicator_) n += ind.capacity() * sizeof(std::uint64_t);
  for (const auto& col : columns_) n += col.capacity();
  for (int pass = 0; pass < 2; ++pass) n += finite_[pass].capacity();
  n += blocks_.capacity();
  for (const auto& per_pass : templates_) {
    for (const LineTemplate& t : per_pass) {
      n += t.level.capacity() + t.a_mem.capacity() * 4 + t.a_pad.capacity() * 4 +
           (t.coarse_begin.capacity() + t.reach_lo.capacity() + t.reach_hi.capacity()) * sizeof(int) +
           t.a_grid.capacity() * 4 + t.a_coarse.capacity() * 4 + t.pos_m.capacity() * 8;
    }
  }
  return n;
}

}  // namespace scrollgrid::edt
