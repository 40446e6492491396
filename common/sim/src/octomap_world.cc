#include "scrollgrid/sim/octomap_world.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>

#include <octomap/OcTree.h>

#include "scrollgrid/base/check.h"

namespace scrollgrid::sim {
namespace {

// The first line of a .bt (AbstractOccupancyOcTree::binaryFileHeader) and of a .ot (AbstractOcTree::
// fileHeader); octomap compares the first line's start with them.
constexpr std::string_view kBinaryHeader = "# Octomap OcTree binary file";
constexpr std::string_view kFullHeader = "# Octomap OcTree file";
constexpr double kMaxResolutionM = 10.0;
// OcTree's depth: the root is at depth 0, the finest leaves (resolution_m) at depth 16, keys 0..2^16-1
// with the origin's corner at key 2^15.
constexpr int kTreeDepth = 16;
constexpr std::int64_t kKeyOrigin = 1 << (kTreeDepth - 1);
// occupiedAreaShare: a height within this many cells of a layer boundary lies on it (0.6 / 0.1 is
// 5.999999999999999 in double).
constexpr double kOnBoundaryCells = 1e-6;

Status fail(std::string_view name, const std::string& what) {
  return Status::invalid("octomap " + std::string(name) + ": " + what);
}

// At most 40 characters of a line, non-printable bytes as '?', for error messages.
std::string excerpt(std::string_view line) {
  std::string out;
  for (char c : line.substr(0, 40)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (line.size() > 40) out += "...";
  return out;
}

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

struct Header {
  std::string id;
  std::uint64_t size = 0;
  double resolution_m = 0.0;
  std::size_t data_offset = 0;  // the first byte of the node stream
};

// The text header as octomap's AbstractOcTree::readHeader reads it, but line by line and strict: each line
// up to "data" is empty, a comment ('#'), or exactly one of "id <type>", "size <count>", "res <metres>",
// each once. Anything else is refused, so that octomap never meets a header it would read differently.
Result<Header> parseHeader(std::string_view bytes, std::string_view name) {
  std::size_t pos = 0;
  const auto nextLine = [&](std::string_view* line) {
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) return false;
    *line = bytes.substr(pos, end - pos);
    pos = end + 1;
    return true;
  };
  std::string_view line;
  if (bytes.empty()) return fail(name, "the file is empty, not an OctoMap .bt");
  if (!nextLine(&line)) {
    if (bytes.starts_with(kBinaryHeader) || kBinaryHeader.starts_with(bytes))
      return fail(name, "truncated header: the file ends in its first line");
    line = bytes;
  }
  if (line.starts_with(kFullHeader))
    return fail(name, "an OctoMap .ot (full-data) file, not a binary .bt: convert it to .bt first");
  if (!line.starts_with(kBinaryHeader))
    return fail(name, "not an OctoMap .bt: the first line reads '" + excerpt(line) + "' instead of '" +
                          std::string(kBinaryHeader) + "'");
  Header h;
  bool has_id = false, has_size = false, has_res = false;
  while (true) {
    if (!nextLine(&line)) return fail(name, "truncated header: it ends before its 'data' line");
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const std::size_t gap = t.find_first_of(" \t");
    const std::string_view key = t.substr(0, gap);
    const std::string_view value = gap == std::string_view::npos ? std::string_view() : trim(t.substr(gap));
    if (key == "data") {
      if (!value.empty()) return fail(name, "header line '" + excerpt(t) + "': nothing may follow 'data'");
      break;
    }
    if (value.empty() || value.find_first_of(" \t") != std::string_view::npos)
      return fail(name, "header line '" + excerpt(t) + "' is not '<keyword> <value>'");
    if (key == "id") {
      if (has_id) return fail(name, "header has two 'id' lines");
      has_id = true;
      h.id = std::string(value);
    } else if (key == "size") {
      if (has_size) return fail(name, "header has two 'size' lines");
      has_size = true;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), h.size);
      if (ec != std::errc() || end != value.data() + value.size() ||
          h.size > std::numeric_limits<std::uint32_t>::max())
        return fail(name, "header 'size " + excerpt(value) + "' is not a node count (0 to 2^32 - 1)");
    } else if (key == "res") {
      if (has_res) return fail(name, "header has two 'res' lines");
      has_res = true;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), h.resolution_m);
      if (ec != std::errc() || end != value.data() + value.size())
        return fail(name, "header 'res " + excerpt(value) + "' is not a number (or beyond a double's range)");
      if (!(h.resolution_m > 0.0 && h.resolution_m <= kMaxResolutionM))
        return fail(name, "resolution " + excerpt(value) + " m is outside (0, 10] m");
    } else {
      return fail(name, "unknown header keyword '" + excerpt(key) + "'");
    }
  }
  if (!has_id) return fail(name, "header has no 'id' line");
  if (h.id != "OcTree")
    return fail(name, "tree type '" + excerpt(h.id) + "' is not OcTree (the only type read here)");
  if (!has_size) return fail(name, "header has no 'size' line");
  if (!has_res) return fail(name, "header has no 'res' line");
  h.data_offset = pos;
  return h;
}

