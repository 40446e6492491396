// The scans of the multiresolution EDT: line templates, groups of lines per coarsest cross-section
// cell, the L1 z kernel, the lower-envelope kernel, and the indicator-driven incremental passes.

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/grid/box.h"

namespace scrollgrid::edt {
namespace {

// Pass 0 scans z with cross-section (x, y); pass 1 scans x across (y, z); pass 2 scans y across (x, z).
// The inner group loop runs over the last cross axis, which is the faster one in memory.
constexpr int kScanAxis[3] = {2, 0, 1};
constexpr int kCrossB[3] = {0, 1, 0};
constexpr int kCrossC[3] = {1, 2, 2};
// The coarse scan-axis cells whose inputs may be finite, for processInterval: all of them.
constexpr std::array<int, 2> kAllInputs = {std::numeric_limits<int>::min(), std::numeric_limits<int>::max()};
// The output positions processInterval computes: all of its interval's.
constexpr std::array<double, 2> kAllOutputs = {-std::numeric_limits<double>::infinity(),
                                               std::numeric_limits<double>::infinity()};

// A pass's group column (index of columns_, and of indicator_ in words) of cross coordinates (vb, vc).
std::size_t groupColumn(const Index3& d, int pass, int vb, int vc) {
  const int b = kCrossB[pass], c = kCrossC[pass];
  return static_cast<std::size_t>(vb & (d[b] - 1)) * d[c] + (vc & (d[c] - 1));
}

Index3 axisVector(int a, int va, int b, int vb, int c, int vc) {
  Index3 v(0, 0, 0);
  v[a] = va;
  v[b] = vb;
  v[c] = vc;
  return v;
}

// Two lanes of a pack (processInterval) as floats and as doubles: native vectors on x86-64 and
// AArch64.
using Lanes2f = float __attribute__((vector_size(8)));
using Lanes2d = double __attribute__((vector_size(16)));

struct Entry {
  long long key;  // cell centre in half-finest-cell units: (2v + 1) * 2^j
  int level;
  int v;
};

}  // namespace

void MultiresEdt::buildTemplates(std::array<bool, 3> axes) {
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  const double half_cell_m = 0.5 * g.finestCellM();
  std::vector<Entry> entries;
  for (int pass = 0; pass < 3; ++pass) {
    const int a = kScanAxis[pass];
    if (!axes[a]) continue;
    const long long outer_lo2 = 2LL * g.fineLo(top)[a];
    for (int k = 0; k <= top; ++k) {
      entries.clear();
      for (int j = k; j <= top; ++j) {
        const int o = g.offset(j)[a];
        for (int v = o; v < o + d[a]; ++v) {
          if (j > k) {
            const int of = g.offset(j - 1)[a];
            if (2 * v >= of && 2 * v + 1 < of + d[a]) continue;  // represented by level j - 1
          }
          entries.push_back({(2LL * v + 1) << j, j, v});
        }
      }
      std::sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) { return x.key < y.key; });
      LineTemplate& t = templates_[pass][k];
      const std::size_t n = entries.size();
      t.level.resize(n);
      t.a_mem.resize(n);
      t.a_pad.resize(n);
      t.a_grid.resize(n);
      t.a_coarse.resize(n);
      t.pos_m.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        const Entry& e = entries[i];
        Index3 cell(0, 0, 0);
        cell[a] = e.v;
        t.level[i] = static_cast<std::int8_t>(e.level);
        t.a_mem[i] = static_cast<std::uint32_t>(static_cast<std::size_t>(e.level) * g.cellsPerLevel() +
                                                g.wrapIndex(cell));
        t.a_pad[i] = static_cast<std::uint32_t>(padded(t.a_mem[i]));
        t.a_grid[i] = static_cast<std::uint32_t>(e.v - g.offset(e.level)[a]);
        t.a_coarse[i] = e.v >> (top - e.level);
        t.pos_m[i] = static_cast<double>(e.key - outer_lo2) * half_cell_m;
      }
      t.run_begin.clear();
      t.run_level.clear();
      for (std::size_t i = 0; i < n; ++i) {
        if (i == 0 || t.level[i] != t.level[i - 1]) {
          t.run_begin.push_back(static_cast<int>(i));
          t.run_level.push_back(t.level[i]);
        }
      }
      t.run_begin.push_back(static_cast<int>(n));
      // Output ranges (docs/EDT.md, "Sharing").
      const double trunc_m = options_.truncation_m, eps = 1e-7;
      auto window = [&](int j, double* lo, double* hi) {
        *lo =
            static_cast<double>((static_cast<long long>(g.offset(j)[a]) << j) * 2 - outer_lo2) * half_cell_m;
        *hi = static_cast<double>((static_cast<long long>(g.offset(j)[a] + d[a]) << j) * 2 - outer_lo2) *
              half_cell_m;
      };
      auto first = [&](auto pred) {
        return static_cast<int>(std::partition_point(t.pos_m.begin(), t.pos_m.end(), pred) - t.pos_m.begin());
      };
      double w_lo, w_hi;
      window(k, &w_lo, &w_hi);
      t.own_lo = first([&](double x) { return x < w_lo - trunc_m - eps; });
      t.own_hi = first([&](double x) { return x <= w_hi + trunc_m + eps; });
      if (k > 0) {
        double f_lo, f_hi;
        window(k - 1, &f_lo, &f_hi);
        t.virt_lo[0] = t.own_lo;
        t.virt_hi[0] = std::max(t.own_lo, first([&](double x) { return x < f_lo - trunc_m + eps; }));
        t.virt_lo[1] = std::min(t.own_hi, first([&](double x) { return x <= f_hi + trunc_m - eps; }));
        t.virt_hi[1] = t.own_hi;
      } else {
        t.virt_lo[0] = t.virt_hi[0] = t.virt_lo[1] = t.virt_hi[1] = 0;
      }
      // Lookup tables that replace binary searches per interval.
      const int oa = g.offset(top)[a];
      t.coarse_begin.resize(static_cast<std::size_t>(d[a]) + 1);
      for (int ca = 0, i = 0; ca <= d[a]; ++ca) {
        while (i < static_cast<int>(n) && t.a_coarse[i] - oa < ca) ++i;
        t.coarse_begin[ca] = i;
      }
      t.reach_lo.resize(n);
      t.reach_hi.resize(n);
      for (int i = 0, lo = 0, hi = 0; i < static_cast<int>(n); ++i) {
        while (t.pos_m[lo] < t.pos_m[i] - trunc_m - eps) ++lo;
        while (hi < static_cast<int>(n) && t.pos_m[hi] <= t.pos_m[i] + trunc_m + eps) ++hi;
        t.reach_lo[i] = lo;
        t.reach_hi[i] = hi;
      }
    }
  }
}

