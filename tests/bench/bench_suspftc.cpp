// Benchmarks (figures in docs/performance.md):
//   ./build/tests/bench/bench_suspftc
// - one right-hand-side evaluation of the 22-state plant,
// - one controller step (three layers, four corners),
// - the 4 s paper scenarios headless: wall time, real-time factor, and for the active run
//   the RMS heave acceleration's relative difference to a tight-tolerance run
//   (scenario 0 passive, 1 active, 2 heave-fault-ftc; the default bs32 and CVODE),
// - a sample's cost outside the integrator and inside it, and one CSV row,
// - one observer step, one fault-detector update and one fault-model application.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/io/mat_recorder.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario paper(const char* name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

State typical_state() {
  State x = State::Zero();
  for (int i = 0; i < 4; ++i) {
    x[idx::unsprung_height(i)] = 0.01 * (i + 1);
    x[idx::unsprung_velocity(i)] = 0.1 * (i - 1.5);
    x[idx::load_pressure(i)] = 2e6 * (i - 1.5);
    x[idx::spool_position(i)] = 1e-4 * (i - 1.5);
  }
  x[idx::kHeave] = 0.02;
  x[idx::kHeaveVelocity] = -0.1;
  x[idx::kPitch] = 0.01;
  x[idx::kPitchRate] = 0.05;
  x[idx::kRoll] = -0.01;
  x[idx::kRollRate] = 0.03;
  return x;
}

void BM_PlantRhs(benchmark::State& state) {
  const Plant plant(PlantParams{});
  State x = typical_state();
  State xd;
  PlantInput in;
  in.servo_input_m = Vector4(1e-4, -1e-4, 2e-4, 0.0);
  const Vector4 road(0.05, 0.02, -0.03, 0.01);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    plant.derivatives(x, in, road, xd);
    benchmark::DoNotOptimize(xd);
  }
}
BENCHMARK(BM_PlantRhs);

void BM_SmcStep(benchmark::State& state) {
  const Plant plant(PlantParams{});
  SmcCascade smc(plant, SmcGains{});
  State y = typical_state();
  smc.activate(y, true);
  for (auto _ : state) {
    benchmark::DoNotOptimize(y);
    ControlOutput out = smc.step(y, 1e-4);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SmcStep);

void BM_ObserverStep(benchmark::State& state) {
  const Plant plant(PlantParams{});
  HeaveObserver obs(plant, ObserverConfig{});
  State y = typical_state();
  obs.reset(y);
  for (auto _ : state) {
    benchmark::DoNotOptimize(y);
    obs.step(y, true, 1e-4);
    benchmark::DoNotOptimize(obs);
  }
}
BENCHMARK(BM_ObserverStep);

// One fault-detector update (the body, spool and pressure models, every residual and its
// evaluation) on the readings and inputs of the paper's active car over 0.5-1.5 s, replayed
// in a loop: the compute target is the detector and the heave observer together
// at <= 25 % of a sample's cost (BM_ActiveSampleParts: begin_step + finish_step). Replayed
// readings, not a made-up state: the pressure model's cost depends on where the valve is.
void BM_FaultDetectorUpdate(benchmark::State& state) {
  struct Reading {
    double t_s;
    State y;
    PlantInput held;  // over the sample before
  };
  std::vector<Reading> trace;
  Simulation sim(paper("active.yaml"));
  PlantInput held;
  for (std::uint64_t k = 0; k <= 15000; ++k) {
    const Sample& s = sim.begin_step();
    if (k >= 5000) trace.push_back({s.t_s, s.y, held});
    held.servo_input_m = s.servo_input_m;
    held.actuators_engaged = s.mode != ControllerMode::kPassive;
    if (k < 15000) sim.finish_step();
  }
  FaultDetector fdi(sim.plant(), FdiConfig{});
  std::size_t i = 0;
  fdi.reset(trace[0].y);
  for (auto _ : state) {
    const Reading& r = trace[i];
    benchmark::DoNotOptimize(fdi.update(r.t_s, r.y, r.held, 1e-4));
    if (++i == trace.size()) {
      i = 0;
      fdi.reset(trace[0].y);
    }
  }
}
BENCHMARK(BM_FaultDetectorUpdate);

void BM_FaultModelApply(benchmark::State& state) {
  FaultModel faults(1);
  FaultSpec noise;
  noise.sensor = SensorId::kHeave;
  noise.kind = FaultKind::kNoise;
  noise.sigma = 0.01;
  faults.add(noise);
  FaultSpec off;
  off.sensor = SensorId::kForceFr;
  off.kind = FaultKind::kOffset;
  off.value = 1e5;
  faults.add(off);
  State y = typical_state();
  double t = 0;
  for (auto _ : state) {
    State m = y;
    faults.apply(t, 1e-4, m);
    t += 1e-4;
    benchmark::DoNotOptimize(m);
  }
}
BENCHMARK(BM_FaultModelApply);

double run_rms_zdd(const Scenario& s) {
  Simulation sim(s);
  const std::uint64_t n = sim.steps_for(s.duration_s);
  double acc = 0;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const double z = sim.begin_step().accel.heave_m_s2;
    acc += z * z;
    if (k < n && !sim.finish_step().ok) return NAN;
  }
  return std::sqrt(acc / static_cast<double>(n + 1));
}

