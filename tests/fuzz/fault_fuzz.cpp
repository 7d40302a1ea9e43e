// The in-process fault campaign: seeded random sequences of accepted sensor faults on the
// paper's active car (scenarios/paper/active.yaml), each run on its own Simulation:
//   ./build/tests/fuzz/fault_fuzz [--sequences 10000] [--seed 1] [--duration 0.5]
//                                 [--only I] [--pressure-bound 1.7] [--spool-bound 1.201]
//                                 [--set key=value]... [--record FILE (with --only)]
// (fault_campaign.hpp says what a sequence is). Reports the halts (solver failures), the
// samples with a non-finite value in any field, the largest |P|/Ps and |z_v|/travel of the
// true state, and what the sensor ranges and the valve range did. Exits 1 on a halt, a
// non-finite value, or a pressure or spool beyond its bound; each failing sequence is listed
// with its faults and the command that replays it.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "fault_campaign.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/io/csv_recorder.hpp"

using namespace suspftc;

namespace {

struct Result {
  campaign::Findings findings;
  bool halted = false;
  std::string halt;
  RunStats stats;
};

Result run(const Scenario& base, const campaign::Sequence& seq, double run_s, CsvRecorder* record) {
  Scenario s = base;
  s.ftc.enabled = seq.ftc;
  Simulation sim(s);
  for (const FaultSpec& f : seq.faults) sim.add_fault(f);
  const double ps = s.plant.hydraulic.supply_pressure_pa;
  const double travel = s.plant.hydraulic.spool_travel_limit_m;
  Result r;
  const std::uint64_t n = sim.steps_for(run_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& sample = sim.begin_step();
    campaign::check(sample, ps, travel, r.findings);
    if (record) record->write(sample);
    if (k == n) break;
    const AdvanceResult a = sim.finish_step();
    if (!a.ok) {
      r.halted = true;
      r.halt = fmt::format("step {}: {}", sim.step_index(), a.message.data());
      break;
    }
  }
  r.stats = sim.run_stats();
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fault_fuzz: seeded sequences of sensor faults on the paper's active car"};
  std::uint64_t sequences = 10000, seed = 1;
  std::optional<std::uint64_t> only;
  // The bounds the hardware sets (docs/robustness.md): the relief valves open at 1.5 Ps and
  // let up to 0.16 Ps more build up at full flow; the end stops hold the spool at 1.2x the
  // travel (the layer-3 overshoot's margin), 10 um allowed for the integration error.
  double run_s = 0.5, pressure_bound = 1.7, spool_bound = 1.201;
  app.add_option("--sequences", sequences, "number of sequences")->check(CLI::Range(1, 10000000));
  app.add_option("--seed", seed, "campaign seed");
  app.add_option("--only", only, "run sequence I alone and list its faults");
  app.add_option("--duration", run_s, "simulated seconds per sequence")
      ->check(CLI::Range(1e-3, 100.0));
  app.add_option("--pressure-bound", pressure_bound, "largest |P|/Ps allowed")
      ->check(CLI::PositiveNumber);
  app.add_option("--spool-bound", spool_bound, "largest |z_v|/travel allowed")
      ->check(CLI::PositiveNumber);
  std::string record_path;
  app.add_option("--record", record_path, "with --only: write every sample to this CSV");
  std::vector<std::string> sets;
  app.add_option("--set", sets, "override a scenario key, as suspd --set (e.g. solver.kind=rk4)");
  CLI11_PARSE(app, argc, argv);

  std::vector<Override> overrides;
  Scenario base;
  try {
    for (const auto& s : sets) overrides.push_back(parse_override(s));
    base =
        load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml", overrides);
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "fault_fuzz: %s\n", e.what());
    return 2;
  }
  std::optional<CsvRecorder> record;
  if (!record_path.empty()) {
    if (!only) {
      std::fprintf(stderr, "fault_fuzz: --record %s: expected together with --only I\n",
                   record_path.c_str());
      return 2;
    }
    record.emplace(record_path);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  campaign::Findings all;
  std::uint64_t halts = 0, failed = 0, faults = 0, ftc_runs = 0;
  std::int64_t servo_clips = 0;
  double worst_p = -1, worst_zv = -1;
  std::uint64_t worst_p_at = 0, worst_zv_at = 0;
  const std::uint64_t first = only.value_or(0), last = only ? *only + 1 : sequences;
  for (std::uint64_t i = first; i < last; ++i) {
    auto rng = campaign::generator(seed, i);
    const campaign::Sequence seq = campaign::draw_sequence(rng, run_s);
    faults += seq.faults.size();
    ftc_runs += seq.ftc ? 1 : 0;
    const Result r = run(base, seq, run_s, record ? &*record : nullptr);
    all.merge(r.findings);
    halts += r.halted ? 1 : 0;
    servo_clips += r.stats.servo_input_clip_samples;
    if (r.findings.max_pressure_over_supply > worst_p) {
      worst_p = r.findings.max_pressure_over_supply;
      worst_p_at = i;
    }
    if (r.findings.max_spool_over_travel > worst_zv) {
      worst_zv = r.findings.max_spool_over_travel;
      worst_zv_at = i;
    }
    const bool bad = r.halted || r.findings.non_finite_samples > 0 ||
                     r.findings.max_pressure_over_supply > pressure_bound ||
                     r.findings.max_spool_over_travel > spool_bound;
    if (bad || only) {
      failed += bad ? 1 : 0;
      std::printf("sequence %llu%s: %s%s|P|/Ps %.4g, |z_v|/travel %.4g, |u| %.4g m\n",
                  static_cast<unsigned long long>(i), seq.ftc ? " (ftc on)" : "",
                  r.halted ? ("HALTED at " + r.halt + "; ").c_str() : "",
                  r.findings.non_finite_samples
                      ? ("non-finite at " + r.findings.first_non_finite + "; ").c_str()
                      : "",
                  r.findings.max_pressure_over_supply, r.findings.max_spool_over_travel,
                  r.findings.max_abs_servo_input_m);
      for (const FaultSpec& f : seq.faults) std::printf("  %s\n", campaign::describe(f).c_str());
      if (bad && failed <= 20)
        std::printf("  replay: fault_fuzz --seed %llu --duration %g --only %llu\n",
                    static_cast<unsigned long long>(seed), run_s,
                    static_cast<unsigned long long>(i));
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const std::uint64_t runs = last - first;
  std::printf(
      "fault_fuzz: %llu sequences (seed %llu, %g s each, %llu faults, fault tolerance on in %llu), "
      "%.1f s wall\n",
      static_cast<unsigned long long>(runs), static_cast<unsigned long long>(seed), run_s,
      static_cast<unsigned long long>(faults), static_cast<unsigned long long>(ftc_runs), wall);
  std::printf("  halts (solver failures)         %llu\n", static_cast<unsigned long long>(halts));
  std::printf("  samples with a non-finite value %llu of %llu%s%s\n",
              static_cast<unsigned long long>(all.non_finite_samples),
              static_cast<unsigned long long>(all.samples),
              all.first_non_finite.empty() ? "" : ", first at ", all.first_non_finite.c_str());
  std::printf("  max |P|/Ps                      %.6f (sequence %llu; bound %g)\n", worst_p,
              static_cast<unsigned long long>(worst_p_at), pressure_bound);
  std::printf("  max |z_v|/travel                %.6f (sequence %llu; bound %g)\n", worst_zv,
              static_cast<unsigned long long>(worst_zv_at), spool_bound);
  std::printf("  max |u|                         %.4g m\n", all.max_abs_servo_input_m);
  std::printf("  samples with a reading at its range limit %llu\n",
              static_cast<unsigned long long>(all.saturated_samples));
  std::printf("  samples with a servo input clipped to the valve range %lld\n",
              static_cast<long long>(servo_clips));
  std::printf("fault_fuzz: %s\n", failed ? "FAILED" : "every sequence passed");
  return failed ? 1 : 0;
}
