#pragma once
// Cyclone DDS (C API, Debian's cyclonedds-dev) carrying byte payloads (serialized protobuf messages) on
// named topics, with the QoS of docs/MESSAGES.md. One participant per process and domain; readers and
// writers belong to it. Not copyable; movable. Thread-safe as the C API is.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/transport/faults.h"

namespace scrollgrid::transport {

enum class Qos : std::uint8_t {
  kSensor,    // best effort, keep last 1, volatile: images, odometry (a late frame is worthless)
  kReliable,  // reliable, keep last 32, volatile: map deltas, EDT updates, trajectories, health
  kLatched,   // reliable, keep last 1, transient local: goal, configuration (late joiners get it)
};

class Participant {
 public:
  // domain: the DDS domain id (one per deployment). The configuration comes from CYCLONEDDS_URI.
  static Result<Participant> create(int domain);
  Participant(Participant&& other) noexcept;
  Participant& operator=(Participant&& other) noexcept;
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  ~Participant();

  std::int32_t handle() const { return handle_; }
  int domain() const { return domain_; }

 private:
  Participant(std::int32_t handle, int domain) : handle_(handle), domain_(domain) {}
  std::int32_t handle_ = 0;
  int domain_ = 0;
};

class Writer {
 public:
  static Result<Writer> create(const Participant& participant, const std::string& topic, Qos qos);
  Writer(Writer&& other) noexcept;
  Writer& operator=(Writer&& other) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer();

  // Publishes payload with the next sequence number (1, 2, ...); returns it.
  Result<std::uint64_t> write(std::span<const std::uint8_t> payload);
  // Readers currently matched.
  int matchedReaders() const;
  const std::string& topic() const { return topic_; }

 private:
  Writer(std::int32_t topic, std::int32_t writer, std::string name)
      : topic_handle_(topic), handle_(writer), topic_(std::move(name)) {}
  std::int32_t topic_handle_ = 0;
  std::int32_t handle_ = 0;
  std::string topic_;
  std::uint64_t seq_ = 0;
};

class Reader {
 public:
  static Result<Reader> create(const Participant& participant, const std::string& topic, Qos qos);
  Reader(Reader&& other) noexcept;
  Reader& operator=(Reader&& other) noexcept;
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  ~Reader();

  // Waits up to timeout_ms for data (0: no wait); true when data is available.
  bool wait(int timeout_ms);
  // Takes every available sample, oldest first (after the injected faults, if any).
  std::vector<Received> takeAll();
  // Injects faults into what takeAll returns (faults.h); replaces an earlier spec, keeping held samples.
  void setFaults(const FaultSpec& spec);
  // What was injected; nullptr without faults.
  const FaultCounters* faultCounters() const;
  // The reader's injector (made, passing everything, when there is none), so that its spec can be
  // changed while the reader is in use; only from the thread that calls takeAll.
  std::shared_ptr<FaultInjector> sharedFaults();
  int matchedWriters() const;
  const std::string& topic() const { return topic_; }

 private:
  Reader(std::int32_t topic, std::int32_t reader, std::int32_t waitset, std::string name)
      : topic_handle_(topic), handle_(reader), waitset_(waitset), topic_(std::move(name)) {}
  std::int32_t topic_handle_ = 0;
  std::int32_t handle_ = 0;
  std::int32_t waitset_ = 0;
  std::string topic_;
  std::shared_ptr<FaultInjector> faults_;
};

// CLOCK_REALTIME in nanoseconds (the clock stamps and latencies are measured on).
std::int64_t nowNs();

}  // namespace scrollgrid::transport