int MultiresEdt::collectLines(Worker& wk, int pass, int gb, int gc) {
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
  const Index3& d = g.dims();
  const int top = g.coarsestLevel();
  int count = 0;
  auto inside = [&](int j, int vb, int vc) {
    const Index3& o = g.offset(j);
    return vb - o[b] >= 0 && vb - o[b] < d[b] && vc - o[c] >= 0 && vc - o[c] < d[c];
  };
  // Depth-first over the cross-section quadtree below the coarsest cell; children in Morton order.
  // wk.lines is sized for the largest group; a line copies its ancestors' cross parts from its parent.
  // Packs (envelope passes only): in a group, level j has 2^(top - j) cells along c, so that cells
  // W m .. W m + W - 1 (W = 4, or 2 when there are only two) hold consecutive wrapped slots (d_c is a
  // power of two), adjacent in memory as c (z) is the fastest axis.
  const bool packing = pass != 0 && top > 0;
  auto visit = [&](auto&& self, int parent, int j, int vb, int vc) -> void {
    const int me = count++;
    Line& line = wk.lines[me];
    const int b_first = std::max(gb * (1 << (top - j)), g.offset(j)[b]);
    line.cross_mem[j] = static_cast<std::uint32_t>(g.wrapIndex(axisVector(a, 0, b, vb, c, vc)));
    line.cross_pad[j] = static_cast<std::uint32_t>(padded(line.cross_mem[j]));
    line.cross_slab[j] = static_cast<std::uint32_t>(me * d[a]);
    line.cross_local[j] = local_offset_[pass][j] +
                          static_cast<std::uint32_t>(((vb - b_first) * d[c] + (vc - g.offset(j)[c])) * d[a]);
    for (int i = j + 1; i <= top; ++i) {
      const Line& up = wk.lines[parent];
      line.cross_mem[i] = up.cross_mem[i];
      line.cross_pad[i] = up.cross_pad[i];
      line.cross_slab[i] = up.cross_slab[i];
      line.cross_local[i] = up.cross_local[i];
    }
    // Every node has a line: its own when not covered, else a virtual one for its far cells.
    const bool covered = j > 0 && inside(j - 1, 2 * vb, 2 * vc) && inside(j - 1, 2 * vb + 1, 2 * vc + 1);
    line.level = j;
    line.own = !covered;
    line.leaf = true;
    wk.in_pack[me] = 0;
    if (j > 0) {
      for (int q = 0; q < 4; ++q) {
        const int cb = 2 * vb + (q & 1), cc = 2 * vc + (q >> 1);
        if (inside(j - 1, cb, cc)) {
          wk.lines[me].leaf = false;
          self(self, me, j - 1, cb, cc);
        }
      }
    }
    if (packing && j < top && line.leaf && line.own) {
      const int s = top - j;
      wk.pack_cell[pack_cell_base_[j] + ((vb - (gb << s)) << s) + (vc - (gc << s))] = me;
    }
  };
  wk.packs.clear();
  if (packing) std::fill(wk.pack_cell.begin(), wk.pack_cell.end(), -1);
  visit(visit, 0, top, gb, gc);
  // A subtree's lines are consecutive: a line is the first of its level and kind below an ancestor
  // when the previous such line has another ancestor there.
  std::array<std::array<int, 2>, grid::kMaxLevels> previous;
  for (auto& p : previous) p = {-1, -1};
  for (int li = 0; li < count; ++li) {
    Line& line = wk.lines[li];
    int& prev = previous[line.level][line.own ? 1 : 0];
    line.writes_ancestor = 0;
    for (int j = line.level + 1; j <= top; ++j) {
      if (prev < 0 || wk.lines[prev].cross_slab[j] != line.cross_slab[j])
        line.writes_ancestor = static_cast<std::uint8_t>(line.writes_ancestor | (1 << j));
    }
    prev = li;
  }
  if (!packing) return count;
  for (int j = 0; j < top; ++j) {
    const int s = top - j, side = 1 << s, width = side >= 4 ? 4 : 2;
    for (int lb = 0; lb < side; ++lb) {
      for (int lc = 0; lc < side; lc += width) {
        const int* l = wk.pack_cell.data() + pack_cell_base_[j] + (lb << s) + lc;
        if (std::find(l, l + width, -1) != l + width) continue;
        Pack pack{j, width, {l[0], l[1], width == 4 ? l[2] : -1, width == 4 ? l[3] : -1}};
        wk.packs.push_back(pack);
        for (int k = 0; k < width; ++k) wk.in_pack[l[k]] = 1;
      }
    }
  }
  return count;
}

void MultiresEdt::mark(Worker& wk, int pass, const Index3& coarse) {
  // Marks are stored undilated; runPass dilates them along its scan axis when it reads them. Pass 3 is
  // the change mask.
  const grid::Geometry& g = geometry_;
  if (!g.isInside(g.coarsestLevel(), coarse)) return;
  const std::size_t w = g.wrapIndex(coarse);
  const bool shared = pool_ != nullptr;  // other threads may mark the same words
  if (pass == 3) {
    const bool listed = shared
                            ? std::atomic_ref<std::uint8_t>(blocks_[w]).exchange(1, std::memory_order_relaxed)
                            : std::exchange(blocks_[w], std::uint8_t{1});
    if (!listed) wk.block_list.push_back(static_cast<std::uint32_t>(w));
    return;
  }
  const Index3& d = g.dims();
  const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
  const std::size_t col = groupColumn(d, pass, coarse[b], coarse[c]);
  const int ia = coarse[a] & (d[a] - 1);
  std::uint64_t& word = indicator_[pass][col * indicator_words_[pass] + (ia >> 6)];
  const std::uint64_t bit = std::uint64_t{1} << (ia & 63);
  if (shared) {
    std::atomic_ref<std::uint64_t>(word).fetch_or(bit, std::memory_order_relaxed);
    std::atomic_ref<std::uint8_t>(columns_[pass][col]).store(1, std::memory_order_relaxed);
  } else {
    word |= bit;
    columns_[pass][col] = 1;
  }
}

