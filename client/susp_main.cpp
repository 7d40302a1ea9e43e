// susp: the thin command-line client of the suspftc service.
//   susp [--domain N] [--vehicle ID] [--timeout S] [--json] SUBCOMMAND ...
// Exit codes: 0 done/accepted, 2 usage error (a bad security file or identity included), 3
// rejected by the server or by this identity's DDS permissions (reason on stderr), 4 no server
// answered within the timeout, 5 (record) the vehicle halted, 6 (record) the server was lost
// before the run's end, 7 (record) the file could not be written (docs/recording.md).
// A usage error is the command line's only: nothing else exits 2.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <span>
#include <streambuf>
#include <string_view>
#include <vector>

#include "json_failure.hpp"
#include "susp.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/cli/command_line.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::cli {

dds::ServiceClient make_client(const CommonOptions& o, const std::string& role,
                               bool subscribe_state, bool best_effort_state,
                               double controller_lease_s) {
  dds::ClientOptions c;
  c.domain = o.domain;
  c.vehicle_id = o.vehicle;
  c.client_id = fmt::format("susp-{}-{}", role, getpid());
  c.subscribe_state = subscribe_state;
  c.best_effort_state = best_effort_state;
  c.controller_lease = std::chrono::milliseconds(std::llround(1e3 * controller_lease_s));
  c.security = o.security;
  return dds::ServiceClient(c);
}

std::string no_server_message(const CommonOptions& o, bool any_vehicle) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return fmt::format(
      "susp: no server answered {}on domain {} within {} s; the domain is {}, the DDS "
      "configuration {}; a server on another domain or network is not seen (susp list shows "
      "what is on this one)",
      any_vehicle ? "" : fmt::format("for vehicle '{}' ", o.vehicle), o.domain, o.timeout_s,
      o.domain_given ? "from --domain" : "the default (--domain N sets another)",
      uri && *uri ? fmt::format("CYCLONEDDS_URI={}", uri)
                  : std::string("Cyclone's default (CYCLONEDDS_URI is not set)"));
}

namespace {

int no_server(const CommonOptions& o) {
  std::cerr << no_server_message(o) << "\n";
  return kNoServer;
}

// The sample period, for printing sample instants: the server's status has it (transient-local:
// it is there as soon as the server's writer matched); 0 when it does not come.
double sample_period(dds::ServiceClient& c, const CommonOptions& o) {
  if (const auto st = c.poll_status()) return st->sample_period_s;
  const auto st = c.wait_for_status(std::min(o.timeout(), std::chrono::milliseconds(1000)));
  return st ? st->sample_period_s : 0.0;
}

int report(const CommonOptions& o, dds::ServiceClient& c, const std::optional<CommandResult>& r) {
  if (!r) return no_server(o);
  const double ts = sample_period(c, o);
  const std::string t = sim_time_text(r->effect_time_s, ts);
  if (o.json) std::cout << ack_json(*r, ts) << "\n";
  if (!r->accepted) {
    std::cerr << "susp: rejected: " << r->reason << "\n";
    return kRejected;
  }
  if (!o.json) {
    std::cout << fmt::format("accepted: {} (takes effect at t = {} s, step {})\n", r->reason, t,
                             r->effect_step);
  }
  return kOk;
}

std::vector<std::string> names(std::span<const std::string_view> list) {
  return {list.begin(), list.end()};
}

// A seed: a whole number in [0, 2^64 - 1]. CLI11 read "-1" into the unsigned option as
// 18446744073709551615 (strtoull wraps negatives), so the text itself is checked.
CLI::Validator seed_validator(const std::string& option) {
  return CLI::Validator(
      [option](std::string& v) -> std::string {
        const bool digits = !v.empty() && v.find_first_not_of("0123456789") == std::string::npos;
        // 2^64 - 1 has 20 digits; a 20-digit number above it does not fit either.
        const bool fits =
            digits && (v.size() < 20 || (v.size() == 20 && v <= "18446744073709551615"));
        if (fits) return std::string();
        return fmt::format("{}: expected a whole number from 0 to 18446744073709551615 (a {})", v,
                           option);
      },
      "SEED >= 0");
}

}  // namespace
}  // namespace suspftc::cli

