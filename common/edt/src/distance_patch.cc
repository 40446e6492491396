#include "scrollgrid/edt/distance_patch.h"

#include <cmath>

#include "scrollgrid/edt/multires_edt.h"

namespace scrollgrid::edt {

std::size_t patchCellCount(const grid::Geometry& geometry, const ChangeMask& mask) {
  std::size_t n = 0;
  forEachPatchCell(geometry, mask, [&](int, const Index3&) { ++n; });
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
  std::vector<float> out;
  out.reserve(patchCellCount(geometry_, mask));
  forEachPatchCell(geometry_, mask, [&](int level, const Index3& cell) {
    out.push_back(std::sqrt(dist_sq_[geometry_.levelIndex(level, cell)]));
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
  std::size_t k = 0;
  forEachPatchCell(geometry_, mask, [&](int level, const Index3& cell) {
    const float m = std::min(distances_m[k++], t);
    dist_sq_[geometry_.levelIndex(level, cell)] = m * m;
  });
  initialised_ = false;  // the per-axis grids are not part of a patch
  return Status::ok();
}

}  // namespace scrollgrid::edt
