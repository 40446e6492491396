// Cyclone DDS topics and the shared-memory ring (common/transport).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>

#include "scrollgrid/transport/dds.h"
#include "scrollgrid/transport/shm_ring.h"
#include "support/random.h"
#include "support/wait.h"

namespace scrollgrid::transport {
namespace {

// A domain of its own per test process, so parallel test runs do not see each other.
int testDomain() { return 100 + static_cast<int>(getpid() % 100); }

std::string uniqueName(const std::string& what) {
  return "/scrollgrid.test." + std::to_string(getpid()) + "." + what;
}

std::vector<std::uint8_t> randomBytes(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng = test::seededRng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

using test::waitFor;

TEST(Crc32c, KnownValues) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32c({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xE3069283u);
  EXPECT_EQ(crc32c({}), 0u);
}

// Bit by bit, the definition of CRC-32C (reflected polynomial 0x82F63B78).
std::uint32_t crcBitwise(const std::vector<std::uint8_t>& data) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : data) {
    c ^= b;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0x82F63B78u & (0u - (c & 1u)));
  }
  return ~c;
}

TEST(Crc32c, EqualsTheBitwiseDefinitionOnRandomData) {
  for (std::size_t n = 0; n < 300; n += 7) {
    const std::vector<std::uint8_t> data = randomBytes(n, 1000 + n);
    EXPECT_EQ(crc32c(data), crcBitwise(data)) << n;
  }
}

TEST(Dds, ReliableTopicDeliversEveryMessageInOrder) {
  Participant pub = Participant::create(testDomain()).value();
  Participant sub = Participant::create(testDomain()).value();
  Reader reader = Reader::create(sub, "test_reliable", Qos::kReliable).value();
  Writer writer = Writer::create(pub, "test_reliable", Qos::kReliable).value();
  ASSERT_TRUE(waitFor([&] { return writer.matchedReaders() == 1 && reader.matchedWriters() == 1; }, 5000));
  std::vector<std::vector<std::uint8_t>> sent;
  for (int i = 0; i < 20; ++i) {
    sent.push_back(randomBytes(static_cast<std::size_t>(i * 997), static_cast<std::uint64_t>(i)));
    Result<std::uint64_t> seq = writer.write(sent.back());
    ASSERT_TRUE(seq.isOk()) << seq.status().message();
    EXPECT_EQ(seq.value(), static_cast<std::uint64_t>(i + 1));
  }
  std::vector<Received> got;
  ASSERT_TRUE(waitFor(
      [&] {
        reader.wait(10);
        for (Received& r : reader.takeAll()) got.push_back(std::move(r));
        return got.size() >= sent.size();
      },
      5000));
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].seq, i + 1);
    EXPECT_EQ(got[i].payload, sent[i]);
    EXPECT_GE(got[i].receive_ns, got[i].publish_ns);
  }
}

// A reader with faults hands out exactly what the injector lets through, and delayed samples arrive.
TEST(Dds, ReaderInjectsFaults) {
  Participant pub = Participant::create(testDomain()).value();
  Participant sub = Participant::create(testDomain()).value();
  Reader reader = Reader::create(sub, "test_faults", Qos::kReliable).value();
  Writer writer = Writer::create(pub, "test_faults", Qos::kReliable).value();
  EXPECT_EQ(reader.faultCounters(), nullptr);
  FaultSpec spec;
  spec.drop = 0.3;
  spec.delay_ms = 30.0;
  reader.setFaults(spec);
  ASSERT_TRUE(waitFor([&] { return writer.matchedReaders() == 1 && reader.matchedWriters() == 1; }, 5000));
  // 30: within the reliable topics' history of 32, so DDS itself keeps every sample.
  for (int i = 0; i < 30; ++i)
    ASSERT_TRUE(writer.write(randomBytes(64, static_cast<std::uint64_t>(i))).isOk());
  std::vector<Received> got;
  ASSERT_TRUE(waitFor(
      [&] {
        reader.wait(10);
        for (Received& r : reader.takeAll()) got.push_back(std::move(r));
        return reader.faultCounters()->dropped + got.size() >= 30u;
      },
      5000));
  EXPECT_EQ(reader.faultCounters()->dropped + got.size(), 30u);
  EXPECT_GT(reader.faultCounters()->dropped, 2u);
  EXPECT_EQ(reader.faultCounters()->delayed, got.size());
  for (std::size_t i = 1; i < got.size(); ++i) EXPECT_GT(got[i].seq, got[i - 1].seq);
}

TEST(Dds, LatchedTopicReachesLateJoiners) {
  Participant pub = Participant::create(testDomain()).value();
  Writer writer = Writer::create(pub, "test_latched", Qos::kLatched).value();
  const std::vector<std::uint8_t> goal = randomBytes(64, 3);
  ASSERT_TRUE(writer.write(goal).isOk());
  Participant sub = Participant::create(testDomain()).value();
  Reader reader = Reader::create(sub, "test_latched", Qos::kLatched).value();
  std::vector<Received> got;
  ASSERT_TRUE(waitFor(
      [&] {
        for (Received& r : reader.takeAll()) got.push_back(std::move(r));
        return !got.empty();
      },
      5000));
  EXPECT_EQ(got.front().payload, goal);
}

