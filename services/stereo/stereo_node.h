#pragma once
// The stereo service's logic: a rectified grey stereo pair in, OpenCV StereoSGBM at the pair's
// resolution, the disparity downsampled to the thesis's 160x120 image out (sim::sgbmDisparity,
// sim::thesisImageFromSgbm: the same code as the simulator's sgbm camera mode). Stamp, sequence and
// pose pass through, so the mapper integrates the image where it was taken.

#include <cstdint>
#include <string>
#include <vector>

#include "scrollgrid/messages.pb.h"
#include "scrollgrid/sim/sgbm.h"

namespace scrollgrid::services {

struct StereoNodeConfig {
  sim::SgbmParams sgbm;
  double min_valid_fraction = 0.5;      // of a 160x120 pixel's footprint (sim::downsampleDisparity)
  bool mask_outside_sensor_fov = true;  // as the simulator's camera modes
  Status validate() const;
};

struct StereoNodeStats {
  std::uint64_t pairs = 0;    // matched
  std::uint64_t invalid = 0;  // rejected
  std::string last_error;
};

class StereoNode {
 public:
  static Result<StereoNode> create(const StereoNodeConfig& config);
  // The disparity image of a pair (pixels inline); an error, counted, for an invalid pair.
  Result<msg::Disparity> onPair(const msg::StereoPair& message,
                                const std::vector<std::uint8_t>* bulk = nullptr);
  const StereoNodeStats& stats() const { return stats_; }

 private:
  explicit StereoNode(const StereoNodeConfig& config) : config_(config) {}
  StereoNodeConfig config_;
  StereoNodeStats stats_;
};

}  // namespace scrollgrid::services
