// The scans of the multiresolution EDT: line templates, groups of lines per coarsest cross-section
// cell, the L1 z kernel, the lower-envelope kernel, and the indicator-driven incremental passes.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/grid/box.h"

namespace scrollgrid::edt {
namespace {

// Pass 0 scans z with cross-section (x, y); pass 1 scans x across (y, z); pass 2 scans y across (x, z).
// The inner group loop runs over the last cross axis, which is the faster one in memory.
constexpr int kScanAxis[3] = {2, 0, 1};
constexpr int kCrossB[3] = {0, 1, 0};
constexpr int kCrossC[3] = {1, 2, 2};

Index3 axisVector(int a, int va, int b, int vb, int c, int vc) {
  Index3 v(0, 0, 0);
  v[a] = va;
  v[b] = vb;
  v[c] = vc;
  return v;
}

struct Entry {
  long long key;  // cell centre in half-finest-cell units: (2v + 1) * 2^j
  int level;
  int v;
};

}  // namespace

void MultiresEdt::buildTemplates() {
  const grid::Geometry& g = geometry_;
  const int top = g.coarsestLevel();
  const Index3& d = g.dims();
  const double half_cell_m = 0.5 * g.finestCellM();
  std::vector<Entry> entries;
  for (int pass = 0; pass < 3; ++pass) {
    const int a = kScanAxis[pass];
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
    }
  }
}

int MultiresEdt::collectLines(int pass, int gb, int gc) {
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass], b = kCrossB[pass], c = kCrossC[pass];
  const Index3& d = g.dims();
  const int top = g.coarsestLevel();
  lines_.clear();
  int slots = 0;
  std::array<std::uint32_t, grid::kMaxLevels> stack_mem{};
  std::array<std::uint32_t, grid::kMaxLevels> stack_slab{};
  std::array<std::uint32_t, grid::kMaxLevels> stack_local{};
  std::array<int, grid::kMaxLevels> b_first{};
  for (int j = 0; j <= top; ++j) b_first[j] = std::max(gb * (1 << (top - j)), g.offset(j)[b]);
  auto inside = [&](int j, int vb, int vc) {
    const Index3& o = g.offset(j);
    return vb - o[b] >= 0 && vb - o[b] < d[b] && vc - o[c] >= 0 && vc - o[c] < d[c];
  };
  // Depth-first over the cross-section quadtree below the coarsest cell; children in Morton order.
  auto visit = [&](auto&& self, int j, int vb, int vc) -> void {
    stack_slab[j] = static_cast<std::uint32_t>(slots++ * d[a]);
    stack_mem[j] = static_cast<std::uint32_t>(g.wrapIndex(axisVector(a, 0, b, vb, c, vc)));
    stack_local[j] = local_offset_[pass][j] +
                     static_cast<std::uint32_t>(((vb - b_first[j]) * d[c] + (vc - g.offset(j)[c])) * d[a]);
    const bool covered = j > 0 && inside(j - 1, 2 * vb, 2 * vc) && inside(j - 1, 2 * vb + 1, 2 * vc + 1);
    // Every node has a line: its own when not covered, else a virtual one for its far cells.
    Line& line = lines_.emplace_back();
    line.level = j;
    line.own = !covered;
    line.leaf = true;
    for (int i = j; i <= top; ++i) {
      line.cross_mem[i] = stack_mem[i];
      line.cross_slab[i] = stack_slab[i];
      line.cross_local[i] = stack_local[i];
    }
    if (j == 0) return;
    const std::size_t me = lines_.size() - 1;
    for (int q = 0; q < 4; ++q) {
      const int cb = 2 * vb + (q & 1), cc = 2 * vc + (q >> 1);
      if (inside(j - 1, cb, cc)) {
        lines_[me].leaf = false;
        self(self, j - 1, cb, cc);
      }
    }
  };
  visit(visit, top, gb, gc);
  return static_cast<int>(lines_.size());
}

void MultiresEdt::markDilated(std::uint8_t* grid, int /*axis*/, const Index3& coarse) {
  // Marks are stored undilated; runPass dilates them along its scan axis when it reads them.
  const grid::Geometry& g = geometry_;
  if (g.isInside(g.coarsestLevel(), coarse)) grid[g.wrapIndex(coarse)] = 1;
}

