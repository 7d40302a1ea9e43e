// A seeded command-fuzzing campaign against the real daemon over loopback DDS:
//   ./build/tests/bench/fuzz_commands [--commands 100000] [--seed 1] [--domain 160]
// Random and malformed fault, control and actuator commands (unknown enums, NaN and inf,
// huge and negative values, empty and over-long strings, unknown vehicles, unknown steps and
// levels), sent in floods of 32. Prints: commands sent, acknowledged accepted / rejected with
// a reason, unanswered by design (other vehicles; actuator commands outside external mode, of
// which the server refuses the ones it reads);
// daemon crashes; state-stream gaps; the daemon's resident memory before and after.
// The oracle: every command to this vehicle is decided again in-process, by a World of the same
// scenario advanced to the sample at which the daemon decided it, from the very bytes that
// went on the wire; the acknowledgement must carry that decision, field by field (accepted or
// not, the reason as the wire carries it, the effect's step and time). So a command the daemon
// wrongly refused, or wrongly took, is a finding, as is one decided out of order or at the
// wrong sample.
// Exits 1 if the daemon died, the stream had a gap, a command to this vehicle went
// unanswered, a refusal gave no reason, a decision differed from the oracle's, or memory grew
// by more than 8 MiB.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>

#include "process.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/service/world.hpp"
#include "suspftc/util/overloaded.hpp"
#include "wire.hpp"

using namespace suspftc;
using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;

namespace {

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

class Fuzzer {
 public:
  explicit Fuzzer(std::uint64_t seed) : rng_(seed) {}

  double number() {
    switch (pick(10)) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return std::numeric_limits<double>::infinity();
      case 2:
        return -std::numeric_limits<double>::infinity();
      case 3:
        return 1e300;
      case 4:
        return -1e300;
      case 5:
        return -std::uniform_real_distribution<double>(0, 10)(rng_);
      case 6:
        return 0.0;
      case 7:
        return std::numeric_limits<double>::denorm_min();
      default:
        return std::uniform_real_distribution<double>(0, 5)(rng_);
    }
  }
  std::string text(std::initializer_list<const char*> valid) {
    switch (pick(6)) {
      case 0:
        return "";
      case 1:
        return std::string(200,
                           static_cast<char>('a' + pick(26)));  // over-long: truncated by the type
      case 2: {
        std::string s;
        for (int i = 0, n = 1 + pick(20); i < n; ++i) s += static_cast<char>(1 + pick(126));
        return s;
      }
      default: {
        auto it = valid.begin();
        std::advance(it, pick(static_cast<int>(valid.size())));
        return *it;
      }
    }
  }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  bool coin() { return pick(2) == 0; }

 private:
  std::mt19937_64 rng_;
};

// The daemon's decisions, made again: a World of the daemon's scenario and pace, the commands
// decoded from the messages exactly as they were written, each applied at the sample boundary
// the daemon's acknowledgement names.
class Oracle {
 public:
  explicit Oracle(const Scenario& scenario) : world_(scenario, Pace::kRealtime, 1.0) {}

  template <typename Msg>
  void sent(Msg m, std::uint64_t id, std::string_view vehicle, std::string_view client) {
    // The address RawCommands::post filled in, so that the decoding sees the wire's bytes.
    dds::put_string(m.vehicle_id, vehicle);
    dds::put_string(m.client_id, client);
    m.command_id = id;
    sent_.emplace(id, dds::from_msg(m));
  }

