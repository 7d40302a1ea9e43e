// suspd: the suspftc simulation server. This stage runs a scenario headless (batch mode):
//   suspd --scenario FILE --pace fast --until SECONDS --record OUT.csv [--set key=value]...
// DDS publishing arrives with the service issue; this command line stays valid then.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>
#include <thread>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/sim/simulation.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}

enum class Pace { kFast, kRealtime };

struct Options {
  std::string scenario;
  std::string pace = "fast";
  double rtf = 1.0;
  std::optional<double> until_s;
  std::string record;
  std::vector<std::string> sets;
  bool quiet = false;
};

int run(const Options& opt) {
  using namespace suspftc;
  using Clock = std::chrono::steady_clock;

  std::vector<Override> overrides;
  for (const auto& s : opt.sets) overrides.push_back(parse_override(s));
  const Scenario scenario = load_scenario(opt.scenario, overrides);
  const Pace pace = opt.pace == "realtime" ? Pace::kRealtime : Pace::kFast;

  Simulation sim(scenario);
  const double until_s = opt.until_s.value_or(scenario.duration_s);
  const std::uint64_t last_step = sim.steps_for(until_s);
  std::optional<CsvRecorder> recorder;
  if (!opt.record.empty()) recorder.emplace(opt.record);

  spdlog::info("scenario '{}': {} s at Ts = {} s ({} steps), mode {}, pace {}", scenario.name,
               until_s, scenario.sample_period_s, last_step, to_string(sim.mode()), opt.pace);

  const auto wall_start = Clock::now();
  const auto period = std::chrono::duration<double>(scenario.sample_period_s / opt.rtf);
  std::int64_t overruns = 0;
  int exit_code = 0;
  for (std::uint64_t k = 0; k <= last_step; ++k) {
    if (g_stop.load()) {
      spdlog::warn("signal received at step {} (t = {} s): stopping cleanly", k, sim.time_s());
      break;
    }
    const Sample& s = sim.begin_step();
    for (const SimEvent& e : sim.events()) {
      spdlog::info("t = {:.4f} s (step {}): {}", e.t_s, e.step, describe(e));
    }
    if (recorder && k % static_cast<std::uint64_t>(scenario.record_every) == 0) recorder->write(s);
    if (k == last_step) break;
    const AdvanceResult r = sim.finish_step();
    if (!r.ok) {
      spdlog::error("step {} (t = {} s): integration failed: {}", k, s.t_s, r.message.data());
      exit_code = 5;
      break;
    }
    if (pace == Pace::kRealtime) {
      // Absolute deadlines: a late step does not push every later one back.
      const auto deadline = wall_start + std::chrono::duration_cast<Clock::duration>(
                                             period * static_cast<double>(k + 1));
      if (Clock::now() > deadline) {
        ++overruns;
      } else {
        std::this_thread::sleep_until(deadline);
      }
    }
  }
  if (recorder) recorder->flush();

  const double wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  const RunStats& st = sim.run_stats();
  const IntegratorStats is = sim.integrator_stats();
  const double ps = scenario.plant.hydraulic.supply_pressure_pa;
  const bool saturated = st.pressure_clip_samples > 0 || st.spool_clip_samples > 0 ||
                         st.pressure_over_supply_samples > 0;
  spdlog::info("done: t = {} s in {:.3f} s wall, real-time factor {:.1f}, overruns {}",
               sim.time_s(), wall_s, wall_s > 0 ? sim.time_s() / wall_s : 0.0, overruns);
  spdlog::info("solver: {} steps, {} rhs evals, {} jacobians, {} error-test failures", is.steps,
               is.rhs_evals, is.jacobian_evals, is.error_test_failures);
  spdlog::info(
      "peaks: |P| {:.3g} Pa ({:.0f}% of Ps), |z_v| {:.3g} m, |u| {:.3g} m; saturated: {} "
      "(P_d clipped in {} samples, z_v,d clipped in {}, |P| > Ps in {})",
      st.max_abs_pressure_pa, 100.0 * st.max_abs_pressure_pa / ps, st.max_abs_spool_m,
      st.max_abs_servo_input_m, saturated ? "yes" : "no", st.pressure_clip_samples,
      st.spool_clip_samples, st.pressure_over_supply_samples);
  const Vector3 rms = st.accel_rms();
  spdlog::info(
      "body accelerations: RMS zdd {:.3f} m/s^2, thetadd {:.3f} rad/s^2, phidd {:.3f} rad/s^2; "
      "peaks {:.3f}, {:.3f}, {:.3f}",
      rms[0], rms[1], rms[2], st.accel_peak[0], st.accel_peak[1], st.accel_peak[2]);
  if (recorder) spdlog::info("recorded {} rows to {}", recorder->rows(), opt.record);
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"suspd: sensor fault-tolerant active suspension simulation server"};
  Options opt;
  app.add_option("--scenario", opt.scenario, "scenario file (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--pace", opt.pace, "pacing: fast (as fast as possible) or realtime")
      ->check(CLI::IsMember({"fast", "realtime"}));
  app.add_option("--rtf", opt.rtf, "real-time factor for realtime pacing")
      ->check(CLI::PositiveNumber);
  app.add_option("--until", opt.until_s,
                 "simulate until this sim time [s] (default: the scenario's duration_s)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--record", opt.record, "write every recorded sample to this CSV file");
  app.add_option("--set", opt.sets, "override a scenario field, e.g. --set controller.mode=smc")
      ->take_all();
  app.add_flag("--quiet", opt.quiet, "log warnings and errors only");
  CLI11_PARSE(app, argc, argv);

  // Logs go to stderr: stdout stays free for data, and errors are where scripts look.
  spdlog::set_default_logger(spdlog::stderr_color_mt("suspd"));
  spdlog::set_pattern("[suspd] [%l] %v");
  if (opt.quiet) spdlog::set_level(spdlog::level::warn);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return run(opt);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
