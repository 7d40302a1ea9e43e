// suspd: the suspftc simulation server. It runs one vehicle's scenario and serves it over
// Cyclone DDS: the state stream, status, events and acknowledgements out; fault, mode and
// world-control commands in. Batch use is the same binary with --until:
//   suspd --scenario FILE --pace fast --until SECONDS --record OUT.csv [--set key=value]...
// Fault campaigns and offline runs belong to suspsim (server/suspsim_main.cpp); suspd keeps
// --campaign and --merge for one release, with a notice:
//   suspd --campaign SPEC --out DIR [--jobs N] [--shard I/N] [--resume] [--no-plot]
//   suspd --merge DIR... --out DIR [--no-plot]
#include <fcntl.h>
#include <fmt/ranges.h>
#include <malloc.h>
#include <spawn.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "dds_vehicle_node.hpp"
#include "offline.hpp"
#include "realtime_priority.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/cli/command_line.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/log_sink.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/log_text.hpp"
#include "suspftc/util/sample_time.hpp"

namespace {

// Exit codes (docs/suspd.md).
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;        // command line, scenario, --set, --record path: nothing ran
constexpr int kExitRuntimeFailure = 3;  // DDS or the file system failed, or an unexpected error
                                        // halted the vehicle of a batch run (--until)
constexpr int kExitVehicleTaken = 4;    // another live server serves this vehicle id on the
                                        // domain at the start (a running server keeps its own)
constexpr int kExitSolverFailure = 5;   // the integrator failed in a batch run (--until)

// The message itself, escaped (log_line): whatever a message quotes from outside that a
// call site missed, one log line stays one line, and no forged "<0>" starts a journal entry.
// The call sites escape and cap what they quote themselves; this is the last line of defence.
class EscapedMessage : public spdlog::custom_flag_formatter {
 public:
  static constexpr std::size_t kMaxLineBytes = 4096;
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const std::string s =
        suspftc::log_line(std::string_view(msg.payload.data(), msg.payload.size()), kMaxLineBytes);
    dest.append(s.data(), s.data() + s.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<EscapedMessage>();
  }
};

// Cyclone's own log (a rejected peer's failed handshake, once a second for as long as it
// tries), through the daemon's log, escaped and rate-limited per message (its numbers masked:
// the same failure with another sequence number is the same line).
void dds_log(std::string_view text) {
  static std::mutex m;
  static suspftc::LogLimiter limiter(3, std::chrono::seconds(60));
  std::string key(text.substr(0, 200));
  for (char& c : key)
    if (c >= '0' && c <= '9') c = '#';
  suspftc::LogLimiter::Decision dec;
  {
    const std::lock_guard<std::mutex> lock(m);
    dec = limiter.admit(key, std::chrono::steady_clock::now());
  }
  if (const std::string more = suspftc::LogLimiter::summary(dec); !more.empty())
    spdlog::warn("dds: {}: {}", suspftc::log_safe(text, 80), more);
  if (dec.log) spdlog::warn("dds: {}", suspftc::log_safe(text, 2 * suspftc::kLogTextMax));
}

// The syslog priority of a log level, for journald's "<N>" line prefix.
class SyslogPriority : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    int p = 6;  // info
    switch (msg.level) {
      case spdlog::level::trace:
      case spdlog::level::debug:
        p = 7;
        break;
      case spdlog::level::warn:
        p = 4;
        break;
      case spdlog::level::err:
        p = 3;
        break;
      case spdlog::level::critical:
        p = 2;
        break;
      default:
        break;
    }
    dest.push_back(static_cast<char>('0' + p));
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<SyslogPriority>();
  }
};

std::atomic<bool>& g_stop = suspftc::cli::stop_flag();  // set by SIGINT, SIGTERM
// The signal handler's self-pipe (cli::stop_wake_fd): a byte per signal, read by StopWaker's
// thread, which wakes the vehicles' waits.
int g_stop_pipe[2] = {-1, -1};

// While it lives, a signal wakes every wait of the vehicles' loops at once (their paced
// waits last a sample's wall period, 0.1 s at 1e-3 real time; the waits for commands 50 ms),
// instead of their noticing g_stop when the wait ends.
class StopWaker {
 public:
  explicit StopWaker(std::function<void()> wake_all) {
    if (g_stop_pipe[0] < 0) return;
    thread_ = std::thread([wake_all = std::move(wake_all)] {
      for (char c = 0; read(g_stop_pipe[0], &c, 1) == 1 && c == 1;) wake_all();
    });
  }
  ~StopWaker() {
    if (!thread_.joinable()) return;
    const char zero = 0;  // ends the thread
    (void)!write(g_stop_pipe[1], &zero, 1);
    thread_.join();
  }
  StopWaker(const StopWaker&) = delete;
  StopWaker& operator=(const StopWaker&) = delete;

