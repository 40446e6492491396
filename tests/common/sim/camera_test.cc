// Camera poses, the three disparity modes, the renderer, SGBM and downsampling on known scenes.

#include "scrollgrid/sim/camera.h"

#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/sgbm.h"
#include "scrollgrid/sim/stereo_renderer.h"
#include "support/random.h"

namespace scrollgrid::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

occupancy::StereoCameraModel modelOf(const PinholeCamera& c) {
  occupancy::StereoCameraModel m;
  m.width_px = c.width_px;
  m.height_px = c.height_px;
  m.focal_px = c.focal_px;
  m.cx_px = c.cx_px;
  m.cy_px = c.cy_px;
  m.baseline_m = ViSensor::kBaselineM;
  m.min_disparity_px = 1e-3;
  m.max_disparity_px = 1e6;
  return m;
}

// A wall of a scene: one fat trunk (radius 2 m) 8 m ahead of a camera at 1 m, crown far above, and ground.
Forest wallScene() {
  Tree t;
  t.position_m = {10.0, 0.0};
  t.trunk_radius_m = 2.0;
  t.height_m = 30.0;
  t.crown_base_m = 25.0;
  t.crown_radius_m = 2.5;
  return Forest({t}, 20.0);
}

Eigen::Isometry3d wallPose() { return cameraPose(Point3(0.0, 0.0, 1.0), 0.0); }

TEST(CameraPose, FromALevelBodyEqualsTheYawOnlyPose) {
  const Point3 p(1.0, 2.0, 1.5);
  const double yaw = 0.7;
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  body.translation() = p;
  const Eigen::Isometry3d a = cameraPoseFromBody(body), b = cameraPose(p, yaw);
  EXPECT_TRUE(a.isApprox(b, 1e-12)) << a.matrix() << "\n" << b.matrix();
}

TEST(CameraPose, OpticalAxisLooksForwardPitchedDownAndTiltsWithTheBody) {
  const Eigen::Isometry3d level = cameraPose(Point3::Zero(), 0.0);
  const Eigen::Vector3d z = level.linear().col(2);
  EXPECT_NEAR(z.x(), std::cos(0.1), 1e-12);
  EXPECT_NEAR(z.z(), -std::sin(0.1), 1e-12);
  EXPECT_NEAR(level.translation().x(), 0.1, 1e-12);
  EXPECT_NEAR(level.linear().col(0).y(), -1.0, 1e-12);  // image x to the right of the body (-y)
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // nose down 0.2 rad
  const Eigen::Vector3d tilted = cameraPoseFromBody(body).linear().col(2);
  EXPECT_NEAR(tilted.z(), -std::sin(0.3), 1e-12);
}

TEST(ViSensorCamera, ScalesWithWidth) {
  const PinholeCamera full = viSensorCamera(752), half = viSensorCamera(376);
  EXPECT_EQ(full.height_px, 480);
  EXPECT_EQ(half.height_px, 240);
  EXPECT_DOUBLE_EQ(half.focal_px, 448.1 / 2.0);
  EXPECT_NEAR(2.0 * std::atan(376.0 / 448.1), 80.0 * M_PI / 180.0, 0.01);  // 80 deg horizontal FOV
  SgbmParams p;
  EXPECT_EQ(p.numDisparitiesFor(752), 64);
  EXPECT_EQ(p.numDisparitiesFor(376), 32);
}

TEST(SensorFov, The160x120ImageHas102RowsInsideTheSensor) {
  const occupancy::StereoCameraModel c = thesisDisparityCamera();
  int rows = 0;
  for (int v = 0; v < c.height_px; ++v) rows += insideSensorFov(c, 80, v);
  EXPECT_EQ(rows, 102);
  EXPECT_FALSE(insideSensorFov(c, 80, 8));
  EXPECT_TRUE(insideSensorFov(c, 80, 9));
  EXPECT_TRUE(insideSensorFov(c, 80, 110));
  EXPECT_FALSE(insideSensorFov(c, 80, 111));
  for (int u = 0; u < c.width_px; ++u) EXPECT_TRUE(insideSensorFov(c, u, 60)) << u;  // all 80 deg across
}