void MultiresEdt::runPass(int pass, const std::uint8_t* occupancy, const float* in, float* out,
                          const std::uint8_t* indicator, std::uint8_t* next, bool compare) {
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
  for (int gb = o[b]; gb < o[b] + d[b]; ++gb) {
    // Batch x and y passes work on a local copy of the row with the scan axis contiguous; a sparse
    // batch skips rows without a marked cell (their outputs are T^2 already).
    bool local = false;
    if (pass != 0 && indicator == nullptr) {
      local = true;
    } else if (pass != 0 && sparse_batch_run_) {
      for (int gc = o[c]; gc < o[c] + d[c] && !local; ++gc)
        for (int va = o[a]; va < o[a] + d[a]; ++va) {
          if (indicator[g.wrapIndex(axisVector(a, va, b, gb, c, gc))] != 0) {
            local = true;
            break;
          }
        }
      if (!local) continue;
      local = false;  // sparse: gathering the few marked lines directly is cheaper than copying rows
    }
    if (local) copyRow(pass, gb, in, local_.data(), true);
    for (int gc = o[c]; gc < o[c] + d[c]; ++gc) {
      if (indicator == nullptr) {
        const int n = collectLines(pass, gb, gc);
        processInterval(pass, n, gb, gc, o[a], o[a] + d[a] - 1, occupancy, in, out, next, compare, pass != 0);
        continue;
      }
      // The marked cells of this column, dilated by T along the scan axis.
      const int dil = dilation_cells_[a];
      bool any = false;
      int prev_mark = -1000000000;
      for (int i = 0; i < d[a]; ++i) {
        const bool m = indicator[g.wrapIndex(axisVector(a, o[a] + i, b, gb, c, gc))] != 0;
        if (m) {
          for (int k = std::max(0, std::max(prev_mark + dil + 1, i - dil)); k < i; ++k) marks_[k] = 1;
          prev_mark = i;
          any = true;
        }
        marks_[i] = (m || i - prev_mark <= dil) ? 1 : 0;
      }
      if (!any) continue;
      const int n = collectLines(pass, gb, gc);
      if (sparse_batch_run_) {
        // One interval from the first to the last marked cell, so that in-place outputs are never
        // read again as inputs of a later interval of the same group.
        int first = 0, last = d[a] - 1;
        while (!marks_[first]) ++first;
        while (!marks_[last]) --last;
        processInterval(pass, n, gb, gc, o[a] + first, o[a] + last, occupancy, in, out, next, compare, local);
        continue;
      }
      for (int i = 0; i < d[a];) {
        if (!marks_[i]) {
          ++i;
          continue;
        }
        int e = i;
        while (e + 1 < d[a] && marks_[e + 1]) ++e;
        processInterval(pass, n, gb, gc, o[a] + i, o[a] + e, occupancy, in, out, next, compare, local);
        i = e + 1;
      }
    }
    if (local) copyRow(pass, gb, local_.data(), out, false);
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
        for (int sz = 0; sz < d.z(); ++sz) {
          if (col[sz] < thr) continue;
          const Index3 v(vx, vy, oj.z() + ((sz - oj.z()) & (d.z() - 1)));
          if (!g.isActive(j, v)) continue;  // occluded cells hold stale values
          markDilated(indicator_[0].data(), 2, grid::parentOf(v, s));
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
          const std::size_t gi = base + ((c0 + cg) & (d[c] - 1));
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

void MultiresEdt::processInterval(int pass, int num_lines, int gb, int gc, int a0, int a1,
                                  const std::uint8_t* occupancy, const float* in, float* out,
                                  std::uint8_t* next, bool compare, bool local) {
  const grid::Geometry& g = geometry_;
  const int a = kScanAxis[pass];
  const int top = g.coarsestLevel();
  const int oa = g.offset(top)[a];
  const double trunc_m = options_.truncation_m;
  const double eps = 1e-7;
  const float t2 = trunc_sq_m2_;

  // Vertex ranges per level and kind (0 own, 1-2 virtual): {out_lo, out_hi, in_lo, in_hi}.
  struct Range {
    int out_lo, out_hi, in_lo, in_hi;
  };
  std::array<std::array<Range, 3>, grid::kMaxLevels> ranges;
  std::array<std::uint8_t, grid::kMaxLevels> have{};
  auto rangesFor = [&](int k) -> const std::array<Range, 3>& {
    if (have[k]) return ranges[k];
    have[k] = 1;
    const LineTemplate& t = templates_[pass][k];
    const auto cb = t.a_coarse.begin();
    const int c_lo = static_cast<int>(std::lower_bound(cb, t.a_coarse.end(), a0) - cb);
    const int c_hi = static_cast<int>(std::upper_bound(cb, t.a_coarse.end(), a1) - cb);
    const int seg_lo[3] = {t.own_lo, t.virt_lo[0], t.virt_lo[1]};
    const int seg_hi[3] = {t.own_hi, t.virt_hi[0], t.virt_hi[1]};
    for (int q = 0; q < 3; ++q) {
      Range& r = ranges[k][q];
      r.out_lo = std::max(seg_lo[q], c_lo);
      r.out_hi = std::min(seg_hi[q], c_hi);
      if (r.out_lo >= r.out_hi) {
        r = {0, 0, 0, 0};
        continue;
      }
      const auto pb = t.pos_m.begin();
      const double lo_m = t.pos_m[r.out_lo] - trunc_m - eps, hi_m = t.pos_m[r.out_hi - 1] + trunc_m + eps;
      r.in_lo = static_cast<int>(std::lower_bound(pb, t.pos_m.end(), lo_m) - pb);
      r.in_hi = static_cast<int>(std::upper_bound(pb, t.pos_m.end(), hi_m) - pb);
    }
    return ranges[k];
  };
  // Calls fn(level, begin, end) for the runs of one level covering [lo, hi).
  auto forRuns = [](const LineTemplate& t, int lo, int hi, auto&& fn) {
    const int nr = static_cast<int>(t.run_level.size());
    for (int r = 0; r < nr; ++r) {
      const int b = std::max(lo, t.run_begin[r]), e = std::min(hi, t.run_begin[r + 1]);
      if (b < e) fn(t.run_level[r], b, e);
    }
  };

  // Reset the merge buffer where this interval writes.
  for (int li = 0; li < num_lines; ++li) {
    const Line& line = lines_[li];
    const LineTemplate& t = templates_[pass][line.level];
    const auto& rs = rangesFor(line.level);
    for (int q = line.own ? 0 : 1; q < (line.own ? 1 : 3); ++q) {
      forRuns(t, rs[q].out_lo, rs[q].out_hi, [&](int j, int b, int e) {
        if (line.leaf && j == line.level) return;  // written directly
        float* slab = slab_.data() + line.cross_slab[j];
        const std::uint32_t* ag = t.a_grid.data();
        for (int i = b; i < e; ++i) slab[ag[i]] = t2;
      });
    }
  }

  bool any_changed = false;
  // A leaf line's own-level cells belong to it alone: written straight to the output, compared first.
  auto directTarget = [&](const Line& line, int j, float** dst, const std::uint32_t** idx) {
    const LineTemplate& t = templates_[pass][line.level];
    *dst = local ? local_.data() + line.cross_local[j] : out + line.cross_mem[j];
    *idx = local ? t.a_grid.data() : t.a_mem.data();
  };
  const bool finite_marks = sparse_batch_run_;
  auto store = [&](float* dst, float val, std::int32_t a_coarse) {
    if (compare && (finite_marks ? val < t2 : *dst != val)) {
      changed_a_[a_coarse - oa] = 1;
      any_changed = true;
    }
    *dst = val;
  };
  // Empty line (nothing nearer than T): its direct cells become T^2. In local mode they already are,
  // since the local row holds the inputs, which are all T^2 over the line's input range.
  auto fillEmpty = [&](const Line& line, const LineTemplate& t, int out_lo, int out_hi) {
    if (local || !line.leaf) return;
    forRuns(t, out_lo, out_hi, [&](int j, int b, int e) {
      if (j != line.level) return;
      float* dst;
      const std::uint32_t* idx;
      directTarget(line, j, &dst, &idx);
      for (int i = b; i < e; ++i) store(dst + idx[i], t2, t.a_coarse[i]);
    });
  };

  double* pos = env_pos_.data();
  double* f = env_f_.data();
  double* z = env_z_.data();
  int* v = env_v_.data();
  for (int li = 0; li < num_lines; ++li) {
    const Line& line = lines_[li];
    const LineTemplate& t = templates_[pass][line.level];
    const auto& rs = rangesFor(line.level);
    for (int q = line.own ? 0 : 1; q < (line.own ? 1 : 3); ++q) {
      const int in_lo = rs[q].in_lo, in_hi = rs[q].in_hi, out_lo = rs[q].out_lo, out_hi = rs[q].out_hi;
      if (out_lo >= out_hi) continue;
      stats_.lines += 1;
      stats_.vertices += in_hi - in_lo;
      if (pass == 0) {
        // L1 along z: forward distance from the last obstacle (-1 marks an obstacle), then backward.
        double last = -std::numeric_limits<double>::infinity();
        int obstacles = 0;
        double* fw = l1_fw_.data();  // indexed by vertex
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
          float* slab = slab_.data() + line.cross_slab[j];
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
        const float* src = local ? local_.data() + line.cross_local[j] : in + line.cross_mem[j];
        const std::uint32_t* am = local ? t.a_grid.data() : t.a_mem.data();
        for (int i = b; i < e; ++i) {
          const float fi = src[am[i]];
          if (fi < t2) {
            pos[n] = t.pos_m[i];
            f[n] = fi;
            ++n;
          }
        }
      });
      if (n == 0) {
        fillEmpty(line, t, out_lo, out_hi);
        continue;
      }
      int kk = 0;
      v[0] = 0;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      for (int qq = 1; qq < n; ++qq) {
        const double fq = f[qq] + pos[qq] * pos[qq];
        int p = v[kk];
        double s = (fq - (f[p] + pos[p] * pos[p])) / (2.0 * (pos[qq] - pos[p]));
        while (s <= z[kk]) {  // ends at kk = 0, where z = -inf
          p = v[--kk];
          s = (fq - (f[p] + pos[p] * pos[p])) / (2.0 * (pos[qq] - pos[p]));
        }
        ++kk;
        v[kk] = qq;
        z[kk] = s;
        z[kk + 1] = std::numeric_limits<double>::infinity();
      }
      int e_idx = 0;
      forRuns(t, out_lo, out_hi, [&](int j, int b, int e) {
        if (line.leaf && j == line.level) {
          float* dst;
          const std::uint32_t* idx;
          directTarget(line, j, &dst, &idx);
          for (int i = b; i < e; ++i) {
            const double x = t.pos_m[i];
            while (z[e_idx + 1] < x) ++e_idx;
            const double dx = x - pos[v[e_idx]];
            store(dst + idx[i], std::min(t2, static_cast<float>(dx * dx + f[v[e_idx]])), t.a_coarse[i]);
          }
          return;
        }
        float* slab = slab_.data() + line.cross_slab[j];
        for (int i = b; i < e; ++i) {
          const double x = t.pos_m[i];
          while (z[e_idx + 1] < x) ++e_idx;
          const double dx = x - pos[v[e_idx]];
          const float val = static_cast<float>(dx * dx + f[v[e_idx]]);
          float& m = slab[t.a_grid[i]];
          if (val < m) m = val;
        }
      });
    }
  }

  // Write the merged values; note which coarse cells along the scan axis changed.
  for (int li = 0; li < num_lines; ++li) {
    const Line& line = lines_[li];
    const LineTemplate& t = templates_[pass][line.level];
    const auto& rs = rangesFor(line.level);
    for (int q = line.own ? 0 : 1; q < (line.own ? 1 : 3); ++q) {
      forRuns(t, rs[q].out_lo, rs[q].out_hi, [&](int j, int b, int e) {
        if (line.leaf && j == line.level) return;  // written directly
        const float* slab = slab_.data() + line.cross_slab[j];
        float* dst = local ? local_.data() + line.cross_local[j] : out + line.cross_mem[j];
        const std::uint32_t* am = local ? t.a_grid.data() : t.a_mem.data();
        const std::uint32_t* ag = t.a_grid.data();
        if (!compare) {
          for (int i = b; i < e; ++i) dst[am[i]] = slab[ag[i]];
          return;
        }
        for (int i = b; i < e; ++i) {
          const float val = slab[ag[i]];
          if (finite_marks ? val < t2 : dst[am[i]] != val) {
            changed_a_[t.a_coarse[i] - oa] = 1;
            any_changed = true;
          }
          dst[am[i]] = val;
        }
      });
    }
  }
  if (!compare || !any_changed || next == nullptr) return;
  const int b = kCrossB[pass], c = kCrossC[pass];
  const int next_axis = pass == 2 ? -1 : kScanAxis[pass + 1];
  for (int va = a0; va <= a1; ++va) {
    if (!changed_a_[va - oa]) continue;
    changed_a_[va - oa] = 0;
    markDilated(next, next_axis, axisVector(a, va, b, gb, c, gc));
  }
}

}  // namespace scrollgrid::edt
