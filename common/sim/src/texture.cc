#include "scrollgrid/sim/texture.h"

#include <algorithm>
#include <cmath>

namespace scrollgrid::sim {
namespace {

std::uint32_t mix(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}

// Lattice values by permutation-table hashing (the pattern repeats every 256 lattice cells; octaves differ in
// spacing and offset, so the sum does not visibly repeat). Tables built once from a fixed generator.
struct NoiseTables {
  std::uint8_t perm[512];
  float value[256];
};

const NoiseTables& tables() {
  static const NoiseTables t = [] {
    NoiseTables n{};
    std::uint32_t state = 0x2545F491u;
    auto next = [&state] { return state = mix(state + 0x9E3779B9u); };
    for (int i = 0; i < 256; ++i) n.perm[i] = static_cast<std::uint8_t>(i);
    for (int i = 255; i > 0; --i) std::swap(n.perm[i], n.perm[next() % static_cast<std::uint32_t>(i + 1)]);
    for (int i = 0; i < 256; ++i) n.perm[256 + i] = n.perm[i];
    for (float& v : n.value) v = static_cast<float>((next() >> 8) * (1.0 / 16777216.0));
    return n;
  }();
  return t;
}

struct Offset {
  int x, y, z;
};
Offset seedOffset(std::uint32_t seed) {
  const std::uint32_t h = mix(seed * 0x9E3779B1u + 0x632BE5ABu);
  return {static_cast<int>(h & 255u), static_cast<int>((h >> 8) & 255u), static_cast<int>((h >> 16) & 255u)};
}

double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// Weight of an octave of lattice spacing `spacing` seen with `footprint`: 1 from two footprints up, fading to
// 0 at one footprint (the sharpest pattern a point-sampled pixel can carry without much aliasing; a gentler
// fade leaves too little fine texture for SGBM: 1.3 px mean error at 376x240 instead of 0.47 px).
double octaveWeight(double spacing, double footprint) {
  const double r = spacing / std::max(footprint, 1e-9);
  return std::clamp(r - 1.0, 0.0, 1.0);
}

double smooth(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

double valueNoise2(double x, double y, std::uint32_t seed) {
  const NoiseTables& t = tables();
  const Offset o = seedOffset(seed);
  const double fx = std::floor(x), fy = std::floor(y);
  const int ix = static_cast<int>(fx) + o.x, iy = static_cast<int>(fy) + o.y;
  const double u = fade(x - fx), v = fade(y - fy);
  const int x0 = ix & 255, x1 = (ix + 1) & 255, y0 = iy & 255, y1 = (iy + 1) & 255;
  const double a = t.value[t.perm[t.perm[x0] + y0]], b = t.value[t.perm[t.perm[x1] + y0]];
  const double c = t.value[t.perm[t.perm[x0] + y1]], d = t.value[t.perm[t.perm[x1] + y1]];
  const double ab = a + (b - a) * u, cd = c + (d - c) * u;
  return ab + (cd - ab) * v;
}

double valueNoise3(const Eigen::Vector3d& p, std::uint32_t seed) {
  const NoiseTables& t = tables();
  const Offset o = seedOffset(seed);
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int ix = static_cast<int>(fx) + o.x, iy = static_cast<int>(fy) + o.y, iz = static_cast<int>(fz) + o.z;
  const double u = fade(p.x() - fx), v = fade(p.y() - fy), w = fade(p.z() - fz);
  const int x0 = ix & 255, x1 = (ix + 1) & 255, y0 = iy & 255, y1 = (iy + 1) & 255;
  const int z0 = iz & 255, z1 = (iz + 1) & 255;
  const int a0 = t.perm[t.perm[x0] + y0], a1 = t.perm[t.perm[x1] + y0];
  const int b0 = t.perm[t.perm[x0] + y1], b1 = t.perm[t.perm[x1] + y1];
  double plane[2];
  const int zs[2] = {z0, z1};
  for (int k = 0; k < 2; ++k) {
    const double a = t.value[t.perm[a0 + zs[k]]], b = t.value[t.perm[a1 + zs[k]]];
    const double c = t.value[t.perm[b0 + zs[k]]], d = t.value[t.perm[b1 + zs[k]]];
    const double ab = a + (b - a) * u, cd = c + (d - c) * u;
    plane[k] = ab + (cd - ab) * v;
  }
  return plane[0] + (plane[1] - plane[0]) * w;
}

double bandLimitedNoise2(double x_m, double y_m, double wavelength_m, int octaves, double gain,
                         double footprint_m, std::uint32_t seed) {
  double sum = 0.0, norm = 0.0, amp = 1.0, spacing = wavelength_m;
  for (int i = 0; i < octaves; ++i) {
    const double w = octaveWeight(spacing, footprint_m);
    const double n = w > 0.0 ? valueNoise2(x_m / spacing, y_m / spacing, seed + 131u * i) : 0.5;
    sum += amp * (0.5 + w * (n - 0.5));
    norm += amp;
    amp *= gain;
    spacing *= 0.5;
    if (w == 0.0) {  // every finer octave is faded out too: add their means at once
      for (int j = i + 1; j < octaves; ++j) sum += amp * 0.5, norm += amp, amp *= gain;
      break;
    }
  }
  return sum / norm;
}

double bandLimitedNoise3(const Eigen::Vector3d& p_m, double wavelength_m, int octaves, double gain,
                         double footprint_m, std::uint32_t seed) {
  double sum = 0.0, norm = 0.0, amp = 1.0, spacing = wavelength_m;
  for (int i = 0; i < octaves; ++i) {
    const double w = octaveWeight(spacing, footprint_m);
    const double n = w > 0.0 ? valueNoise3(p_m / spacing, seed + 131u * i) : 0.5;
    sum += amp * (0.5 + w * (n - 0.5));
    norm += amp;
    amp *= gain;
    spacing *= 0.5;
    if (w == 0.0) {
      for (int j = i + 1; j < octaves; ++j) sum += amp * 0.5, norm += amp, amp *= gain;
      break;
    }
  }
  return sum / norm;
}

double surfaceAlbedo(const Forest& forest, const RayHit& hit, const Point3& p, double footprint_m,
                     const TextureParams& params) {
  switch (hit.kind) {
    case SurfaceKind::kGround: {
      // Soil and litter: patches of a few metres, clumps of decimetres, grain down to a centimetre.
      const double n = bandLimitedNoise2(p.x(), p.y(), 3.0, 9, 0.9, footprint_m, params.seed);
      const double grain = bandLimitedNoise2(p.x(), p.y(), 0.08, 3, 0.6, footprint_m, params.seed + 17u);
      const double a = 0.5 + params.ground_contrast * (2.5 * (n - 0.5) + 0.35 * (grain - 0.5));
      return std::clamp(0.42 * a + 0.05, 0.02, 0.95);
    }
    case SurfaceKind::kTrunk: {
      // Bark: ridges stretched along the trunk, turned by the tree's yaw so trees differ.
      const Tree& t = forest.trees()[static_cast<std::size_t>(hit.tree)];
      const double c = std::cos(t.yaw_rad), s = std::sin(t.yaw_rad);
      const Eigen::Vector2d rel = p.head<2>() - t.position_m;
      // Anisotropic: 4 cm across, 30 cm along; footprint measured in the finer (across) unit.
      const Eigen::Vector3d q((c * rel.x() - s * rel.y()) / 0.04, (s * rel.x() + c * rel.y()) / 0.04,
                              (p.z() + 10.0 * t.shape) / 0.3);
      const double ridges =
          bandLimitedNoise3(q, 4.0, 6, 0.65, footprint_m / 0.04, params.seed + 101u * (1 + t.shape));
      const double a = 0.5 + params.bark_contrast * 1.1 * (ridges - 0.5);
      return std::clamp(0.32 * a + 0.06, 0.02, 0.95);
    }
    case SurfaceKind::kCrown: {
      // Foliage: leaf clusters with dark gaps.
      const double n = bandLimitedNoise3(p, 0.8, 7, 0.9, footprint_m, params.seed + 997u);
      const double a = 0.5 + params.foliage_contrast * 3.0 * (n - 0.5);
      return std::clamp(0.28 * a + 0.04, 0.02, 0.95);
    }
  }
  return 0.5;
}

double skyRadiance(const Eigen::Vector3d& dir) { return 0.78 + 0.12 * smooth(-0.2, 1.0, dir.z()); }

}  // namespace scrollgrid::sim
