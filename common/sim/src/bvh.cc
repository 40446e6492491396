#include "scrollgrid/sim/bvh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "scrollgrid/base/check.h"

namespace scrollgrid::sim {
namespace {

constexpr int kBins = 16;
// Deep enough for any sane input, shallow enough for the traversal stacks (64 entries).
constexpr int kMaxDepth = 48;

}  // namespace

double Aabb::area() const {
  if (empty()) return 0.0;
  const Eigen::Vector3d e = hi - lo;
  return 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
}

Bvh::Bvh(const std::vector<Aabb>& boxes, int max_leaf_items) {
  SCROLLGRID_CHECK(max_leaf_items >= 1, "a BVH leaf holds at least one item");
  SCROLLGRID_CHECK(boxes.size() < (1u << 31), "too many items for a BVH");
  if (boxes.empty()) return;
  std::vector<Eigen::Vector3d> centres(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    SCROLLGRID_CHECK(!boxes[i].empty() && boxes[i].lo.allFinite() && boxes[i].hi.allFinite(),
                     "BVH boxes must be finite and non-empty");
    centres[i] = 0.5 * (boxes[i].lo + boxes[i].hi);
  }
  std::vector<std::uint32_t> order(boxes.size());
  std::iota(order.begin(), order.end(), 0u);
  nodes_.reserve(2 * boxes.size() / static_cast<std::size_t>(max_leaf_items) + 1);
  struct Task {
    std::uint32_t begin, end;
    int depth;
  };
  // Depth first with an explicit stack, so that the first child follows its parent.
  std::vector<std::pair<Task, std::uint32_t>> stack;  // the range and the parent whose `first` it sets
  constexpr std::uint32_t kRoot = ~0u;
  stack.push_back({{0, static_cast<std::uint32_t>(boxes.size()), 0}, kRoot});
  while (!stack.empty()) {
    const Task task = stack.back().first;
    const std::uint32_t parent = stack.back().second;
    stack.pop_back();
    const std::uint32_t index = static_cast<std::uint32_t>(nodes_.size());
    if (parent != kRoot) nodes_[parent].first = index;
    Node node;
    Aabb centre_box;
    for (std::uint32_t i = task.begin; i < task.end; ++i) {
      node.box.grow(boxes[order[i]]);
      centre_box.grow(centres[order[i]]);
    }
    const std::uint32_t n = task.end - task.begin;
    auto makeLeaf = [&] {
      node.first = static_cast<std::uint32_t>(items_.size());
      node.count = n;
      for (std::uint32_t i = task.begin; i < task.end; ++i) items_.push_back(order[i]);
      nodes_.push_back(node);
    };
    if (n <= static_cast<std::uint32_t>(max_leaf_items) || task.depth >= kMaxDepth) {
      makeLeaf();
      continue;
    }
    // Binned SAH over the centres' widest axis.
    const Eigen::Vector3d extent = centre_box.hi - centre_box.lo;
    int axis = 0;
    if (extent.y() > extent[axis]) axis = 1;
    if (extent.z() > extent[axis]) axis = 2;
    std::uint32_t mid = task.begin;
    if (extent[axis] > 0.0) {
      const double lo = centre_box.lo[axis], scale = kBins / extent[axis];
      auto binOf = [&](std::uint32_t item) {
        return std::min(kBins - 1, static_cast<int>((centres[item][axis] - lo) * scale));
      };
      std::array<Aabb, kBins> bin_box;
      std::array<std::uint32_t, kBins> bin_count{};
      for (std::uint32_t i = task.begin; i < task.end; ++i) {
        const int b = binOf(order[i]);
        bin_box[b].grow(boxes[order[i]]);
        ++bin_count[b];
      }
      // Cost of splitting after bin k: area(left) * count(left) + area(right) * count(right).
      std::array<double, kBins - 1> left_cost{};
      Aabb acc;
      std::uint32_t cnt = 0;
      for (int k = 0; k < kBins - 1; ++k) {
        acc.grow(bin_box[k]), cnt += bin_count[k];
        left_cost[k] = acc.area() * cnt;
      }
      acc = Aabb{}, cnt = 0;
      double best = std::numeric_limits<double>::infinity();
      int best_k = -1;
      for (int k = kBins - 1; k >= 1; --k) {
        acc.grow(bin_box[k]), cnt += bin_count[k];
        const double cost = left_cost[k - 1] + acc.area() * cnt;
        if (cnt < n && cnt > 0 && cost < best) best = cost, best_k = k - 1;
      }
      // A leaf when no split beats testing every item (traversal costs about one item test).
      if (best_k >= 0 && best < node.box.area() * (n - 1.0)) {
        mid = static_cast<std::uint32_t>(
            std::partition(order.begin() + task.begin, order.begin() + task.end,
                           [&](std::uint32_t item) { return binOf(item) <= best_k; }) -
            order.begin());
      } else if (n <= 4u * static_cast<std::uint32_t>(max_leaf_items)) {
        makeLeaf();
        continue;
      }
    }
    if (mid == task.begin || mid == task.end) {
      // All centres coincide along the axis (or no useful split): halve by index.
      mid = task.begin + n / 2;
      std::nth_element(order.begin() + task.begin, order.begin() + mid, order.begin() + task.end,
                       [&](std::uint32_t a, std::uint32_t b) { return centres[a][axis] < centres[b][axis]; });
    }
    nodes_.push_back(node);
    // The second child is set when it is popped; the first (pushed last) is built right after this node.
    stack.push_back({{mid, task.end, task.depth + 1}, index});
    stack.push_back({{task.begin, mid, task.depth + 1}, kRoot});
  }
}

}  // namespace scrollgrid::sim