TEST(IdealSource, IsTheTrueDisparityWithRowsOutsideTheSensorMasked) {
  const Forest forest = wallScene();
  IdealDisparitySource sut(forest, true);
  const DisparityImage img = sut.render(wallPose());
  const std::vector<float> truth = trueDisparity(forest, sut.camera(), wallPose());
  ASSERT_EQ(img.disparity_px.size(), 160u * 120u);
  for (int v = 0; v < 120; ++v) {
    for (int u = 0; u < 160; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 160 + u;
      if (!insideSensorFov(sut.camera(), u, v)) {
        EXPECT_TRUE(std::isnan(img.disparity_px[i]));
      } else if (std::isnan(truth[i])) {
        EXPECT_TRUE(std::isnan(img.disparity_px[i]));
      } else {
        EXPECT_EQ(img.disparity_px[i], truth[i]);
      }
    }
  }
  // The wall: at the image centre the ray meets the trunk 8 m ahead along the axis pitched 0.1 rad down.
  const std::size_t centre = 60 * 160 + 80;
  const double depth = (8.0 - 0.1) / std::cos(0.1);  // along the optical axis to the plane x = 8 m
  EXPECT_NEAR(img.disparity_px[centre], sut.camera().focal_px * 0.11 / depth, 0.05);
  EXPECT_TRUE(img.frame().validate().isOk());
}

TEST(StereoRenderer, NoiseHasTheVISensorSigmaAndSeedsRepeat) {
  const Forest forest = wallScene();
  StereoRenderParams p;
  p.width_px = 188;
  p.seed = 1;
  StereoRenderer a = StereoRenderer::create(forest, p).value();
  StereoRenderer b = StereoRenderer::create(forest, p).value();
  p.seed = 2;
  StereoRenderer c = StereoRenderer::create(forest, p).value();
  const StereoPair pa = a.render(wallPose()), pb = b.render(wallPose()), pc = c.render(wallPose());
  EXPECT_EQ(pa.left.pixels, pb.left.pixels);
  EXPECT_EQ(pa.right.pixels, pb.right.pixels);
  double sum = 0.0, sum2 = 0.0;
  long n = 0;
  for (std::size_t i = 0; i < pa.left.pixels.size(); ++i) {
    const int x = pa.left.pixels[i], y = pc.left.pixels[i];
    if (x < 8 || x > 247 || y < 8 || y > 247) continue;  // away from clipping
    sum += x - y, sum2 += double(x - y) * (x - y), ++n;
  }
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  // Two independent draws of sigma = 0.007 * 255 each, plus quantisation (1/12 per image).
  const double expected = std::sqrt(2.0 * (std::pow(0.007 * 255.0, 2) + 1.0 / 12.0));
  EXPECT_NEAR(sd, expected, 0.05 * expected);
}

TEST(StereoRenderer, RightViewIsTheLeftShiftedByTheTrueDisparity) {
  const Forest forest = wallScene();
  StereoRenderParams p;
  p.width_px = 376;
  p.pixel_noise_sigma = 0.0;
  StereoRenderer sut = StereoRenderer::create(forest, p).value();
  const Eigen::Isometry3d pose = wallPose();
  const std::vector<float> left = sut.radiance(pose);
  const std::vector<float> right = sut.radiance(pose * Eigen::Translation3d(0.11, 0.0, 0.0));
  const std::vector<float> d = renderIdealDisparity(forest, modelOf(sut.camera()), pose, 1e4);
  const int w = sut.camera().width_px, h = sut.camera().height_px;
  double shifted = 0.0, unshifted = 0.0;
  long n = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 60; u < w - 2; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      if (!std::isfinite(d[i]) || d[i] < 1.0) continue;
      const double x = u - d[i];
      const int x0 = static_cast<int>(std::floor(x));
      const double f = x - x0;
      const double r = (1 - f) * right[static_cast<std::size_t>(v) * w + x0] +
                       f * right[static_cast<std::size_t>(v) * w + x0 + 1];
      shifted += std::abs(left[i] - r);
      unshifted += std::abs(left[i] - right[i]);
      ++n;
    }
  }
  ASSERT_GT(n, 10000);
  EXPECT_LT(shifted / n, 0.01);                 // under 2.6 grey levels
  EXPECT_GT(unshifted / n, 4.0 * shifted / n);  // the texture carries the disparity
}