// The node stream as OccupancyOcTreeBase::readBinaryNode reads it, without building anything: per inner
// node two bytes holding 2 bits per child (bits 2i, 2i + 1 of child i: 1,0 free leaf, 0,1 occupied leaf, 1,1
// inner node, 0,0 none), the inner children following depth first in child order. octomap reads past the end,
// past depth 16 and childless inner nodes without noticing; here each is an error, as is a count other than
// `size` and a byte after the tree. Returns the number of nodes.
Result<std::uint64_t> checkNodeStream(std::string_view data, std::uint64_t expected_nodes,
                                      std::string_view name) {
  std::vector<int> pending{0};  // depths of the inner nodes still to read, the next one at the back
  std::uint64_t nodes = 1;
  std::size_t pos = 0;
  while (!pending.empty()) {
    const int depth = pending.back();
    pending.pop_back();
    if (data.size() - pos < 2)
      return fail(name, "truncated: the node data ends after " + std::to_string(data.size()) +
                            " bytes, inside the tree (header size " + std::to_string(expected_nodes) +
                            " nodes, " + std::to_string(nodes) + " announced so far)");
    const auto bits = static_cast<std::uint16_t>(static_cast<unsigned char>(data[pos]) |
                                                 (static_cast<unsigned char>(data[pos + 1]) << 8));
    int children = 0, inner = 0;
    for (int i = 0; i < 8; ++i) {
      const int code = (bits >> (2 * i)) & 3;  // bits 2i (low) and 2i + 1 of child i
      if (code == 0) continue;
      ++children;
      if (code == 3) ++inner;
    }
    if (children == 0)
      return fail(name, "corrupt: the inner node at data byte " + std::to_string(pos) + " has no children");
    if (inner > 0 && depth + 1 >= kTreeDepth)
      return fail(name, "corrupt: the node data goes deeper than the tree's " + std::to_string(kTreeDepth) +
                            " levels (data byte " + std::to_string(pos) + ")");
    nodes += static_cast<std::uint64_t>(children);
    for (int k = 0; k < inner; ++k) pending.push_back(depth + 1);  // all at the same depth: order is free
    pos += 2;
  }
  if (pos != data.size())
    return fail(name, std::to_string(data.size() - pos) + " unexpected bytes after the tree's " +
                          std::to_string(pos) + " bytes of node data");
  if (nodes != expected_nodes)
    return fail(name, "the header's size " + std::to_string(expected_nodes) + " differs from the " +
                          std::to_string(nodes) + " nodes in the data");
  return nodes;
}

// First i in [0, n] with origin + (i + 0.5) cell >= v (the centre formula of voxelise, evaluated the same
// way, so that index ranges agree exactly with a point-by-point test); a binary search, as the centres are
// non-decreasing in i however the rounding falls.
std::int64_t firstCentreAtOrAbove(double v, double origin, double cell, std::int64_t n) {
  std::int64_t lo = 0, hi = n;
  while (lo < hi) {
    const std::int64_t mid = lo + (hi - lo) / 2;
    if (origin + (static_cast<double>(mid) + 0.5) * cell >= v) {
      hi = mid;
    } else {
      lo = mid + 1;
    }
  }
  return lo;
}

// ceil((hi - lo) / cell), a whole number within 1e-9 counting as whole, 0 for an empty extent.
std::int64_t cellsAlong(double lo, double hi, double cell) {
  const double cells = (hi - lo) / cell;
  SCROLLGRID_CHECK(!std::isnan(cells) && cells < 0x1p52, "octomap world: extent not finite or too large");
  return cells > 0.0 ? static_cast<std::int64_t>(std::ceil(cells - 1e-9)) : 0;
}

// [x0, x1) x [y0, y1) in cell indices.
struct CellRect {
  std::int64_t x0, x1, y0, y1;
};

