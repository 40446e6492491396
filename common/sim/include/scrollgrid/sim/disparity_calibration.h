#pragma once
// Calibration of the noisy camera mode against the SGBM mode: render the same views in both, compare each
// against the true disparity per pixel class, fit NoisyDisparityParams to the SGBM statistics, and check the
// fitted model reproduces them (docs/SIMULATOR.md has the numbers).

#include <string>
#include <vector>

#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/mission.h"

namespace scrollgrid::sim {

// What a measured disparity image did at the pixels of one class, against the truth (160x120 px).
struct ClassErrorStats {
  long long pixels = 0;
  long long invalid = 0;
  std::vector<float> errors;  // measured - true of the valid pixels; kNoTruth: the measured disparity
  std::vector<float> of_max;  // measured / the camera's maximum disparity of the valid pixels (not kNoTruth)
  std::vector<float> fg_errors;  // measured - the largest true disparity of the 3x3 neighbourhood

  double invalidFraction() const { return pixels ? static_cast<double>(invalid) / pixels : 0.0; }
};

// The class's statistics in the terms of ClassErrorModel: the core (median and 1.4826 MAD of the errors),
// the gross errors (beyond max(3 core sigmas, 0.2 px) from the median), the share of those within 0.5 px of
// the foreground disparity (fattening, kEdge and kOccluded only), the quantiles of the other gross errors.
ClassErrorModel summarise(const ClassErrorStats& s, PixelClass c);

class DisparityComparison {
 public:
  // measured and truth in camera's pixels (truth: NaN where nothing is in range); classes of the truth.
  void add(std::span<const float> truth, std::span<const PixelClass> classes, std::span<const float> measured,
           const occupancy::StereoCameraModel& camera);
  const ClassErrorStats& of(PixelClass c) const { return by_class_[static_cast<int>(c)]; }
  long long frames() const { return frames_; }
  // Invalid share of the pixels inside the sensor's FOV.
  double invalidFractionInFov() const;
  // Over the valid pixels with a true disparity: mean |error|, and the share with |error| > 1 px (4.7 px of
  // the VI-Sensor image); the share of kNoTruth pixels given a (spurious) disparity.
  double meanAbsErrorPx() const;
  double grossErrorFraction() const;
  double spuriousFraction() const;
  // One row per class with the fitted model's terms, then the totals.
  std::string table() const;

 private:
  ClassErrorStats by_class_[kNumPixelClasses];
  long long frames_ = 0;
};

// The noisy model whose per-class terms are those of `sgbm` (summarise() per class).
NoisyDisparityParams fitNoisyParams(const DisparityComparison& sgbm, const PixelClassParams& classes = {});

struct CalibrationParams {
  int frames = 20;  // views, spread over forests (frames_per_forest each)
  int frames_per_forest = 5;
  ForestParams forest;  // its seed is the first forest's, then +1 per forest
  MissionParams mission;
  DisparityCameraConfig camera;  // mode is ignored: sgbm, noisy (fitted) and noisy (camera.noisy) all run
  double min_clearance_m = 0.6;  // views only where a vehicle could be
  std::uint64_t seed = 1;        // of the view poses
  Status validate() const;
};

struct CalibrationResult {
  DisparityComparison sgbm;     // SGBM mode against the truth
  NoisyDisparityParams fitted;  // fitNoisyParams(sgbm)
  DisparityComparison noisy;    // the noisy mode with `fitted` on the same views
  DisparityComparison preset;   // the noisy mode with params.camera.noisy (e.g. calibrated()) on them
  double sgbm_render_ms = 0.0, sgbm_match_ms = 0.0, sgbm_downsample_ms = 0.0;  // mean per frame
  double noisy_ms = 0.0, ideal_ms = 0.0;                                       // mean per frame
};

Result<CalibrationResult> calibrateNoisyModel(const CalibrationParams& params);

// The fitted model as C++ source, for pasting into NoisyDisparityParams::calibrated().
std::string presetSource(const NoisyDisparityParams& p);

}  // namespace scrollgrid::sim