 private:
  std::thread thread_;
};

struct Options {
  std::string scenario;
  std::string pace = "realtime";
  double rtf = 1.0;
  int domain = 0;
  std::string vehicle = "car1";
  bool vehicle_given = false;             // --vehicle was on the command line
  std::string vehicles;                   // --vehicles N | ID,ID,...: several in one process
  std::vector<std::string> vehicle_sets;  // --vehicle-set ID:key=value
  std::optional<double> publish_rate_hz;
  std::optional<std::string> until;  // --until SECONDS | inf, as given
  std::optional<double> until_s;     // ... read: infinity for inf
  std::string record;
  std::optional<std::string> record_format;  // --format; default: by the --record extension
  std::optional<double> record_rate_hz;      // --record-rate
  std::optional<std::string> record_max_size, record_split_size;  // "10M", "2G", ...
  std::optional<double> record_split_duration_s;
  std::vector<std::string> sets;
  bool quiet = false;
  bool paused = false;
  double controller_timeout_s = 1.0;
  int realtime_priority = 0;   // SCHED_FIFO priority of the paced loop; 0: the default scheduler
  double claim_wait_s = 0.25;  // listen for another server of the vehicle id before claiming it
  suspftc::SecuritySettings security;  // --security DIR --identity NAME: DDS Security
  // Campaigns.
  std::string campaign;
  std::vector<std::string> merge;
  std::string out;
  int jobs = 0;
  std::string shard;
  bool resume = false;
  bool no_plot = false;
};

int run_campaign(const Options& opt) {
  suspftc::offline::CampaignArgs args;
  args.spec = opt.campaign;
  args.out = opt.out;
  args.jobs = opt.jobs;
  args.shard = opt.shard;
  args.resume = opt.resume;
  args.no_plot = opt.no_plot;
  args.program = "suspd";
  return suspftc::offline::run_campaign(args, &g_stop);
}

// With no scenario file: the paper's active car (K1 = 7) on the paper's endless sine road.
suspftc::Scenario built_in_scenario(const std::vector<suspftc::Override>& overrides) {
  const char* yaml = R"(name: paper-active (built in)
road: {kind: sine, amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}, frequency_rad_s: 9.0, speed_m_s: 20.0}
controller: {mode: smc, smc: {k1: [7, 7, 7]}}
initial_state: {wheels_on_road: true}
)";
  return suspftc::parse_scenario(yaml, "built-in scenario", overrides);
}

// What every vehicle's node takes from the command line, whether one runs or several.
suspftc::DdsNodeOptions node_options(const Options& opt, const std::string& vehicle) {
  using namespace suspftc;
  DdsNodeOptions no;
  no.domain = opt.domain;
  no.vehicle_id = vehicle;
  no.pace = *pace_from_string(opt.pace);
  no.rtf = opt.rtf;
  no.publish_rate_hz = opt.publish_rate_hz;
  if (opt.record_format && opt.record.empty()) {
    throw std::invalid_argument(
        fmt::format("--format {}: expected with --record FILE, the file it is the format of",
                    *opt.record_format));
  }
  if (!opt.record.empty()) no.record_format = record_format_for(opt.record, opt.record_format);
  if (opt.record.empty() && (opt.record_rate_hz || opt.record_max_size || opt.record_split_size ||
                             opt.record_split_duration_s)) {
    throw std::invalid_argument(
        "--record-rate, --record-max-size, --record-split-size and --record-split-duration: "
        "expected with --record FILE, the recording they shape");
  }
  no.record_rate_hz = opt.record_rate_hz;
  if (opt.record_max_size)
    no.record_split.max_bytes = parse_byte_size(*opt.record_max_size, "--record-max-size");
  if (opt.record_split_size)
    no.record_split.part_bytes = parse_byte_size(*opt.record_split_size, "--record-split-size");
  no.record_split.part_duration_s = opt.record_split_duration_s;
  no.scenario_file = opt.scenario;
  no.overrides = opt.sets;
  no.start_paused = opt.paused;
  no.controller_timeout_s = opt.controller_timeout_s;
  no.realtime_priority = opt.realtime_priority;
  no.security = {opt.security.dir, opt.security.identity, opt.security.governance};
  no.claim_window = std::chrono::milliseconds(std::lround(opt.claim_wait_s * 1e3));
  return no;
}