  // Empty when the acknowledgement carries the oracle's decision, otherwise what differed.
  std::string check(const CommandAck& ack) {
    const auto it = sent_.find(ack.header.command_id);
    if (it == sent_.end())
      return "an acknowledgement of command " + std::to_string(ack.header.command_id) +
             " that was not sent, or was acknowledged twice";
    const IncomingCommand in = std::move(it->second);
    sent_.erase(it);
    // The sample the daemon decided at: an answer says it (the step it was decided at), except
    // an accepted fault with a start of its own, whose effect step is that start. Such a
    // decision holds at any sample up to its start, so the previous decision's sample serves.
    const bool own_start =
        in.body && std::visit(Overloaded{[](const InjectFault& c) { return !c.start_now; },
                                         [](const InjectActuatorFault& c) { return !c.start_now; },
                                         [](const auto&) { return false; }},
                              *in.body);
    const std::uint64_t at =
        ack.result.accepted && own_start ? decided_at_ : ack.result.effect_step;
    if (at < world_.sim().step_index())
      return "decided at step " + std::to_string(at) + ", before the previous decision's step " +
             std::to_string(world_.sim().step_index());
    while (world_.sim().step_index() < at) {
      if (!world_.may_advance())
        return "decided at step " + std::to_string(at) + ", but the oracle's world is paused at " +
               std::to_string(world_.sim().step_index());
      world_.begin_step();
      (void)world_.finish_step();
    }
    decided_at_ = at;
    CommandAck expected{in.header,
                        in.body ? world_.apply(*in.body) : world_.refuse(in.body.error())};
    // As the wire carries it (the reason is bounded there).
    suspftc_msg_CommandAck wire{};
    dds::to_msg(expected, wire);
    expected = dds::from_msg(wire);
    if (expected == ack) return {};
    return "command " + std::to_string(ack.header.command_id) + " at step " + std::to_string(at) +
           ": the daemon answered " + (ack.result.accepted ? "accepted" : "rejected") + " '" +
           ack.result.reason + "' (effect step " + std::to_string(ack.result.effect_step) +
           "), the oracle " + (expected.result.accepted ? "accepted" : "rejected") + " '" +
           expected.result.reason + "' (effect step " +
           std::to_string(expected.result.effect_step) + ")";
  }
  std::size_t outstanding() const { return sent_.size(); }

