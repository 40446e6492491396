// scrollgrid health: records the health messages of a running pipeline (topic health, once a second per
// process) as CSV, one row per value, for long runs (tools/soak.sh) and their plots, e.g.
//   scrollgrid health --domain 7 --out results/soak/health.csv
// Columns: wall_s (since the recorder started), process, key, value. Keys: uptime_s, received, dropped,
// invalid and every entry of the message's stats (rss_mb, backlog_<topic>, <topic>_p99_ms, ...). Runs
// until SIGINT or SIGTERM, or --seconds.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <string>

#include "commands.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/transport/dds.h"

namespace scrollgrid::tools {
namespace {

constexpr const char* kTopic = "scrollgrid/health";  // services/runtime topics::kHealth

std::atomic<bool> g_stop{false};

struct HealthOptions {
  int domain = 0;
  std::string out;
  double seconds = 0.0;
};

int runHealth(const HealthOptions& o) {
  Result<transport::Participant> p = transport::Participant::create(o.domain);
  if (!p) return std::fprintf(stderr, "health: %s\n", p.status().message().c_str()), 1;
  Result<transport::Reader> r = transport::Reader::create(p.value(), kTopic, transport::Qos::kReliable);
  if (!r) return std::fprintf(stderr, "health: %s\n", r.status().message().c_str()), 1;
  std::ofstream csv(o.out);
  if (!csv) return std::fprintf(stderr, "health: cannot write %s\n", o.out.c_str()), 1;
  csv << "wall_s,process,key,value\n";
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  const auto start = std::chrono::steady_clock::now();
  long long messages = 0, invalid = 0;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  while (!g_stop && (o.seconds <= 0.0 || elapsed() < o.seconds)) {
    r.value().wait(200);
    for (const transport::Received& s : r.value().takeAll()) {
      msg::Health h;
      if (!h.ParseFromArray(s.payload.data(), static_cast<int>(s.payload.size())) || h.process().empty() ||
          h.process().find(',') != std::string::npos) {
        ++invalid;
        continue;
      }
      const double t = elapsed();
      auto row = [&](const std::string& key, double value) {
        csv << t << ',' << h.process() << ',' << key << ',' << value << '\n';
      };
      row("uptime_s", h.uptime_s());
      row("received", static_cast<double>(h.received()));
      row("dropped", static_cast<double>(h.dropped()));
      row("invalid", static_cast<double>(h.invalid()));
      for (const msg::Health::Stat& stat : h.stats()) row(stat.key(), stat.value());
      ++messages;
    }
    csv.flush();
  }
  std::printf("health: %lld messages recorded in %s (%lld unparseable)\n", messages, o.out.c_str(), invalid);
  return 0;
}

}  // namespace

void addHealthCommand(CLI::App& app, std::function<int()>* run) {
  auto o = std::make_shared<HealthOptions>();
  CLI::App* cmd = app.add_subcommand("health", "Record a running pipeline's health messages as CSV");
  cmd->add_option("--domain", o->domain, "DDS domain of the pipeline")->check(CLI::Range(0, 232));
  cmd->add_option("--out", o->out, "CSV file (wall_s, process, key, value)")->required();
  cmd->add_option("--seconds", o->seconds, "Stop after this long (0: at SIGINT or SIGTERM)");
  cmd->callback([run, o] { *run = [o] { return runHealth(*o); }; });
}

}  // namespace scrollgrid::tools
