// libFuzzer target: configuration text. The input is used as a service's YAML file (faults sections,
// services/runtime), as a fault spec (SCROLLGRID_FAULTS, fault_control) and as a grid spec
// ("multires64x32L3@0.15"). Each must be parsed or refused with a reason, never crash.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "runtime/runtime.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/transport/faults.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static const std::string path = [] {
    std::string p = "/dev/shm/scrollgrid_fuzz_config_" + std::to_string(getpid()) + ".yaml";
    std::atexit([] {
      std::remove(("/dev/shm/scrollgrid_fuzz_config_" + std::to_string(getpid()) + ".yaml").c_str());
    });
    return p;
  }();
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  (void)scrollgrid::services::faultSpecsAtStart("edt", path);
  if (auto yaml = scrollgrid::services::loadYaml(path)) {
    double rate = 0.0;
    std::string map;
    if (auto edt = scrollgrid::services::sectionOf(yaml.value(), "edt", "fuzz"))
      (void)scrollgrid::services::readKey(edt.value(), "rate_hz", &rate);
    if (auto mapper = scrollgrid::services::sectionOf(yaml.value(), "mapper", "fuzz"))
      (void)scrollgrid::services::readKey(mapper.value(), "map", &map);
  }
  (void)scrollgrid::transport::parseFaultSpecs(text);
  (void)scrollgrid::occupancy::parseGridSpec(text);
  return 0;
}
