// suspsim: the offline program. Everything that needs no DDS: one run of a scenario into a
// recording, fault campaigns, the merge of a campaign's shards and a campaign's plot. It
// starts no DDS participant, so a 4 s car costs its 30 ms of computing and nothing more
// (docs/suspsim.md).
//   suspsim run [SCENARIO] [--set key=value]... [--until T] [--record FILE [--rate HZ]]
//   suspsim campaign SPEC --out DIR [--jobs N] [--shard I/N] [--resume] [--no-plot]
//                    [--dry-run] [--max-runs N]
//   suspsim merge DIR... --out DIR [--no-plot]
//   suspsim report DIR
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "offline.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/cli/command_line.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/sample_time.hpp"

namespace {

using namespace suspftc;
namespace off = suspftc::offline;

std::atomic<bool>& g_stop = suspftc::cli::stop_flag();  // set by SIGINT, SIGTERM

struct RunArgs {
  std::string scenario;
  std::vector<std::string> sets;
  std::optional<std::string> until;  // seconds, as given; default: the scenario's duration_s
  std::string record;
  std::optional<std::string> format;
  std::optional<double> rate_hz;
  bool quiet = false;
};

// With no scenario file: the paper's active car (K1 = 7) on the paper's sine road, 4 s (the
// daemon's built-in car runs without end; an offline run needs an end).
Scenario built_in_scenario(const std::vector<Override>& overrides) {
  const char* yaml = R"(name: paper-active (built in)
duration_s: 4.0
road: {kind: sine, amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}, frequency_rad_s: 9.0, speed_m_s: 20.0}
controller: {mode: smc, smc: {k1: [7, 7, 7]}}
initial_state: {wheels_on_road: true}
)";
  return parse_scenario(yaml, "built-in scenario", overrides);
}

