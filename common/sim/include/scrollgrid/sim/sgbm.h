#pragma once
// Stereo matching of a rendered pair with OpenCV's StereoSGBM (the thesis's depth source), and the
// downsampling of the disparity to the mapper's 160x120 image. OpenCV stays inside the .cc files.

#include <span>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/occupancy/camera.h"
#include "scrollgrid/sim/stereo_renderer.h"

namespace scrollgrid::sim {

struct SgbmParams {
  // 0: the VI-Sensor's 64 disparities scaled with the image width and rounded up to a multiple of 16
  // (64 at 752 px, 32 at 376 px), which keeps the minimum range f B / n at 0.77 m.
  int num_disparities = 0;
  int block_size = 5;
  int uniqueness_ratio = 10;      // percent
  int speckle_window_size = 100;  // px; 0 disables the speckle filter
  int speckle_range_px = 2;
  int disp12_max_diff_px = 1;  // left-right consistency; < 0 disables
  int pre_filter_cap = 63;
  // Run OpenCV on one thread (cv::setNumThreads(1), which is process-wide): experiments run parallel jobs on
  // few cores, and REFERENCE.md's timings are single-core.
  bool single_thread = true;
  Status validate() const;
  int numDisparitiesFor(int width_px) const;
};

// Float disparity of the left image at the pair's resolution (px of that image); NaN where SGBM found no
// match (including the leftmost numDisparities columns, which have no search range).
std::vector<float> sgbmDisparity(const StereoPair& pair, const SgbmParams& params);

// Disparity `src` of camera src_cam resampled to the camera `dst` (same optical centre and orientation,
// square pixels): each destination pixel takes the median of the valid source pixels inside its footprint,
// scaled by dst.focal / src.focal, or NaN when fewer than min_valid_fraction of them are valid, when the
// footprint's centre lies outside the source image, or when the result is outside dst's disparity range.
std::vector<float> downsampleDisparity(std::span<const float> src, const PinholeCamera& src_cam,
                                       const occupancy::StereoCameraModel& dst,
                                       double min_valid_fraction = 0.5);

}  // namespace scrollgrid::sim