namespace {

int run_susp(int argc, char** argv);

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  for (int i = 1; i < argc; ++i) json = json || std::string_view(argv[i]) == "--json";
  if (!json) return run_susp(argc, argv);
  suspftc::cli::CountingBuf out(std::cout.rdbuf());
  suspftc::cli::LastLineBuf err(std::cerr.rdbuf());
  std::streambuf* const old_out = std::cout.rdbuf(&out);
  std::streambuf* const old_err = std::cerr.rdbuf(&err);
  const int code = run_susp(argc, argv);
  std::cout.flush();
  std::cerr.flush();
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  if (code != 0 && out.count() == 0) {
    std::string error = err.last_line();
    if (error.rfind("susp: ", 0) == 0) error.erase(0, 6);
    std::cout << fmt::format("{{\"ok\": false, \"exit_code\": {}, \"error\": {}}}\n", code,
                             suspftc::json_string(error.empty() ? "failed" : error));
  }
  return code;
}

namespace suspftc::cli {
namespace {

// Every subcommand and the values of its options, as CLI11 fills them in.
struct Verbs {
  CLI::App* status = nullptr;
  bool status_all = false;

  CLI::App* inject = nullptr;
  std::string sensor, kind, at = "now";
  std::optional<double> value, duration;
  double sigma = 0, rate = 0, amplitude = 0;
  std::optional<std::uint64_t> seed;
  std::string actuator;

  CLI::App* clear = nullptr;
  std::string clear_sensor, clear_actuator;
  bool clear_all = false;

  CLI::App* mode = nullptr;
  std::string mode_name;
  CLI::App* ftc = nullptr;
  std::string ftc_state;
  std::optional<double> delay;
  std::string ftc_source;
  CLI::App* pace = nullptr;
  std::string pace_name;
  std::optional<double> rtf;
  CLI::App* pause = nullptr;
  CLI::App* resume = nullptr;
  CLI::App* step = nullptr;
  std::uint64_t steps = 1;
  CLI::App* run_until = nullptr;
  double until = 0;
  CLI::App* reset = nullptr;
  std::optional<std::uint64_t> reset_seed;

  CLI::App* record = nullptr;
  std::string out;
  std::optional<std::string> for_text, max_size, split_size;
  std::optional<double> record_rate_hz, split_duration_s;
  std::optional<std::string> record_format;
  bool record_all = false;

  CLI::App* dash = nullptr;
  double refresh_hz = 10;
  bool dash_fleet = false;
  CLI::App* web = nullptr;
  WebOptions web_options;

  CLI::App* control = nullptr;
  std::string law = "smc", level = "valve", scenario;
  double skyhook = 2500, lease_s = 0.25;
  int control_priority = 0;

