// Distance and gradient queries: trilinear interpolation within the owner level (docs/EDT.md).

#include <algorithm>
#include <cmath>
#include <limits>

#include "scrollgrid/edt/multires_edt.h"

namespace scrollgrid::edt {

float MultiresEdt::cornerValue(int level, const Index3& cell) const {
  const grid::Geometry& g = geometry_;
  if (g.isActive(level, cell)) return std::sqrt(dist_sq_[g.levelIndex(level, cell)]);
  // Not active at this level: the owner cell of the corner's centre (coarser outside the window, finer
  // where the cell is covered), or the truncation distance outside the grid.
  const Point3 c = g.cellCentreM(level, cell);
  const Index3 fine = grid::fineCellOf(c, g.finestCellInv());
  const int owner = g.ownerLevel(fine);
  if (owner < 0) return static_cast<float>(options_.truncation_m);
  return std::sqrt(dist_sq_[g.levelIndex(owner, grid::parentOf(fine, owner))]);
}

double MultiresEdt::distanceAt(const Point3& p_m) const { return distanceAt(p_m, nullptr); }

double MultiresEdt::lowerBoundAt(const Point3& p_m) const {
  if (!p_m.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  const grid::Geometry& g = geometry_;
  const int owner = g.ownerLevelOf(p_m);
  const int coarsest = g.numLevels() - 1;
  {
    // Within a coarsest cell of the outer window's faces the stencil blends toward the truncation
    // (corners outside the window): nothing is known there.
    const double r = g.cellSizeM(coarsest);
    const Eigen::Vector3d lo = g.offset(coarsest).cast<double>() * r;
    const Eigen::Vector3d hi = (g.offset(coarsest) + g.dims()).cast<double>() * r;
    if (owner < 0 || ((p_m - lo).array() < r).any() || ((hi - p_m).array() < r).any()) return 0.0;
  }
  const double d = distanceAt(p_m, nullptr);
  int j = coarsest;
  for (int l = owner; l < coarsest; ++l) {
    const double r = g.cellSizeM(l);
    const Eigen::Vector3d lo = g.offset(l).cast<double>() * r;
    const Eigen::Vector3d hi = (g.offset(l) + g.dims()).cast<double>() * r;
    if (((p_m.array() - d) >= lo.array()).all() && ((p_m.array() + d) <= hi.array()).all()) {
      j = l;
      break;
    }
  }
  const double rq = g.cellSizeM(owner), rj = g.cellSizeM(j);
  const double bound = 0.5 * std::sqrt(3.0) * (rq + rj + (j > 0 ? rj : 0.0));
  return std::max(0.0, d - bound);
}

double MultiresEdt::distanceAt(const Point3& p_m, Eigen::Vector3d* gradient) const {
  const grid::Geometry& g = geometry_;
  if (gradient) gradient->setZero();
  // Far outside (and beyond the range of cell indices): the truncation distance.
  if (!p_m.allFinite() || p_m.cwiseAbs().maxCoeff() * g.finestCellInv() > 1e9) return options_.truncation_m;
  const int level = g.ownerLevelOf(p_m);
  if (level < 0) return options_.truncation_m;
  const double inv = 1.0 / g.cellSizeM(level);
  const Eigen::Vector3d u = p_m * inv - Eigen::Vector3d::Constant(0.5);
  const Eigen::Vector3d base = u.array().floor();
  const Eigen::Vector3d t = u - base;
  const Index3 b0 = base.cast<int>();
  double c[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) c[i][j][k] = cornerValue(level, Index3(b0.x() + i, b0.y() + j, b0.z() + k));
  const double tx = t.x(), ty = t.y(), tz = t.z();
  // Interpolate along z, then y, then x.
  double cz[2][2], dcz[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      cz[i][j] = c[i][j][0] + tz * (c[i][j][1] - c[i][j][0]);
      dcz[i][j] = c[i][j][1] - c[i][j][0];
    }
  const double cy0 = cz[0][0] + ty * (cz[0][1] - cz[0][0]);
  const double cy1 = cz[1][0] + ty * (cz[1][1] - cz[1][0]);
  const double value = cy0 + tx * (cy1 - cy0);
  if (gradient) {
    const double gx = cy1 - cy0;
    const double gy0 = cz[0][1] - cz[0][0], gy1 = cz[1][1] - cz[1][0];
    const double gy = gy0 + tx * (gy1 - gy0);
    const double gz0 = dcz[0][0] + ty * (dcz[0][1] - dcz[0][0]);
    const double gz1 = dcz[1][0] + ty * (dcz[1][1] - dcz[1][0]);
    const double gz = gz0 + tx * (gz1 - gz0);
    *gradient = Eigen::Vector3d(gx, gy, gz) * inv;
  }
  return value;
}

void MultiresEdt::distancesAt(std::span<const Point3> points_m, std::span<double> distances_m,
                              std::span<Eigen::Vector3d> gradients) const {
  SCROLLGRID_CHECK(distances_m.size() == points_m.size(), "distancesAt: distances must match points");
  SCROLLGRID_CHECK(gradients.empty() || gradients.size() == points_m.size(), "distancesAt: gradients size");
  const bool with_gradient = !gradients.empty();
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    distances_m[i] = distanceAt(points_m[i], with_gradient ? &gradients[i] : nullptr);
  }
}

}  // namespace scrollgrid::edt