int run_one(const RunArgs& a) {
  std::vector<Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(parse_override(s));
  const Scenario scenario =
      a.scenario.empty() ? built_in_scenario(overrides) : load_scenario(a.scenario, overrides);
  if (!scenario.fleet_ids.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: a fleet file; suspsim run takes one vehicle's scenario (suspd serves fleets)",
        a.scenario));
  }
  double until_s = scenario.duration_s;
  if (a.until) {
    const std::string& u = *a.until;
    char* end = nullptr;
    until_s = std::strtod(u.c_str(), &end);
    if (end == u.c_str() || *end != '\0' || !limits::sim_time_ok(until_s)) {
      throw std::invalid_argument(fmt::format(
          "--until {}: expected a sim time in seconds in [0, {}] (an offline run needs an end)", u,
          limits::kMaxSimTime_s));
    }
  }
  Simulation sim(scenario);
  const std::uint64_t last = sim.steps_for(until_s);
  std::unique_ptr<Recorder> rec;
  if (!a.record.empty()) {
    const RecordingInfo info = scenario_recording_info(scenario, "suspsim", a.scenario, a.sets);
    const std::uint64_t every = scenario_record_stride(scenario, a.rate_hz, "--rate");
    try {
      rec = make_recorder(a.record, record_format_for(a.record, a.format), info, every, {});
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(fmt::format("--record: {}", e.what()));
    }
  } else if (a.rate_hz || a.format) {
    throw std::invalid_argument("--rate and --format: expected with --record FILE");
  }
  spdlog::info("scenario '{}', Ts = {} s: running until t = {} s{}", scenario.name,
               scenario.sample_period_s, sample_instant(last, scenario.sample_period_s),
               a.record.empty() ? "" : fmt::format(", recording to {}", a.record));
  const auto t0 = std::chrono::steady_clock::now();
  int code = off::kExitOk;
  for (std::uint64_t k = 0;; ++k) {
    const Sample& s = sim.begin_step();
    if (!a.quiet) {
      for (const SimEvent& e : sim.events())
        spdlog::info("t = {} s: {}", sample_instant(e.step, scenario.sample_period_s), describe(e));
    }
    if (rec) rec->write(s);
    if (k == last) break;
    if (g_stop.load()) {
      spdlog::warn("signal received at t = {} s: stopped cleanly",
                   sample_instant(k, scenario.sample_period_s));
      code = off::kExitStopped;
      break;
    }
    const AdvanceResult r = sim.finish_step();
    if (!r.ok) {
      spdlog::error("solver failure at t = {} s (step {}): {}",
                    sample_instant(k, scenario.sample_period_s), k, r.message.data());
      code = off::kExitSolverFailure;
      break;
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (rec) {
    try {
      rec->close();
      spdlog::info("recorded {} rows to {}", rec->rows(), a.record);
    } catch (const std::exception& e) {
      spdlog::error("recording {} stopped early: {}; what it holds stays readable", a.record,
                    e.what());
      if (code == off::kExitOk) code = off::kExitRuntimeFailure;
    }
  }
  const double sim_s = sim.time_s();
  spdlog::info("done: t = {} s in {:.3f} s wall, real-time factor {:.1f}",
               sample_instant(sim.step_index(), scenario.sample_period_s), wall_s,
               wall_s > 0 ? sim_s / wall_s : 0.0);
  off::log_run_summary(sim);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("suspsim");
  logger->set_pattern("[suspsim] [%l] %v");
  spdlog::set_default_logger(logger);

  CLI::App app{"suspsim: suspftc's offline program: runs, campaigns, merges and reports, no DDS",
               "suspsim"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // every default shows in --help
  add_version_flag(app, campaign::code_version());

  RunArgs ra;
  CLI::App* run = app.add_subcommand("run", "run one scenario, optionally into a recording");
  run->add_option("scenario", ra.scenario,
                  "scenario YAML (default: the paper's active car on its sine road, 4 s)")
      ->check(CLI::ExistingFile);
  run->add_option("--set", ra.sets, "override a scenario value: key=value (repeatable)");
  run->add_option("--until", ra.until,
                  "sim time to stop at [s] (default: the scenario's duration_s)");
  run->add_option("--record", ra.record,
                  "record every sample to FILE (.csv, .mat; default: no recording)");
  run->add_option("--format", ra.format, "csv | mat | mat5 (default: by the --record extension)");
  run->add_option("--rate", ra.rate_hz, "recorded samples per second (default: every sample)")
      ->check(finite_in(1e-6, 1e6, "a rate [Hz]"));
  run->add_flag("--quiet", ra.quiet, "do not log the run's events");

  off::CampaignArgs ca;
  CLI::App* camp = app.add_subcommand("campaign", "run a fault campaign (YAML spec) into --out");
  camp->add_option("spec", ca.spec, "campaign spec YAML")->required()->check(CLI::ExistingFile);
  camp->add_option("--out", ca.out,
                   "folder of runs.csv, summary.md, ... (required but with --dry-run)");
  camp->add_option("--jobs", ca.jobs, "worker threads (default: 0, one per core)")
      ->check(CLI::Range(0, 1024));
  camp->add_option("--shard", ca.shard, "run only the rows whose index mod N == I, e.g. 0/4");
  camp->add_flag("--resume", ca.resume, "keep the rows already in --out and run only the others");
  camp->add_flag("--no-plot", ca.no_plot, "do not make criticality.png");
  camp->add_flag("--dry-run", ca.dry_run,
                 "make the plan and print its run count and its first and last run; run nothing");
  camp->add_option("--max-runs", ca.max_runs,
                   "refuse a spec that expands to more runs (default: 0, i.e. 10000000)")
      ->check(CLI::NonNegativeNumber);

  std::vector<std::string> shards;
  std::string merge_out;
  bool merge_no_plot = false;
  CLI::App* merge = app.add_subcommand("merge", "combine a campaign's shard folders into --out");
  merge->add_option("dirs", shards, "the shards' --out folders")->required();
  merge->add_option("--out", merge_out, "the combined folder (required)")->required();
  merge->add_flag("--no-plot", merge_no_plot, "do not make criticality.png");

  std::string report_dir;
  CLI::App* report =
      app.add_subcommand("report", "draw criticality.png of a finished campaign folder");
  report->add_option("dir", report_dir, "a campaign's --out folder")
      ->required()
      ->check(CLI::ExistingDirectory);

  if (const auto code = parse_command_line(app, argc, argv, off::kExitBadInput)) return *code;
  ca.program = "suspsim";
  suspftc::cli::stop_on_signals();
  try {
    if (*run) return run_one(ra);
    if (*camp) {
      if (ca.out.empty() && !ca.dry_run) {
        spdlog::error("campaign: --out DIR is required: the folder of runs.csv, summary.md, ...");
        return off::kExitBadInput;
      }
      return off::run_campaign(ca, &g_stop);
    }
    if (*merge) return off::run_merge(shards, merge_out, merge_no_plot);
    if (*report) {
      if (!std::filesystem::exists(std::filesystem::path(report_dir) / "runs.csv")) {
        spdlog::error("{}: no runs.csv; expected the --out folder of a finished campaign",
                      report_dir);
        return off::kExitBadInput;
      }
      return off::plot_campaign(report_dir) ? off::kExitOk : off::kExitRuntimeFailure;
    }
  } catch (const campaign::CampaignError& e) {
    spdlog::error("{}", e.what());
    return off::kExitBadInput;
  } catch (const ScenarioError& e) {
    spdlog::error("{}", e.what());
    return off::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    spdlog::error("{}", e.what());
    return off::kExitBadInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return off::kExitRuntimeFailure;
  }
  return off::kExitOk;
}
