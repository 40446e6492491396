#include "scrollgrid/transport/faults.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace scrollgrid::transport {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> out;
  for (std::size_t start = 0;;) {
    const std::size_t end = s.find(sep, start);
    out.push_back(
        trim(s.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) return out;
    start = end + 1;
  }
}

Result<double> number(std::string_view entry, std::string_view key, std::string_view text) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    return Status::invalid("faults '" + std::string(entry) + "': " + std::string(key) + " is not a number");
  }
  return v;
}

}  // namespace

Status FaultSpec::validate() const {
  for (double p : {drop, duplicate, reorder, truncate, corrupt}) {
    if (!(p >= 0.0 && p <= 1.0)) return Status::invalid("faults: probabilities must be in [0, 1]");
  }
  if (burst < 1 || burst > 100000) return Status::invalid("faults: burst must be in [1, 100000]");
  if (!(delay_ms >= 0.0 && delay_ms <= 60000.0) || !(jitter_ms >= 0.0 && jitter_ms <= 60000.0))
    return Status::invalid("faults: delay_ms and jitter_ms must be in [0, 60000]");
  return Status::ok();
}

bool FaultSpec::active() const {
  return drop > 0.0 || delay_ms > 0.0 || jitter_ms > 0.0 || duplicate > 0.0 || reorder > 0.0 ||
         truncate > 0.0 || corrupt > 0.0;
}

Result<std::map<std::string, FaultSpec>> parseFaultSpecs(std::string_view text) {
  std::map<std::string, FaultSpec> out;
  for (std::string_view entry : split(text, ';')) {
    if (entry.empty()) continue;
    const std::size_t colon = entry.find(':');
    if (colon == std::string_view::npos || colon == 0)
      return Status::invalid("faults '" + std::string(entry) + "': expected TOPIC:key=value,...");
    const std::string topic(trim(entry.substr(0, colon)));
    FaultSpec spec;
    for (std::string_view kv : split(entry.substr(colon + 1), ',')) {
      if (kv.empty()) continue;
      const std::size_t eq = kv.find('=');
      if (eq == std::string_view::npos)
        return Status::invalid("faults '" + std::string(entry) + "': expected key=value, got '" +
                               std::string(kv) + "'");
      const std::string_view key = trim(kv.substr(0, eq));
      Result<double> v = number(entry, key, trim(kv.substr(eq + 1)));
      if (!v) return v.status();
      const double x = v.value();
      if (key == "drop") {
        spec.drop = x;
      } else if (key == "burst") {
        if (x != std::floor(x)) return Status::invalid("faults: burst must be an integer");
        spec.burst = x >= 1.0 && x <= 100000.0 ? static_cast<int>(x) : 0;
      } else if (key == "delay_ms") {
        spec.delay_ms = x;
      } else if (key == "jitter_ms") {
        spec.jitter_ms = x;
      } else if (key == "duplicate") {
        spec.duplicate = x;
      } else if (key == "reorder") {
        spec.reorder = x;
      } else if (key == "truncate") {
        spec.truncate = x;
      } else if (key == "corrupt") {
        spec.corrupt = x;
      } else if (key == "seed") {
        if (x < 0.0 || x != std::floor(x) || x > 1e15)
          return Status::invalid("faults: seed must be a whole number");
        spec.seed = static_cast<std::uint64_t>(x);
      } else {
        return Status::invalid("faults '" + std::string(entry) + "': unknown key '" + std::string(key) + "'");
      }
    }
    if (Status s = spec.validate(); !s)
      return Status::invalid("faults '" + std::string(entry) + "': " + s.message());
    if (!out.emplace(topic, spec).second) return Status::invalid("faults: topic '" + topic + "' given twice");
  }
  return out;
}

std::optional<FaultSpec> faultSpecFor(const std::map<std::string, FaultSpec>& specs,
                                      const std::string& topic) {
  const std::size_t slash = topic.rfind('/');
  const std::string name = slash == std::string::npos ? topic : topic.substr(slash + 1);
  if (auto it = specs.find(name); it != specs.end()) return it->second;
  if (auto it = specs.find("*"); it != specs.end()) return it->second;
  return std::nullopt;
}

FaultInjector::FaultInjector(const FaultSpec& spec) : spec_(spec), rng_(spec.seed) {}

bool FaultInjector::draw(double p) {
  return p > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p;
}

void FaultInjector::hold(Received r, std::int64_t now_ns) {
  double delay_ms = spec_.delay_ms;
  if (spec_.jitter_ms > 0.0) delay_ms += std::uniform_real_distribution<double>(0.0, spec_.jitter_ms)(rng_);
  if (delay_ms > 0.0) ++counters_.delayed;
  held_.emplace_back(now_ns + static_cast<std::int64_t>(delay_ms * 1e6), std::move(r));
}

void FaultInjector::setSpec(const FaultSpec& spec) {
  spec_ = spec;
  burst_left_ = spec.drop > 0.0 ? std::min(burst_left_, spec.burst - 1) : 0;
}

std::vector<Received> FaultInjector::apply(std::vector<Received> taken, std::int64_t now_ns) {
  for (Received& r : taken) {
    if (burst_left_ > 0 || draw(spec_.drop)) {
      if (burst_left_ > 0) {
        --burst_left_;
      } else {
        burst_left_ = spec_.burst - 1;
      }
      ++counters_.dropped;
      continue;
    }
    if (!r.payload.empty() && draw(spec_.truncate)) {
      r.payload.resize(std::uniform_int_distribution<std::size_t>(0, r.payload.size() - 1)(rng_));
      ++counters_.truncated;
    }
    if (!r.payload.empty() && draw(spec_.corrupt)) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(0, r.payload.size() - 1)(rng_);
      r.payload[i] ^= static_cast<std::uint8_t>(1u << std::uniform_int_distribution<int>(0, 7)(rng_));
      ++counters_.corrupted;
    }
    const bool twice = draw(spec_.duplicate);
    if (!reordered_ && draw(spec_.reorder)) {  // goes out after the next sample
      ++counters_.reordered;
      if (twice) {
        ++counters_.duplicated;
        hold(r, now_ns);
      }
      reordered_ = std::move(r);
      continue;
    }
    if (twice) {
      ++counters_.duplicated;
      hold(r, now_ns);
    }
    hold(std::move(r), now_ns);
    if (reordered_) {
      hold(std::move(*reordered_), now_ns);
      reordered_.reset();
    }
  }
  // Release what is due, in the order it falls due (arrival order among equals).
  std::stable_sort(held_.begin(), held_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Received> out;
  std::size_t n = 0;
  while (n < held_.size() && held_[n].first <= now_ns) out.push_back(std::move(held_[n++].second));
  held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

}  // namespace scrollgrid::transport
