// scrollgrid inject: changes the injected faults of a running pipeline (topic fault_control), e.g.
//   scrollgrid inject --domain 7 --process edt "map_delta:drop=0.3,burst=10"
//   scrollgrid inject --domain 7 ""          (every process: no faults)

#include <chrono>
#include <string>
#include <thread>

#include "commands.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/transport/dds.h"
#include "scrollgrid/transport/faults.h"

namespace scrollgrid::tools {
namespace {

constexpr const char* kTopic = "scrollgrid/fault_control";  // services/runtime topics::kFaultControl

struct InjectOptions {
  int domain = 0;
  std::string process = "*";
  std::string spec;
  double wait_s = 5.0;
};

int runInject(const InjectOptions& o) {
  if (Result<std::map<std::string, transport::FaultSpec>> parsed = transport::parseFaultSpecs(o.spec);
      !parsed) {
    std::fprintf(stderr, "inject: %s\n", parsed.status().message().c_str());
    return 2;
  }
  Result<transport::Participant> p = transport::Participant::create(o.domain);
  if (!p) {
    std::fprintf(stderr, "inject: %s\n", p.status().message().c_str());
    return 1;
  }
  Result<transport::Writer> w = transport::Writer::create(p.value(), kTopic, transport::Qos::kReliable);
  if (!w) {
    std::fprintf(stderr, "inject: %s\n", w.status().message().c_str());
    return 1;
  }
  // Wait for the processes to be discovered (the topic keeps no history for late joiners).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  int matched = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    matched = w.value().matchedReaders();
    if (matched > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the others of the pipeline
      matched = w.value().matchedReaders();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (matched == 0) {
    std::fprintf(stderr, "inject: no process on domain %d within %.1f s\n", o.domain, o.wait_s);
    return 1;
  }
  msg::FaultControl c;
  messages::fillHeader(c.mutable_header(), transport::nowNs(), 1, "world", "scrollgrid-inject");
  c.set_process(o.process);
  c.set_spec(o.spec);
  const std::string bytes = c.SerializeAsString();
  if (Result<std::uint64_t> s =
          w.value().write({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
      !s) {
    std::fprintf(stderr, "inject: %s\n", s.status().message().c_str());
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let reliable delivery finish
  std::printf("sent to %s (%d processes on domain %d): %s\n", o.process.c_str(), matched, o.domain,
              o.spec.empty() ? "no faults" : o.spec.c_str());
  return 0;
}

}  // namespace

void addInjectCommand(CLI::App& app, std::function<int()>* run) {
  auto o = std::make_shared<InjectOptions>();
  CLI::App* cmd =
      app.add_subcommand("inject", "Change the injected faults of a running pipeline (fault_control)");
  cmd->add_option("--domain", o->domain, "DDS domain of the pipeline")->check(CLI::Range(0, 232));
  cmd->add_option("--process", o->process, "Process name (sim, stereo, mapper, edt, planner), * for all");
  cmd->add_option("--wait-s", o->wait_s, "How long to wait for the processes to be discovered");
  cmd->add_option("spec", o->spec, "TOPIC:key=value,...;... (transport/faults.h); empty: no faults")
      ->required();
  cmd->callback([run, o] { *run = [o] { return runInject(*o); }; });
}

}  // namespace scrollgrid::tools