void MultiresEdt::markBlocks(const grid::Box& box) {
  // mark() for every cell of the box and pass, by group column: one columns_ flag per column.
  const grid::Geometry& g = geometry_;
  const Index3& d = g.dims();
  const grid::Box cells = box.intersect(grid::windowBox(g.offset(g.coarsestLevel()), d));
  if (cells.empty()) return;
  for (int pass = 0; pass < 3; ++pass) {
    const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
    for (int vb = cells.lo[b]; vb < cells.hi[b]; ++vb) {
      for (int vc = cells.lo[c]; vc < cells.hi[c]; ++vc) {
        const std::size_t col = groupColumn(d, pass, vb, vc);
        std::uint64_t* words = indicator_[pass].data() + col * indicator_words_[pass];
        for (int va = cells.lo[a]; va < cells.hi[a]; ++va) {
          const int ia = va & (d[a] - 1);
          words[ia >> 6] |= std::uint64_t{1} << (ia & 63);
        }
        columns_[pass][col] = 1;
      }
    }
  }
  // The change mask: mark()'s pass 3 without its window test and atomics.
  Worker& wk = workers_[0];
  grid::forEachCell(cells, [&](const Index3& v) {
    const std::size_t w = g.wrapIndex(v);
    if (!std::exchange(blocks_[w], std::uint8_t{1})) wk.block_list.push_back(static_cast<std::uint32_t>(w));
  });
}

void MultiresEdt::setFinite(Worker& wk, int pass, std::size_t w, bool finite) {
  // Bit 0: the block has a finite output now; bit 1: it had one before this update (saved on its
  // first write, bit 2); wk.finite_touched lists the blocks whose bits 1-2 endUpdateFinite clears.
  std::uint8_t& f = finite_[pass][w];
  if (!(f & 4)) {
    wk.finite_touched[pass].push_back(static_cast<std::uint32_t>(w));
    f = static_cast<std::uint8_t>(4 | ((f & 1) << 1));
  }
  f = static_cast<std::uint8_t>((f & ~1) | (finite ? 1 : 0));
}

void MultiresEdt::endUpdateFinite() {
  for (Worker& wk : workers_) {
    for (int pass = 0; pass < 2; ++pass) {
      for (const std::uint32_t w : wk.finite_touched[pass]) finite_[pass][w] &= 1;
      wk.finite_touched[pass].clear();
    }
  }
}

void MultiresEdt::rebuildFinite() {
  // After a dense batch: a block is finite if any slot of its cells holds a finite value (occluded
  // cells too, which only makes the flags conservative).
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  const float* grids[2] = {dz_sq_.data(), dzx_sq_.data()};
  for (int pass = 0; pass < 2; ++pass) {
    std::fill(finite_[pass].begin(), finite_[pass].end(), 0);
    for (Worker& wk : workers_) wk.finite_touched[pass].clear();
    for (int j = 0; j <= top; ++j) {
      const Index3& oj = g.offset(j);
      const std::size_t level = static_cast<std::size_t>(j) * g.cellsPerLevel();
      for (int sx = 0; sx < d.x(); ++sx)
        for (int sy = 0; sy < d.y(); ++sy)
          for (int sz = 0; sz < d.z(); ++sz) {
            if (grids[pass][padded(level + g.wrapIndex(Index3(sx, sy, sz)))] >= trunc_sq_m2_) continue;
            const Index3 v(oj.x() + ((sx - oj.x()) & (d.x() - 1)), oj.y() + ((sy - oj.y()) & (d.y() - 1)),
                           oj.z() + ((sz - oj.z()) & (d.z() - 1)));
            finite_[pass][g.wrapIndex(grid::parentOf(v, top - j))] = 1;
          }
    }
  }
}