const char* kScenarios[] = {"passive.yaml", "active.yaml", "heave-fault-ftc.yaml"};

// arg 0: scenario (0 passive, 1 active, 2 heave-fault-ftc); arg 1: integrator (0 the default
// bs32, 1 CVODE at its default rtol 1e-6, the former default)
void BM_PaperScenario4s(benchmark::State& state) {
  Scenario s = paper(kScenarios[state.range(0)]);
  if (state.range(1) == 1) s.solver.kind = IntegratorKind::kCvode;
  double rms = 0;
  for (auto _ : state) rms = run_rms_zdd(s);
  state.counters["sim_s"] = s.duration_s;
  state.counters["sample_rate_hz"] = 1.0 / s.sample_period_s;
  state.counters["rtf"] =
      benchmark::Counter(s.duration_s, benchmark::Counter::kIsIterationInvariantRate);
  // Accuracy against a tight run (CVODE rtol 1e-9).
  static std::map<int, double> tight;
  if (!tight.count(static_cast<int>(state.range(0)))) {
    Scenario t = paper(kScenarios[state.range(0)]);
    t.solver.kind = IntegratorKind::kCvode;
    t.solver.relative_tolerance = 1e-9;
    tight[static_cast<int>(state.range(0))] = run_rms_zdd(t);
  }
  const double ref = tight[static_cast<int>(state.range(0))];
  state.counters["rms_zdd"] = rms;
  state.counters["rms_zdd_rel_diff_vs_tight"] = std::abs(rms - ref) / ref;
}
BENCHMARK(BM_PaperScenario4s)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->ArgNames({"scenario", "cvode"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

// The per-sample cost outside the integrator: begin_step (sensors, faults, supervisor,
// observer, controller, the sample and its statistics) on the active car, and one integration
// step alone (finish_step, the default bs32), measured apart over the same 4 s run.
void BM_ActiveSampleParts(benchmark::State& state) {
  const Scenario s = paper("heave-fault-ftc.yaml");
  using Clock = std::chrono::steady_clock;
  Clock::duration begin{}, finish{};
  std::uint64_t samples = 0;
  for (auto _ : state) {
    Simulation sim(s);
    const std::uint64_t n = sim.steps_for(s.duration_s);
    for (std::uint64_t k = 0; k < n; ++k) {
      const auto t0 = Clock::now();
      benchmark::DoNotOptimize(sim.begin_step());
      const auto t1 = Clock::now();
      if (!sim.finish_step().ok) break;
      finish += Clock::now() - t1;
      begin += t1 - t0;
      ++samples;
    }
  }
  const double n = static_cast<double>(samples);
  state.counters["begin_step_ns"] = std::chrono::duration<double, std::nano>(begin).count() / n;
  state.counters["finish_step_ns"] = std::chrono::duration<double, std::nano>(finish).count() / n;
}
BENCHMARK(BM_ActiveSampleParts)->Unit(benchmark::kMillisecond)->Iterations(3);

// One CSV row (suspd --record, at every sample by default).
void BM_CsvRecorderWrite(benchmark::State& state) {
  Simulation sim(paper("active.yaml"));
  const Sample smp = sim.begin_step();
  CsvRecorder rec("/dev/null");
  for (auto _ : state) rec.write(smp);
}
BENCHMARK(BM_CsvRecorderWrite);

// One MAT chunk: 1 000 rows buffered, then appended to every variable and flushed (what the
// write that ends a chunk costs the paced loop of suspd --record run.mat).
void BM_MatRecorderChunk(benchmark::State& state) {
  Simulation sim(paper("active.yaml"));
  const Sample smp = sim.begin_step();
  const std::string path = "/tmp/suspftc_bench_chunk.mat";
  MatRecorder rec(path, {}, MatRecorder::kDefaultChunkRows);
  for (auto _ : state) {
    for (std::size_t i = 0; i < MatRecorder::kDefaultChunkRows; ++i) rec.write(smp);
  }
  rec.close();
  std::remove(path.c_str());
}
BENCHMARK(BM_MatRecorderChunk)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace suspftc

BENCHMARK_MAIN();