 private:
  World world_;
  std::unordered_map<std::uint64_t, IncomingCommand> sent_;
  std::uint64_t decided_at_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  long commands = 100000;
  std::uint64_t seed = 1;
  int domain = 160;
  const char* server_path = SUSPD_PATH;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--commands") commands = std::atol(argv[i + 1]);
    if (k == "--seed") seed = std::strtoull(argv[i + 1], nullptr, 10);
    if (k == "--domain") domain = std::atoi(argv[i + 1]);
    if (k == "--suspd") server_path = argv[i + 1];  // e.g. a wrapper that runs it under heaptrack
  }
  if (!std::getenv("CYCLONEDDS_URI"))
    setenv("CYCLONEDDS_URI", "file://" SUSPFTC_SOURCE_DIR "/scripts/dds-loopback.xml", 1);
  // Passive car: faults corrupt only measurements, which the passive suspension ignores, so
  // valid-but-wild faults cannot legitimately blow the simulation up during the campaign.
  // The server's log, in a directory of this run's own so that two build trees' fuzzers never
  // write one file; removed when the run passes, named when it does not.
  std::string log_dir =
      (std::filesystem::temp_directory_path() / "suspftc_fuzz_server.XXXXXX").string();
  if (::mkdtemp(log_dir.data()) == nullptr) {
    std::cerr << "fuzz: cannot make a directory from " << log_dir << " for the server's log\n";
    return 4;
  }
  const std::string log_path = log_dir + "/server.log";
  const std::string scenario_path =
      std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/passive.yaml";
  Oracle oracle(load_scenario(scenario_path));
  ChildProcess server(server_path,
                      {"--scenario", scenario_path, "--until", "inf", "--pace", "realtime",
                       "--publish-rate", "1000", "--domain", std::to_string(domain), "--quiet"},
                      log_path);
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "fuzzer";
  dds::ServiceClient car(o);  // acks and states, in domain types
  // The commands themselves go on the wire as they are (that is what is fuzzed), under the
  // same client id, to this vehicle and to one no server owns.
  suspftc::testing::RawCommands raw(domain, "car1", "fuzzer");
  // The ghost's commands in car1's partition, where the server reads: it must route them to
  // no vehicle (in the ghost's own partition they would never reach it).
  suspftc::testing::RawCommands ghost(dds::Participant(domain), "ghost", "fuzzer",
                                      dds::vehicle_partition("car1"));
  if (!car.wait_for_status(10s) || !raw.wait_for_server(5s) || !ghost.wait_for_server(5s)) {
    std::cerr << "fuzz: no server; its log: " << log_path << "\n";
    return 4;
  }
  // Warm up until the state writer's history is full (5000 samples at 1 kHz publishing: 5 s
  // of simulation), so that what grows afterwards is what the commands cost. Counted in the
  // server's own steps (6 s of simulation at 10 kHz), whatever the wall clock does; the bound
  // of the wait is its declared failure.
  const auto warm_up_by = std::chrono::steady_clock::now() + 120s;
  for (;;) {
    const auto st = car.poll_status();
    if (st && st->step >= 60000) break;
    if (std::chrono::steady_clock::now() >= warm_up_by) {
      std::cerr << "fuzz: the server did not reach step 60000 (6 s of simulation) in 120 s; its "
                   "log: "
                << log_path << "\n";
      return 4;
    }
    std::this_thread::sleep_for(20ms);  // the poll's interval, not a synchronisation
  }
  const long rss_before = rss_kib(server.pid());
  Fuzzer f(seed);
  long sent = 0, accepted = 0, rejected = 0, rejected_without_reason = 0, unanswered_by_design = 0,
       missing_acks = 0, mismatches = 0, gaps = 0, states = 0, actuator_refusals = 0;
  std::uint64_t prev_step = 0;
  bool have_prev = false;
  auto drain_states = [&] {
    StateSample st;
    while (car.take_state(st)) {
      if (have_prev && st.sample.step != prev_step + 10) ++gaps;
      prev_step = st.sample.step;
      have_prev = true;
      ++states;
    }
  };
  const auto start = std::chrono::steady_clock::now();
  while (sent < commands) {
    std::vector<std::uint64_t> pending;
    for (int b = 0; b < 32 && sent < commands; ++b, ++sent) {
      const int what = f.pick(10);
      if (what < 4) {
        suspftc_msg_FaultCommand c{};
        c.clear = f.pick(5) == 0;
        dds::put_string(c.sensor, f.text({"heave", "pitch", "roll", "wheel_fr", "spool_rl",
                                          "force_fr", "all"}));
        dds::put_string(
            c.kind, f.text({"breakdown", "stuck", "offset", "gain", "drift", "noise", "outliers"}));
        c.has_value = f.coin();
        c.value = f.number();
        c.sigma = f.number();
        c.amplitude = f.number();
        c.rate_hz = f.number();
        c.start_now = f.coin();
        c.start_s = f.number();
        c.has_duration = f.coin();
        c.duration_s = f.number();
        c.has_seed = f.coin();
        c.seed = static_cast<std::uint64_t>(f.pick(1 << 30));
        if (f.pick(10) == 0) {
          ghost.post(c);
          ++unanswered_by_design;
        } else {
          pending.push_back(raw.post(c));
          oracle.sent(c, pending.back(), "car1", "fuzzer");
        }
      } else if (what < 8) {
        suspftc_msg_ControlCommand c{};
        // Verbs that would legitimately stop or restart the stream get malformed arguments.
        dds::put_string(
            c.verb, f.text({"mode", "ftc", "ftc", "step", "reset", "pace", "run_until", "jump"}));
        const std::string verb(dds::get_string(c.verb));
        c.number = f.number();
        dds::put_string(c.text, f.text({"on", "off", "passive", "turbo", "warp", "lockstep-ish"}));
        // (step: 0 samples; a reset has no malformed form since its seed became a whole 64-bit
        // number on the wire: it goes to the ghost vehicle only.)
        if (verb == "step") c.steps = 0;
        if (verb == "run_until") c.number = std::numeric_limits<double>::quiet_NaN();
        if (verb == "pace") dds::put_string(c.text, "warp");
        if (verb == "mode" && dds::get_string(c.text) != "passive")
          dds::put_string(c.text, "turbo");
        if (verb == "reset" || f.pick(10) == 0) {
          ghost.post(c);
          ++unanswered_by_design;
        } else {
          pending.push_back(raw.post(c));
          oracle.sent(c, pending.back(), "car1", "fuzzer");
        }
      } else {
        suspftc_msg_ActuatorCommand a{};
        a.step = static_cast<std::uint64_t>(f.pick(1 << 30));
        a.level = static_cast<std::uint8_t>(f.pick(256));
        for (double& v : a.value) v = f.number();
        raw.post(a);
        // Outside external mode an answer is refused with the reason when the server reads
        // it, but the command reader keeps only the newest per vehicle (keep-last 1): of a
        // flood, the older ones are never read. Their refusals are counted apart.
        ++unanswered_by_design;
      }
    }
    // Every command to this vehicle is answered: collect the burst's acknowledgements.
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    std::size_t got = 0;
    while (got < pending.size() && std::chrono::steady_clock::now() < deadline) {
      if (const auto ack = car.poll_ack()) {
        if (ack->result.reason.find("is not in external mode") != std::string::npos) {
          ++actuator_refusals;
          continue;
        }
        ++got;
        if (std::string differs = oracle.check(*ack); !differs.empty()) {
          if (++mismatches <= 5)
            std::printf("  decision differs from the oracle's: %s\n", differs.c_str());
        }
        if (ack->result.accepted) {
          ++accepted;
        } else if (!ack->result.reason.empty()) {
          ++rejected;
        } else {
          ++rejected_without_reason;  // a refusal must say why: a finding
        }
      } else {
        std::this_thread::sleep_for(50us);
      }
      drain_states();
    }
    missing_acks += static_cast<long>(pending.size() - got);
    drain_states();
    if (server.wait(0ms)) break;  // the daemon died
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  drain_states();
  const bool alive = !server.wait(0ms).has_value();
  const long rss_after = alive ? rss_kib(server.pid()) : -1;
  const auto status = car.poll_status();
  server.signal(SIGTERM);
  const auto rc = server.wait(10s);
  std::printf("fuzz campaign, seed %llu: %ld commands in %.1f s (%.0f/s)\n",
              static_cast<unsigned long long>(seed), sent, wall, static_cast<double>(sent) / wall);
  std::printf(
      "  acknowledged: %ld accepted, %ld rejected with a reason; %ld unanswered by design (of "
      "which %ld actuator commands refused outside external mode); %ld acks missing; %ld "
      "rejected without a reason\n",
      accepted, rejected, unanswered_by_design, actuator_refusals, missing_acks,
      rejected_without_reason);
  std::printf("  daemon crashes: %d (exit code on SIGTERM: %d); state samples %ld, gaps %ld\n",
              alive ? 0 : 1, rc ? *rc : -1, states, gaps);
  std::printf("  daemon resident memory: %ld KiB before, %ld KiB after (%+ld KiB)\n", rss_before,
              rss_after, rss_after - rss_before);
  if (status) {
    std::printf("  server counters: %llu accepted, %llu rejected\n",
                static_cast<unsigned long long>(status->commands_accepted),
                static_cast<unsigned long long>(status->commands_rejected));
  }
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer keeps freed memory in its quarantine (hundreds of MB by design): the RSS
  // says nothing about leaks there (LeakSanitizer checks those at exit), so the bound is only
  // enforced on normal builds.
  const bool memory_ok = true;
  std::printf("  (AddressSanitizer build: the memory bound is not enforced)\n");
#else
  const bool memory_ok = rss_after - rss_before < 8 * 1024;
#endif
  std::printf("  decisions the oracle made otherwise: %ld\n", mismatches);
  // A campaign that was all refusals (or all acceptances) would say nothing of the other kind.
  const bool both_kinds = accepted > 0 && rejected > 0;
  if (!both_kinds) std::printf("  the campaign lacked accepted or rejected commands\n");
  const bool ok = alive && rc == 0 && gaps == 0 && missing_acks == 0 &&
                  rejected_without_reason == 0 && mismatches == 0 && both_kinds && memory_ok;
  std::printf("  verdict: %s\n", ok ? "pass" : "FAIL");
  if (ok) {
    std::error_code ec;
    std::filesystem::remove_all(log_dir, ec);
  } else {
    std::printf("  server log: %s\n", log_path.c_str());
  }
  return ok ? 0 : 1;
}
