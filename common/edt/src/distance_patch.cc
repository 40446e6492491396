#include "scrollgrid/edt/distance_patch.h"

#include <cmath>

#include "scrollgrid/edt/multires_edt.h"

namespace scrollgrid::edt {

std::size_t patchCellCount(const grid::Geometry& geometry, const ChangeMask& mask) {
  std::size_t n = 0;
  forEachPatchBox(geometry, mask, [&](int, const Index3& lo, const Index3& hi) {
    const Index3 size = (hi - lo).cwiseMax(0);
    n += static_cast<std::size_t>(size.x()) * size.y() * size.z();
  });
  return n;
}

bool maskMatches(const grid::Geometry& geometry, const ChangeMask& mask) {
  return !mask.full && mask.coarsest_level == geometry.coarsestLevel() &&
         mask.dims_cells == geometry.dims() &&
         mask.coarse_offset == geometry.offset(geometry.coarsestLevel()) &&
         mask.blocks.size() == geometry.cellsPerLevel();
}

std::vector<float> MultiresEdt::exportPatch(const ChangeMask& mask) const {
  SCROLLGRID_CHECK(maskMatches(geometry_, mask), "exportPatch: the mask does not fit the transform");
  std::vector<float> out(patchCellCount(geometry_, mask));
  float* next = out.data();
  forEachPatchRun(geometry_, mask, [&](std::size_t slot, int count) {
    const float* from = dist_sq_.data() + slot;
    for (int i = 0; i < count; ++i) next[i] = std::sqrt(from[i]);
    next += count;
  });
  return out;
}

Status MultiresEdt::importPatch(const grid::LevelOffsets& offsets, const ChangeMask& mask,
                                std::span<const float> distances_m) {
  grid::Geometry after = geometry_;
  after.setCentre(offsets[0] + geometry_.dims() / 2);
  for (int l = 0; l < geometry_.numLevels(); ++l) {
    if (after.offset(l) != offsets[l]) return Status::invalid("edt patch: offsets are not centred");
  }
  if (!maskMatches(after, mask)) return Status::invalid("edt patch: the change mask does not fit the grid");
  if (patchCellCount(after, mask) != distances_m.size())
    return Status::invalid("edt patch: wrong number of distances for its change mask");
  for (float v : distances_m) {
    if (!std::isfinite(v) || v < 0.0f)
      return Status::invalid("edt patch: a distance is negative or not finite");
  }
  if (after.offsets() != geometry_.offsets()) adoptGeometry(offsets);
  const float t = static_cast<float>(options_.truncation_m);
  const float* next = distances_m.data();
  forEachPatchRun(geometry_, mask, [&](std::size_t slot, int count) {
    float* to = dist_sq_.data() + slot;
    for (int i = 0; i < count; ++i) {
      const float m = std::min(next[i], t);
      to[i] = m * m;
    }
    next += count;
  });
  initialised_ = false;  // the per-axis grids are not part of a patch
  return Status::ok();
}

}  // namespace scrollgrid::edt