TEST(Sgbm, LeftColumnsWithoutSearchRangeAreInvalid) {
  const Forest forest = wallScene();
  StereoRenderParams p;
  p.width_px = 376;
  StereoRenderer r = StereoRenderer::create(forest, p).value();
  const std::vector<float> d = sgbmDisparity(r.render(wallPose()), SgbmParams{});
  for (int v = 0; v < 240; v += 7) {
    for (int u = 0; u < 32; ++u)
      EXPECT_TRUE(std::isnan(d[static_cast<std::size_t>(v) * 376 + u])) << u << "," << v;
  }
}

// SGBM against the truth on the wall scene, at the VI-Sensor's resolution and at half of it.
TEST(Sgbm, DisparityOfAKnownSceneIsWithinTheErrorBudget) {
  const Forest forest = wallScene();
  for (int width : {752, 376}) {
    StereoRenderParams p;
    p.width_px = width;
    StereoRenderer r = StereoRenderer::create(forest, p).value();
    const StereoPair pair = r.render(wallPose());
    const std::vector<float> d = sgbmDisparity(pair, SgbmParams{});
    const std::vector<float> truth = renderIdealDisparity(forest, modelOf(pair.camera), wallPose(), 1e4);
    const int n_disp = SgbmParams{}.numDisparitiesFor(width);
    std::vector<double> err;
    long valid_truth = 0, invalid = 0;
    for (int v = 2; v < pair.camera.height_px - 2; ++v) {
      for (int u = n_disp; u < width - 2; ++u) {
        const std::size_t i = static_cast<std::size_t>(v) * width + u;
        const float t = truth[i];
        // Smooth surfaces only (no discontinuity within 2 px) with a disparity in range.
        bool smooth = std::isfinite(t) && t >= 1.0 && t < n_disp - 1;
        for (int k = -2; k <= 2 && smooth; ++k) {
          for (int j = -2; j <= 2 && smooth; ++j) {
            const float q = truth[static_cast<std::size_t>(v + k) * width + u + j];
            smooth = std::isfinite(q) && std::abs(q - t) < 0.5 * (1 + std::abs(k) + std::abs(j));
          }
        }
        if (!smooth) continue;
        ++valid_truth;
        if (!std::isfinite(d[i])) {
          ++invalid;
          continue;
        }
        err.push_back(std::abs(d[i] - t));
      }
    }
    ASSERT_GT(valid_truth, 1000);
    const double mean = std::accumulate(err.begin(), err.end(), 0.0) / err.size();
    std::sort(err.begin(), err.end());
    std::printf("SGBM %dx%d on the wall scene: mean |e| %.3f px, median %.3f px, invalid %.3f\n", width,
                pair.camera.height_px, mean, err[err.size() / 2], double(invalid) / valid_truth);
    EXPECT_LT(mean, 0.6) << width;  // REFERENCE.md: 0.36-0.46 px on its scenes
    EXPECT_LT(err[err.size() / 2], 0.3) << width;
    EXPECT_LT(double(invalid) / valid_truth, 0.1) << width;
  }
}

TEST(Downsample, ScalesByTheFocalRatioAndTakesTheMedian) {
  const PinholeCamera src = viSensorCamera(376);
  const occupancy::StereoCameraModel dst = thesisDisparityCamera();
  std::vector<float> d(static_cast<std::size_t>(src.width_px) * src.height_px, 23.5f);
  // A block of invalid pixels and one of outliers.
  for (int v = 100; v < 140; ++v) {
    for (int u = 100; u < 140; ++u) d[static_cast<std::size_t>(v) * src.width_px + u] = kNaN;
  }
  for (int v = 0; v < src.height_px; ++v) d[static_cast<std::size_t>(v) * src.width_px + 300] = 60.0f;
  const std::vector<float> out = downsampleDisparity(d, src, dst);
  const double scale = dst.focal_px / src.focal_px;
  int nan_inside = 0;
  for (int v = 0; v < dst.height_px; ++v) {
    for (int u = 0; u < dst.width_px; ++u) {
      const float o = out[static_cast<std::size_t>(v) * dst.width_px + u];
      const double x = (u - dst.cx_px) / scale + src.cx_px, y = (v - dst.cy_px) / scale + src.cy_px;
      if (!insideSensorFov(dst, u, v)) {
        EXPECT_TRUE(std::isnan(o)) << u << "," << v;
      } else if (x > 101 && x < 138 && y > 101 && y < 138) {
        EXPECT_TRUE(std::isnan(o)) << u << "," << v;
        ++nan_inside;
      } else if (std::isfinite(o)) {
        EXPECT_NEAR(o, 23.5 * scale, 1e-4) << u << "," << v;  // the outlier column never wins the median
      }
    }
  }
  EXPECT_GT(nan_inside, 150);
}

