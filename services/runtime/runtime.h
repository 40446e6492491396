#pragma once
// What every service main shares: command line and YAML configuration, logging, SIGINT/SIGTERM, the DDS
// participant, typed publishers and subscribers of protobuf messages with bulk arrays through shared
// memory, and the health message. The logic stays in the node classes.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include "scrollgrid/base/latency.h"
#include "scrollgrid/base/status.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/transport/dds.h"
#include "scrollgrid/transport/shm_ring.h"

namespace scrollgrid::services {

// Set by SIGINT / SIGTERM.
const std::atomic<bool>& stopRequested();
void installSignalHandlers();

struct CommonOptions {
  std::string config_path;    // YAML; keys of the service's section override defaults, CLI overrides YAML
  int domain = 0;             // DDS domain (SCROLLGRID_DOMAIN)
  bool shared_memory = true;  // bulk arrays through POSIX shared memory (SCROLLGRID_SHM=0 turns it off)
  std::string log_level = "info";
};

// --config, --domain, --no-shm, --log-level; defaults from SCROLLGRID_DOMAIN, SCROLLGRID_SHM and
// SCROLLGRID_LOG_LEVEL.
void addCommonOptions(CLI::App& app, CommonOptions* options);

// Loads the YAML file (empty path: an empty node). Errors name the file and the problem.
Result<YAML::Node> loadYaml(const std::string& path);
// node[key] as T when present, else fallback; an error when present but of the wrong type.
template <class T>
Status readKey(const YAML::Node& node, const std::string& key, T* out) {
  if (!node || node.IsNull()) return Status::ok();
  if (!node.IsMap()) return Status::invalid("config: expected a map of keys where '" + key + "' is read");
  try {
    if (!node[key]) return Status::ok();
    *out = node[key].as<T>();
  } catch (const YAML::Exception& e) {
    return Status::invalid("config key '" + key + "': " + e.what());
  }
  return Status::ok();
}
// doc[key] when doc is a map (an empty node when it has no such key or doc is empty); an error when doc
// is something else, or doc[key] is neither a map nor empty.
Result<YAML::Node> sectionOf(const YAML::Node& doc, const std::string& key, const std::string& where);

void setupLogging(const std::string& process, const std::string& level);

// A service's section of the YAML file, read for the keys whose option the command line did not give
// (the command line wins). The first error is kept.
class ConfigSection {
 public:
  // Sets up logging for `process`, then loads its section of common.config_path (empty path: none).
  static Result<ConfigSection> load(const CLI::App& app, const std::string& process,
                                    const CommonOptions& common);
  // Reads key into *out, unless `flag` (e.g. "--map") was given on the command line.
  template <class T>
  ConfigSection& read(const std::string& key, T* out, const char* flag = nullptr) {
    if (status_.isOk() && (flag == nullptr || app_->count(flag) == 0)) status_ = readKey(section_, key, out);
    return *this;
  }
  const Status& status() const { return status_; }

 private:
  ConfigSection(const CLI::App& app, YAML::Node section) : app_(&app), section_(std::move(section)) {}
  const CLI::App* app_;
  YAML::Node section_;
  Status status_;
};

// Counters published in the health message and logged once per period. latency_ms: per input topic,
// DDS write to take (transport and queueing, not the bulk copy), and anything else a process times
// (its compute time per step, end-to-end latency); each is published as <name>_p50_ms and <name>_p99_ms.
struct Health {
  std::uint64_t received = 0, dropped = 0, invalid = 0;
  std::map<std::string, double> stats;
  std::map<std::string, LatencyStats> latency_ms;
  std::map<std::string, transport::FaultCounters> faults;  // per input topic with injected faults
  // Per input topic: the most samples one take returned since the last health message (a consumer that
  // falls behind takes ever larger batches); published as backlog_<topic>, then reset.
  std::map<std::string, std::size_t> backlog;
  std::string last_error;
};

// "name p50 0.21 / p99 0.52 ms (1234)" for every entry of health.latency_ms, joined with "; ".
std::string latencySummary(const Health& health);
// What was injected per topic (empty without faults): "map_delta: 12 dropped, ...; ...".
std::string faultSummary(const Health& health);
// The same as a JSON object: {"name": {"p50": .., "p99": .., "max": .., "count": ..}, ...}.
std::string latencyJson(const Health& health);

class Bus {
 public:
  static Result<std::unique_ptr<Bus>> create(const std::string& process, const CommonOptions& options);

