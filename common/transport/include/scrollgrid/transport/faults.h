#pragma once
// Fault injection on what a Reader takes, per topic, for testing the pipeline under dropped, late,
// duplicated, reordered and damaged messages (docs/MESSAGES.md, "Fault injection"). A spec is a list
// "TOPIC:key=value,key=value;TOPIC:..." where TOPIC is a topic's last part ("map_delta") or "*" for every
// topic without its own entry. Keys:
//   drop=P              each sample is dropped with probability P
//   burst=N             a drop takes N consecutive samples (default 1)
//   delay_ms=D          each sample is held D ms ...
//   jitter_ms=J         ... plus U(0, J) ms
//   duplicate=P         delivered twice
//   reorder=P           held back and delivered after the next sample
//   truncate=P          payload cut to a random shorter length
//   corrupt=P           one random byte of the payload flipped
//   seed=S              of the draws (default 1): the same spec and input give the same faults
// The services take specs from the YAML configuration ("faults", per process), SCROLLGRID_FAULTS (wins)
// and, while running, the fault_control topic (`scrollgrid inject`); services/runtime.

#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/transport/received.h"

namespace scrollgrid::transport {

struct FaultSpec {
  double drop = 0.0;
  int burst = 1;
  double delay_ms = 0.0, jitter_ms = 0.0;
  double duplicate = 0.0, reorder = 0.0, truncate = 0.0, corrupt = 0.0;
  std::uint64_t seed = 1;
  Status validate() const;
  bool active() const;  // injects anything at all
};

// Topic (last part, or "*") -> spec. Errors name the entry and the problem.
Result<std::map<std::string, FaultSpec>> parseFaultSpecs(std::string_view text);
// The entry for topic ("scrollgrid/map_delta" or "map_delta"), else "*", else nullopt.
std::optional<FaultSpec> faultSpecFor(const std::map<std::string, FaultSpec>& specs,
                                      const std::string& topic);

struct FaultCounters {
  std::uint64_t dropped = 0, delayed = 0, duplicated = 0, reordered = 0, truncated = 0, corrupted = 0;
  bool any() const { return dropped + delayed + duplicated + reordered + truncated + corrupted > 0; }
};

class FaultInjector {
 public:
  explicit FaultInjector(const FaultSpec& spec);
  // A new spec while running; held samples stay held, a burst in progress ends when the new spec drops
  // nothing and is cut to the new burst length otherwise.
  void setSpec(const FaultSpec& spec);
  const FaultSpec& spec() const { return spec_; }

  // The samples to hand out at now_ns: those just taken (oldest first) after the faults, together with
  // earlier ones whose delay is over, in the order they fall due.
  std::vector<Received> apply(std::vector<Received> taken, std::int64_t now_ns);
  std::size_t held() const { return held_.size() + (reordered_ ? 1 : 0); }
  const FaultCounters& counters() const { return counters_; }

 private:
  bool draw(double p);
  void hold(Received r, std::int64_t now_ns);

  FaultSpec spec_;
  std::mt19937_64 rng_;
  int burst_left_ = 0;
  std::vector<std::pair<std::int64_t, Received>> held_;  // (due, sample), in arrival order
  std::optional<Received> reordered_;
  FaultCounters counters_;
};

}  // namespace scrollgrid::transport
