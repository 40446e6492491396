#include "runtime.h"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <malloc.h>
#include <thread>
#include <unistd.h>

#include <spdlog/sinks/stdout_color_sinks.h>

#include "scrollgrid/messages/codec.h"

namespace scrollgrid::services {
namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop = true; }

}  // namespace

const std::atomic<bool>& stopRequested() { return g_stop; }

void installSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void addCommonOptions(CLI::App& app, CommonOptions* o) {
  if (const char* d = std::getenv("SCROLLGRID_DOMAIN")) o->domain = std::atoi(d);
  if (const char* s = std::getenv("SCROLLGRID_SHM")) o->shared_memory = std::string(s) != "0";
  if (const char* l = std::getenv("SCROLLGRID_LOG_LEVEL")) o->log_level = l;
  app.add_option("--config", o->config_path, "YAML configuration (deploy/config/*.yaml)");
  app.add_option("--domain", o->domain, "DDS domain id (SCROLLGRID_DOMAIN)")->check(CLI::Range(0, 232));
  app.add_flag("!--no-shm", o->shared_memory, "Bulk arrays inline over DDS, not through shared memory");
  app.add_option("--log-level", o->log_level, "trace | debug | info | warn | error (SCROLLGRID_LOG_LEVEL)")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

Result<YAML::Node> loadYaml(const std::string& path) {
  if (path.empty()) return YAML::Node();
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return Status::invalid("config " + path + ": " + e.what());
  }
}

void setupLogging(const std::string& process, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(process);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %n %^%l%$ %v");
  spdlog::set_level(spdlog::level::from_str(level));
}

Result<YAML::Node> sectionOf(const YAML::Node& doc, const std::string& key, const std::string& where) {
  if (!doc || doc.IsNull()) return YAML::Node();
  if (!doc.IsMap()) return Status::invalid(where + ": expected a map with a '" + key + "' section");
  try {
    YAML::Node section = doc[key];
    if (section && !section.IsNull() && !section.IsMap())
      return Status::invalid(where + ": '" + key + "' must be a map");
    return section;
  } catch (const YAML::Exception& e) {
    return Status::invalid(where + ": " + e.what());
  }
}

Result<ConfigSection> ConfigSection::load(const CLI::App& app, const std::string& process,
                                          const CommonOptions& common) {
  setupLogging(process, common.log_level);
  Result<YAML::Node> yaml = loadYaml(common.config_path);
  if (!yaml) return yaml.status();
  Result<YAML::Node> section = sectionOf(yaml.value(), process, "config " + common.config_path);
  if (!section) return section.status();
  return ConfigSection(app, section.value());
}

namespace {

// A YAML map topic -> {key: value} in the text format of transport/faults.h.
Result<std::string> faultText(const YAML::Node& node, const std::string& where) {
  if (!node || node.IsNull()) return std::string();
  if (!node.IsMap()) return Status::invalid(where + ": faults must map topics to {key: value}");
  std::string text;
  try {
    for (const auto& topic : node) {
      const std::string name = topic.first.as<std::string>();
      if (!topic.second.IsMap() || name.find_first_of(":;") != std::string::npos)
        return Status::invalid(where + ": faults." + name.substr(0, 40) + " must be a map of a topic");
      text += name + ":";
      for (const auto& kv : topic.second) {
        const std::string key = kv.first.as<std::string>(), value = kv.second.as<std::string>();
        if ((key + value).find_first_of(",;=:") != std::string::npos)
          return Status::invalid(where + ": faults." + name.substr(0, 40) + ": bad entry");
        text += key + "=" + value + ",";
      }
      text += ";";
    }
  } catch (const YAML::Exception& e) {
    return Status::invalid(where + ": faults: " + e.what());
  }
  return text;
}

}  // namespace

