// scrollgrid latency: per-hop transport latency between two processes on this host, the way the services
// move data: a payload inline in a DDS sample (UDP over loopback, fragmented when large) or through a
// shared-memory ring with a DDS descriptor (services/runtime Bus::publishBulk / getBulk). The receiver is a
// child process; latency is from just before the sender writes (ring and sample) to the moment the
// receiver holds a verified copy. Prints p50 / p99 / max per transport and payload size.

#include "scrollgrid/base/latency.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "commands.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/transport/dds.h"
#include "scrollgrid/transport/shm_ring.h"

namespace scrollgrid::tools {
namespace {

constexpr const char* kTopic = "scrollgrid/latency_probe";

struct LatencyOptions {
  int count = 200;
  double rate_hz = 20.0;
  std::vector<std::size_t> sizes{80 * 1000, 1500 * 1000};
  int domain = 0;
};

std::string segmentName(int domain) { return "/scrollgrid." + std::to_string(domain) + ".latency_probe"; }

// A probe: 8 bytes of send time, then either the payload (inline) or a serialized BulkRef (shared memory).
std::vector<std::uint8_t> probe(std::int64_t send_ns, std::span<const std::uint8_t> body) {
  std::vector<std::uint8_t> out(sizeof(send_ns) + body.size());
  std::memcpy(out.data(), &send_ns, sizeof(send_ns));
  if (!body.empty()) std::memcpy(out.data() + sizeof(send_ns), body.data(), body.size());
  return out;
}

// The receiving process: takes `count` probes (or gives up after a quiet timeout) and writes each latency
// in ms as a double to fd. Exit code 0 when all arrived.
int receive(int domain, bool shm, std::size_t size, int count, int fd) {
  Result<transport::Participant> p = transport::Participant::create(domain);
  if (!p) return std::fprintf(stderr, "receiver: %s\n", p.status().message().c_str()), 2;
  Result<transport::Reader> r = transport::Reader::create(p.value(), kTopic, transport::Qos::kReliable);
  if (!r) return std::fprintf(stderr, "receiver: %s\n", r.status().message().c_str()), 2;
  transport::ShmRingReader ring;
  std::vector<std::uint8_t> copy;
  int got = 0, bad = 0;
  auto last = std::chrono::steady_clock::now();
  while (got + bad < count && std::chrono::steady_clock::now() - last < std::chrono::seconds(10)) {
    if (!r.value().wait(100)) continue;
    for (transport::Received& m : r.value().takeAll()) {
      last = std::chrono::steady_clock::now();
      std::int64_t send_ns = 0;
      if (m.payload.size() < sizeof(send_ns)) {
        ++bad;
        continue;
      }
      std::memcpy(&send_ns, m.payload.data(), sizeof(send_ns));
      const std::uint8_t* body = m.payload.data() + sizeof(send_ns);
      const std::size_t body_bytes = m.payload.size() - sizeof(send_ns);
      bool ok = true;
      if (shm) {
        msg::BulkRef ref;
        ok = ref.ParseFromArray(body, static_cast<int>(body_bytes));
        if (ok) {
          const transport::BulkDescriptor d{ref.segment(),    ref.instance(),   ref.slot(),
                                            ref.generation(), ref.size_bytes(), ref.crc32c()};
          ok = ring.read(d, &copy).isOk() && copy.size() == size;
        }
      } else {
        copy.assign(body, body + body_bytes);  // what a consumer does with an inline array
        ok = copy.size() == size;
      }
      if (!ok) {
        ++bad;
        continue;
      }
      const double ms = static_cast<double>(transport::nowNs() - send_ns) * 1e-6;
      if (::write(fd, &ms, sizeof(ms)) != static_cast<ssize_t>(sizeof(ms))) return 2;
      ++got;
    }
  }
  if (got < count)
    std::fprintf(stderr, "receiver: %d of %d probes arrived intact (%d bad)\n", got, count, bad);
  return got == count ? 0 : 1;
}

// One case: forks the receiver, sends `count` probes at rate_hz, collects the receiver's latencies.
Result<LatencyStats> runCase(const LatencyOptions& o, bool shm, std::size_t size) {
  int fds[2];
  if (pipe(fds) != 0) return Status::invalid("latency: pipe failed");
  const pid_t child = fork();
  if (child < 0) return Status::invalid("latency: fork failed");
  if (child == 0) {
    close(fds[0]);
    std::_Exit(receive(o.domain, shm, size, o.count, fds[1]));
  }
  close(fds[1]);
  LatencyStats stats(static_cast<std::size_t>(o.count));
  Status failure = Status::ok();
  {
    Result<transport::Participant> p = transport::Participant::create(o.domain);
    if (!p) return p.status();
    Result<transport::Writer> w = transport::Writer::create(p.value(), kTopic, transport::Qos::kReliable);
    if (!w) return w.status();
    std::optional<transport::ShmRingWriter> ring;
    if (shm) {
      Result<transport::ShmRingWriter> r = transport::ShmRingWriter::create(segmentName(o.domain), 8, size);
      if (!r) return r.status();
      ring.emplace(std::move(r).value());
    }
    for (int i = 0; i < 200 && w.value().matchedReaders() == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    if (w.value().matchedReaders() == 0) failure = Status::invalid("latency: the receiver did not appear");
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let discovery settle both ways
    std::vector<std::uint8_t> payload(size);
    for (std::size_t i = 0; i < size; ++i) payload[i] = static_cast<std::uint8_t>(i * 131u);
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / o.rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; failure.isOk() && i < o.count; ++i) {
      std::this_thread::sleep_until(next);
      next += period;
      const std::int64_t send_ns = transport::nowNs();
      std::vector<std::uint8_t> bytes;
      if (shm) {
        Result<transport::BulkDescriptor> d = ring->write(payload);
        if (!d) {
          failure = d.status();
          break;
        }
        msg::BulkRef ref;
        ref.set_segment(d.value().segment);
        ref.set_instance(d.value().instance);
        ref.set_slot(d.value().slot);
        ref.set_generation(d.value().generation);
        ref.set_size_bytes(d.value().size_bytes);
        ref.set_crc32c(d.value().crc32c);
        const std::string s = ref.SerializeAsString();
        bytes = probe(send_ns, {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()});
      } else {
        bytes = probe(send_ns, payload);
      }
      if (Result<std::uint64_t> seq = w.value().write(bytes); !seq) failure = seq.status();
    }
    double ms = 0.0;
    while (read(fds[0], &ms, sizeof(ms)) == static_cast<ssize_t>(sizeof(ms))) stats.add(ms);
    close(fds[0]);
    int status = 0;
    waitpid(child, &status, 0);
    if (failure.isOk() && (!WIFEXITED(status) || WEXITSTATUS(status) != 0))
      failure = Status::invalid("latency: the receiver lost probes (see above)");
  }  // the ring is unlinked here
  if (!failure) return failure;
  return stats;
}

int runLatency(const LatencyOptions& o) {
  if (std::getenv("CYCLONEDDS_URI") == nullptr)
    std::printf("note: CYCLONEDDS_URI is not set; tools/latency.sh uses deploy/cyclonedds-loopback.xml\n");
  std::printf(
      "per-hop transport latency, %d probes per case at %.0f Hz, DDS domain %d (one process to another)\n",
      o.count, o.rate_hz, o.domain);
  std::printf("%-28s %10s %10s %10s %10s\n", "transport", "payload", "p50 ms", "p99 ms", "max ms");
  int rc = 0;
  for (bool shm : {true, false}) {
    for (std::size_t size : o.sizes) {
      Result<LatencyStats> s = runCase(o, shm, size);
      const char* name = shm ? "shared memory + DDS descriptor" : "DDS inline (UDP loopback)";
      if (!s) {
        std::printf("%-28s %8zu KB  failed: %s\n", name, size / 1000, s.status().message().c_str());
        rc = 1;
        continue;
      }
      std::printf("%-28s %7zu KB %10.3f %10.3f %10.3f\n", name, size / 1000, s.value().percentile(50),
                  s.value().percentile(99), s.value().max());
      std::fflush(stdout);
    }
  }
  return rc;
}

}  // namespace

void addLatencyCommand(CLI::App& app, std::function<int()>* run) {
  auto options = std::make_shared<LatencyOptions>();
  const char* env = std::getenv("SCROLLGRID_DOMAIN");
  options->domain = env ? std::atoi(env) : 150 + static_cast<int>(getpid() % 50);
  CLI::App* cmd =
      app.add_subcommand("latency", "Per-hop transport latency: shared memory vs DDS inline (UDP)");
  cmd->add_option("--count", options->count, "Probes per case")->check(CLI::Range(10, 100000));
  cmd->add_option("--rate", options->rate_hz, "Probes per second")->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--sizes", options->sizes, "Payload sizes, bytes")->delimiter(',');
  cmd->add_option("--domain", options->domain, "DDS domain (SCROLLGRID_DOMAIN)")->check(CLI::Range(0, 232));
  cmd->callback([=] { *run = [=] { return runLatency(*options); }; });
}

}  // namespace scrollgrid::tools