// Where a served run ends (docs/recording.md, "Run length"): --until, else the scenario's
// duration_s; without end only when asked (--until inf) or when the scenario has no duration
// (the built-in endless road). `text` is the start line's words for it.
struct RunEnd {
  std::optional<double> until_s;  // the sim time of the last sample; none: without end
  std::string text;
};
RunEnd run_end(const Options& opt, const suspftc::Scenario& scenario) {
  if (opt.until_s && std::isinf(*opt.until_s))
    return {std::nullopt, "running without end (--until inf)"};
  if (opt.until_s)
    return {opt.until_s, fmt::format("running until t = {} s (--until)", *opt.until_s)};
  if (scenario.duration_given) {
    return {scenario.duration_s,
            fmt::format("running until t = {} s (the scenario's duration_s)", scenario.duration_s)};
  }
  return {std::nullopt,
          "running without end (the scenario has no duration_s; --until T sets an end)"};
}

// --vehicles: N (ids car1..carN) or a comma-separated list of ids.
std::vector<std::string> fleet_ids(const std::string& spec) {
  std::vector<std::string> ids;
  if (!spec.empty() && spec.find_first_not_of("0123456789") == std::string::npos) {
    const long n = std::stol(spec.substr(0, 6));
    if (n < 1 || n > 1000 || spec.size() > 6) {
      throw std::invalid_argument(
          fmt::format("--vehicles {}: expected 1 to 1000 vehicles, or a list of ids", spec));
    }
    for (long i = 1; i <= n; ++i) ids.push_back(fmt::format("car{}", i));
    return ids;
  }
  std::stringstream in(spec);
  for (std::string id; std::getline(in, id, ',');) ids.push_back(id);
  if (!spec.empty() && spec.back() == ',') ids.emplace_back();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string& id = ids[i];
    if (std::find(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(i), id) !=
        ids.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: vehicle id '{}' is given twice; expected distinct ids", spec, id));
    }
    if (id.empty() || id.find_first_of(" \t") != std::string::npos) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: an empty id or one with a space; expected a number of vehicles or "
          "ids separated by commas, e.g. --vehicles car1,car2,truck",
          spec));
    }
  }
  return ids;
}

// The --record file of one vehicle of a fleet: run.csv -> run_car2.csv.
std::string fleet_record_path(const std::string& path, const std::string& id) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "_" + id + p.extension().string())).string();
}

// The vehicles of a fleet file (the scenario's `vehicles:` list): all of them, or the ones
// --vehicles picks (several processes, on several hosts, may share one file).
std::vector<std::string> file_fleet_ids(const Options& opt,
                                        const std::vector<std::string>& listed) {
  if (opt.vehicles.empty()) return listed;
  if (opt.vehicles.find_first_not_of("0123456789") == std::string::npos) {
    throw std::invalid_argument(
        fmt::format("--vehicles {}: {} lists its vehicles ({}); expected ids from it, or no "
                    "--vehicles to serve them all",
                    opt.vehicles, opt.scenario, fmt::join(listed, ", ")));
  }
  const std::vector<std::string> ids = fleet_ids(opt.vehicles);
  for (const auto& id : ids) {
    if (std::find(listed.begin(), listed.end(), id) == listed.end()) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: vehicle '{}' is not in {}'s vehicles list ({}); expected ids from it, "
          "or no --vehicles to serve them all",
          opt.vehicles, id, opt.scenario, fmt::join(listed, ", ")));
    }
  }
  return ids;
}