// Cells covered by the union of the rectangles: a sweep over y with a segment tree over the distinct x
// edges (cover count and covered length per node), O(n log n) whatever the rectangles' size.
class UnionArea {
 public:
  static std::int64_t cells(const std::vector<CellRect>& rects) {
    UnionArea u;
    struct Event {
      std::int64_t y;
      int delta;
      std::int64_t x0, x1;
    };
    std::vector<Event> events;
    for (const CellRect& r : rects) {
      if (r.x0 >= r.x1 || r.y0 >= r.y1) continue;
      u.xs_.push_back(r.x0);
      u.xs_.push_back(r.x1);
      events.push_back({r.y0, +1, r.x0, r.x1});
      events.push_back({r.y1, -1, r.x0, r.x1});
    }
    if (events.empty()) return 0;
    std::sort(u.xs_.begin(), u.xs_.end());
    u.xs_.erase(std::unique(u.xs_.begin(), u.xs_.end()), u.xs_.end());
    std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.y < b.y; });
    const std::size_t segments = u.xs_.size() - 1;  // >= 1: every rectangle has x0 < x1
    u.cover_.assign(4 * segments, 0);
    u.length_.assign(4 * segments, 0);
    std::int64_t total = 0, y = events.front().y;
    for (const Event& e : events) {
      total += u.length_[1] * (e.y - y);
      y = e.y;
      const auto first = std::lower_bound(u.xs_.begin(), u.xs_.end(), e.x0) - u.xs_.begin();
      const auto last = std::lower_bound(u.xs_.begin(), u.xs_.end(), e.x1) - u.xs_.begin();
      u.add(1, 0, segments, static_cast<std::size_t>(first), static_cast<std::size_t>(last), e.delta);
    }
    return total;
  }

 private:
  // Adds delta to the cover of the elementary segments [first, last) within node's [lo, hi).
  void add(std::size_t node, std::size_t lo, std::size_t hi, std::size_t first, std::size_t last, int delta) {
    if (last <= lo || hi <= first) return;
    if (first <= lo && hi <= last) {
      cover_[node] += delta;
    } else {
      const std::size_t mid = lo + (hi - lo) / 2;
      add(2 * node, lo, mid, first, last, delta);
      add(2 * node + 1, mid, hi, first, last, delta);
    }
    if (cover_[node] > 0) {
      length_[node] = xs_[hi] - xs_[lo];
    } else if (hi - lo == 1) {
      length_[node] = 0;
    } else {
      length_[node] = length_[2 * node] + length_[2 * node + 1];
    }
  }

  std::vector<std::int64_t> xs_;
  std::vector<int> cover_;
  std::vector<std::int64_t> length_;
};

}  // namespace

Result<OctomapWorld> parseOctomap(std::string_view bytes, std::string_view name) {
  Result<Header> header = parseHeader(bytes, name);
  if (!header) return header.status();
  const Header& h = header.value();
  const std::string_view data = bytes.substr(h.data_offset);
  if (h.size == 0) return fail(name, "the tree is empty (size 0): no occupied leaf");
  // An inner node takes 2 bytes and adds at most 8 nodes: more nodes than that cannot be there.
  if (h.size > 1 + 4 * static_cast<std::uint64_t>(data.size()))
    return fail(name, "truncated: the header's size " + std::to_string(h.size) + " needs more than the " +
                          std::to_string(data.size()) + " bytes of node data");
  if (Result<std::uint64_t> nodes = checkNodeStream(data, h.size, name); !nodes) return nodes.status();

  // The node stream is a well-formed tree: octomap's own node reader builds it (readBinaryData: the header
  // is already read, and octomap's readBinary would print its debug line to stderr on every file), then
  // its view is checked once more.
  std::istringstream in{std::string(data)};
  octomap::OcTree tree(h.resolution_m);
  tree.readBinaryData(in);
  if (tree.size() != h.size || in.fail() || in.tellg() != static_cast<std::streamoff>(data.size()) ||
      tree.getTreeDepth() != kTreeDepth)
    return fail(name, "octomap could not read the tree (" + std::to_string(tree.size()) + " of " +
                          std::to_string(h.size) + " nodes)");

  OctomapWorld world;
  world.resolution_m = tree.getResolution();
  Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Array3d hi = -lo;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    ++world.leaves;
    // The leaf's extent from its key (the node's centre key), in double: key boundaries are exact
    // multiples of the resolution, so boxes of neighbouring leaves share their faces exactly.
    const std::int64_t span = std::int64_t{1} << (kTreeDepth - static_cast<int>(it.getDepth()));
    const octomap::OcTreeKey key = it.getKey();
    Box b;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t first = static_cast<std::int64_t>(key[a]) & ~(span - 1);
      b.min_m[a] = static_cast<double>(first - kKeyOrigin) * world.resolution_m;
      b.max_m[a] = static_cast<double>(first + span - kKeyOrigin) * world.resolution_m;
    }
    lo = lo.min(b.min_m.array());
    hi = hi.max(b.max_m.array());
    if (tree.isNodeOccupied(*it)) world.occupied.push_back(b);
  }
  if (world.occupied.empty())
    return fail(name, "no occupied leaf (" + std::to_string(world.leaves) + " leaves, all free)");
  world.bounds = Box{lo.matrix(), hi.matrix()};
  if (!world.bounds.min_m.allFinite() || !world.bounds.max_m.allFinite())
    return fail(name, "the tree's bounds are not finite");
  return world;
}

