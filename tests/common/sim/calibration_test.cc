// The noisy camera mode against the SGBM mode. Also the calibration tool: with
//   SCROLLGRID_CALIBRATION_FRAMES=60 SCROLLGRID_CALIBRATION_WIDTH=752 SCROLLGRID_CALIBRATION_FOREST_SEED=1
//   SCROLLGRID_CALIBRATION_VIEW_SEED=1 build/bin/test_sim --gtest_filter='Calibration*'
// it prints the per-class tables and the fitted preset of NoisyDisparityParams::calibrated(752) (width 376
// for the other preset); docs/SIMULATOR.md records the runs. By default it runs 6 views of forests the
// presets were not fitted on.

#include <cstdio>
#include <cstdlib>

#include <gtest/gtest.h>

#include "scrollgrid/sim/disparity_calibration.h"

namespace scrollgrid::sim {
namespace {

int envInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v ? std::atoi(v) : fallback;
}

void print(const char* title, const DisparityComparison& c) {
  std::printf("%s\n%s\n", title, c.table().c_str());
}

TEST(Calibration, NoisyModeReproducesTheSgbmStatisticsItWasFittedTo) {
  CalibrationParams p;
  p.frames = envInt("SCROLLGRID_CALIBRATION_FRAMES", 6);
  p.frames_per_forest = 5;
  p.camera.sgbm_width_px = envInt("SCROLLGRID_CALIBRATION_WIDTH", 376);
  p.camera.noisy = NoisyDisparityParams::calibrated(p.camera.sgbm_width_px);
  p.forest.seed = static_cast<std::uint64_t>(envInt("SCROLLGRID_CALIBRATION_FOREST_SEED", 1000));
  p.seed = static_cast<std::uint64_t>(envInt("SCROLLGRID_CALIBRATION_VIEW_SEED", 77));
  const Result<CalibrationResult> made = calibrateNoisyModel(p);
  ASSERT_TRUE(made.isOk()) << made.status().message();
  const CalibrationResult& r = made.value();
  print("SGBM mode against the truth", r.sgbm);
  print("noisy mode, fitted to these frames", r.noisy);
  print("noisy mode, the preset calibrated()", r.preset);
  std::printf("fitted preset:\n%s", presetSource(r.fitted).c_str());
  std::printf("wall ms per frame: sgbm render %.1f, match %.1f, downsample %.1f; noisy %.2f; ideal %.2f\n",
              r.sgbm_render_ms, r.sgbm_match_ms, r.sgbm_downsample_ms, r.noisy_ms, r.ideal_ms);

  // The fitted model on the same views reproduces the aggregate statistics closely.
  EXPECT_NEAR(r.noisy.invalidFractionInFov(), r.sgbm.invalidFractionInFov(), 0.01);
  // (The mean |error| is dominated by the few too-near and occluded pixels, so it varies most.)
  EXPECT_NEAR(r.noisy.meanAbsErrorPx(), r.sgbm.meanAbsErrorPx(), 0.15 * r.sgbm.meanAbsErrorPx());
  EXPECT_NEAR(r.noisy.grossErrorFraction(), r.sgbm.grossErrorFraction(), 0.01);
  EXPECT_NEAR(r.noisy.spuriousFraction(), r.sgbm.spuriousFraction(), 0.05);
  for (PixelClass c : {PixelClass::kInterior, PixelClass::kEdge, PixelClass::kTooNear}) {
    EXPECT_NEAR(r.noisy.of(c).invalidFraction(), r.sgbm.of(c).invalidFraction(), 0.05) << toString(c);
  }
  const ClassErrorModel si = summarise(r.sgbm.of(PixelClass::kInterior), PixelClass::kInterior);
  const ClassErrorModel ni = summarise(r.noisy.of(PixelClass::kInterior), PixelClass::kInterior);
  EXPECT_NEAR(ni.sigma_px, si.sigma_px, 0.15 * si.sigma_px);
  EXPECT_NEAR(ni.bias_px, si.bias_px, 0.02);

  // The preset (fitted on other forests) matches these fresh views within the spread between view sets.
  EXPECT_NEAR(r.preset.invalidFractionInFov(), r.sgbm.invalidFractionInFov(), 0.04);
  EXPECT_NEAR(r.preset.meanAbsErrorPx(), r.sgbm.meanAbsErrorPx(), 0.5 * r.sgbm.meanAbsErrorPx());
  EXPECT_NEAR(r.preset.grossErrorFraction(), r.sgbm.grossErrorFraction(), 0.025);
  const ClassErrorModel pi = summarise(r.preset.of(PixelClass::kInterior), PixelClass::kInterior);
  EXPECT_NEAR(pi.sigma_px, si.sigma_px, 0.3 * si.sigma_px);
}

}  // namespace
}  // namespace scrollgrid::sim