// Several vehicles in one process: --vehicles, or a fleet file's list (`listed`).
int run_fleet(const Options& opt, const std::vector<std::string>& listed) {
  using namespace suspftc;
  const std::vector<std::string> ids =
      listed.empty() ? fleet_ids(opt.vehicles) : file_fleet_ids(opt, listed);
  const std::size_t n = ids.size();
  // Every vehicle's scenario first: bad input is refused before anything joins the domain.
  std::map<std::string, std::vector<std::string>> own_sets;
  for (const auto& vs : opt.vehicle_sets) {
    const auto colon = vs.find(':');
    const std::string id = colon == std::string::npos ? "" : vs.substr(0, colon);
    if (colon == std::string::npos || std::find(ids.begin(), ids.end(), id) == ids.end()) {
      throw std::invalid_argument(
          fmt::format("--vehicle-set {}: expected ID:key=value with ID one of --vehicles ({})", vs,
                      fmt::join(ids, ", ")));
    }
    own_sets[id].push_back(vs.substr(colon + 1));
  }
  std::vector<Scenario> scenarios;
  std::vector<std::vector<std::string>> sets_of;
  for (const auto& id : ids) {
    std::vector<std::string> sets = opt.sets;
    for (const auto& s : own_sets[id]) sets.push_back(s);
    try {
      std::vector<Override> overrides;
      for (const auto& s : sets) overrides.push_back(parse_override(s));
      scenarios.push_back(opt.scenario.empty() ? built_in_scenario(overrides)
                          : listed.empty()     ? load_scenario(opt.scenario, overrides)
                                               : load_fleet_vehicle(opt.scenario, id, overrides));
    } catch (const ScenarioError& e) {
      throw ScenarioError(fmt::format("vehicle '{}': {}", id, e.what()));
    }
    sets_of.push_back(std::move(sets));
  }
  // One participant and one set of endpoints for all. Each vehicle's state history takes a
  // share of 20 000 samples (~34 MB at ~1.7 KB a sample, whatever N), at least 100 and at most
  // the single vehicle's 5000: a reliable reader further behind loses the oldest samples of
  // that vehicle (its recorder marks the gap).
  const int state_writer_depth = static_cast<int>(std::clamp<std::size_t>(20000 / n, 100, 5000));
  std::vector<DdsNodeOptions> node_opts;  // before the domain: bad input joins nothing
  for (std::size_t i = 0; i < n; ++i) {
    DdsNodeOptions no = node_options(opt, ids[i]);
    no.until_s = run_end(opt, scenarios[i]).until_s;
    if (!opt.record.empty()) no.record_path = fleet_record_path(opt.record, ids[i]);
    no.overrides = sets_of[i];
    no.state_writer_depth = state_writer_depth;
    // A fleet writes its states on each vehicle's own loop thread (StatePublisher's inline
    // mode): a hand-off per sample would be two context switches per sample and vehicle.
    no.state_queue_depth = n > 1 ? 0 : 4096;
    no.sleep_every_sample = n == 1;
    node_opts.push_back(std::move(no));
  }
  dds::DomainOptions dopt;
  dopt.domain = opt.domain;
  dopt.vehicle_ids = ids;
  dopt.state_writer_depth = state_writer_depth;
  dopt.security = node_opts[0].security;
  dopt.claim_window = node_opts[0].claim_window;
  auto shared = std::make_shared<dds::ServerDomain>(dopt);

  std::vector<std::unique_ptr<DdsVehicleNode>> nodes;
  for (std::size_t i = 0; i < n; ++i) {
    node_opts[i].shared_domain = shared;
    nodes.push_back(std::make_unique<DdsVehicleNode>(scenarios[i], node_opts[i]));
  }
  std::string shown;
  for (std::size_t i = 0; i < n && i < 8; ++i) shown += (i ? ", " : "") + ids[i];
  if (n > 8) shown += ", ...";
  std::string end_text = run_end(opt, scenarios[0]).text;
  for (std::size_t i = 1; i < n; ++i) {
    if (node_opts[i].until_s != node_opts[0].until_s) {
      end_text = "each vehicle running until its own scenario's duration_s";
      break;
    }
  }
  spdlog::info(
      "{} vehicles ({}) on domain {} in one process: scenario '{}', Ts = {} s, pace {}{}, {}", n,
      shown, opt.domain, scenarios[0].name, scenarios[0].sample_period_s, opt.pace,
      opt.pace == "realtime" ? fmt::format(" x{}", opt.rtf) : "", end_text);
  for (std::size_t i = 0; i < n; ++i) {
    if (const std::string model = describe_model(scenarios[i]); !model.empty())
      spdlog::info("vehicle '{}': {}", ids[i], model);
  }

  // A thread per vehicle: each paces itself (it sleeps between its samples), pauses and halts
  // on its own; a solver failure or an error halts only its vehicle (VehicleNode's error edge).
  std::vector<NodeSummary> sums(n);
  std::vector<std::string> errors(n);
  {
    const StopWaker waker([&] {
      for (auto& node : nodes) node->wake();
    });
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < n; ++i) {
      threads.emplace_back([&, i] {
        try {
          sums[i] = nodes[i]->run(g_stop);
        } catch (const std::exception& e) {
          errors[i] = e.what();
          sums[i].runtime_failed = true;
        }
      });
    }
    for (auto& t : threads) t.join();
  }
  if (g_stop.load()) spdlog::warn("signal received: every vehicle stopped cleanly");
  int code = kExitOk;
  double worst_rtf = std::numeric_limits<double>::infinity();
  std::uint64_t overruns = 0, published = 0, failures = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const NodeSummary& sum = sums[i];
    const double running_s = sum.wall_s - sum.paused_wall_s;
    const double rtf = running_s > 0 ? sum.sim_time_s / running_s : 0.0;
    if (running_s > 0) worst_rtf = std::min(worst_rtf, rtf);
    overruns += sum.overruns;
    published += sum.published;
    failures += sum.publish_failures + sum.write_failures;
    spdlog::info(
        "vehicle '{}': t = {} s, real-time factor {:.2f} while running, overruns {}, {} states "
        "published ({} failed writes), {} failed ack, event and status writes{}{}",
        ids[i], sample_instant(sum.steps, scenarios[i].sample_period_s), rtf, sum.overruns,
        sum.published, sum.publish_failures, sum.write_failures,
        sum.halt_reason.empty() ? "" : "; halted: " + sum.halt_reason,
        errors[i].empty() ? "" : "; error: " + errors[i]);
    if (code == kExitOk && sum.solver_failed) code = kExitSolverFailure;
    if (code == kExitOk && sum.runtime_failed) code = kExitRuntimeFailure;
  }
  spdlog::info(
      "fleet: {} vehicles, worst real-time factor {:.2f}, overruns {}, {} states published, {} "
      "failed writes",
      n, std::isfinite(worst_rtf) ? worst_rtf : 0.0, overruns, published, failures);
  return code;
}

