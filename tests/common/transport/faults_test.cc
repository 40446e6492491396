// Fault injection: the spec parser, and each fault against what a naive model of it must produce, over
// many samples with fixed seeds.

#include "scrollgrid/transport/faults.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <gtest/gtest.h>

namespace scrollgrid::transport {
namespace {

std::vector<Received> samples(std::uint64_t first, int n, std::size_t bytes = 16) {
  std::vector<Received> out;
  for (int i = 0; i < n; ++i) {
    Received r;
    r.seq = first + static_cast<std::uint64_t>(i);
    r.payload.assign(bytes, static_cast<std::uint8_t>(r.seq));
    out.push_back(r);
  }
  return out;
}

// Within 5 standard deviations of a binomial(n, p) count.
void expectBinomial(std::uint64_t count, int n, double p) {
  const double sd = std::sqrt(n * p * (1.0 - p));
  EXPECT_NEAR(static_cast<double>(count), n * p, 5.0 * sd + 1.0);
}

TEST(Faults, ParsesSpecsAndRejectsBadOnes) {
  auto ok =
      parseFaultSpecs("map_delta:drop=0.3,burst=10; edt_update:delay_ms=20,jitter_ms=5;*:duplicate=0.1");
  ASSERT_TRUE(ok.isOk()) << ok.status().message();
  EXPECT_EQ(ok.value().at("map_delta").drop, 0.3);
  EXPECT_EQ(ok.value().at("map_delta").burst, 10);
  EXPECT_EQ(ok.value().at("edt_update").delay_ms, 20.0);
  EXPECT_EQ(faultSpecFor(ok.value(), "scrollgrid/map_delta")->burst, 10);
  EXPECT_EQ(faultSpecFor(ok.value(), "scrollgrid/trajectory")->duplicate, 0.1);  // "*"
  EXPECT_FALSE(faultSpecFor(parseFaultSpecs("a:drop=1").value(), "b").has_value());
  EXPECT_TRUE(parseFaultSpecs("").isOk());
  for (const char* bad :
       {"map_delta", "map_delta:drop", "map_delta:drop=x", "map_delta:drop=1.5", "map_delta:drop=-0.1",
        "map_delta:burst=0", "map_delta:burst=2.5", "map_delta:fly=1", "map_delta:delay_ms=-1",
        "a:drop=0.1;a:drop=0.2", ":drop=0.1", "a:drop=nan"}) {
    EXPECT_FALSE(parseFaultSpecs(bad).isOk()) << bad;
  }
}

TEST(Faults, NoFaultsIsTheIdentity) {
  FaultInjector f(FaultSpec{});
  const std::vector<Received> in = samples(1, 100);
  const std::vector<Received> out = f.apply(in, 0);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) EXPECT_EQ(out[i].payload, in[i].payload);
}

TEST(Faults, DropsAtTheRateAndInBursts) {
  for (int burst : {1, 10}) {
    FaultSpec s;
    s.drop = 0.05;
    s.burst = burst;
    s.seed = 3 + burst;
    FaultInjector f(s);
    std::vector<std::uint64_t> seen;
    const int n = 20000;
    for (int k = 0; k < n / 100; ++k) {  // in batches, as takeAll hands them over
      for (const Received& r : f.apply(samples(1 + k * 100, 100), 0)) seen.push_back(r.seq);
    }
    EXPECT_EQ(seen.size() + f.counters().dropped, static_cast<std::size_t>(n));
    // Every run of missing sequence numbers is a whole number of bursts' worth or longer.
    std::uint64_t prev = 0;
    int runs = 0;
    for (std::uint64_t q : seen) {
      if (q != prev + 1) {
        ++runs;
        EXPECT_GE(q - prev - 1, static_cast<std::uint64_t>(burst)) << "burst " << burst;
      }
      prev = q;
    }
    // A burst starts with probability drop per delivered sample.
    expectBinomial(static_cast<std::uint64_t>(runs), static_cast<int>(seen.size()), s.drop);
  }
}

// A burst in progress ends when the faults stop (a spec without drops), and is cut to a shorter burst.
TEST(Faults, ABurstEndsWithItsSpec) {
  FaultSpec s;
  s.drop = 1.0;
  s.burst = 50;
  FaultInjector f(s);
  EXPECT_TRUE(f.apply(samples(1, 1), 0).empty());  // a burst of 50 has started
  FaultSpec shorter = s;
  shorter.drop = 0.0001;
  shorter.burst = 3;
  f.setSpec(shorter);
  EXPECT_TRUE(f.apply(samples(2, 2), 0).empty());  // the rest of a burst of 3
  EXPECT_EQ(f.apply(samples(4, 1), 0).size(), 1u);
  f.setSpec(s);
  EXPECT_TRUE(f.apply(samples(5, 1), 0).empty());
  f.setSpec(FaultSpec{});
  EXPECT_EQ(f.apply(samples(6, 10), 0).size(), 10u);  // no faults: the burst is over
}

TEST(Faults, DuplicatesReordersAndDamagesWithoutLosingSamples) {
  FaultSpec s;
  s.duplicate = 0.1;
  s.reorder = 0.1;
  s.truncate = 0.05;
  s.corrupt = 0.05;
  s.seed = 8;
  FaultInjector f(s);
  const int n = 10000;
  std::vector<Received> out = f.apply(samples(1, n, 32), 0);
  EXPECT_EQ(out.size() + f.held(), n + f.counters().duplicated);
  std::map<std::uint64_t, int> count;
  int inversions = 0, short_payloads = 0, damaged = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    ++count[out[i].seq];
    if (i > 0 && out[i].seq < out[i - 1].seq) ++inversions;
    if (out[i].payload.size() < 32) ++short_payloads;
    if (out[i].payload.size() == 32 &&
        std::any_of(out[i].payload.begin(), out[i].payload.end(),
                    [&](std::uint8_t b) { return b != static_cast<std::uint8_t>(out[i].seq); }))
      ++damaged;
  }
  for (const auto& [seq, c] : count) EXPECT_LE(c, 2) << seq;
  EXPECT_GE(count.size() + f.held(), static_cast<std::size_t>(n));  // nothing lost
  expectBinomial(f.counters().duplicated, n, s.duplicate);
  expectBinomial(f.counters().reordered, n, s.reorder * (1.0 - s.reorder));  // not while one is held
  expectBinomial(f.counters().truncated, n, s.truncate);
  EXPECT_GT(inversions, 0);
  EXPECT_GE(short_payloads, static_cast<int>(f.counters().truncated) - 2);  // a held or duplicated one
  EXPECT_GT(damaged, 0);
}

TEST(Faults, DelaysHoldSamplesUntilDue) {
  FaultSpec s;
  s.delay_ms = 20.0;
  s.jitter_ms = 10.0;
  FaultInjector f(s);
  const std::int64_t t0 = 1'000'000'000;
  EXPECT_TRUE(f.apply(samples(1, 50), t0).empty());
  EXPECT_TRUE(f.apply({}, t0 + 19'900'000).empty());  // before the shortest delay
  const std::size_t early = f.apply({}, t0 + 25'000'000).size();
  const std::size_t rest = f.apply({}, t0 + 30'000'001).size();
  EXPECT_EQ(early + rest, 50u);
  EXPECT_GT(early, 0u);
  EXPECT_GT(rest, 0u);
  EXPECT_EQ(f.held(), 0u);
  EXPECT_EQ(f.counters().delayed, 50u);
}

}  // namespace
}  // namespace scrollgrid::transport