TEST(Downsample, NeedsHalfTheFootprintValid) {
  const PinholeCamera src = viSensorCamera(752);
  occupancy::StereoCameraModel dst = thesisDisparityCamera();
  std::vector<float> d(static_cast<std::size_t>(src.width_px) * src.height_px, kNaN);
  for (std::size_t i = 0; i < d.size(); i += 3) d[i] = 20.0f;  // a third valid everywhere
  for (float o : downsampleDisparity(d, src, dst, 0.5)) EXPECT_TRUE(std::isnan(o));
  int valid = 0;
  for (float o : downsampleDisparity(d, src, dst, 0.25)) valid += std::isfinite(o);
  EXPECT_GT(valid, 160 * 100);
}

TEST(SgbmSource, ReturnsThe160x120ImageNearTheTruth) {
  const Forest forest = wallScene();
  DisparityCameraConfig cfg;
  cfg.mode = DisparityMode::kSgbm;
  Result<std::unique_ptr<DisparitySource>> made = makeDisparitySource(forest, cfg);
  ASSERT_TRUE(made.isOk()) << made.status().message();
  DisparitySource& sut = *made.value();
  EXPECT_EQ(sut.mode(), DisparityMode::kSgbm);
  const DisparityImage img = sut.render(wallPose());
  EXPECT_TRUE(img.frame().validate().isOk());
  const std::vector<float> truth = trueDisparity(forest, sut.camera(), wallPose());
  const std::vector<PixelClass> cls = classifyPixels(truth, sut.camera(), {});
  long interior = 0, valid = 0, close = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (cls[i] != PixelClass::kInterior) continue;
    ++interior;
    if (!std::isfinite(img.disparity_px[i])) continue;
    ++valid;
    close += std::abs(img.disparity_px[i] - truth[i]) < 0.5;
  }
  ASSERT_GT(interior, 5000);
  EXPECT_GT(double(valid) / interior, 0.95);
  EXPECT_GT(double(close) / valid, 0.9);
  const auto& timing = static_cast<SgbmDisparitySource&>(sut).lastTiming();
  std::printf("sgbm mode 376x240 -> 160x120: render %.1f ms, match %.1f ms, downsample %.1f ms (wall)\n",
              timing.render_ms, timing.match_ms, timing.downsample_ms);
}

TEST(PixelClasses, MarkBorderSkyNearEdgesAndOcclusions) {
  occupancy::StereoCameraModel c = thesisDisparityCamera();
  // Rows: background at 2 px with a foreground block at 8 px in columns 60-79, sky in the top rows.
  std::vector<float> t(160 * 120, 2.0f);
  for (int v = 0; v < 120; ++v) {
    for (int u = 60; u < 80; ++u) t[static_cast<std::size_t>(v) * 160 + u] = 8.0f;
    for (int u = 100; u < 110; ++u) t[static_cast<std::size_t>(v) * 160 + u] = 20.0f;  // nearer than 0.77 m
  }
  for (int v = 0; v < 20; ++v) {
    for (int u = 0; u < 160; ++u) t[static_cast<std::size_t>(v) * 160 + u] = kNaN;
  }
  const std::vector<PixelClass> sut = classifyPixels(t, c, {});
  auto at = [&](int u, int v) { return sut[static_cast<std::size_t>(v) * 160 + u]; };
  EXPECT_EQ(at(80, 5), PixelClass::kOutsideFov);
  EXPECT_EQ(at(5, 60), PixelClass::kLeftBorder);
  EXPECT_EQ(at(40, 15), PixelClass::kNoTruth);
  EXPECT_EQ(at(105, 60), PixelClass::kTooNear);
  EXPECT_EQ(at(40, 60), PixelClass::kInterior);
  EXPECT_EQ(at(70, 60), PixelClass::kInterior);
  // Left of the foreground, d_fg - d_bg = 6 px of background are hidden from the right camera: a
  // background pixel u lands at u - 2 in the right image, the foreground's left edge at 60 - 8 = 52.
  EXPECT_EQ(at(59, 60), PixelClass::kOccluded);
  EXPECT_EQ(at(55, 60), PixelClass::kOccluded);
  EXPECT_EQ(at(54, 60), PixelClass::kInterior);  // 54 - 2 = 52: just visible
  EXPECT_EQ(at(80, 60), PixelClass::kEdge);      // right of the foreground: visible, next to the edge
  EXPECT_EQ(at(40, 20), PixelClass::kEdge);      // below the sky
}

