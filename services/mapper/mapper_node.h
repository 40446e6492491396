#pragma once
// The mapper: owns the scrolling occupancy grid. Per disparity image it scrolls to the camera's body
// position, integrates the image and emits a map delta (the scroll and the flipped cells) with a
// consecutive delta sequence number; with scroll_ahead, a scroll goes out as a delta of its own before
// the integration, so that the EDT works on it while the mapper casts rays. Every keyframe_every images,
// and when asked, it also emits a keyframe (the whole grid) so a consumer that lost deltas can
// resynchronise. No transport here: the
// service main moves the messages (services/mapper/main.cc), tests call the node directly.

#include <cstdint>
#include <functional>
#include <string>

#include "scrollgrid/messages.pb.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::services {

struct MapperConfig {
  std::string map = "multires64x32L3@0.15";  // occupancy::parseGridSpec
  int keyframe_every = 20;                   // images between periodic keyframes (1 s at 20 Hz)
  // A scroll is sent ahead of the image's observations, as its own delta (msg::MapDelta::scroll_ahead).
  bool scroll_ahead = true;
  // The grid keeps its height while the camera stays this close to the centre cell
  // (occupancy::OccupancyGridOptions::vertical_deadband_m); 0: centred on every cell crossed.
  double vertical_deadband_m = 0.0;
  // The depth filter (occupancy::OccupancyGridOptions, docs/GRID.md): obstacles only within
  // max_hit_range_m, isolated disparities (fewer than disparity_min_support agreeing neighbours) dropped,
  // a hit holding the unknown cells around it against the image's misses (hit_guard); 0 / false: off (the
  // thesis). For planner: safe, 8 m, 2 and true.
  double max_hit_range_m = 0.0;
  int disparity_min_support = 0;
  bool hit_guard = false;
  std::uint64_t epoch = 1;  // identifies this mapper's run (the service sets its start time): consumers
                            // notice a restarted mapper, whose delta sequence starts again at 1
  // The grid's options: the map spec's, with the settings above.
  Result<occupancy::OccupancyGridOptions> gridOptions() const;
  Status validate() const;
};

struct MapperOutput {
  msg::MapDelta delta;
  // A keyframe is due (periodic or requested): the caller publishes the delta first, then
  // keyframe(stamp), so that making the keyframe does not delay the delta.
  bool keyframe_due = false;
};

struct MapperStats {
  std::uint64_t images = 0;
  std::uint64_t invalid = 0;  // rejected images (bad message or update error)
  std::uint64_t dropped = 0;  // sequence gaps in the incoming images
  std::uint64_t keyframes = 0;
  std::uint64_t scrolls = 0;           // images on which the grid scrolled
  std::uint64_t vertical_scrolls = 0;  // of them, those that moved it along z
  std::string last_error;
};

class MapperNode {
 public:
  static Result<MapperNode> create(const MapperConfig& config);

  // One disparity message; the body position is the camera's (the grid is centred on it). An invalid
  // message is counted and returns its reason; the grid is then unchanged. With scroll_ahead and when
  // the grid scrolls, `ahead` receives the scroll's delta before the image is integrated (without
  // `ahead` the scroll goes out in the returned delta).
  using AheadSink = std::function<void(const msg::MapDelta&)>;
  Result<MapperOutput> onDisparity(const msg::Disparity& message,
                                   const std::vector<std::uint8_t>* bulk = nullptr,
                                   const AheadSink& ahead = {});
  // Restores the grid from a keyframe (a restarted mapper continues the map it had); the grid is
  // unchanged on error.
  Status restore(const msg::MapKeyframe& keyframe);
  // A keyframe request: the next output has keyframe_due.
  void requestKeyframe() { keyframe_requested_ = true; }
  // The current grid as a keyframe message.
  msg::MapKeyframe keyframe(std::int64_t stamp_ns) const;

  const occupancy::OccupancyGrid& grid() const { return grid_; }
  const MapperStats& stats() const { return stats_; }
  std::uint64_t lastDeltaSeq() const { return delta_seq_; }

 private:
  MapperNode(const MapperConfig& config, occupancy::OccupancyGrid grid)
      : config_(config), grid_(std::move(grid)) {}
  // The next delta message (the next sequence number) carrying delta.
  msg::MapDelta deltaMessage(const edt::MapDelta& delta, std::int64_t stamp_ns, bool scroll_ahead);

  MapperConfig config_;
  occupancy::OccupancyGrid grid_;
  MapperStats stats_;
  std::uint64_t delta_seq_ = 0;
  std::uint64_t last_image_seq_ = 0;
  std::int64_t last_image_stamp_ns_ = 0;
  bool keyframe_requested_ = true;  // the first output carries one
};

}  // namespace scrollgrid::services