Result<OctomapWorld> readOctomap(const std::string& path) {
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) return fail(path, "no such file");
  if (std::filesystem::is_directory(st)) return fail(path, "is a directory, not a .bt file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open the file for reading");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fail(path, "reading the file failed");
  return parseOctomap(bytes, path);
}

Eigen::Vector3i voxeliseDims(const Box& box, double cell_m) {
  SCROLLGRID_CHECK(cell_m > 0.0 && std::isfinite(cell_m), "voxelise: cell_m must be positive and finite");
  Eigen::Vector3i n;
  std::int64_t total = 1;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t cells = cellsAlong(box.min_m[a], box.max_m[a], cell_m);
    SCROLLGRID_CHECK(cells <= std::numeric_limits<std::int32_t>::max(), "voxelise: more than 2^31 cells");
    n[a] = static_cast<int>(cells);
    total = std::min<std::int64_t>(total * cells, std::int64_t{1} << 40);
  }
  SCROLLGRID_CHECK(total <= std::numeric_limits<std::int32_t>::max(), "voxelise: more than 2^31 cells");
  return n;
}

std::vector<std::uint8_t> voxelise(const OctomapWorld& world, const Box& box, double cell_m) {
  const Eigen::Vector3i n = voxeliseDims(box, cell_m);
  std::vector<std::uint8_t> grid(static_cast<std::size_t>(n.x()) * n.y() * n.z(), 0);
  if (grid.empty()) return grid;
  for (const Box& b : world.occupied) {
    int first[3], last[3];  // cells [first, last) per axis
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      first[a] = static_cast<int>(firstCentreAtOrAbove(b.min_m[a], box.min_m[a], cell_m, n[a]));
      last[a] = static_cast<int>(firstCentreAtOrAbove(b.max_m[a], box.min_m[a], cell_m, n[a]));
      empty = empty || first[a] >= last[a];
    }
    if (empty) continue;
    for (int k = first[2]; k < last[2]; ++k)
      for (int j = first[1]; j < last[1]; ++j) {
        const std::size_t row = static_cast<std::size_t>(n.x()) * (j + static_cast<std::size_t>(n.y()) * k);
        std::fill(grid.begin() + static_cast<std::ptrdiff_t>(row + first[0]),
                  grid.begin() + static_cast<std::ptrdiff_t>(row + last[0]), std::uint8_t{1});
      }
  }
  return grid;
}

double occupiedAreaShare(const OctomapWorld& world, double z_m) {
  const double res = world.resolution_m;
  SCROLLGRID_CHECK(res > 0.0 && std::isfinite(res), "occupiedAreaShare: resolution_m must be positive");
  const Box& bounds = world.bounds;
  const std::int64_t nx = cellsAlong(bounds.min_m.x(), bounds.max_m.x(), res);
  const std::int64_t ny = cellsAlong(bounds.min_m.y(), bounds.max_m.y(), res);
  if (nx == 0 || ny == 0) return 0.0;
  const double u = z_m / res;
  const double nearest = std::round(u);
  // The layers whose closed extent [k res, (k + 1) res] holds z_m: one, or the two beside a boundary.
  const bool on_boundary = std::abs(u - nearest) <= kOnBoundaryCells;
  const double first_layer = on_boundary ? nearest - 1.0 : std::floor(u);
  const double last_layer = on_boundary ? nearest : first_layer;
  // Each occupied box crossing a layer's mid-height covers a rectangle of cells (centres inside); the
  // boxes of two layers overlap in xy, so the cells are counted as a union.
  std::vector<CellRect> rects;
  for (double k = first_layer; k <= last_layer; k += 1.0) {
    const double z_mid_m = (k + 0.5) * res;
    for (const Box& b : world.occupied) {
      if (!(b.min_m.z() <= z_mid_m && z_mid_m < b.max_m.z())) continue;
      rects.push_back({firstCentreAtOrAbove(b.min_m.x(), bounds.min_m.x(), res, nx),
                       firstCentreAtOrAbove(b.max_m.x(), bounds.min_m.x(), res, nx),
                       firstCentreAtOrAbove(b.min_m.y(), bounds.min_m.y(), res, ny),
                       firstCentreAtOrAbove(b.max_m.y(), bounds.min_m.y(), res, ny)});
    }
  }
  return static_cast<double>(UnionArea::cells(rects)) / (static_cast<double>(nx) * static_cast<double>(ny));
}

}  // namespace scrollgrid::sim
