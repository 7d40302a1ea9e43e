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
#include "suspd.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/cli/command_line.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/log_sink.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/log_text.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspd {
namespace {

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
}  // namespace suspd

using namespace suspd;  // the options, exit codes and runners of the daemon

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
  add_options(app, opt);
  if (const auto code = suspftc::parse_command_line(app, argc, argv, kExitBadInput)) return *code;
  if (const auto code = check_options(app, opt)) return *code;
  set_up_logging(opt.quiet);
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
