// The services' runtime: fault specs from YAML and the environment at start, and changed while running
// through fault_control.

#include "runtime/runtime.h"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/messages/codec.h"
#include "support/wait.h"

namespace scrollgrid::services {
namespace {

int testDomain() { return 100 + static_cast<int>((getpid() + 37) % 100); }

std::string writeYaml(const std::string& text) {
  const std::string path = "/tmp/scrollgrid_runtime_test_" + std::to_string(getpid()) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

// The health's resident sizes: 64 MiB touched on the heap show in the private part.
TEST(Runtime, ResidentMemoryCountsWhatTheHeapTouches) {
  const ResidentMiB before = residentMiB();
  EXPECT_GT(before.anonymous, 0.0);
  EXPECT_GE(before.total, before.anonymous);
  std::vector<char> block(64u << 20);
  for (std::size_t i = 0; i < block.size(); i += 4096) block[i] = static_cast<char>(i >> 12);
  const ResidentMiB after = residentMiB();
  EXPECT_GT(after.anonymous - before.anonymous, 60.0);
  EXPECT_GT(after.total - before.total, 60.0);
  EXPECT_EQ(block[4096 * 5], 5);
}

TEST(Runtime, TrimmingTheHeapReturnsFreedPagesBetweenLiveOnes) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers replace malloc; malloc_trim has nothing to trim";
#endif
  // 32 MiB of 8 KiB blocks (below the mmap threshold, so from the heap), each followed by a small live
  // block: once the large ones are freed the heap cannot shrink from its top, and its free pages stay
  // resident until they are trimmed.
  constexpr int kBlocks = 4096;
  std::vector<char*> large, pinned;
  for (int i = 0; i < kBlocks; ++i) {
    large.push_back(static_cast<char*>(std::malloc(8192)));
    pinned.push_back(static_cast<char*>(std::malloc(16)));
    std::memset(large.back(), i & 0x7f, 8192);
    pinned.back()[0] = static_cast<char>(i);
  }
  const double live_mib = heapInUseMiB();
  for (char* p : large) std::free(p);
  EXPECT_GT(live_mib - heapInUseMiB(), 30.0);  // the heap in use drops at the free, not at the trim
  const double before_mib = residentMiB().anonymous;
  trimHeap();
  const double after_mib = residentMiB().anonymous;
  // Each freed 8 KiB chunk holds at least one whole page: at least 16 MiB come back.
  EXPECT_GT(before_mib - after_mib, 16.0) << before_mib << " -> " << after_mib << " MiB";
  for (int i = 0; i < kBlocks; ++i) EXPECT_EQ(pinned[i][0], static_cast<char>(i));
  for (char* p : pinned) std::free(p);
}

TEST(Runtime, FaultSpecsComeFromYamlThenTheProcessSectionThenTheEnvironment) {
  unsetenv("SCROLLGRID_FAULTS");
  const std::string path = writeYaml(
      "faults:\n  map_delta: {drop: 0.1, burst: 10}\n  '*': {delay_ms: 2}\n"
      "edt:\n  faults:\n    map_delta: {drop: 0.5}\n");
  auto edt = faultSpecsAtStart("edt", path);
  ASSERT_TRUE(edt.isOk()) << edt.status().message();
  EXPECT_DOUBLE_EQ(edt.value().at("map_delta").drop, 0.5);  // the section's entry replaces the top one
  EXPECT_EQ(edt.value().at("map_delta").burst, 1);
  EXPECT_DOUBLE_EQ(edt.value().at("*").delay_ms, 2.0);
  auto mapper = faultSpecsAtStart("mapper", path);
  ASSERT_TRUE(mapper.isOk());
  EXPECT_DOUBLE_EQ(mapper.value().at("map_delta").drop, 0.1);
  EXPECT_EQ(mapper.value().at("map_delta").burst, 10);

  setenv("SCROLLGRID_FAULTS", "trajectory:drop=0.3", 1);
  auto env = faultSpecsAtStart("edt", path);
  unsetenv("SCROLLGRID_FAULTS");
  ASSERT_TRUE(env.isOk());
  EXPECT_EQ(env.value().size(), 1u);
  EXPECT_DOUBLE_EQ(env.value().at("trajectory").drop, 0.3);

  // Not maps where maps belong (a scalar or a list document, a scalar section) are errors, not crashes.
  for (const char* bad : {"faults: [1, 2]\n", "faults:\n  map_delta: {drop: 2}\n",
                          "faults:\n  map_delta: {dorp: 0.1}\n", "faults:\n  map_delta: 0.1\n", "hello\n",
                          "[1, 2]\n", "edt: 5\n", "edt:\n  faults: x\n", "faults:\n  'a:b': {drop: 0.1}\n"}) {
    EXPECT_FALSE(faultSpecsAtStart("edt", writeYaml(bad)).isOk()) << bad;
  }
  std::remove(path.c_str());
}

using test::waitFor;

TEST(Runtime, FaultControlChangesTheFaultsOfARunningProcess) {
  unsetenv("SCROLLGRID_FAULTS");
  CommonOptions o;
  o.domain = testDomain();
  std::unique_ptr<Bus> bus = Bus::create("edt", o).value();
  transport::Reader reader = bus->reader("scrollgrid/test_control", transport::Qos::kReliable);
  transport::Participant other = transport::Participant::create(o.domain).value();
  transport::Writer data =
      transport::Writer::create(other, "scrollgrid/test_control", transport::Qos::kReliable).value();
  transport::Writer control =
      transport::Writer::create(other, topics::kFaultControl, transport::Qos::kReliable).value();
  ASSERT_TRUE(waitFor([&] { return data.matchedReaders() == 1 && control.matchedReaders() == 1; }, 5000));
  const std::vector<std::uint8_t> payload(16, 7);
  Health health;
  auto sendAndCount = [&](int n) {
    for (int i = 0; i < n; ++i) EXPECT_TRUE(data.write(payload).isOk());
    std::size_t got = 0;
    waitFor(
        [&] {
          got += reader.takeAll().size();
          const transport::FaultCounters* f = reader.faultCounters();
          return got + (f ? f->dropped : 0) >= static_cast<std::size_t>(n);
        },
        3000);
    return got;
  };
  auto sendControl = [&](const std::string& process, const std::string& spec) {
    msg::FaultControl c;
    c.set_process(process);
    c.set_spec(spec);
    const std::string bytes = c.SerializeAsString();
    EXPECT_TRUE(control.write({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}).isOk());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    bus->pollFaultControl(&health);
  };
  EXPECT_EQ(sendAndCount(10), 10u);  // no faults yet

  sendControl("edt", "test_control:drop=1");
  EXPECT_EQ(sendAndCount(10), 0u);
  EXPECT_EQ(reader.faultCounters()->dropped, 10u);

  sendControl("mapper", "");  // addressed to another process: ignored
  EXPECT_EQ(sendAndCount(5), 0u);

  const std::uint64_t invalid = health.invalid;
  sendControl("*", "test_control:drop=7");  // rejected, counted; the faults stay
  EXPECT_EQ(health.invalid, invalid + 1);
  EXPECT_EQ(sendAndCount(5), 0u);

  sendControl("*", "");  // every process: no faults
  EXPECT_EQ(sendAndCount(10), 10u);
  EXPECT_EQ(reader.faultCounters()->dropped, 20u);
}

// A publish that fails is counted by the bus (and logged), not lost without a trace.
TEST(Runtime, FailedPublishesAreCounted) {
  unsetenv("SCROLLGRID_FAULTS");
  CommonOptions o;
  o.domain = testDomain();
  std::unique_ptr<Bus> bus = Bus::create("planner", o).value();
  transport::Writer writer =
      transport::Writer::create(bus->participant(), "scrollgrid/test_publish", transport::Qos::kReliable)
          .value();
  msg::Goal goal;
  messages::fillHeader(goal.mutable_header(), 1, 1, "world", "test");
  bus->publish(writer, goal);
  EXPECT_EQ(bus->publishFailures(), 0u);
  transport::Writer kept = std::move(writer);  // `writer` no longer has a DDS writer: publishing on it fails
  for (int i = 0; i < 3; ++i) bus->publish(writer, goal);
  EXPECT_EQ(bus->publishFailures(), 3u);
  bus->publish(kept, goal);
  EXPECT_EQ(bus->publishFailures(), 3u);
}

}  // namespace
}  // namespace scrollgrid::services
