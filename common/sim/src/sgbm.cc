#include "scrollgrid/sim/sgbm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace scrollgrid::sim {

Status SgbmParams::validate() const {
  std::ostringstream why;
  if (num_disparities < 0 || num_disparities % 16 != 0 || num_disparities > 256)
    why << "num_disparities must be 0 (derived) or a multiple of 16 up to 256, got " << num_disparities;
  else if (block_size < 1 || block_size % 2 == 0 || block_size > 21)
    why << "block_size must be odd in [1, 21], got " << block_size;
  else if (uniqueness_ratio < 0 || uniqueness_ratio > 100)
    why << "uniqueness_ratio must be in [0, 100]";
  else if (speckle_window_size < 0 || speckle_range_px < 0)
    why << "speckle parameters must be >= 0";
  else if (pre_filter_cap < 1 || pre_filter_cap > 63)
    why << "pre_filter_cap must be in [1, 63]";
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("sgbm params: " + s);
}

int SgbmParams::numDisparitiesFor(int width_px) const {
  if (num_disparities > 0) return num_disparities;
  const double n = ViSensor::kNumDisparities * static_cast<double>(width_px) / ViSensor::kWidthPx;
  return std::max(16, static_cast<int>(std::ceil(n / 16.0 - 1e-9)) * 16);
}

std::vector<float> sgbmDisparity(const StereoPair& pair, const SgbmParams& params) {
  SCROLLGRID_CHECK(params.validate().isOk(), "invalid SGBM parameters");
  SCROLLGRID_CHECK(
      pair.left.width_px == pair.right.width_px && pair.left.height_px == pair.right.height_px &&
          pair.left.pixels.size() == static_cast<std::size_t>(pair.left.width_px) * pair.left.height_px &&
          pair.right.pixels.size() == pair.left.pixels.size(),
      "stereo pair images must have the same size");
  const int w = pair.left.width_px, h = pair.left.height_px;
  const int n = params.numDisparitiesFor(w);
  const int bs = params.block_size;
  if (params.single_thread && cv::getNumThreads() != 1) cv::setNumThreads(1);
  cv::Ptr<cv::StereoSGBM> sgbm =
      cv::StereoSGBM::create(0, n, bs, 8 * bs * bs, 32 * bs * bs, params.disp12_max_diff_px,
                             params.pre_filter_cap, params.uniqueness_ratio, params.speckle_window_size,
                             params.speckle_range_px, cv::StereoSGBM::MODE_SGBM_3WAY);
  // The Mats wrap the images without copying; OpenCV only reads them.
  const cv::Mat left(h, w, CV_8UC1, const_cast<std::uint8_t*>(pair.left.pixels.data()));
  const cv::Mat right(h, w, CV_8UC1, const_cast<std::uint8_t*>(pair.right.pixels.data()));
  cv::Mat disp16;
  sgbm->compute(left, right, disp16);  // CV_16S, disparity * 16, invalid (min disparity - 1) * 16
  std::vector<float> out(static_cast<std::size_t>(w) * h, std::numeric_limits<float>::quiet_NaN());
  for (int v = 0; v < h; ++v) {
    const std::int16_t* row = disp16.ptr<std::int16_t>(v);
    for (int u = 0; u < w; ++u) {
      if (row[u] >= 0) out[static_cast<std::size_t>(v) * w + u] = row[u] / 16.0f;
    }
  }
  return out;
}

std::vector<float> downsampleDisparity(std::span<const float> src, const PinholeCamera& src_cam,
                                       const occupancy::StereoCameraModel& dst, double min_valid_fraction) {
  SCROLLGRID_CHECK(src.size() == static_cast<std::size_t>(src_cam.width_px) * src_cam.height_px,
                   "source disparity size does not match its camera");
  const double s = src_cam.focal_px / dst.focal_px;  // source pixels per destination pixel
  const float scale = static_cast<float>(1.0 / s);
  std::vector<float> out(static_cast<std::size_t>(dst.width_px) * dst.height_px,
                         std::numeric_limits<float>::quiet_NaN());
  std::vector<float> valid;
  for (int v = 0; v < dst.height_px; ++v) {
    const double yc = (v - dst.cy_px) * s + src_cam.cy_px;
    if (yc < -0.5 || yc > src_cam.height_px - 0.5) continue;
    const int y0 = std::max(0, static_cast<int>(std::ceil(yc - s / 2)));
    const int y1 = std::min(src_cam.height_px, static_cast<int>(std::ceil(yc + s / 2)));
    for (int u = 0; u < dst.width_px; ++u) {
      const double xc = (u - dst.cx_px) * s + src_cam.cx_px;
      if (xc < -0.5 || xc > src_cam.width_px - 0.5) continue;
      const int x0 = std::max(0, static_cast<int>(std::ceil(xc - s / 2)));
      const int x1 = std::min(src_cam.width_px, static_cast<int>(std::ceil(xc + s / 2)));
      valid.clear();
      int total = 0;
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x, ++total) {
          const float d = src[static_cast<std::size_t>(y) * src_cam.width_px + x];
          if (std::isfinite(d)) valid.push_back(d);
        }
      }
      if (total == 0 || valid.empty() || valid.size() < min_valid_fraction * total) continue;
      const auto mid = valid.begin() + static_cast<std::ptrdiff_t>(valid.size() / 2);
      std::nth_element(valid.begin(), mid, valid.end());
      float med = *mid;
      if (valid.size() % 2 == 0) med = 0.5f * (med + *std::max_element(valid.begin(), mid));
      const float d = med * scale;
      if (dst.isValidDisparity(d)) out[static_cast<std::size_t>(v) * dst.width_px + u] = d;
    }
  }
  return out;
}

}  // namespace scrollgrid::sim