void MultiresEdt::runPass(int pass, const std::uint8_t* occupancy, const float* in, float* out, bool sparse,
                          bool compare) {
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
  const int top = g.coarsestLevel();
  const Index3& o = g.offset(top);
  const Index3& d = g.dims();
  const auto t0 = std::chrono::steady_clock::now();
  struct Timer {
    double* ms;
    std::chrono::steady_clock::time_point t0;
    ~Timer() {
      *ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    }
  } timer{&stats_.pass_ms[pass], t0};
  // Memory stride of the scan axis in a per-block array such as finite_ (wrapIndex order: z fastest).
  const std::size_t a_stride = a == 0 ? static_cast<std::size_t>(d.y()) * d.z() : (a == 1 ? d.z() : 1);
  const int words = indicator_words_[pass];
  // One row of groups (cross b = gb): its groups' outputs, marks and finite_ blocks are its own; the
  // marks it sets for the next pass and the change mask are shared (mark()).
  auto row = [&](Worker& wk, int gb) {
    std::uint8_t* columns = columns_[pass].data() + static_cast<std::size_t>(gb & (d[b] - 1)) * d[c];
    // Rows without a marked column have nothing to do (their outputs are T^2 in a sparse batch).
    if (sparse && std::find(columns, columns + d[c], 1) == columns + d[c]) return;
    // The dense x and y passes work on a local copy of the row with the scan axis contiguous; sparse
    // passes gather the few marked lines directly, which is cheaper than copying rows.
    const bool local = !sparse && pass != 0;
    if (local) copyRow(pass, gb, in, wk.local.data(), true);
    for (int gc = o[c]; gc < o[c] + d[c]; ++gc) {
      if (!sparse) {
        const int n = collectLines(wk, pass, gb, gc);
        processInterval(wk, pass, n, gb, gc, o[a], o[a] + d[a] - 1, kAllInputs, kAllOutputs, occupancy, in,
                        out, compare, local, false);
        continue;
      }
      std::uint8_t& column = columns[gc & (d[c] - 1)];
      if (!column) continue;
      column = 0;
      // The marked cells of this column (2), dilated by T along the scan axis (1); the pass consumes
      // its marks.
      const std::size_t col_base = g.wrapIndex(axisVector(a, 0, b, gb, c, gc));
      auto at = [&](int i) {
        return col_base + static_cast<std::size_t>((o[a] + i) & (d[a] - 1)) * a_stride;
      };
      const int dil = dilation_cells_[a];
      const double trunc_m = options_.truncation_m, coarse_m = g.finestCellM() * (1 << top);
      std::uint64_t* bits = indicator_[pass].data() + groupColumn(d, pass, gb, gc) * words;
      // The group's lines, collected when an interval needs them (an x-pass fill does not).
      int n = -1;
      auto groupLines = [&] {
        if (n < 0) n = collectLines(wk, pass, gb, gc);
        return n;
      };
      // A run [i, e] of marked (2) and dilated (1) cells.
      auto scanRun = [&](int i, int e) {
        // An envelope pass whose inputs within T are T^2, before and after this update, keeps T^2
        // outputs: only the marked cells are written (those whose slot or line changed), without a
        // scan. Near the outer window's faces the cells within T beyond a face are read through the
        // wrapped slot: an input that left the window with the scroll had that slot, so the slot's
        // flag from before this update (bit 1) covers it; one beyond the other face was not in the
        // window before or after (the slot's flags only make the check more conservative).
        bool fill = false;
        if (pass != 0 && track_finite_) {
          const std::uint8_t* fin = finite_[pass - 1].data();
          fill = true;
          for (int k = i - dil; k <= e + dil && fill; ++k) fill = (fin[at(k)] & 3) == 0;
        }
        if (!fill) {
          // Only the outputs within T of a marked cell can change: those of the dilated cells farther
          // than T from every marked one keep their values.
          int first_mark = i, last_mark = e;
          while (wk.marks[first_mark] != 2) ++first_mark;
          while (wk.marks[last_mark] != 2) --last_mark;
          const std::array<double, 2> outputs = {first_mark * coarse_m - trunc_m - 1e-6,
                                                 (last_mark + 1) * coarse_m + trunc_m + 1e-6};
          processInterval(wk, pass, groupLines(), gb, gc, o[a] + i, o[a] + e, kAllInputs, outputs, occupancy,
                          in, out, compare, local, false);
        } else {
          if (i - dil < 0 || e + dil >= d[a]) {
            for (int k = i; k <= e; ++k) wk.stats.face_filled_blocks += wk.marks[k] == 2 ? 1 : 0;
          }
          if (pass == 1) {
            // x pass: every slot of the marked blocks, of every level, is set to T^2 (occluded cells too,
            // which no line reads), without collecting the group's lines.
            for (int k = i; k <= e; ++k) {
              if (wk.marks[k] != 2) continue;
              const Index3 block = axisVector(a, o[a] + k, b, gb, c, gc);
              fillBlock(block, out);
              wk.stats.filled_blocks += 1;
              setFinite(wk, pass, g.wrapIndex(block), false);
            }
          } else {
            processInterval(wk, pass, groupLines(), gb, gc, o[a] + i, o[a] + e, kAllInputs, kAllOutputs,
                            nullptr, in, out, compare, local, true);
          }
        }
      };
      int first = 0, last = d[a] - 1, first_mark, last_mark;
      if (words == 1) {
        // Along the window (bit i: window cell i) by rotation, dilated by shifts.
        const int shift = o[a] & (d[a] - 1);
        const std::uint64_t all = d[a] == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << d[a]) - 1;
        const std::uint64_t raw = bits[0];
        bits[0] = 0;
        const std::uint64_t marked = shift == 0 ? raw : ((raw >> shift) | (raw << (d[a] - shift))) & all;
        std::uint64_t runs = marked;
        for (int k = 1; k <= dil; ++k) runs |= (marked << k) | (marked >> k);
        runs &= all;
        for (std::uint64_t r = runs; r != 0; r &= r - 1) {
          const int i = std::countr_zero(r);
          wk.marks[i] = (marked >> i) & 1 ? 2 : 1;
        }
        if (!sparse_batch_run_) {
          while (runs != 0) {
            const int i = std::countr_zero(runs);
            const int len = std::countr_one(runs >> i);
            scanRun(i, i + len - 1);
            runs = len + i == 64 ? 0 : runs & ~(((std::uint64_t{1} << len) - 1) << i);
          }
          continue;
        }
        first = std::countr_zero(runs);
        last = 63 - std::countl_zero(runs);
        first_mark = std::countr_zero(marked);
        last_mark = 63 - std::countl_zero(marked);
      } else {
        int prev_mark = -1000000000;
        for (int i = 0; i < d[a]; ++i) {
          const int ia = (o[a] + i) & (d[a] - 1);
          const bool m = (bits[ia >> 6] >> (ia & 63)) & 1;
          if (m) {
            for (int k = std::max(0, std::max(prev_mark + dil + 1, i - dil)); k < i; ++k) wk.marks[k] = 1;
            prev_mark = i;
          }
          wk.marks[i] = m ? 2 : (i - prev_mark <= dil ? 1 : 0);
        }
        std::fill(bits, bits + words, 0);
        if (!sparse_batch_run_) {
          for (int i = 0; i < d[a];) {
            if (!wk.marks[i]) {
              ++i;
              continue;
            }
            int e = i;
            while (e + 1 < d[a] && wk.marks[e + 1]) ++e;
            scanRun(i, e);
            i = e + 1;
          }
          continue;
        }
        while (!wk.marks[first]) ++first;
        while (!wk.marks[last]) --last;
        first_mark = first;
        last_mark = last;
        while (wk.marks[first_mark] != 2) ++first_mark;
        while (wk.marks[last_mark] != 2) --last_mark;
      }
      // A sparse batch: one interval from the first to the last marked cell, so that in-place outputs
      // are never read again as inputs of a later interval of the same group. Unmarked cells have T^2
      // inputs (no obstacle for the z pass): only the marked ones are read.
      const std::array<int, 2> inputs = {o[a] + first_mark, o[a] + last_mark};
      processInterval(wk, pass, groupLines(), gb, gc, o[a] + first, o[a] + last, inputs, kAllOutputs,
                      occupancy, in, out, compare, local, false);
    }
    if (local) copyRow(pass, gb, wk.local.data(), out, false);
  };
  if (!pool_) {
    for (int gb = o[b]; gb < o[b] + d[b]; ++gb) row(workers_[0], gb);
  } else {
    std::atomic<int> next{0};
    pool_->run([&](int k) {
      for (int r = next.fetch_add(1); r < d[b]; r = next.fetch_add(1)) row(workers_[k], o[b] + r);
    });
  }
  for (Worker& wk : workers_) {
    stats_.lines += std::exchange(wk.stats.lines, 0);
    stats_.vertices += std::exchange(wk.stats.vertices, 0);
    stats_.pass_vertices[pass] += std::exchange(wk.stats.pass_vertices[pass], 0);
    stats_.filled_blocks += std::exchange(wk.stats.filled_blocks, 0);
    stats_.face_filled_blocks += std::exchange(wk.stats.face_filled_blocks, 0);
  }
}

void MultiresEdt::fillBlock(const Index3& block, float* out) {
  // The cells of every level inside coarsest cell `block`, clipped to the level's window; out is a
  // per-axis grid (padded()).
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  for (int j = 0; j <= top; ++j) {
    const int s = top - j;
    const Index3& oj = g.offset(j);
    Index3 lo, hi;
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = std::max(block[ax] << s, oj[ax]);
      hi[ax] = std::min((block[ax] + 1) << s, oj[ax] + d[ax]);
    }
    for (int x = lo.x(); x < hi.x(); ++x)
      for (int y = lo.y(); y < hi.y(); ++y)
        for (int z = lo.z(); z < hi.z(); ++z) out[padded(g.levelIndex(j, Index3(x, y, z)))] = trunc_sq_m2_;
  }
}

