#pragma once
// Procedural textures for the rendered stereo pairs: band-limited value noise fixed to the world, so both
// cameras of a pair see the same pattern on a surface (what stereo matching needs) and distant surfaces fade
// to their mean instead of aliasing.

#include <cstdint>

#include <Eigen/Core>

#include "scrollgrid/sim/forest.h"

namespace scrollgrid::sim {

// Smooth value noise in [0, 1] on the unit lattice (quintic interpolation of hashed lattice values).
double valueNoise2(double x, double y, std::uint32_t seed);
double valueNoise3(const Eigen::Vector3d& p, std::uint32_t seed);

// Sum of `octaves` octaves of value noise with lattice spacing wavelength / 2^i and amplitude gain^i,
// normalised to [0, 1]. An octave whose spacing is below two footprints (the surface length one pixel
// covers) fades out to its mean: the pattern is band-limited to what the pixel can resolve.
double bandLimitedNoise2(double x_m, double y_m, double wavelength_m, int octaves, double gain,
                         double footprint_m, std::uint32_t seed);
double bandLimitedNoise3(const Eigen::Vector3d& p_m, double wavelength_m, int octaves, double gain,
                         double footprint_m, std::uint32_t seed);

struct TextureParams {
  double ground_contrast = 1.0;  // 0 gives a uniform (textureless) ground, as plain Gazebo ground planes
  double bark_contrast = 1.0;
  double foliage_contrast = 1.0;
  std::uint32_t seed = 7;
};

// Albedo in [0, 1] of the surface at `hit` (a hit of `forest`), at point p_m, seen with footprint_m per
// pixel.
double surfaceAlbedo(const Forest& forest, const RayHit& hit, const Point3& p_m, double footprint_m,
                     const TextureParams& params);

// Radiance in [0, 1] of the sky in the unit direction dir: a smooth gradient, textureless.
double skyRadiance(const Eigen::Vector3d& dir);

}  // namespace scrollgrid::sim