  CLI::App* list = nullptr;
  CLI::App* echo = nullptr;
  std::string echo_topic;
  std::optional<double> echo_rate_hz;
  std::optional<std::uint64_t> echo_count;
};

// The options every verb takes; returns --domain's, to tell whether it was given.
CLI::Option* add_common_options(CLI::App& app, CommonOptions& o, SecuritySettings& security) {
  auto* domain_option =
      app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--vehicle", o.vehicle, "vehicle id");
  app.add_option("--timeout", o.timeout_s, "seconds to wait for a server")
      ->check(CLI::Range(0.01, 3600.0));
  app.add_flag("--json", o.json, "data as JSON");
  add_security_options(app, security);
  return domain_option;
}

// status, inject, clear.
void add_fault_verbs(CLI::App& app, Verbs& v) {
  v.status = app.add_subcommand(
      "status", "the server's status: pacing, mode, RTF, overruns, faults, counters");
  v.status->add_flag("--all", v.status_all, "every vehicle on the domain");

  auto* inject = v.inject = app.add_subcommand("inject", "inject a sensor or an actuator fault");
  auto* inject_sensor = inject->add_option(
      "--sensor", v.sensor,
      "heave, pitch, roll, wheel_fr..wheel_rl, spool_fr..spool_rl, force_fr..force_rl (this or "
      "--actuator is required)");
  auto* inject_actuator = inject->add_option(
      "--actuator", v.actuator,
      "an actuator fault instead, on the corner fr, fl, rr or rl (this or --sensor is "
      "required)");
  inject_sensor->excludes(inject_actuator);
  inject_actuator->excludes(inject_sensor);
  inject
      ->add_option("--kind", v.kind,
                   "sensor: breakdown, stuck, offset, gain, drift, noise, outliers; actuator: "
                   "stuck_spool, leakage, supply_loss, gain_loss, bypass")
      ->required();
  inject->add_option("--value", v.value,
                     "sensor: stuck value, offset, gain, or drift rate (per second); actuator: "
                     "stuck_spool position [m], leakage [1/s] added to beta, supply_loss and "
                     "gain_loss the fraction left (required by offset, gain, drift, leakage, "
                     "supply_loss, gain_loss; default for stuck: the last good reading)");
  // No default shown: each is required by its kind and refused by the others.
  inject->add_option("--sigma", v.sigma, "noise: its standard deviation (required there)")
      ->default_str("");
  inject->add_option("--rate", v.rate, "outliers: spikes per second (required there)")
      ->default_str("");
  inject->add_option("--amplitude", v.amplitude, "outliers: the spike size (required there)")
      ->default_str("");
  inject->add_option("--at", v.at, "sim time of the start [s], or 'now'");
  inject->add_option("--for", v.duration, "duration [s] (default: until cleared)");
  inject->add_option("--seed", v.seed, "seed of the fault's random stream")
      ->check(seed_validator("seed"));

  auto* clear = v.clear = app.add_subcommand("clear", "clear faults");
  clear->add_option("--sensor", v.clear_sensor,
                    "the sensor whose faults end (this, --actuator or --all is required)");
  clear->add_option("--actuator", v.clear_actuator,
                    "the actuator (fr, fl, rr, rl) whose faults end (this, --sensor or --all is "
                    "required)");
  clear->add_flag("--all", v.clear_all, "every fault, on the sensors and the actuators");
}

// mode, ftc, pace, pause, resume, step, run-until, reset: the simulation's commands.
void add_sim_verbs(CLI::App& app, Verbs& v) {
  v.mode = app.add_subcommand("mode", "controller mode");
  v.mode->add_option("mode", v.mode_name, "passive | smc | external")
      ->required()
      ->check(CLI::IsMember(names(kModeNames)));
  auto* ftc = v.ftc = app.add_subcommand("ftc", "fault tolerance on or off");
  ftc->add_option("state", v.ftc_state, "on | off")
      ->required()
      ->check(CLI::IsMember({"on", "off"}));
  ftc->add_option("--delay", v.delay,
                  "detection delay [s] of source truth (default: keep the server's)")
      ->check(CLI::NonNegativeNumber);
  ftc->add_option("--source", v.ftc_source,
                  "where the supervisor learns of sensor faults: detector (the fault detector's "
                  "isolations, the default with 'on') or truth (the fault model, after --delay: "
                  "the paper's assumed FDI)")
      ->check(CLI::IsMember({"truth", "detector"}));
  v.pace = app.add_subcommand("pace", "pacing");
  v.pace->add_option("pace", v.pace_name, "realtime | fast | lockstep")
      ->required()
      ->check(CLI::IsMember(names(kPaceNames)));
  v.pace
      ->add_option("--rtf", v.rtf, "real-time factor (realtime; default 1), 1e-3 to 1000")
      // Not CLI::PositiveNumber: 1e-12 passed it, and the server's paced sleep then lasted
      // years; the server refuses the same range (limits.hpp).
      ->check(finite_in(limits::kMinRtf, limits::kMaxRtf, "a real-time factor"));
  v.pause = app.add_subcommand("pause", "pause the simulation");
  v.resume = app.add_subcommand("resume", "resume the simulation");
  v.step = app.add_subcommand("step", "advance N samples, then pause");
  v.step->add_option("N", v.steps, "number of samples")
      ->required()
      ->check(CLI::Validator(
          [](std::string& n) -> std::string {
            return (n.find_first_not_of("0123456789") == std::string::npos && !n.empty() &&
                    std::stoull(n) >= 1 && n.size() < 12)
                       ? std::string()
                       : "step " + n + ": expected a whole number of samples >= 1";
          },
          "N >= 1"));
  v.run_until = app.add_subcommand("run-until", "advance until sim time T, then pause");
  v.run_until->add_option("T", v.until, "sim time [s]")->required();
  v.reset = app.add_subcommand("reset", "back to the scenario's initial state");
  v.reset->add_option("--seed", v.reset_seed, "a new scenario seed")->check(seed_validator("seed"));
}

void add_record_verb(CLI::App& app, Verbs& v) {
  auto* record = v.record = app.add_subcommand(
      "record", "record the state stream to CSV or MAT, every sample, none lost");
  record->add_option("--out", v.out, "the file: CSV, or MAT 7.3 for a .mat name")->required();
  record->add_flag("--all", v.record_all,
                   "every vehicle on the domain: --out is a folder, one file per vehicle "
                   "(<id>.csv, or <id>.mat with --format mat)");
  record->add_option("--format", v.record_format,
                     "csv | mat (MAT 7.3, also mat73) | mat5 (MAT 5, for scipy and Octave); "
                     "default: mat for a .mat name, else csv (docs/formats.md)");
  record->add_option("--for", v.for_text,
                     "sim seconds to record, or inf (the default): until the run ends, the "
                     "vehicle halts, or Ctrl-C");
  record->add_option("--rate", v.record_rate_hz,
                     "record one sample in k: this rate [Hz], the stream's rate divided by a "
                     "whole number (within 1%); default: every sample of the stream");
  record->add_option("--max-size", v.max_size,
                     "stop once the recording reaches this size, e.g. 10M, 2G; the file ends "
                     "with a '# max-size reached' line (default: no limit)");
  record->add_option("--split-size", v.split_size,
                     "record in parts of this size (OUT_0000.csv, ...) listed in OUT_index.csv "
                     "(default: one file)");
  record
      ->add_option("--split-duration", v.split_duration_s,
                   "record in parts of this many sim seconds, listed in OUT_index.csv "
                   "(default: one file)")
      ->check(CLI::PositiveNumber);
}

// dash, web: the vehicle on a screen.
void add_view_verbs(CLI::App& app, Verbs& v) {
  auto* dash = v.dash = app.add_subcommand("dash", "live terminal dashboard (q quits)");
  dash->add_option("--refresh", v.refresh_hz, "redraws per second")->check(CLI::Range(1.0, 60.0));
  dash->add_flag("--fleet", v.dash_fleet,
                 "every vehicle on the domain, one line each; Enter focuses one, Esc comes back");

  WebOptions& w = v.web_options;
  auto* web = v.web = app.add_subcommand(
      "web", "browser dashboard: serves one page and streams the vehicle to it (Ctrl-C stops)");
  web->add_option("--port", w.port, "HTTP port (0: any free one, printed)")
      ->check(CLI::Range(0, 65535));
  web->add_option("--bind", w.bind,
                  "address to listen on: an IPv4 address such as 127.0.0.1 (all: 0.0.0.0, with "
                  "--allow-remote)");
  web->add_option("--rate-hz", w.rate_hz, "frames per second sent to each page")
      ->check(CLI::Range(1.0, 200.0));
  web->add_flag(
      "--allow-commands", w.allow_commands,
      "let the page inject and clear faults and switch mode and ftc (default: read-only)");
  web->add_flag("--allow-remote", w.allow_remote,
                "let --bind name a non-loopback address: the page (plain HTTP, no login) is then "
                "served to other machines");
}

void add_control_verb(CLI::App& app, Verbs& v) {
  auto* control = v.control =
      app.add_subcommand("control", "an external controller closing the loop over DDS");
  control->add_option("--law", v.law, "smc (the server's cascade) | skyhook")
      ->check(CLI::IsMember({"smc", "skyhook"}));
  control
      ->add_option("--level", v.level,
                   "valve (servo inputs) | force (the server's inner loops track)")
      ->check(CLI::IsMember({"valve", "force"}));
  control->add_option("--scenario", v.scenario,
                      "scenario whose vehicle and gains the law uses (default: the paper's)");
  control->add_option("--skyhook-damping", v.skyhook, "skyhook damping per corner [N s/m]")
      ->check(CLI::PositiveNumber);
  control
      ->add_option("--lease", v.lease_s,
                   "liveliness lease [s]: the server sees this controller gone this long after "
                   "its process dies (a machine that stalls a process for longer needs more)")
      ->check(CLI::Range(0.01, 10.0));
  control
      ->add_option("--realtime-priority", v.control_priority,
                   "SCHED_FIFO priority (1-99) of this controller's threads, so that a loaded "
                   "machine cannot delay its answers past the server's watchdog; 0: the default "
                   "scheduler (needs root or CAP_SYS_NICE; refused, it runs at the default)")
      ->check(CLI::Range(0, 99));
}

// list, echo: what is on the domain.
void add_domain_verbs(CLI::App& app, Verbs& v) {
  v.list = app.add_subcommand(
      "list", "what is on the domain: each vehicle, its server (host, pid), pace, mode, readers");
  auto* echo = v.echo = app.add_subcommand("echo", "print a topic as JSON lines (Ctrl-C stops)");
  echo->add_option("topic", v.echo_topic, "state | status | events")
      ->required()
      ->check(CLI::IsMember({"state", "status", "events"}));
  echo->add_option("--rate", v.echo_rate_hz,
                   "state: samples per second printed (default: every sample); status: polls "
                   "per second (default: 1)")
      ->check(finite_in(1e-3, 1e6, "a rate [Hz]"));
  echo->add_option("--count", v.echo_count, "stop after this many lines (default: until Ctrl-C)")
      ->check(CLI::PositiveNumber);
}

void add_help_footers(CLI::App& app, const CommonOptions& o) {
  // susp --help: every subcommand with a line that shows it at work.
  static constexpr std::pair<const char*, const char*> kExamples[] = {
      {"status", "susp status --all"},
      {"inject", "susp inject --sensor heave --kind breakdown --at 0.5"},
      {"clear", "susp clear --sensor heave"},
      {"mode", "susp mode passive"},
      {"ftc", "susp ftc on --source detector"},
      {"pace", "susp pace realtime --rtf 0.5"},
      {"pause", "susp pause"},
      {"resume", "susp resume"},
      {"step", "susp step 100"},
      {"run-until", "susp run-until 2.5"},
      {"reset", "susp reset --seed 7"},
      {"record", "susp record --out run.mat --for 60"},
      {"dash", "susp dash --fleet"},
      {"web", "susp web --port 8080 --allow-commands"},
      {"control", "susp control --law skyhook --level force"},
      {"list", "susp list --json"},
      {"echo", "susp echo state --rate 10 --count 5"},
  };
  // Each verb's help also names the options every verb takes (given before or after it).
  const std::string shared = fmt::format(
      "Options of every verb, before or after it: --domain INT (default {}), --vehicle TEXT "
      "(default {}), --timeout SECONDS (default {}), --json, --security DIR, --identity NAME, "
      "--governance FILE (susp --help says more)",
      o.domain, o.vehicle, o.timeout_s);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) sub->footer(shared);
  std::string examples = "Examples, one per subcommand (SUBCOMMAND --help for its options):\n";
  for (const auto& [name, line] : kExamples) examples += fmt::format("  {:<10} {}\n", name, line);
  app.footer(examples);
}

int run_status(const CommonOptions& o, bool all) {
  auto c = make_client(o, "status", false);
  if (all) {
    const auto statuses = c.all_statuses(o.timeout() < std::chrono::milliseconds(1500)
                                             ? o.timeout()
                                             : std::chrono::milliseconds(1500));
    if (statuses.empty()) {
      std::cerr << no_server_message(o, true) << "\n";
      return kNoServer;
    }
    std::cout << status_table(statuses, o.json);
    return kOk;
  }
  const auto s = c.wait_for_status(o.timeout());
  if (!s) return no_server(o);
  std::cout << status_text(*s, o.json) << (o.json ? "\n" : "");
  return kOk;
}

int run_record_verb(const CommonOptions& o, const Verbs& v) {
  RecordChoice choice;
  if (v.for_text) {
    // A positive number of seconds or inf; 0 was once "until the end" by accident.
    const std::string& for_text = *v.for_text;
    char* end = nullptr;
    const double s = for_text == "inf" ? std::numeric_limits<double>::infinity()
                                       : std::strtod(for_text.c_str(), &end);
    if (for_text != "inf" &&
        (end != for_text.c_str() + for_text.size() || !std::isfinite(s) || !(s > 0))) {
      std::cerr << "susp: --for " << for_text
                << ": expected sim seconds above 0 (e.g. --for 60), or --for inf to record "
                   "until the run ends (the default)\n";
      return kUsage;
    }
    choice.for_s = s;
  }
  choice.rate_hz = v.record_rate_hz;
  if (v.max_size) choice.split.max_bytes = parse_byte_size(*v.max_size, "--max-size");
  if (v.split_size) choice.split.part_bytes = parse_byte_size(*v.split_size, "--split-size");
  choice.split.part_duration_s = v.split_duration_s;
  if (v.record_all) return run_record_all(o, v.out, v.record_format, choice);
  return run_record(o, v.out, record_format_for(v.out, v.record_format), choice);
}

// Runs the subcommand the command line named.
int run_verb(const CommonOptions& o, Verbs& v) {
  if (v.status->parsed()) return run_status(o, v.status_all);
  // inject, clear, mode, ftc: checked by the same code as susp web's page (commands.cpp).
  const auto send_checked = [&](const char* role, const Decoded<Command>& command) {
    if (!command) {
      std::cerr << "susp: " << command.error() << "\n";
      return kUsage;
    }
    auto c = make_client(o, role, false);
    return report(o, c, c.send(*command, o.timeout()));
  };
  if (v.inject->parsed()) {
    return send_checked(
        "inject", inject_command({v.sensor, v.actuator, v.kind, v.at, v.value, v.duration, v.sigma,
                                  v.rate, v.amplitude, v.seed}));
  }
  if (v.clear->parsed()) {
    return send_checked("clear", clear_command({v.clear_sensor, v.clear_actuator, v.clear_all}));
  }
  auto verb = [&](const char* role, const Command& command) {
    auto c = make_client(o, role, false);
    return report(o, c, c.send(command, o.timeout()));
  };
  if (v.mode->parsed()) return send_checked("mode", mode_command(v.mode_name));
  if (v.ftc->parsed()) {
    return send_checked("ftc", ftc_command(v.ftc_state, v.delay, v.ftc_source));
  }
  if (v.pace->parsed()) {
    // `susp pace realtime` means real time, factor 1, whatever an earlier --rtf set; the
    // other paces have no factor and leave it alone (the wire's "none": keep it).
    const Pace p = *pace_from_string(v.pace_name);
    if (p == Pace::kRealtime && !v.rtf) v.rtf = 1.0;
    return verb("pace", SetPace{p, v.rtf});
  }
  if (v.pause->parsed()) return verb("pause", Pause{});
  if (v.resume->parsed()) return verb("resume", Resume{});
  if (v.step->parsed()) return verb("step", StepN{v.steps});
  if (v.run_until->parsed()) return verb("run-until", RunUntil{v.until});
  if (v.reset->parsed()) return verb("reset", Reset{v.reset_seed});
  if (v.record->parsed()) return run_record_verb(o, v);
  if (v.dash->parsed()) return run_dash(o, v.refresh_hz, v.dash_fleet);
  if (v.list->parsed()) {
    auto c = make_client(o, "list", false);
    return run_list(o, c);
  }
  if (v.echo->parsed()) return run_echo(o, v.echo_topic, v.echo_rate_hz, v.echo_count);
  if (v.web->parsed()) return run_web(o, v.web_options);
  if (v.control->parsed()) {
    return run_control(o, v.law, v.level, v.scenario, v.skyhook, v.lease_s, v.control_priority);
  }
  return kUsage;
}

}  // namespace
}  // namespace suspftc::cli