int run(const Options& opt) {
  using namespace suspftc;
  std::vector<Override> overrides;
  for (const auto& s : opt.sets) overrides.push_back(parse_override(s));
  const Scenario scenario =
      opt.scenario.empty() ? built_in_scenario(overrides) : load_scenario(opt.scenario, overrides);
  // A fleet file lists its vehicles (each one's scenario is loaded by run_fleet).
  const std::vector<std::string>& listed = scenario.fleet_ids;
  if (!listed.empty() && opt.vehicle_given) {
    throw std::invalid_argument(fmt::format(
        "--vehicle {}: {} lists its vehicles ({}); expected --vehicles with ids from it (one "
        "or several), or neither to serve them all",
        opt.vehicle, opt.scenario, fmt::join(listed, ", ")));
  }
  if (!opt.vehicles.empty() || !listed.empty()) return run_fleet(opt, listed);
  if (!opt.vehicle_sets.empty()) {
    throw std::invalid_argument(
        "--vehicle-set: expected with --vehicles (the vehicles it picks from); for one "
        "vehicle use --set");
  }

  DdsNodeOptions no = node_options(opt, opt.vehicle);
  const RunEnd end = run_end(opt, scenario);
  no.until_s = end.until_s;
  no.record_path = opt.record;
  DdsVehicleNode node(scenario, no);
  if (opt.realtime_priority > 0 && no.pace != Pace::kRealtime) {
    spdlog::info("--realtime-priority {} takes effect while the pacing is realtime",
                 opt.realtime_priority);
  }
  spdlog::info("vehicle '{}' on domain {}: scenario '{}', Ts = {} s, pace {}{}, {}", opt.vehicle,
               opt.domain, scenario.name, scenario.sample_period_s, opt.pace,
               no.pace == Pace::kRealtime ? fmt::format(" x{}", opt.rtf) : "", end.text);
  if (const std::string model = describe_model(scenario); !model.empty()) spdlog::info("{}", model);

  const NodeSummary sum = [&] {
    const StopWaker waker([&] { node.wake(); });
    return node.run(g_stop);
  }();
  const std::string t_end = sample_instant(sum.steps, scenario.sample_period_s);
  if (g_stop.load()) spdlog::warn("signal received at t = {} s: stopped cleanly", t_end);
  const double running_s = sum.wall_s - sum.paused_wall_s;
  spdlog::info(
      "done: t = {} s in {:.3f} s wall ({:.3f} s paused), real-time factor {:.2f} while running, "
      "overruns {}, {} states published ({} failed writes, {} waits for the writer thread), {} "
      "failed ack, event and status writes",
      t_end, sum.wall_s, sum.paused_wall_s, running_s > 0 ? sum.sim_time_s / running_s : 0.0,
      sum.overruns, sum.published, sum.publish_failures, sum.publish_waits, sum.write_failures);
  if (sum.lateness.samples > 0) {
    // bench_service --only realtime prints this line.
    spdlog::info(
        "lateness of published samples: p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us ({} samples, "
        "handed to the writer after their deadlines)",
        sum.lateness.p50_us, sum.lateness.p99_us, sum.lateness.max_us, sum.lateness.samples);
  }
  if (sum.external_answers > 0) {
    // bench_service --only watchdog-false prints this line.
    spdlog::info(
        "external control: {} answers applied, longest silence answered {} publish periods, "
        "{:.1f} ms wall (the watchdog trips at {})",
        sum.external_answers, sum.longest_silence_periods, 1e3 * sum.longest_silence_wall_s,
        scenario.watchdog_periods);
  }
  suspftc::offline::log_run_summary(node.world().sim());
  if (!opt.record.empty() && !sum.recording_failed) spdlog::info("recorded to {}", opt.record);
  if (sum.recording_failed)
    spdlog::error("recording {} stopped early (the error above); what it holds stays readable",
                  opt.record);
  spdlog::info("commands: {} accepted, {} rejected", node.world().counters().commands_accepted,
               node.world().counters().commands_rejected);
  if (sum.solver_failed) return kExitSolverFailure;
  if (sum.runtime_failed) return kExitRuntimeFailure;
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // Cyclone's receive threads each get a glibc malloc arena and keep what they freed: under a
  // command flood the daemon's RSS grew by ~130 bytes per command (fuzz_commands, 300k
  // commands: +29 MB; two arenas: +22 MB). One arena bounds it (+7 MB after 300k), and the
  // step loop, which allocates nothing, does not contend for it.
  mallopt(M_ARENA_MAX, 1);
  CLI::App app{"suspd: sensor fault-tolerant active suspension simulation server (Cyclone DDS)",
               "suspd"};
  suspftc::add_version_flag(app, suspftc::campaign::code_version());
  app.option_defaults()->always_capture_default();  // every default shows in --help
  // Long-running settings in a file (a service's): one `name = value` per line, the long
  // options' names without "--" (TOML), e.g. `domain = 7`, `set = ["fdi.hold_samples=8"]`.
  // The command line overrides the file; an unknown name is an error.
  app.set_config("--config", "",
                 "a file of settings: one 'option = value' per line (TOML), the long options' "
                 "names without '--'; the command line overrides it")
      ->check(CLI::ExistingFile);
  app.allow_config_extras(CLI::config_extras_mode::error);
  Options opt;
  app.add_option("--scenario", opt.scenario,
                 "scenario file (YAML); default: the paper's active car, endless road")
      ->check(CLI::ExistingFile);
  app.add_option("--pace", opt.pace, "pacing: realtime (default), fast, lockstep")
      ->check(CLI::IsMember({"realtime", "fast", "lockstep"}));
  app.add_option("--rtf", opt.rtf, "real-time factor for realtime pacing (1e-3 to 1000)")
      ->check(suspftc::finite_in(suspftc::limits::kMinRtf, suspftc::limits::kMaxRtf,
                                 "a real-time factor"));
  app.add_option("--domain", opt.domain, "DDS domain id")->check(CLI::Range(0, 232));
  auto* one_vehicle =
      app.add_option("--vehicle", opt.vehicle, "vehicle id (the key of every topic)");
  app.add_option("--vehicles", opt.vehicles,
                 "serve several vehicles in this process: a number N (ids car1..carN) or ids "
                 "separated by commas; each runs the scenario with its own state, pacing and "
                 "commands. A scenario with a vehicles: list (a fleet file) serves its own; "
                 "--vehicles then picks ids from it")
      ->excludes(one_vehicle);
  app.add_option("--vehicle-set", opt.vehicle_sets,
                 "with --vehicles: override a scenario field of one vehicle, ID:key=value, "
                 "e.g. --vehicle-set car2:seed=7 (after the --set of all)")
      ->take_all();
  app.add_option("--publish-rate", opt.publish_rate_hz,
                 "state samples per second (default: every sample)");
  app.add_option("--until", opt.until,
                 "stop after the sample at this sim time [s], or 'inf': run without end, until "
                 "a signal (default: the scenario's duration_s; without end for a scenario "
                 "without one)");
  app.add_option("--record", opt.record,
                 "write every recorded sample to this file: CSV, or MAT 7.3 for a .mat name "
                 "(default: no recording)");
  app.add_option("--format", opt.record_format,
                 "the --record file's format: csv | mat (MAT 7.3, also mat73) | mat5 (MAT 5, for "
                 "scipy and Octave); default: mat for a .mat name, else csv (docs/formats.md)");
  app.add_option("--record-rate", opt.record_rate_hz,
                 "record one sample in k: this rate [Hz], the sample rate divided by a whole "
                 "number (within 1%); default: the scenario's record_every");
  app.add_option("--record-max-size", opt.record_max_size,
                 "stop recording (the run goes on) once the record reaches this size, e.g. 10M, "
                 "2G; the file ends with a '# max-size reached' line (default: no limit)");
  app.add_option("--record-split-size", opt.record_split_size,
                 "record in parts of this size (FILE_0000.csv, ...) listed in FILE_index.csv "
                 "(default: one file)");
  app.add_option("--record-split-duration", opt.record_split_duration_s,
                 "record in parts of this many sim seconds (FILE_0000.csv, ...), listed in "
                 "FILE_index.csv (default: one file)")
      ->check(CLI::PositiveNumber);
  app.add_option("--set", opt.sets, "override a scenario field, e.g. --set controller.mode=smc")
      ->take_all();
  app.add_option("--controller-timeout", opt.controller_timeout_s,
                 "the outer bound: wall-clock seconds without the external controller's command "
                 "before falling back to the internal smc (the watchdog, "
                 "controller.watchdog_periods, and a lost controller writer trip sooner)")
      ->check(suspftc::finite_in(1e-3, 3600.0, "a timeout [s]"));
  app.add_option("--realtime-priority", opt.realtime_priority,
                 "run the paced loop (while realtime) and the transport's receive threads under "
                 "SCHED_FIFO at this priority (1-99; needs root or CAP_SYS_NICE; default 0: the "
                 "normal scheduler)")
      ->check(CLI::Range(0, 99));
  app.add_option("--claim-wait", opt.claim_wait_s,
                 "seconds to listen for another server of this vehicle id on the domain before "
                 "serving it (default 0.25; discovery on loopback takes ~0.03 s)")
      ->check(suspftc::finite_in(0.0, 60.0, "a time [s]"));
  app.add_flag("--paused", opt.paused,
               "start paused at t = 0; a resume, step or run_until command starts it");
  app.add_flag("--quiet", opt.quiet, "log warnings and errors only");
  suspftc::add_security_options(app, opt.security);
  auto* campaign =
      app.add_option("--campaign", opt.campaign,
                     "run a fault campaign (YAML spec) in-process, without DDS, into --out")
          ->check(CLI::ExistingFile);
  auto* merge = app.add_option("--merge", opt.merge,
                               "combine the --out folders of a campaign's shards into --out")
                    ->take_all()
                    ->excludes(campaign);
  app.add_option("--out", opt.out,
                 "campaign: the folder of runs.csv, summary.md, ... (required there)");
  app.add_option("--jobs", opt.jobs, "campaign: worker threads (default: one per core)")
      ->check(CLI::Range(1, 1024));
  app.add_option("--shard", opt.shard,
                 "campaign: run only the rows whose index mod N == I, e.g. --shard 0/4");
  app.add_flag("--resume", opt.resume,
               "campaign: keep the rows already in --out and run only the others");
  app.add_flag("--no-plot", opt.no_plot, "campaign: do not make criticality.png");
  if (const auto code = suspftc::parse_command_line(app, argc, argv, kExitBadInput)) return *code;
  opt.vehicle_given = app.count("--vehicle") > 0;
  if (opt.until) {
    // A number of seconds >= 0 or inf; strtod alone would take "nan", "1e999" and "5 s".
    const std::string& u = *opt.until;
    char* end = nullptr;
    const double v =
        u == "inf" ? std::numeric_limits<double>::infinity() : std::strtod(u.c_str(), &end);
    if (u != "inf" &&
        (u.empty() || end != u.c_str() + u.size() || !suspftc::limits::sim_time_ok(v))) {
      std::fprintf(stderr,
                   "suspd: --until %s: expected a sim time in seconds in [0, %.0f] (the horizon; "
                   "e.g. --until 5), or inf to run without end until a signal\n",
                   u.c_str(), suspftc::limits::kMaxSimTime_s);
      return kExitBadInput;
    }
    opt.until_s = v;
  }
  if ((!opt.campaign.empty() || !opt.merge.empty()) && opt.out.empty()) {
    std::fprintf(stderr, "suspd: --campaign and --merge need --out DIR\n");
    return kExitBadInput;
  }
  // A campaign's runs are made from its spec alone (bit-reproducible from their rows): an
  // option of a served vehicle would be silently ignored there, so it is refused.
  if (!opt.campaign.empty() || !opt.merge.empty()) {
    for (const char* name :
         {"--scenario", "--set", "--pace", "--rtf", "--vehicle", "--vehicles", "--vehicle-set",
          "--publish-rate", "--until", "--record", "--format", "--record-rate", "--record-max-size",
          "--record-split-size", "--record-split-duration", "--controller-timeout",
          "--realtime-priority", "--claim-wait", "--paused"}) {
      if (app.count(name) == 0) continue;
      std::fprintf(stderr,
                   "suspd: %s does not apply to %s: a campaign's runs come from its spec alone; "
                   "put scenario overrides in the spec's base.set, or make the key an axis "
                   "under grid.parameters\n",
                   name, opt.campaign.empty() ? "--merge" : "--campaign");
      return kExitBadInput;
    }
  }
  (void)merge;
  if (const auto error = suspftc::security_usage_error(opt.security)) {
    std::fprintf(stderr, "suspd: %s\n", error->c_str());
    return kExitBadInput;
  }

  // Logs go to stderr: stdout stays free for data, and errors are where scripts look. Under
  // systemd (JOURNAL_STREAM names the journal's stream) each line starts with its syslog
  // priority, "<3>" for an error, which journald reads as the entry's priority (sd-daemon(3)).
  spdlog::set_default_logger(spdlog::stderr_color_mt("suspd"));
  if (std::getenv("JOURNAL_STREAM")) {
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<SyslogPriority>('*').add_flag<EscapedMessage>('&').set_pattern(
        "<%*>[suspd] [%l] %&");
    spdlog::set_formatter(std::move(formatter));
  } else {
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<EscapedMessage>('&').set_pattern("[suspd] [%l] %&");
    spdlog::set_formatter(std::move(formatter));
  }
  suspftc::dds::route_cyclone_log(&dds_log);
  if (opt.quiet) spdlog::set_level(spdlog::level::warn);
  // The handler's end never blocks (a full pipe only drops a byte: the waker is awake).
  if (pipe2(g_stop_pipe, O_CLOEXEC) != 0 || fcntl(g_stop_pipe[1], F_SETFL, O_NONBLOCK) != 0)
    g_stop_pipe[0] = g_stop_pipe[1] = -1;
  suspftc::cli::stop_wake_fd().store(g_stop_pipe[1]);
  suspftc::cli::stop_on_signals();
  // Nothing is re-read on SIGHUP (the command line is the whole configuration): ignored,
  // where its default action would end the daemon without its clean stop.
  std::signal(SIGHUP, SIG_IGN);
  try {
    if (!opt.campaign.empty() || !opt.merge.empty()) {
      spdlog::warn(
          "suspd {}: moved to `suspsim {}` (the same options); suspd keeps it for this "
          "release",
          opt.campaign.empty() ? "--merge" : "--campaign",
          opt.campaign.empty() ? "merge" : "campaign");
    }
    if (!opt.campaign.empty()) return run_campaign(opt);
    if (!opt.merge.empty()) return suspftc::offline::run_merge(opt.merge, opt.out, opt.no_plot);
    // Before any participant exists: Cyclone reads its configuration when it makes the domain.
    if (opt.realtime_priority > 0) {
      if (const std::string why = suspftc::schedule_transport_threads(opt.realtime_priority);
          !why.empty()) {
        spdlog::warn(
            "--realtime-priority {}: SCHED_FIFO refused ({}); the transport's threads run at the "
            "default priority (it needs root or CAP_SYS_NICE)",
            opt.realtime_priority, why);
      }
    }
    return run(opt);
  } catch (const suspftc::ScenarioError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const suspftc::campaign::CampaignError& e) {
    // The campaign's folders and options (a folder to resume, shards to merge): the user's
    // input, refused before anything is overwritten.
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const suspftc::dds::VehicleTaken& e) {
    spdlog::error("{}", e.what());
    return kExitVehicleTaken;
  } catch (const suspftc::dds::SecurityError& e) {
    // A security file or identity that cannot work, refused before joining the domain (or
    // the identity's permissions lack what suspd publishes and reads).
    spdlog::error("{}", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitRuntimeFailure;
  }
}
