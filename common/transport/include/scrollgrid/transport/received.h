#pragma once
// One sample as a Reader hands it out (dds.h), and as fault injection sees it (faults.h).

#include <cstdint>
#include <vector>

namespace scrollgrid::transport {

struct Received {
  std::uint64_t seq = 0;
  std::int64_t publish_ns = 0;
  std::int64_t receive_ns = 0;  // CLOCK_REALTIME when taken
  std::vector<std::uint8_t> payload;
};

}  // namespace scrollgrid::transport