TEST(NoisySource, DrawsEachClassFromItsModel) {
  const Forest forest({}, 10.0);
  NoisyDisparityParams p;
  ClassErrorModel& m = p.of(PixelClass::kInterior);
  m.invalid = 0.1;
  m.bias_px = 0.05;
  m.sigma_px = 0.2;
  m.outlier = 0.1;
  m.gross.q = {2.0, 2.2, 2.5, 2.8, 3.0};
  p.classes.mask_outside_sensor_fov = false;
  p.classes.left_border_columns = 0;
  NoisyDisparitySource sut(forest, p, 7);
  const std::vector<float> truth(160 * 120, 6.0f);
  long invalid = 0, gross = 0, core = 0;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < 5; ++k) {
    for (float d : sut.corrupt(truth)) {
      if (!std::isfinite(d)) {
        ++invalid;
      } else if (std::abs(d - 6.0) > 1.5) {
        ++gross;
      } else {
        ++core, sum += d - 6.0, sum2 += (d - 6.0) * (d - 6.0);
      }
    }
  }
  const double n = 5.0 * 160 * 120;
  EXPECT_NEAR(invalid / n, 0.1, 0.01);
  EXPECT_NEAR(gross / (n - invalid), 0.1, 0.01);
  EXPECT_NEAR(sum / core, 0.05, 0.01);
  EXPECT_NEAR(std::sqrt(sum2 / core - (sum / core) * (sum / core)), 0.2, 0.01);
}

TEST(NoisySource, IsRepeatablePerSeed) {
  ForestParams fp;
  const Forest forest = Forest::generate(fp).value();
  const Mission mission = makeMission(forest, {}).value();
  const Eigen::Isometry3d pose = cameraPose(mission.start_m + Point3(8, 0, 0), 0.0);
  DisparityCameraConfig cfg;
  cfg.mode = DisparityMode::kNoisy;
  cfg.seed = 3;
  auto a = makeDisparitySource(forest, cfg).value(), b = makeDisparitySource(forest, cfg).value();
  cfg.seed = 4;
  auto c = makeDisparitySource(forest, cfg).value();
  const DisparityImage ia = a->render(pose), ib = b->render(pose), ic = c->render(pose);
  int differ_ab = 0, differ_ac = 0;
  for (std::size_t i = 0; i < ia.disparity_px.size(); ++i) {
    const float x = ia.disparity_px[i], y = ib.disparity_px[i], z = ic.disparity_px[i];
    differ_ab += !(x == y || (std::isnan(x) && std::isnan(y)));
    differ_ac += !(x == z || (std::isnan(x) && std::isnan(z)));
  }
  EXPECT_EQ(differ_ab, 0);
  EXPECT_GT(differ_ac, 1000);
  EXPECT_TRUE(ia.frame().validate().isOk());
}