  transport::Participant& participant() { return participant_; }
  // A reader on topic with the faults the configuration gives it (faultSpecsAtStart), which a
  // FaultControl message can change while it runs; aborts with the reason when DDS cannot make one.
  transport::Reader reader(const std::string& topic, transport::Qos qos);
  // Applies the FaultControl messages (topic fault_control) addressed to this process to all of its
  // readers; publishHealth calls it. A bad spec is counted in health.invalid and logged; the faults stay.
  void pollFaultControl(Health* health);
  const std::string& process() const { return process_; }
  bool sharedMemory() const { return shared_memory_; }
  int domain() const { return domain_; }

  // Publishes a serialized message. A failure is the bus's to report: it is counted per topic (health
  // stat publish_failed_<topic>, and the health message's last error) and logged, the first one at once,
  // then at most one line per topic and second with the number since the last line.
  void publish(transport::Writer& writer, const google::protobuf::Message& message);
  // Publishes *message with its bulk array `bytes`: through the writer's topic's ring when shared memory
  // is on (the message gets the BulkRef and clear_inline(*message) drops its inline copy), inline when it
  // is off or the ring fails (logged). Failures are counted and logged as by publish.
  template <class M, class ClearInline>
  void publishBulk(transport::Writer& writer, M* message, std::span<const std::uint8_t> bytes,
                   std::uint64_t slot_bytes, ClearInline&& clear_inline) {
    msg::BulkRef ref;
    Result<bool> moved = putBulk(writer.topic(), bytes, slot_bytes, &ref);
    if (!moved) spdlog::warn("{} sent inline: {}", writer.topic(), moved.status().message());
    if (moved && moved.value()) {
      *message->mutable_bulk() = ref;
      clear_inline(*message);
    }
    publish(writer, *message);
  }
  // Reads a BulkRef's payload.
  Status getBulk(const msg::BulkRef& ref, std::vector<std::uint8_t>* out);
  // The payload of a received message: nullptr when it has no bulk reference, else buffer with the bulk
  // read into it. A bulk that cannot be read is counted (health.invalid, last_error) and logged as
  // "dropped <what>: <why>", and the message is to be dropped: returns false.
  template <class M>
  bool payloadOf(const M& message, std::vector<std::uint8_t>* buffer, Health* health, std::string_view what,
                 const std::vector<std::uint8_t>** payload) {
    *payload = nullptr;
    if (!message.has_bulk()) return true;
    if (Status s = getBulk(message.bulk(), buffer); !s) {
      ++health->invalid;
      health->last_error = s.message();
      spdlog::warn("dropped {}: {}", what, s.message());
      return false;
    }
    *payload = buffer;
    return true;
  }
  // Publishes that failed, on all topics, since the bus was made.
  std::uint64_t publishFailures() const;

  // Publishes health and applies fault control (pollFaultControl). It first returns the heap's free
  // pages to the system (trimHeap; health comes once a second), so that freed memory does not stay
  // resident over a long run (docs/results/reliability.md, "Where the memory goes").
  void publishHealth(Health& health, double uptime_s);

 private:
  // Moves `bytes` through the topic's ring when shared memory is on (fills *ref, returns true); false
  // when it is off, and an error when the ring fails: the caller then sends the bytes inline.
  Result<bool> putBulk(const std::string& topic, std::span<const std::uint8_t> bytes,
                       std::uint64_t slot_bytes, msg::BulkRef* ref);
  Bus(std::string process, transport::Participant participant, bool shm, int domain,
      std::map<std::string, transport::FaultSpec> faults)
      : process_(std::move(process)),
        participant_(std::move(participant)),
        shared_memory_(shm),
        domain_(domain),
        faults_(std::move(faults)) {}
  void applyFaults();
  // Counts a failed publish on topic and logs it, at most once per second and topic.
  void notePublishFailure(const std::string& topic, const Status& error);
  // Logs the failures not logged yet of topics whose last line is a second old or more.
  void logPublishFailures();

  struct PublishFailures {
    std::uint64_t total = 0;
    std::uint64_t unlogged = 0;  // since the last line in the log
    std::string last_error;
    std::chrono::steady_clock::time_point last_logged{};
  };