void MultiresEdt::markObstacleBlocks(const std::uint8_t* occupancy) {
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  int threshold = 256;  // obstacle iff value >= threshold (the state thresholds are monotone)
  for (int v = 255; v >= 0 && obstacle_[v]; --v) threshold = v;
  if (threshold > 255) return;
  const std::uint8_t thr = static_cast<std::uint8_t>(threshold);
  for (int j = 0; j <= top; ++j) {
    const Index3& oj = g.offset(j);
    const int s = top - j;
    const std::uint8_t* level = occupancy + static_cast<std::size_t>(j) * g.cellsPerLevel();
    for (int sx = 0; sx < d.x(); ++sx) {
      const int vx = oj.x() + ((sx - oj.x()) & (d.x() - 1));
      for (int sy = 0; sy < d.y(); ++sy) {
        const std::uint8_t* col = level + g.wrapIndex(Index3(sx, sy, 0));
        std::uint8_t mx = 0;
        for (int sz = 0; sz < d.z(); ++sz) mx = std::max(mx, col[sz]);
        if (mx < thr) continue;
        const int vy = oj.y() + ((sy - oj.y()) & (d.y() - 1));
        int last_block = std::numeric_limits<int>::min();  // the column's cells share their block's x, y
        for (int sz = 0; sz < d.z(); ++sz) {
          if (col[sz] < thr) continue;
          const Index3 v(vx, vy, oj.z() + ((sz - oj.z()) & (d.z() - 1)));
          if ((v.z() >> s) == last_block || !g.isActive(j, v)) continue;  // occluded cells hold stale values
          last_block = v.z() >> s;
          mark(workers_[0], 0, grid::parentOf(v, s));
        }
      }
    }
  }
}

void MultiresEdt::copyRow(int pass, int gb, const float* from, float* to, bool to_local) {
  // to_local: grid `from` -> local row `to`; else local row `from` -> grid `to`.
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  for (int j = 0; j <= top; ++j) {
    const int lo = std::max(gb * (1 << (top - j)), g.offset(j)[b]);
    const int hi = std::min((gb + 1) * (1 << (top - j)), g.offset(j)[b] + d[b]);
    const Index3& oj = g.offset(j);
    const std::size_t level_base = static_cast<std::size_t>(j) * g.cellsPerLevel();
    const std::size_t loc_off = local_offset_[pass][j];
    for (int vb = lo; vb < hi; ++vb) {
      for (int ag = 0; ag < d[a]; ++ag) {
        // The cross axis c (z) is contiguous in the grid: one run per (scan, b) cell, split at the wrap.
        const std::size_t base = level_base + g.wrapIndex(axisVector(a, oj[a] + ag, b, vb, c, 0));
        const std::size_t row = static_cast<std::size_t>(vb - lo) * d[c] * d[a] + ag;
        const int c0 = oj[c] & (d[c] - 1);
        for (int cg = 0; cg < d[c]; ++cg) {
          // The x pass's grids are both per-axis grids (padded); the y pass reads one, writes dist_sq_.
          const std::size_t slot = base + ((c0 + cg) & (d[c] - 1));
          const std::size_t gi = options_.incremental && (pass == 1 || to_local) ? padded(slot) : slot;
          const std::size_t li = row + static_cast<std::size_t>(cg) * d[a];
          if (to_local) {
            to[loc_off + li] = from[gi];
          } else {
            to[gi] = from[loc_off + li];
          }
        }
      }
    }
  }
}

