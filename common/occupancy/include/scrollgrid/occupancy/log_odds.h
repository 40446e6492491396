#pragma once
// uint8 log-odds cells: unknown = 128, free below, occupied above (thesis sec. 3.2, 3.3).

#include <cstdint>
#include <string>

#include "scrollgrid/base/status.h"

namespace scrollgrid::occupancy {

inline constexpr std::uint8_t kUnknown = 128;
inline constexpr std::uint8_t kOccludedValue = 0;  // coarse cells hidden behind a finer level
// One uint8 step in natural log-odds. Chosen so that the OctoMap/ewok increments are whole steps.
inline constexpr double kLogOddsPerStep = 0.05;

enum class CellState : std::uint8_t { kFree = 0, kUnknown = 1, kOccupied = 2 };

struct OccupancyParams {
  int hit_steps = 17;            // +0.85 log-odds per hit
  int miss_steps = 8;            // -0.40 log-odds per miss
  std::uint8_t clamp_min = 88;   // -2.0 log-odds (OctoMap clamping_thres_min 0.12)
  std::uint8_t clamp_max = 198;  // +3.5 log-odds (OctoMap clamping_thres_max 0.97)
  // State thresholds: occupied if value > occupied_above, free if value < free_below, else unknown.
  std::uint8_t occupied_above = kUnknown;
  std::uint8_t free_below = kUnknown;

  // The multiresolution grid: three states split at 128, as eq. 3.6 requires.
  static OccupancyParams multires() { return {}; }
  // ewok's uniform grid: occupied if log-odds > 0.85, free if < -0.4 (REFERENCE.md).
  static OccupancyParams ewokBaseline() {
    OccupancyParams p;
    p.occupied_above = static_cast<std::uint8_t>(kUnknown + 17);
    p.free_below = static_cast<std::uint8_t>(kUnknown - 8);
    return p;
  }
  Status validate() const;

  CellState state(std::uint8_t v) const {
    return v > occupied_above ? CellState::kOccupied
                              : (v < free_below ? CellState::kFree : CellState::kUnknown);
  }
  std::uint8_t applyHit(std::uint8_t v) const {
    if (v >= clamp_max) return v;
    const int n = v + hit_steps;
    return static_cast<std::uint8_t>(n > clamp_max ? clamp_max : n);
  }
  std::uint8_t applyMiss(std::uint8_t v) const {
    if (v <= clamp_min) return v;
    const int n = v - miss_steps;
    return static_cast<std::uint8_t>(n < clamp_min ? clamp_min : n);
  }
};

// Eq. 3.6, L_c = L_max / 4 + L / 2 with L_max = 255, rounded toward the cell's own side of 128 (up above,
// down below, 128 stays): a transfer never changes a cell's state and moves it toward unknown.
constexpr std::uint8_t coarseToFine(std::uint8_t parent) {
  const int num = 255 + 2 * parent;  // 4 * exact value
  if (parent > kUnknown) return static_cast<std::uint8_t>((num + 3) / 4);
  if (parent < kUnknown) return static_cast<std::uint8_t>(num / 4);
  return kUnknown;
}

}  // namespace scrollgrid::occupancy
