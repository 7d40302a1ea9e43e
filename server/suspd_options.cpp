#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "suspd.hpp"
#include "suspftc/util/limits.hpp"

namespace suspd {

void add_options(CLI::App& app, Options& opt) {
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
  (void)merge;
}

std::optional<int> check_options(const CLI::App& app, Options& opt) {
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
  if (const auto error = suspftc::security_usage_error(opt.security)) {
    std::fprintf(stderr, "suspd: %s\n", error->c_str());
    return kExitBadInput;
  }

  return std::nullopt;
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

}  // namespace suspd