// The noisy source casts only the rows of the sensor's field of view and one row around it; what it draws
// is bit for bit what the model draws from the truth of the whole image, pose after pose.
TEST(NoisySource, CastingOnlyAroundTheSensorsViewDrawsTheSameImage) {
  ForestParams fp;
  fp.density_per_m2 = 0.2;
  const Forest forest = Forest::generate(fp).value();
  const Mission mission = makeMission(forest, {}).value();
  DisparityCameraConfig cfg;
  cfg.mode = DisparityMode::kNoisy;
  cfg.seed = 5;
  auto sut = makeDisparitySource(forest, cfg).value();
  NoisyDisparityParams p = cfg.noisy;
  p.classes.mask_outside_sensor_fov = true;
  NoisyDisparitySource whole(forest, p, cfg.seed);
  std::mt19937_64 rng = test::seededRng(11);
  auto uniform = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  int compared = 0;
  for (int k = 0; k < 12; ++k) {
    Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
    body.linear() = (Eigen::AngleAxisd(uniform(-M_PI, M_PI), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(uniform(-0.3, 0.3), Eigen::Vector3d::UnitY()))
                        .toRotationMatrix();
    body.translation() = mission.start_m + Point3(uniform(0, 20), uniform(-5, 5), uniform(-0.5, 2));
    const Eigen::Isometry3d pose = cameraPoseFromBody(body);
    const DisparityImage got = sut->render(pose);
    const std::vector<float> want = whole.corrupt(trueDisparity(forest, sut->camera(), pose));
    ASSERT_EQ(got.disparity_px.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      const float a = got.disparity_px[i], b = want[i];
      ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "pose " << k << " pixel " << i;
      compared += std::isfinite(b);
    }
  }
  EXPECT_GT(compared, 12 * 5000);
}

TEST(SensorFov, BoxHoldsThePixelsInsideGrownByTheMargin) {
  const occupancy::StereoCameraModel thesis = thesisDisparityCamera();
  const PixelBox b0 = sensorFovBox(thesis, 0), b1 = sensorFovBox(thesis, 1), b30 = sensorFovBox(thesis, 30);
  EXPECT_EQ(b0.u_begin, 0);
  EXPECT_EQ(b0.u_end, 160);
  EXPECT_EQ(b0.v_begin, 9);
  EXPECT_EQ(b0.v_end, 111);
  EXPECT_EQ(b1.v_begin, 8);
  EXPECT_EQ(b1.v_end, 112);
  EXPECT_EQ(b30.v_begin, 0);  // clipped to the image
  EXPECT_EQ(b30.v_end, 120);
  // A wider image than the sensor's: columns are cut too, and the box is the tightest one.
  occupancy::StereoCameraModel wide = thesis;
  wide.width_px = 200;
  wide.cx_px = 99.5;
  const PixelBox w = sensorFovBox(wide, 0);
  for (int v = 0; v < wide.height_px; ++v) {
    for (int u = 0; u < wide.width_px; ++u) {
      const bool in_box = u >= w.u_begin && u < w.u_end && v >= w.v_begin && v < w.v_end;
      EXPECT_EQ(in_box, insideSensorFov(wide, u, v)) << u << " " << v;
    }
  }
  EXPECT_GT(w.u_begin, 0);
  EXPECT_LT(w.u_end, 200);
  // Nothing inside: an empty box.
  wide.cx_px = 1e4;
  const PixelBox none = sensorFovBox(wide, 1);
  EXPECT_GE(none.u_begin, none.u_end);
}

TEST(DisparitySource, ModesParseAndTheFactoryValidates) {
  EXPECT_EQ(parseDisparityMode("sgbm").value(), DisparityMode::kSgbm);
  EXPECT_EQ(parseDisparityMode("noisy").value(), DisparityMode::kNoisy);
  EXPECT_EQ(parseDisparityMode("ideal").value(), DisparityMode::kIdeal);
  EXPECT_FALSE(parseDisparityMode("lidar").isOk());
  for (DisparityMode m : {DisparityMode::kIdeal, DisparityMode::kSgbm, DisparityMode::kNoisy}) {
    EXPECT_EQ(parseDisparityMode(toString(m)).value(), m);
  }
  const Forest forest({}, 10.0);
  DisparityCameraConfig cfg;
  cfg.sgbm_width_px = 8;
  EXPECT_FALSE(makeDisparitySource(forest, cfg).isOk());
  cfg = {};
  cfg.sgbm.block_size = 4;
  EXPECT_FALSE(makeDisparitySource(forest, cfg).isOk());
  cfg = {};
  cfg.noisy.of(PixelClass::kEdge).invalid = 1.5;
  EXPECT_FALSE(makeDisparitySource(forest, cfg).isOk());
  EXPECT_TRUE(NoisyDisparityParams::calibrated().validate().isOk());
  EXPECT_TRUE(NoisyDisparityParams::calibrated(376).validate().isOk());
}

}  // namespace
}  // namespace scrollgrid::sim