void MultiresEdt::processInterval(Worker& wk, int pass, int num_lines, int gb, int gc, int a0, int a1,
                                  std::array<int, 2> inputs, std::array<double, 2> outputs,
                                  const std::uint8_t* occupancy, const float* in, float* out, bool compare,
                                  bool local, bool fill) {
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass];
  const int top = g.coarsestLevel();
  const int oa = g.offset(top)[a];
  const double trunc_m = options_.truncation_m;
  const double eps = 1e-7;
  const float t2 = trunc_sq_m2_;
  const int d_a = g.dims()[a];
  // The per-axis grids (the z pass's output, the x pass's input and output, the y pass's input) are
  // padded (padded()); the occupancy and the final distances are not.
  const bool in_pad = options_.incremental && pass >= 1, out_pad = options_.incremental && pass <= 1;
  auto inCross = [&](const Line& line, int j) { return in_pad ? line.cross_pad[j] : line.cross_mem[j]; };
  auto inA = [&](const LineTemplate& t) { return in_pad ? t.a_pad.data() : t.a_mem.data(); };
  auto outCross = [&](const Line& line, int j) { return out_pad ? line.cross_pad[j] : line.cross_mem[j]; };
  auto outA = [&](const LineTemplate& t) { return out_pad ? t.a_pad.data() : t.a_mem.data(); };

  // Vertex ranges per level and kind (0 own, 1-2 virtual): {out_lo, out_hi, in_lo, in_hi}.
  struct Range {
    int out_lo, out_hi, in_lo, in_hi;
  };
  std::array<std::array<Range, 3>, grid::kMaxLevels> ranges;
  std::array<std::uint8_t, grid::kMaxLevels> have{};
  const bool clipped = outputs != kAllOutputs;
  auto rangesFor = [&](int k) -> const std::array<Range, 3>& {
    if (have[k]) return ranges[k];
    have[k] = 1;
    const LineTemplate& t = templates_[pass][k];
    auto coarseBegin = [&](long long va) { return t.coarse_begin[std::clamp<long long>(va - oa, 0, d_a)]; };
    const int c_lo = coarseBegin(a0), c_hi = coarseBegin(a1 + 1LL);
    const int in_c_lo = coarseBegin(inputs[0]), in_c_hi = coarseBegin(inputs[1] + 1LL);
    const int seg_lo[3] = {t.own_lo, t.virt_lo[0], t.virt_lo[1]};
    const int seg_hi[3] = {t.own_hi, t.virt_hi[0], t.virt_hi[1]};
    // The outputs at positions in `outputs` (partition points of the sorted positions).
    const auto pb = t.pos_m.begin();
    const int p_lo =
        clipped ? static_cast<int>(std::lower_bound(pb + c_lo, pb + c_hi, outputs[0]) - pb) : c_lo;
    const int p_hi =
        clipped ? static_cast<int>(std::upper_bound(pb + p_lo, pb + c_hi, outputs[1]) - pb) : c_hi;
    for (int q = 0; q < 3; ++q) {
      Range& r = ranges[k][q];
      r.out_lo = std::max(seg_lo[q], p_lo);
      r.out_hi = std::min(seg_hi[q], p_hi);
      if (r.out_lo >= r.out_hi) {
        r = {0, 0, 0, 0};
        continue;
      }
      r.in_lo = std::max(t.reach_lo[r.out_lo], in_c_lo);
      r.in_hi = t.reach_hi[r.out_hi - 1];
      r.in_hi = std::max(r.in_lo, std::min(r.in_hi, in_c_hi));
    }
    return ranges[k];
  };
  // Calls fn(level, begin, end) for the runs of one level covering [lo, hi).
  auto forRuns = [](const LineTemplate& t, int lo, int hi, auto&& fn) {
    const int nr = static_cast<int>(t.run_level.size());
    const int* begin = t.run_begin.data();
    int r = 0;
    while (r < nr && begin[r + 1] <= lo) ++r;
    for (; r < nr && begin[r] < hi; ++r)
      fn(t.run_level[r], std::max(lo, begin[r]), std::min(hi, begin[r + 1]));
  };

  // Calls fn(line, t, level, begin, end) for every run of output vertices of the group's lines (own
  // or virtual ranges), or only for the merged ones (shared cells, written through the merge buffer);
  // an ancestor's cells once per level and kind of line below it (Line::writes_ancestor).
  auto forOutputRuns = [&](bool merged_only, auto&& fn) {
    for (int li = 0; li < num_lines; ++li) {
      const Line& line = wk.lines[li];
      if (merged_only && line.leaf && line.writes_ancestor == 0) continue;
      const LineTemplate& t = templates_[pass][line.level];
      const auto& rs = rangesFor(line.level);
      for (int q = line.own ? 0 : 1; q < (line.own ? 1 : 3); ++q) {
        forRuns(t, rs[q].out_lo, rs[q].out_hi, [&](int j, int b, int e) {
          if (merged_only && line.leaf && j == line.level) return;            // written directly
          if (j != line.level && !((line.writes_ancestor >> j) & 1)) return;  // by another line
          fn(line, t, j, b, e);
        });
      }
    }
  };
  const bool track_finite = compare && pass < 2 && track_finite_;
  // A block whose outputs were not all computed (clipped) keeps its flag when it had a finite value.
  auto finishFinite = [&] {
    if (!track_finite) return;
    const int b = kCrossB[pass], c = kCrossC[pass];
    for (int va = a0; va <= a1; ++va) {
      const std::size_t w = g.wrapIndex(axisVector(a, va, b, gb, c, gc));
      setFinite(wk, pass, w, wk.finite_a[va - oa] != 0 || (clipped && (finite_[pass][w] & 1)));
      wk.finite_a[va - oa] = 0;
    }
  };
  if (fill) {
    // Every input within T is T^2 (runPass checked): so is every output. The marked cells of the
    // interval (wk.marks 2: those whose slot or line changed) are written without a scan; the others
    // hold T^2 already.
    const std::uint8_t* marked = wk.marks.data() - oa;
    forOutputRuns(false, [&](const Line& line, const LineTemplate& t, int j, int b, int e) {
      float* dst = out + outCross(line, j);
      const std::uint32_t* am = outA(t);
      for (int i = b; i < e; ++i) {
        if (marked[t.a_coarse[i]] == 2) dst[am[i]] = t2;
      }
    });
    const int b = kCrossB[pass], c = kCrossC[pass];
    for (int va = a0; va <= a1; ++va) {
      if (marked[va] != 2) continue;
      wk.stats.filled_blocks += 1;
      if (track_finite) setFinite(wk, pass, g.wrapIndex(axisVector(a, va, b, gb, c, gc)), false);
    }
    return;
  }

  // Reset the merge buffer where this interval writes.
  forOutputRuns(true, [&](const Line& line, const LineTemplate& t, int j, int b, int e) {
    float* slab = wk.slab.data() + line.cross_slab[j];
    const std::uint32_t* ag = t.a_grid.data();
    for (int i = b; i < e; ++i) slab[ag[i]] = t2;
  });

  bool any_changed = false;
  // A leaf line's own-level cells belong to it alone: written straight to the output, compared first.
  auto directTarget = [&](const Line& line, int j, float** dst, const std::uint32_t** idx) {
    const LineTemplate& t = templates_[pass][line.level];
    *dst = local ? wk.local.data() + line.cross_local[j] : out + outCross(line, j);
    *idx = local ? t.a_grid.data() : outA(t);
  };
  // Notes a changed output for the next pass, and a finite output for finite_.
  auto note = [&](const float* dst, float val, std::int32_t a_coarse) {
    if (*dst != val) {
      wk.changed_a[a_coarse - oa] = 1;
      any_changed = true;
    }
    if (track_finite && val < t2) wk.finite_a[a_coarse - oa] = 1;
  };
  // A sparse batch starts from T^2 outputs (in place too: an output is at most its input, so a T^2
  // output has a T^2 input), so it writes only finite values, and those mark the next pass.
  const bool sparse_batch = sparse_batch_run_;
  auto store = [&](float* dst, float val, std::int32_t a_coarse) {
    if (sparse_batch) {
      if (val < t2) {
        *dst = val;
        wk.changed_a[a_coarse - oa] = 1;
        any_changed = true;
        if (track_finite) wk.finite_a[a_coarse - oa] = 1;
      }
      return;
    }
    if (compare) note(dst, val, a_coarse);
    *dst = val;
  };
  // Empty line (nothing nearer than T): its direct cells become T^2. In local mode they already are,
  // since the local row holds the inputs, which are all T^2 over the line's input range; in a sparse
  // batch they start at T^2.
  auto fillEmpty = [&](const Line& line, const LineTemplate& t, int out_lo, int out_hi) {
    if (local || sparse_batch || !line.leaf) return;
    forRuns(t, out_lo, out_hi, [&](int j, int b, int e) {
      if (j != line.level) return;
      float* dst;
      const std::uint32_t* idx;
      directTarget(line, j, &dst, &idx);
      for (int i = b; i < e; ++i) store(dst + idx[i], t2, t.a_coarse[i]);
    });
  };

  // The packs (collectLines): W leaf lines of one level whose cells are adjacent in memory, scanned
  // together. Each output is the minimum over the vertices within T of dx^2 + f, the arithmetic of the
  // envelope below (the same values); an input of T^2 adds nothing, as the envelope skips it.
  const bool use_packs = pass != 0 && !local;
  auto scanPack = [&]<int W>(const Pack& pack) {
    constexpr int kPairs = W / 2;
    const LineTemplate& t = templates_[pass][pack.level];
    const Range& r = rangesFor(pack.level)[0];
    if (r.out_lo >= r.out_hi) return;
    const Line* lane[W];
    for (int l = 0; l < W; ++l) lane[l] = &wk.lines[pack.lines[l]];
    wk.stats.lines += W;
    wk.stats.vertices += W * (r.in_hi - r.in_lo);
    wk.stats.pass_vertices[pass] += W * (r.in_hi - r.in_lo);
    const double* pos_m = t.pos_m.data();
    double* lanes_f = wk.pack_f.data() - W * static_cast<std::ptrdiff_t>(r.in_lo);  // indexed by vertex
    forRuns(t, r.in_lo, r.in_hi, [&](int j, int b, int e) {
      const std::uint32_t* am = inA(t);
      if (j == pack.level) {  // the lanes' own cells, adjacent
        const float* src = in + inCross(*lane[0], j);
        for (int i = b; i < e; ++i) {
          for (int p = 0; p < kPairs; ++p) {
            Lanes2f v;
            std::memcpy(&v, src + am[i] + 2 * p, sizeof v);
            const Lanes2d w = __builtin_convertvector(v, Lanes2d);
            std::memcpy(lanes_f + W * i + 2 * p, &w, sizeof w);
          }
        }
        return;
      }
      for (int l = 0; l < W; ++l) {
        const float* src = in + inCross(*lane[l], j);
        for (int i = b; i < e; ++i) lanes_f[W * i + l] = src[am[i]];
      }
    });
    forRuns(t, r.out_lo, r.out_hi, [&](int j, int b, int e) {
      float* dst = out + outCross(*lane[0], j);
      const std::uint32_t* am = outA(t);
      for (int i = b; i < e; ++i) {
        const int lo = std::max(t.reach_lo[i], r.in_lo), hi = std::min(t.reach_hi[i], r.in_hi);
        const double x = pos_m[i];
        Lanes2d m[kPairs];
        for (int p = 0; p < kPairs; ++p) m[p] = Lanes2d{t2, t2};
        for (int k = lo; k < hi; ++k) {
          const double dx = x - pos_m[k];
          const Lanes2d dx2 = {dx * dx, dx * dx};
          for (int p = 0; p < kPairs; ++p) {
            Lanes2d fk;
            std::memcpy(&fk, lanes_f + W * k + 2 * p, sizeof fk);
            const Lanes2d v = dx2 + fk;
            m[p] = v < m[p] ? v : m[p];
          }
        }
        // m <= T^2, which a float holds exactly, so the rounded values are at most T^2 too.
        Lanes2f val[kPairs];
        for (int p = 0; p < kPairs; ++p) val[p] = __builtin_convertvector(m[p], Lanes2f);
        if (j != pack.level) {
          for (int l = 0; l < W; ++l) {
            float& sl = wk.slab[lane[l]->cross_slab[j] + t.a_grid[i]];
            sl = std::min(sl, val[l / 2][l % 2]);
          }
          continue;
        }
        float* cell = dst + am[i];
        if (sparse_batch) {
          for (int l = 0; l < W; ++l) store(cell + l, val[l / 2][l % 2], t.a_coarse[i]);
          continue;
        }
        // store() for the W adjacent cells at once.
        bool changed = false, finite = false;
        for (int p = 0; p < kPairs; ++p) {
          Lanes2f old;
          std::memcpy(&old, cell + 2 * p, sizeof old);
          const auto ne = old != val[p];
          const auto fin = val[p] < t2;
          changed = changed || ne[0] || ne[1];
          finite = finite || fin[0] || fin[1];
          std::memcpy(cell + 2 * p, &val[p], sizeof val[p]);
        }
        if (compare && changed) {
          wk.changed_a[t.a_coarse[i] - oa] = 1;
          any_changed = true;
        }
        if (track_finite && finite) wk.finite_a[t.a_coarse[i] - oa] = 1;
      }
    });
  };
  if (use_packs) {
    for (const Pack& pack : wk.packs) {
      if (pack.width == 4) {
        scanPack.template operator()<4>(pack);
      } else {
        scanPack.template operator()<2>(pack);
      }
    }
  }

  double* pos = wk.env_pos.data();
  double* f = wk.env_f.data();
  double* z = wk.env_z.data();
  double* ep = wk.env_ep.data();
  double* ef = wk.env_ef.data();
  double* eg = wk.env_eg.data();
  for (int li = 0; li < num_lines; ++li) {
    if (use_packs && wk.in_pack[li]) continue;
    const Line& line = wk.lines[li];
    const LineTemplate& t = templates_[pass][line.level];
    const auto& rs = rangesFor(line.level);
    for (int q = line.own ? 0 : 1; q < (line.own ? 1 : 3); ++q) {
      const int in_lo = rs[q].in_lo, in_hi = rs[q].in_hi, out_lo = rs[q].out_lo, out_hi = rs[q].out_hi;
      if (out_lo >= out_hi) continue;
      wk.stats.lines += 1;
      wk.stats.vertices += in_hi - in_lo;
      wk.stats.pass_vertices[pass] += in_hi - in_lo;
      if (pass == 0 && sparse_batch) {
        // L1 along z in a sparse batch: only the obstacles (in the marked cells) and the outputs within
        // T of them; the same arithmetic as the scan below: min(x - last obstacle, next obstacle - x).
        int n = 0;
        forRuns(t, in_lo, in_hi, [&](int j, int b, int e) {
          const std::uint8_t* occ = occupancy + line.cross_mem[j];
          const std::uint32_t* am = t.a_mem.data();
          for (int i = b; i < e; ++i) {
            pos[n] = t.pos_m[i];
            n += obstacle_[occ[am[i]]] ? 1 : 0;
          }
        });
        if (n == 0) continue;
        const auto pb = t.pos_m.begin();
        const int env_lo =
            static_cast<int>(std::lower_bound(pb + out_lo, pb + out_hi, pos[0] - trunc_m - eps) - pb);
        const int env_hi =
            static_cast<int>(std::upper_bound(pb + env_lo, pb + out_hi, pos[n - 1] + trunc_m + eps) - pb);
        const double inf = std::numeric_limits<double>::infinity();
        int k = 0;  // first obstacle after x
        forRuns(t, env_lo, env_hi, [&](int j, int b, int e) {
          const bool direct = line.leaf && j == line.level;
          float* slab = wk.slab.data() + line.cross_slab[j];
          float* dst = nullptr;
          const std::uint32_t* idx = nullptr;
          if (direct) directTarget(line, j, &dst, &idx);
          for (int i = b; i < e; ++i) {
            const double x = t.pos_m[i];
            while (k < n && pos[k] <= x) ++k;
            const double dist = std::min(k > 0 ? x - pos[k - 1] : inf, k < n ? pos[k] - x : inf);
            const float sq = std::min(t2, static_cast<float>(dist * dist));
            if (direct) {
              store(dst + idx[i], sq, t.a_coarse[i]);
            } else {
              float& m = slab[t.a_grid[i]];
              if (sq < m) m = sq;
            }
          }
        });
        continue;
      }
      if (pass == 0) {
        // L1 along z: forward distance from the last obstacle (-1 marks an obstacle), then backward.
        double last = -std::numeric_limits<double>::infinity();
        int obstacles = 0;
        double* fw = wk.l1_fw.data();  // indexed by vertex
        forRuns(t, in_lo, in_hi, [&](int j, int b, int e) {
          const std::uint8_t* occ = occupancy + line.cross_mem[j];
          const std::uint32_t* am = t.a_mem.data();
          for (int i = b; i < e; ++i) {
            const bool obst = obstacle_[occ[am[i]]];
            if (obst) {
              last = t.pos_m[i];
              ++obstacles;
            }
            fw[i] = obst ? -1.0 : t.pos_m[i] - last;
          }
        });
        if (obstacles == 0) {
          fillEmpty(line, t, out_lo, out_hi);
          continue;
        }
        double nxt = std::numeric_limits<double>::infinity();
        for (int i = in_hi - 1; i >= out_hi; --i) {
          if (fw[i] < 0.0) nxt = t.pos_m[i];
        }
        const int nr = static_cast<int>(t.run_level.size());
        for (int r = nr - 1; r >= 0; --r) {
          const int b = std::max(out_lo, t.run_begin[r]), e = std::min(out_hi, t.run_begin[r + 1]);
          if (b >= e) continue;
          const int j = t.run_level[r];
          const bool direct = line.leaf && j == line.level;
          float* slab = wk.slab.data() + line.cross_slab[j];
          float* dst = nullptr;
          const std::uint32_t* idx = nullptr;
          if (direct) directTarget(line, j, &dst, &idx);
          for (int i = e - 1; i >= b; --i) {
            const double fwd = fw[i];
            double dist = 0.0;
            if (fwd < 0.0) {
              nxt = t.pos_m[i];
            } else {
              dist = std::min(fwd, nxt - t.pos_m[i]);
            }
            const float sq = std::min(t2, static_cast<float>(dist * dist));
            if (direct) {
              store(dst + idx[i], sq, t.a_coarse[i]);
            } else {
              float& m = slab[t.a_grid[i]];
              if (sq < m) m = sq;
            }
          }
        }
        continue;
      }
      // Lower envelope of parabolas (Felzenszwalb-Huttenlocher) on the vertices nearer than T.
      int n = 0;
      forRuns(t, in_lo, in_hi, [&](int j, int b, int e) {
        const float* src = local ? wk.local.data() + line.cross_local[j] : in + inCross(line, j);
        const std::uint32_t* am = local ? t.a_grid.data() : inA(t);
        for (int i = b; i < e; ++i) {
          const float fi = src[am[i]];
          pos[n] = t.pos_m[i];
          f[n] = fi;
          n += fi < t2 ? 1 : 0;
        }
      });
      if (n == 0) {
        fillEmpty(line, t, out_lo, out_hi);
        continue;
      }
      // The envelope's parabolas k: vertex position ep[k], value ef[k], ef + ep^2 in eg[k], and the
      // interval [z[k], z[k + 1]) where they are lowest.
      int kk = 0;
      ep[0] = pos[0];
      ef[0] = f[0];
      eg[0] = f[0] + pos[0] * pos[0];
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      for (int qq = 1; qq < n; ++qq) {
        const double pq = pos[qq];
        const double gq = f[qq] + pq * pq;
        double s = (gq - eg[kk]) / (2.0 * (pq - ep[kk]));
        while (s <= z[kk]) {  // ends at kk = 0, where z = -inf
          --kk;
          s = (gq - eg[kk]) / (2.0 * (pq - ep[kk]));
        }
        ++kk;
        ep[kk] = pq;
        ef[kk] = f[qq];
        eg[kk] = gq;
        z[kk] = s;
        z[kk + 1] = std::numeric_limits<double>::infinity();
      }
      // A sparse batch leaves the outputs farther than T from every finite input at T^2.
      int env_lo = out_lo, env_hi = out_hi;
      if (sparse_batch) {
        const auto pb = t.pos_m.begin();
        env_lo = static_cast<int>(std::lower_bound(pb + out_lo, pb + out_hi, pos[0] - trunc_m - eps) - pb);
        env_hi =
            static_cast<int>(std::upper_bound(pb + env_lo, pb + out_hi, pos[n - 1] + trunc_m + eps) - pb);
      }
      int e_idx = 0;
      forRuns(t, env_lo, env_hi, [&](int j, int b, int e) {
        if (line.leaf && j == line.level) {
          float* dst;
          const std::uint32_t* idx;
          directTarget(line, j, &dst, &idx);
          for (int i = b; i < e; ++i) {
            const double x = t.pos_m[i];
            while (z[e_idx + 1] < x) ++e_idx;
            const double dx = x - ep[e_idx];
            store(dst + idx[i], std::min(t2, static_cast<float>(dx * dx + ef[e_idx])), t.a_coarse[i]);
          }
          return;
        }
        float* slab = wk.slab.data() + line.cross_slab[j];
        for (int i = b; i < e; ++i) {
          const double x = t.pos_m[i];
          while (z[e_idx + 1] < x) ++e_idx;
          const double dx = x - ep[e_idx];
          const float val = static_cast<float>(dx * dx + ef[e_idx]);
          float& m = slab[t.a_grid[i]];
          if (val < m) m = val;
        }
      });
    }
  }

  // Write the merged values; note which coarse cells along the scan axis changed.
  forOutputRuns(true, [&](const Line& line, const LineTemplate& t, int j, int b, int e) {
    const float* slab = wk.slab.data() + line.cross_slab[j];
    float* dst = local ? wk.local.data() + line.cross_local[j] : out + outCross(line, j);
    const std::uint32_t* am = local ? t.a_grid.data() : outA(t);
    const std::uint32_t* ag = t.a_grid.data();
    if (!compare) {
      for (int i = b; i < e; ++i) dst[am[i]] = slab[ag[i]];
      return;
    }
    for (int i = b; i < e; ++i) store(dst + am[i], slab[ag[i]], t.a_coarse[i]);
  });
  finishFinite();
  if (!compare || !any_changed) return;
  const int b = kCrossB[pass], c = kCrossC[pass];
  for (int va = a0; va <= a1; ++va) {
    if (!wk.changed_a[va - oa]) continue;
    wk.changed_a[va - oa] = 0;
    if (pass < 2 || mark_mask_) mark(wk, pass + 1, axisVector(a, va, b, gb, c, gc));
  }
}

}  // namespace scrollgrid::edt