Result<std::map<std::string, transport::FaultSpec>> faultSpecsAtStart(const std::string& process,
                                                                      const std::string& config_path) {
  std::map<std::string, transport::FaultSpec> specs;
  Result<YAML::Node> yaml = loadYaml(config_path);
  if (!yaml) return yaml.status();
  const std::string where = "config " + config_path;
  Result<YAML::Node> top = sectionOf(yaml.value(), "faults", where);
  if (!top) return top.status();
  Result<YAML::Node> own = sectionOf(yaml.value(), process, where);
  if (!own) return own.status();
  Result<YAML::Node> own_faults = sectionOf(own.value(), "faults", where + ": " + process);
  if (!own_faults) return own_faults.status();
  for (const YAML::Node& node : {top.value(), own_faults.value()}) {
    Result<std::string> text = faultText(node, where);
    if (!text) return text.status();
    Result<std::map<std::string, transport::FaultSpec>> parsed = transport::parseFaultSpecs(text.value());
    if (!parsed) return Status::invalid("config " + config_path + ": " + parsed.status().message());
    for (auto& [topic, spec] : parsed.value()) specs[topic] = spec;
  }
  if (const char* f = std::getenv("SCROLLGRID_FAULTS"); f != nullptr && *f != 0) {
    Result<std::map<std::string, transport::FaultSpec>> parsed = transport::parseFaultSpecs(f);
    if (!parsed) return Status::invalid("SCROLLGRID_FAULTS: " + parsed.status().message());
    specs = std::move(parsed).value();
  }
  return specs;
}

Result<std::unique_ptr<Bus>> Bus::create(const std::string& process, const CommonOptions& options) {
  Result<std::map<std::string, transport::FaultSpec>> faults =
      faultSpecsAtStart(process, options.config_path);
  if (!faults) return faults.status();
  for (const auto& [topic, spec] : faults.value()) {
    if (spec.active()) spdlog::warn("injecting faults on {}", topic);
  }
  Result<transport::Participant> p = transport::Participant::create(options.domain);
  if (!p) return p.status();
  auto bus = std::unique_ptr<Bus>(new Bus(process, std::move(p).value(), options.shared_memory,
                                          options.domain, std::move(faults).value()));
  Result<transport::Writer> w =
      transport::Writer::create(bus->participant_, topics::kHealth, transport::Qos::kReliable);
  if (!w) return w.status();
  bus->health_writer_.emplace(std::move(w).value());
  Result<transport::Reader> control =
      transport::Reader::create(bus->participant_, topics::kFaultControl, transport::Qos::kReliable);
  if (!control) return control.status();
  bus->fault_control_.emplace(std::move(control).value());
  return bus;
}

transport::Reader Bus::reader(const std::string& topic, transport::Qos qos) {
  transport::Reader r = transport::Reader::create(participant_, topic, qos).value();
  std::shared_ptr<transport::FaultInjector> injector = r.sharedFaults();
  injector->setSpec(transport::faultSpecFor(faults_, topic).value_or(transport::FaultSpec{}));
  injectors_.emplace_back(topic, injector);
  return r;
}

void Bus::applyFaults() {
  for (const auto& [topic, weak] : injectors_) {
    if (std::shared_ptr<transport::FaultInjector> injector = weak.lock())
      injector->setSpec(transport::faultSpecFor(faults_, topic).value_or(transport::FaultSpec{}));
  }
}

void Bus::pollFaultControl(Health* health) {
  if (!fault_control_) return;
  for (const msg::FaultControl& c :
       takeMessages<msg::FaultControl>(*fault_control_, health, &fault_control_seq_)) {
    if (!c.process().empty() && c.process() != "*" && c.process() != process_) continue;
    Result<std::map<std::string, transport::FaultSpec>> parsed = transport::parseFaultSpecs(c.spec());
    if (!parsed) {
      ++health->invalid;
      health->last_error = "fault_control: " + parsed.status().message();
      spdlog::warn("ignored fault control: {}", parsed.status().message());
      continue;
    }
    faults_ = std::move(parsed).value();
    applyFaults();
    spdlog::warn("faults now: {}", c.spec().empty() ? "none" : c.spec());
  }
}