  std::string process_;
  transport::Participant participant_;
  bool shared_memory_;
  int domain_;
  std::map<std::string, transport::ShmRingWriter> rings_;
  std::map<std::string, transport::ShmRingReader> readers_;
  std::optional<transport::Writer> health_writer_;
  std::uint64_t health_seq_ = 0;
  std::map<std::string, transport::FaultSpec> faults_;
  // Every reader's injector, to change its spec while it runs.
  std::vector<std::pair<std::string, std::weak_ptr<transport::FaultInjector>>> injectors_;
  std::optional<transport::Reader> fault_control_;
  std::uint64_t fault_control_seq_ = 0;
  std::map<std::string, PublishFailures> publish_failures_;  // by topic name (topicName)
  std::string last_publish_error_;
};

// The fault specs a process starts with: the YAML file's top-level "faults" map, then its own section's
// (entries for the same topic replace), then SCROLLGRID_FAULTS (replaces all). In YAML a topic (last
// part, or "*") maps to the keys of transport/faults.h: {drop: 0.1, burst: 10}.
Result<std::map<std::string, transport::FaultSpec>> faultSpecsAtStart(const std::string& process,
                                                                      const std::string& config_path);

// "scrollgrid/map_delta" -> "map_delta".
std::string topicName(const std::string& topic);

// Larger payloads are refused before parsing (a full field inline is 1.6 MB, a 752x480 pair 0.7 MB).
inline constexpr std::size_t kMaxMessageBytes = 16u << 20;

// Parses every sample of reader into M; oversized or invalid payloads and sequence gaps are counted in
// health.
template <class M>
std::vector<M> takeMessages(transport::Reader& reader, Health* health, std::uint64_t* last_seq) {
  std::vector<M> out;
  LatencyStats* latency = nullptr;
  std::vector<transport::Received> taken = reader.takeAll();
  if (const transport::FaultCounters* f = reader.faultCounters(); f != nullptr && f->any())
    health->faults[topicName(reader.topic())] = *f;
  if (!taken.empty()) {
    std::size_t& backlog = health->backlog[topicName(reader.topic())];
    backlog = std::max(backlog, taken.size());
  }
  for (transport::Received& r : taken) {
    ++health->received;
    if (latency == nullptr) latency = &health->latency_ms[topicName(reader.topic())];
    latency->add(static_cast<double>(r.receive_ns - r.publish_ns) * 1e-6);
    if (*last_seq != 0 && r.seq > *last_seq + 1) health->dropped += r.seq - *last_seq - 1;
    if (r.seq <= *last_seq) *last_seq = 0;  // the publisher restarted
    *last_seq = r.seq;
    M m;
    if (r.payload.size() > kMaxMessageBytes) {
      ++health->invalid;
      health->last_error = "oversized " + m.GetTypeName() + " on " + reader.topic();
      spdlog::warn("dropped a {} byte message on {} (more than {})", r.payload.size(), reader.topic(),
                   kMaxMessageBytes);
      continue;
    }
    if (!m.ParseFromArray(r.payload.data(), static_cast<int>(r.payload.size()))) {
      ++health->invalid;
      health->last_error = "unparseable " + m.GetTypeName() + " on " + reader.topic();
      spdlog::warn("dropped an unparseable message on {}", reader.topic());
      continue;
    }
    out.push_back(std::move(m));
  }
  return out;
}

// This process's resident memory in MiB (/proc/self/statm), 0 where unknown: all of it (published as
// rss_mb), and its private part (rss_anon_mb: resident minus shared, that is heap and stacks without the
// mapped libraries and shared-memory segments, whose pages come and go with the page cache).
struct ResidentMiB {
  double total = 0.0, anonymous = 0.0;
};
ResidentMiB residentMiB();
// The bytes malloc has handed out and not had back, in MiB (glibc mallinfo2; published as heap_mb):
// live heap, whatever its pages, so that a growing heap and a growing resident size can be told apart.
double heapInUseMiB();
// Returns the free pages inside every malloc arena to the system (glibc malloc_trim). Freed memory
// otherwise stays resident: its chunks lie between live ones, so the heap cannot shrink from its top.
void trimHeap();

// Runs body every period until stopRequested().
void runEvery(std::chrono::milliseconds period, const std::function<void()>& body);
// Runs body as soon as `trigger` has data, at most once per min_period (data arriving sooner waits, and
// is coalesced), and at least once per max_period without data; until stopRequested().
void runOnData(transport::Reader& trigger, std::chrono::milliseconds min_period,
               std::chrono::milliseconds max_period, const std::function<void()>& body);

// The topics of docs/MESSAGES.md.
namespace topics {
inline constexpr const char* kStereoPair = "scrollgrid/stereo_pair";
inline constexpr const char* kDisparity = "scrollgrid/disparity";
inline constexpr const char* kOdometry = "scrollgrid/odometry";
inline constexpr const char* kMapDelta = "scrollgrid/map_delta";
inline constexpr const char* kMapKeyframe = "scrollgrid/map_keyframe";
inline constexpr const char* kKeyframeRequest = "scrollgrid/keyframe_request";
inline constexpr const char* kFieldRequest = "scrollgrid/field_request";
inline constexpr const char* kEdtUpdate = "scrollgrid/edt_update";
inline constexpr const char* kTrajectory = "scrollgrid/trajectory";
inline constexpr const char* kGoal = "scrollgrid/goal";
inline constexpr const char* kHealth = "scrollgrid/health";
inline constexpr const char* kFaultControl = "scrollgrid/fault_control";
}  // namespace topics

}  // namespace scrollgrid::services