namespace {

int run_susp(int argc, char** argv) {
  using namespace suspftc;
  using namespace suspftc::cli;
  CLI::App app{"susp: drive a suspftc simulation server over DDS", "susp"};
  app.fallthrough();  // common options are accepted before or after the subcommand
  add_version_flag(app, campaign::code_version());
  // Every default shows in --help ("[10]" after the option), subcommands' too.
  app.option_defaults()->always_capture_default();
  app.require_subcommand(1);
  CommonOptions o;
  SecuritySettings security;
  CLI::Option* const domain_option = add_common_options(app, o, security);
  // The order of these calls is the order of the subcommands in susp --help.
  Verbs v;
  add_fault_verbs(app, v);
  add_sim_verbs(app, v);
  add_record_verb(app, v);
  add_view_verbs(app, v);
  add_control_verb(app, v);
  add_domain_verbs(app, v);
  add_help_footers(app, o);

  if (const auto code = parse_command_line(app, argc, argv, kUsage)) return *code;
  o.domain_given = domain_option->count() > 0;
  if (o.json && v.dash->parsed()) {
    std::cerr << "susp: --json: dash draws a terminal screen, it prints no data; expected --json "
                 "with status, record, control or a command\n";
    return kUsage;
  }
  if (const auto error = security_usage_error(security)) {
    std::cerr << "susp: " << *error << "\n";
    return kUsage;
  }
  o.security = {security.dir, security.identity, security.governance};

  try {
    return run_verb(o, v);
  } catch (const dds::NotPermitted& e) {
    // The identity's DDS permissions do not allow this subcommand (a viewer injecting).
    std::cerr << "susp: refused: " << e.what() << "\n";
    return kRejected;
  } catch (const std::exception& e) {
    // Bad input, a security file or identity that cannot work among it (dds::SecurityError).
    std::cerr << "susp: " << e.what() << "\n";
    return kUsage;
  }
}

}  // namespace