TEST(Dds, BadArgumentsAreErrors) {
  EXPECT_FALSE(Participant::create(-1).isOk());
  EXPECT_FALSE(Participant::create(500).isOk());
  Participant p = Participant::create(testDomain()).value();
  EXPECT_FALSE(Writer::create(p, "", Qos::kReliable).isOk());
  EXPECT_FALSE(Reader::create(p, std::string(300, 'a'), Qos::kReliable).isOk());
}

TEST(ShmRing, RoundTripsPayloadsOfEverySize) {
  ShmRingWriter w = ShmRingWriter::create(uniqueName("round"), 4, 100000).value();
  ShmRingReader r;
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{63}, std::size_t{64}, std::size_t{99999},
                        std::size_t{100000}}) {
    const std::vector<std::uint8_t> data = randomBytes(n, n);
    Result<BulkDescriptor> d = w.write(data);
    ASSERT_TRUE(d.isOk()) << d.status().message();
    std::vector<std::uint8_t> out;
    const Status s = r.read(d.value(), &out);
    ASSERT_TRUE(s.isOk()) << n << ": " << s.message();
    EXPECT_EQ(out, data);
  }
  EXPECT_FALSE(w.write(randomBytes(100001, 1)).isOk());  // over the slot size
}

TEST(ShmRing, OverwrittenSlotsAndBadDescriptorsAreRejected) {
  const std::string name = uniqueName("reject");
  ShmRingWriter w = ShmRingWriter::create(name, 2, 4096).value();
  ShmRingReader r;
  const BulkDescriptor first = w.write(randomBytes(100, 1)).value();
  (void)w.write(randomBytes(100, 2)).value();
  (void)w.write(randomBytes(100, 3)).value();  // slot of `first` again
  std::vector<std::uint8_t> out = {42};
  EXPECT_FALSE(r.read(first, &out).isOk());
  EXPECT_EQ(out, std::vector<std::uint8_t>{42});  // untouched
  BulkDescriptor d = w.write(randomBytes(100, 4)).value();
  BulkDescriptor bad = d;
  bad.slot = 7;
  EXPECT_FALSE(r.read(bad, &out).isOk());
  bad = d;
  bad.size_bytes = 1 << 20;
  EXPECT_FALSE(r.read(bad, &out).isOk());
  bad = d;
  bad.crc32c ^= 1;
  EXPECT_FALSE(r.read(bad, &out).isOk());
  bad = d;
  bad.generation += 1;  // odd
  EXPECT_FALSE(r.read(bad, &out).isOk());
  bad = d;
  bad.segment = uniqueName("missing");
  EXPECT_FALSE(r.read(bad, &out).isOk());
  bad.segment = "no-slash";
  EXPECT_FALSE(r.read(bad, &out).isOk());
  EXPECT_TRUE(r.read(d, &out).isOk());
}

TEST(ShmRing, RestartedWriterIsReadAgainAndCleanShutdownUnlinks) {
  const std::string name = uniqueName("restart");
  ShmRingReader r;
  std::vector<std::uint8_t> out;
  BulkDescriptor before;
  {
    ShmRingWriter w = ShmRingWriter::create(name, 3, 1024).value();
    before = w.write(randomBytes(10, 1)).value();
    ASSERT_TRUE(r.read(before, &out).isOk());
  }  // clean shutdown: unlinked
  EXPECT_FALSE(ShmRingReader().read(before, &out).isOk());
  ShmRingWriter again = ShmRingWriter::create(name, 3, 1024).value();
  const BulkDescriptor after = again.write(randomBytes(20, 2)).value();
  ASSERT_TRUE(r.read(after, &out).isOk());  // the reader reopens the new segment
  EXPECT_EQ(out, randomBytes(20, 2));
}

TEST(ShmRing, ConcurrentWriterNeverYieldsTornPayloads) {
  const std::string name = uniqueName("torn");
  ShmRingWriter w = ShmRingWriter::create(name, 2, 1 << 16).value();
  std::atomic<bool> stop{false};
  std::mutex m;
  std::vector<BulkDescriptor> published;
  std::thread writer([&] {
    for (std::uint64_t i = 0; !stop; ++i) {
      std::vector<std::uint8_t> data(1 << 16, static_cast<std::uint8_t>(i));
      BulkDescriptor d = w.write(data).value();
      {
        std::lock_guard<std::mutex> lock(m);
        published.push_back(d);
      }
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  });
  ShmRingReader r;
  int ok = 0, rejected = 0;
  while (true) {  // the first write
    std::lock_guard<std::mutex> lock(m);
    if (!published.empty()) break;
  }
  for (int k = 0; k < 2000; ++k) {
    BulkDescriptor d;
    {
      std::lock_guard<std::mutex> lock(m);
      if (published.empty()) continue;
      d = published.back();
    }
    std::vector<std::uint8_t> out;
    if (r.read(d, &out).isOk()) {
      ++ok;
      // Every byte of an accepted payload is the same value: never a mix of two writes.
      ASSERT_TRUE(std::all_of(out.begin(), out.end(), [&](std::uint8_t b) { return b == out[0]; }));
    } else {
      ++rejected;
    }
  }
  stop = true;
  writer.join();
  EXPECT_GT(ok, 0);
  RecordProperty("rejected", rejected);
}

}  // namespace
}  // namespace scrollgrid::transport