void Bus::publish(transport::Writer& writer, const google::protobuf::Message& message) {
  std::string bytes;
  if (!message.SerializeToString(&bytes)) {
    notePublishFailure(writer.topic(), Status::invalid("cannot serialize " + message.GetTypeName()));
    return;
  }
  Result<std::uint64_t> seq =
      writer.write({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
  if (!seq) notePublishFailure(writer.topic(), seq.status());
}

void Bus::notePublishFailure(const std::string& topic, const Status& error) {
  PublishFailures& f = publish_failures_[topicName(topic)];
  ++f.total;
  ++f.unlogged;
  f.last_error = error.message();
  last_publish_error_ = "publish on " + topic + ": " + error.message();
  if (f.total == 1) {
    spdlog::warn("publish on {} failed: {}", topic, error.message());
    f.unlogged = 0;
    f.last_logged = std::chrono::steady_clock::now();
  } else {
    logPublishFailures();
  }
}

void Bus::logPublishFailures() {
  const auto now = std::chrono::steady_clock::now();
  for (auto& [topic, f] : publish_failures_) {
    if (f.unlogged == 0 || now - f.last_logged < std::chrono::seconds(1)) continue;
    spdlog::warn("{} more publish(es) on {} failed ({} in all), the last: {}", f.unlogged, topic, f.total,
                 f.last_error);
    f.unlogged = 0;
    f.last_logged = now;
  }
}

std::uint64_t Bus::publishFailures() const {
  std::uint64_t n = 0;
  for (const auto& [topic, f] : publish_failures_) n += f.total;
  return n;
}

Result<bool> Bus::putBulk(const std::string& topic, std::span<const std::uint8_t> bytes,
                          std::uint64_t slot_bytes, msg::BulkRef* ref) {
  if (!shared_memory_) return false;
  auto it = rings_.find(topic);
  if (it == rings_.end()) {
    std::string name = "/scrollgrid." + std::to_string(domain_) + "." + topic;
    for (char& c : name) {
      if (c == '/' && &c != &name[0]) c = '.';
    }
    Result<transport::ShmRingWriter> w = transport::ShmRingWriter::create(name, 8, slot_bytes);
    if (!w) return w.status();
    it = rings_.emplace(topic, std::move(w).value()).first;
  }
  Result<transport::BulkDescriptor> d = it->second.write(bytes);
  if (!d) return d.status();
  ref->set_segment(d.value().segment);
  ref->set_instance(d.value().instance);
  ref->set_slot(d.value().slot);
  ref->set_generation(d.value().generation);
  ref->set_size_bytes(d.value().size_bytes);
  ref->set_crc32c(d.value().crc32c);
  return true;
}

Status Bus::getBulk(const msg::BulkRef& ref, std::vector<std::uint8_t>* out) {
  transport::BulkDescriptor d{ref.segment(),    ref.instance(),   ref.slot(),
                              ref.generation(), ref.size_bytes(), ref.crc32c()};
  return readers_[ref.segment()].read(d, out);
}

void Bus::publishHealth(Health& health, double uptime_s) {
  const auto trim_start = std::chrono::steady_clock::now();
  trimHeap();
  const double trim_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - trim_start).count();
  pollFaultControl(&health);
  msg::Health h;
  messages::fillHeader(h.mutable_header(), transport::nowNs(), ++health_seq_, "world", process_);
  h.set_process(process_);
  h.set_uptime_s(uptime_s);
  h.set_received(health.received);
  h.set_dropped(health.dropped);
  h.set_invalid(health.invalid);
  std::map<std::string, double> stats = health.stats;
  for (const auto& [topic, f] : health.faults) {
    stats["faults_" + topic + "_dropped"] = static_cast<double>(f.dropped);
    stats["faults_" + topic + "_delayed"] = static_cast<double>(f.delayed);
    stats["faults_" + topic + "_duplicated"] = static_cast<double>(f.duplicated);
    stats["faults_" + topic + "_reordered"] = static_cast<double>(f.reordered);
    stats["faults_" + topic + "_truncated"] = static_cast<double>(f.truncated);
    stats["faults_" + topic + "_corrupted"] = static_cast<double>(f.corrupted);
  }
  for (const auto& [k, l] : health.latency_ms) {
    stats[k + "_p50_ms"] = l.percentile(50);
    stats[k + "_p99_ms"] = l.percentile(99);
  }
  for (auto& [topic, most] : health.backlog) {
    stats["backlog_" + topic] = static_cast<double>(most);
    most = 0;
  }
  logPublishFailures();
  for (const auto& [topic, f] : publish_failures_)
    stats["publish_failed_" + topic] = static_cast<double>(f.total);
  const ResidentMiB rss = residentMiB();
  stats["rss_mb"] = rss.total;
  stats["rss_anon_mb"] = rss.anonymous;
  stats["trim_ms"] = trim_ms;
  stats["heap_mb"] = heapInUseMiB();
  for (const auto& [key, value] : stats) {
    msg::Health::Stat* entry = h.add_stats();
    entry->set_key(key);
    entry->set_value(value);
  }
  h.set_last_error(health.last_error.empty() ? last_publish_error_ : health.last_error);
  if (health_writer_) publish(*health_writer_, h);  // a failure shows in the next health message
}

ResidentMiB residentMiB() {
  std::ifstream statm("/proc/self/statm");
  long long size_pages = 0, resident_pages = 0, shared_pages = 0;
  if (!(statm >> size_pages >> resident_pages >> shared_pages)) return {};
  const double mib = static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
  return {static_cast<double>(resident_pages) * mib,
          static_cast<double>(resident_pages - shared_pages) * mib};
}

void trimHeap() { malloc_trim(0); }

double heapInUseMiB() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd) / (1024.0 * 1024.0);
}

