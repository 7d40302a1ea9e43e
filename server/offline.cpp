#include "offline.hpp"

#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <thread>

#include "suspftc/campaign/campaign.hpp"

namespace suspftc::offline {

std::string find_data_file(const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  for (const fs::path& p :
       {exe.parent_path() / name, exe.parent_path().parent_path() / "share" / "suspftc" / name}) {
    if (fs::exists(p, ec)) return p.string();
  }
  return {};
}

bool plot_campaign(const std::string& dir) {
  const std::string python = "/usr/bin/python3";
  const std::string script = find_data_file("campaign_plot.py");
  const std::string how = fmt::format(
      "to make it: apt-get install python3-matplotlib, then {} scripts/campaign_plot.py {}", python,
      dir);
  if (!std::filesystem::exists(python) || script.empty()) {
    spdlog::warn(
        "criticality.png not made: {} is missing; {}",
        script.empty() ? "campaign_plot.py (next to the program or in share/suspftc/)" : python,
        how);
    return false;
  }
  std::vector<std::string> args = {python, script, dir};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  int status = 0;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0 ||
      waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    spdlog::warn("criticality.png not made: {} failed; {}", script, how);
    return false;
  }
  spdlog::info("wrote {}/criticality.png", dir);
  return true;
}

int run_campaign(const CampaignArgs& args, const std::atomic<bool>* stop) {
  campaign::Options co;
  co.out_dir = args.out;
  co.jobs = args.jobs;
  co.resume = args.resume;
  co.stop = stop;
  if (!args.shard.empty()) {
    char slash = 0;
    std::istringstream in(args.shard);
    if (!(in >> co.shard_index >> slash >> co.shard_count) || slash != '/' || !in.eof() ||
        co.shard_count < 1 || co.shard_index < 0 || co.shard_index >= co.shard_count) {
      spdlog::error("--shard {}: expected I/N with 0 <= I < N, e.g. --shard 0/4", args.shard);
      return kExitBadInput;
    }
  }
  campaign::PlanLimits limits;
  if (args.max_runs > 0) limits.max_runs = args.max_runs;
  const auto t0 = std::chrono::steady_clock::now();
  const campaign::Plan plan = campaign::load_campaign(args.spec, limits);
  const auto shards = static_cast<std::size_t>(co.shard_count);
  const auto shard = static_cast<std::size_t>(co.shard_index);
  const std::size_t owned = plan.size() > shard ? (plan.size() - shard + shards - 1) / shards : 0;
  // The count first, on its own line: what a study costs before anything runs.
  spdlog::info("campaign '{}': {} runs: {} fault runs and {} baselines{}", plan.name, plan.size(),
               plan.fault_runs(), plan.baseline_runs(),
               co.shard_count > 1 ? fmt::format("; shard {} of them", owned) : "");
  if (args.dry_run) {
    // The first and the last run, made from their indices as a campaign makes each run.
    for (const std::size_t i : {std::size_t{0}, plan.size() - 1}) {
      const campaign::Run r = plan.run(i);
      spdlog::info("run {}: {}{}, ftc {}, mode {}, road {}, speed {}, seed {}", i,
                   campaign::to_string(r.role),
                   r.fault
                       ? fmt::format(" {} {}{} at {} s", to_string(r.fault->sensor),
                                     to_string(r.fault->kind),
                                     r.magnitude.empty() ? "" : " " + r.magnitude, r.fault->start_s)
                       : std::string(),
                   r.ftc, r.mode, r.road, r.speed, r.seed);
    }
    spdlog::info("dry run: the plan was made in {:.3f} s; nothing ran, nothing was written",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return kExitOk;
  }
  spdlog::info("campaign '{}': {} jobs, into {}", plan.name,
               co.jobs > 0 ? co.jobs : static_cast<int>(std::thread::hardware_concurrency()),
               args.out);
  co.on_progress = [](const campaign::Progress& p) {
    const double rate = p.wall_s > 0 ? p.sim_s / p.wall_s : 0.0;
    const double eta =
        p.done > 0 ? p.wall_s * static_cast<double>(p.total - p.done) / static_cast<double>(p.done)
                   : 0.0;
    spdlog::info("campaign: {}/{} runs ({} failed), {:.0f} simulated s per wall s, ETA {:.1f} s",
                 p.done, p.total, p.failed, rate, eta);
  };
  const campaign::Report rep = campaign::run_campaign(plan, co);
  spdlog::info(
      "campaign: {} rows in {}/runs.csv ({} resumed, {} runs computed, {} failed) in {:.2f} s "
      "wall: {:.0f} simulated s per wall s",
      rep.rows, args.out, rep.resumed, rep.computed, rep.failed, rep.wall_s,
      rep.wall_s > 0 ? rep.sim_s / rep.wall_s : 0.0);
  if (!rep.complete) {
    spdlog::warn(
        "campaign stopped before its end: the finished rows are kept; finish it with "
        "the same command and --resume");
    return kExitStopped;
  }
  if (rep.summary) {
    spdlog::info("wrote {}/summary.md and {}/criticality.csv", args.out, args.out);
    if (!args.no_plot) plot_campaign(args.out);
  } else {
    spdlog::info("shard {} done: combine the shards with {} merge DIR... --out DIR", args.shard,
                 args.program);
  }
  return kExitOk;
}

int run_merge(const std::vector<std::string>& shard_dirs, const std::string& out, bool no_plot) {
  const campaign::Report rep = campaign::merge_campaigns(shard_dirs, out);
  spdlog::info(
      "merged {} shards: {} rows ({} failed) into {}/runs.csv, summary.md, "
      "criticality.csv",
      shard_dirs.size(), rep.rows, rep.failed, out);
  if (!no_plot) plot_campaign(out);
  return kExitOk;
}

void log_run_summary(const Simulation& sim) {
  const Scenario& scenario = sim.scenario();
  const RunStats& st = sim.run_stats();
  const IntegratorStats is = sim.integrator_stats();
  const double ps = scenario.plant.hydraulic.supply_pressure_pa;
  const bool saturated = st.pressure_clip_samples > 0 || st.spool_clip_samples > 0 ||
                         st.pressure_over_supply_samples > 0;
  spdlog::info("solver: {} steps, {} rhs evals, {} jacobians, {} error-test failures", is.steps,
               is.rhs_evals, is.jacobian_evals, is.error_test_failures);
  spdlog::info(
      "peaks: |P| {:.3g} Pa ({:.0f}% of Ps), |z_v| {:.3g} m, |u| {:.3g} m; saturated: {} "
      "(P_d clipped in {} samples, z_v,d clipped in {}, |P| > Ps in {})",
      st.max_abs_pressure_pa, 100.0 * st.max_abs_pressure_pa / ps, st.max_abs_spool_m,
      st.max_abs_servo_input_m, saturated ? "yes" : "no", st.pressure_clip_samples,
      st.spool_clip_samples, st.pressure_over_supply_samples);
  spdlog::info(
      "limits: a reading at its sensor's range in {} samples, servo input clipped to +-{} m in "
      "{}, external commands clipped in {}, non-finite controller outputs refused in {}",
      st.saturated_reading_samples, scenario.plant.hydraulic.servo_input_limit_m,
      st.servo_input_clip_samples, st.external_clip_samples, st.held_input_samples);
  std::string residuals;
  for (int r = 0; r < kNumResiduals; ++r) {
    residuals +=
        fmt::format("{}{} {:.3g}", r ? ", " : "", kResidualNames[r], st.max_armed_residual[r]);
  }
  spdlog::info("fault detector: largest residual / threshold once armed: {}; alarms in {} samples",
               residuals, st.fdi_alarm_samples);
  const Vector3 rms = st.accel_rms();
  spdlog::info(
      "body accelerations: RMS zdd {:.3f} m/s^2, thetadd {:.3f} rad/s^2, phidd {:.3f} rad/s^2; "
      "peaks {:.3f}, {:.3f}, {:.3f}",
      rms[0], rms[1], rms[2], st.accel_peak[0], st.accel_peak[1], st.accel_peak[2]);
  // Road holding beside comfort (docs/tyre.md): per corner the tyre load's RMS deviation from
  // its static load, as a fraction of it (1 or more: the wheel's grip comes and goes), the peak
  // suspension travel against the stroke, and the time off the road.
  const Plant& plant = sim.plant();
  const double n = st.samples > 0 ? static_cast<double>(st.samples) : 1.0;
  const VehicleParams& v = plant.params().vehicle;
  std::string holding;
  for (int c = 0; c < kNumCorners; ++c) {
    const double load_rms = st.tyre_load_rms_n(c);
    const auto off = plant.unilateral_tyres() ? st.airborne_samples[c] : st.tyre_pulling_samples[c];
    holding += fmt::format(
        "{}{} load RMS {:.3g} N = {:.2f} x static, travel peak {:.3g} m = "
        "{:.2f} x stroke, {} {:.3g} %",
        c ? "; " : "", kCornerNames[c], load_rms, load_rms / plant.static_wheel_load_n()[c],
        st.travel_peak_m[c], st.travel_peak_m[c] / v.suspension_stroke_m,
        plant.unilateral_tyres() ? "airborne" : "tyre pulling",
        100.0 * static_cast<double>(off) / n);
  }
  spdlog::info("road holding (tyres {}): {}", to_string(v.tyre_contact), holding);
  // The wheel hop's damping after the last bump (sim/simulation.hpp, HopDecay: the logarithmic
  // decrement of the wheel's acceleration over 3 cycles once the road under it stood still).
  std::string hop;
  for (int c = 0; c < kNumCorners; ++c) {
    if (std::isnan(st.hop[c].damping_ratio)) continue;
    hop += fmt::format("{}{} {:.3f} (road still from t = {:.4f} s)", hop.empty() ? "" : ", ",
                       kCornerNames[c], st.hop[c].damping_ratio, st.hop[c].flat_since_s);
  }
  if (!hop.empty())
    spdlog::info(
        "wheel hop damping ratio, from the decay of the wheel's acceleration over 3 cycles "
        "after the road stood still: {}",
        hop);
  if (!plant.unilateral_tyres()) {
    bool pulled = false;
    for (int c = 0; c < kNumCorners; ++c) pulled = pulled || st.tyre_pulling_samples[c] > 0;
    if (pulled)
      spdlog::warn(
          "the linear tyre pulled the wheels down onto the road (tyre pulling above): a real "
          "wheel would have left it, so these results are optimistic; see "
          "vehicle.tyre_contact: unilateral (docs/tyre.md)");
  }
}

}  // namespace suspftc::offline
