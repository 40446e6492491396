#include "scrollgrid/grid/geometry.h"

#include <bit>
#include <cmath>
#include <sstream>

namespace scrollgrid::grid {

std::string GridConfig::invalidReason() const {
  std::ostringstream why;
  if (num_levels < 1 || num_levels > kMaxLevels) {
    why << "num_levels must be in [1, " << kMaxLevels << "], got " << num_levels;
  } else if (!std::isfinite(finest_cell_m) || finest_cell_m <= 0.0) {
    why << "finest_cell_m must be a positive finite number, got " << finest_cell_m;
  } else {
    for (int a = 0; a < 3; ++a) {
      const int d = dims_cells[a];
      if (d < kMinDimCells || d > kMaxDimCells || !std::has_single_bit(static_cast<unsigned>(d))) {
        why << "dims_cells[" << a << "] must be a power of two in [" << kMinDimCells << ", " << kMaxDimCells
            << "], got " << d;
        break;
      }
    }
  }
  // World coordinates of the finest level must fit in int with room for shifts: the outer window spans
  // d * 2^(L-1) fine cells; keep a wide margin for positions up to about 10^6 cells.
  if (why.str().empty()) {
    const long long span = static_cast<long long>(dims_cells.maxCoeff()) << (num_levels - 1);
    const long long cells =
        static_cast<long long>(dims_cells.x()) * dims_cells.y() * dims_cells.z() * num_levels;
    if (span > (1LL << 20)) {
      why << "grid too large: the outer window spans " << span << " fine cells";
    } else if (cells > (1LL << 30)) {
      why << "grid too large: " << cells << " cells in all levels (at most 2^30)";
    }
  }
  return why.str();
}

Status GridConfig::validate() const {
  const std::string why = invalidReason();
  return why.empty() ? Status::ok() : Status::invalid("grid config: " + why);
}

Result<Geometry> Geometry::create(const GridConfig& config) {
  if (Status s = config.validate(); !s) return s;
  Geometry g;
  g.config_ = config;
  g.mask_ = Index3(config.dims_cells.array() - 1);
  const int log_y = std::countr_zero(static_cast<unsigned>(config.dims_cells.y()));
  const int log_z = std::countr_zero(static_cast<unsigned>(config.dims_cells.z()));
  g.shift_y_ = log_z;
  g.shift_x_ = log_y + log_z;
  g.cells_per_level_ = static_cast<std::size_t>(config.dims_cells.x()) *
                       static_cast<std::size_t>(config.dims_cells.y()) *
                       static_cast<std::size_t>(config.dims_cells.z());
  g.finest_cell_inv_ = 1.0 / config.finest_cell_m;
  g.setCentre(Index3::Zero());
  return g;
}

LevelOffsets Geometry::offsetsFor(const Index3& c0) const {
  LevelOffsets o{};
  for (int l = 0; l < numLevels(); ++l) o[l] = parentOf(c0, l) - dims() / 2;
  for (int l = numLevels(); l < kMaxLevels; ++l) o[l] = Index3::Zero();
  return o;
}

Index3 Geometry::partialOffset(int level) const {
  const Index3 c = parentOf(c0_, level);
  return {c.x() & 1, c.y() & 1, c.z() & 1};
}

void Geometry::setCentre(const Index3& c0) {
  c0_ = c0;
  offsets_ = offsetsFor(c0);
}

}  // namespace scrollgrid::grid