std::string topicName(const std::string& topic) {
  const std::size_t slash = topic.rfind('/');
  return slash == std::string::npos ? topic : topic.substr(slash + 1);
}

std::string faultSummary(const Health& health) {
  std::string out;
  for (const auto& [topic, f] : health.faults) {
    if (!out.empty()) out += "; ";
    out += fmt::format("{}: {} dropped, {} delayed, {} duplicated, {} reordered, {} truncated, {} corrupted",
                       topic, f.dropped, f.delayed, f.duplicated, f.reordered, f.truncated, f.corrupted);
  }
  return out;
}

std::string latencySummary(const Health& health) {
  std::string out;
  for (const auto& [k, l] : health.latency_ms) {
    if (l.empty()) continue;
    if (!out.empty()) out += "; ";
    out +=
        fmt::format("{} p50 {:.2f} / p99 {:.2f} ms ({})", k, l.percentile(50), l.percentile(99), l.count());
  }
  return out.empty() ? "none" : out;
}

std::string latencyJson(const Health& health) {
  std::string out = "{";
  for (const auto& [k, l] : health.latency_ms) {
    if (out.size() > 1) out += ", ";
    out += fmt::format("\"{}\": {{\"p50\": {:.3f}, \"p99\": {:.3f}, \"max\": {:.3f}, \"count\": {}}}", k,
                       l.percentile(50), l.percentile(99), l.max(), l.count());
  }
  return out + "}";
}

void runEvery(std::chrono::milliseconds period, const std::function<void()>& body) {
  auto next = std::chrono::steady_clock::now();
  while (!g_stop) {
    body();
    next += period;
    const auto now = std::chrono::steady_clock::now();
    if (next < now) next = now;  // late: do not try to catch up
    std::this_thread::sleep_until(next);
  }
}

void runOnData(transport::Reader& trigger, std::chrono::milliseconds min_period,
               std::chrono::milliseconds max_period, const std::function<void()>& body) {
  using Clock = std::chrono::steady_clock;
  auto last = Clock::now() - max_period;
  while (!g_stop) {
    const auto since = Clock::now() - last;
    if (since < min_period) {
      std::this_thread::sleep_for(min_period - since);
      continue;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(max_period - since).count();
    trigger.wait(static_cast<int>(std::max<long long>(1, left)));
    if (g_stop) break;
    last = Clock::now();
    body();
  }
}

}  // namespace scrollgrid::services
