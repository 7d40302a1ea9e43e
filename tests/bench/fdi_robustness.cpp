// The fault detector against a model that is not the car (docs/fdi-robust.md): the car runs as a
// Simulation of its scenario, and a separate FaultDetector, built on the car's parameters with
// one group scaled, reads its samples (y with realistic noise added here, seeded; the held input
// rebuilt from the sample before: servo input, mode, healthy actuators; the clip's saturation).
//   ./build/tests/bench/fdi_robustness false-alarms [--seconds S] [--error F] [--stated F]
//        [--noise realistic|none]     ISO A-D x 15, 25 m/s x 5 groups x (+F, -F), S s each
//        (45 s: one hour in all), fault-free: alarm episodes, alarmed samples, worst residual.
//   ./build/tests/bench/fdi_robustness breakdowns [--error F] [--stated F] [--noise ...]
//        heave, pitch, roll and the four LVDTs broken down at 0.6 s (and 1.1 s) on the same
//        grid, 1.5 s runs: the fraction isolated (right) within 20 ms of the onset.
//   ./build/tests/bench/fdi_robustness run [--scenario FILE] [--set key=value]...
//        [--error-group G --error F] [--stated F] [--noise ...] [--fault SENSOR:KIND:VALUE:AT]...
//        one run: its alarms, isolations, saturations and worst residuals, as text.
// Exit 0 when it ran (the figures are the output), 2 on a bad argument.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/estimation/fault_detector.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

struct RunSpec {
  std::string scenario = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/examples/iso-road.yaml";
  std::vector<Override> sets;
  GroupFractions error;     // the car's parameters against the model's: model = scaled(car, error)
  ModelUncertainty stated;  // what the detector is told
  bool noise = true;
  std::uint64_t noise_seed = 1;
  std::vector<FaultSpec> faults;
  bool verbose = false;
  int trace = -1;  // a residual to print each sample of [trace_from_s, trace_to_s]
  double trace_from_s = 0.0, trace_to_s = 0.0;
};

struct RunResult {
  double seconds = 0.0;
  double samples = 0, alarm_samples = 0, episodes = 0, saturated_samples = 0, ambiguous_samples = 0;
  std::optional<double> first_alarm_s;
  std::array<std::optional<double>, kNumSensors> first_isolated_s;
  std::array<bool, kNumSensors> ever_isolated{};
  std::array<double, kNumResiduals> worst{}, worst_t{}, worst_threshold{};
};

RunResult run_one(const RunSpec& spec) {
  Scenario sc = load_scenario(spec.scenario, spec.sets);
  for (const FaultSpec& f : spec.faults) {
    TimelineEvent e;
    e.at_s = f.start_s;
    e.fault = f;
    sc.events.push_back(e);
  }
  std::stable_sort(sc.events.begin(), sc.events.end(),
                   [](const TimelineEvent& a, const TimelineEvent& b) { return a.at_s < b.at_s; });
  Simulation sim(sc);
  const Plant model(scaled(sc.plant, spec.error));
  const SensorNoise noise = spec.noise ? realistic_sensor_noise() : no_sensor_noise();
  FaultDetector det(model, sc.fdi, spec.stated, noise);
  std::mt19937_64 rng(spec.noise_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::uint64_t n = sim.steps_for(sc.duration_s);
  RunResult out;
  PlantInput held;
  std::uint16_t last_alarms = 0;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    State y = s.y;
    for (int i = 0; i < kNumSensors; ++i) {
      // A broken or stuck sensor reads its fault's value, without the live sensor's noise.
      const auto dead = (1u << static_cast<int>(FaultKind::kBreakdown)) |
                        (1u << static_cast<int>(FaultKind::kStuck));
      if (s.faults[i] & dead) continue;
      const auto states = states_of(static_cast<SensorId>(i));
      for (int j = 0; j < states.count; ++j) y[states.index[j]] += noise[i].sigma[j] * normal(rng);
    }
    if (k == 0) det.reset(y);
    const FdiStatus& st = det.update(s.t_s, y, held, sc.sample_period_s, s.saturated_sensors);
    if (spec.trace >= 0 && s.t_s >= spec.trace_from_s && s.t_s <= spec.trace_to_s) {
      const int r = spec.trace;
      const int corner = r >= kFirstForceResidual ? r - kFirstForceResidual : 0;
      fmt::print("  {:.4f} {} {:.3f} thr {:.4g} y {:.5g} x {:.5g} spool {:.4g} u {:.4g} P {:.5g}\n",
                 s.t_s, kResidualNames[r], st.residual[r], det.threshold()[r],
                 r >= kFirstForceResidual ? y[idx::load_pressure(corner)] : 0.0,
                 r >= kFirstForceResidual ? det.estimates().pressure_pa[corner] : 0.0,
                 s.x[idx::spool_position(corner)], held.servo_input_m[corner],
                 s.x[idx::load_pressure(corner)]);
    }
    held.servo_input_m = s.servo_input_m;
    held.actuators_engaged = s.mode != ControllerMode::kPassive;
    ++out.samples;
    out.alarm_samples += st.alarms ? 1 : 0;
    out.saturated_samples += st.saturated ? 1 : 0;
    out.ambiguous_samples += st.ambiguous ? 1 : 0;
    if (st.alarms && !last_alarms) {
      ++out.episodes;
      if (!out.first_alarm_s) out.first_alarm_s = s.t_s;
      if (spec.verbose)
        fmt::print("  {:.4f} s: alarm {} ({})\n", s.t_s, describe_alarms(st.alarms), describe(st));
    }
    if (spec.verbose && st.alarms != last_alarms && last_alarms && st.alarms)
      fmt::print("  {:.4f} s: alarms now {} ({})\n", s.t_s, describe_alarms(st.alarms),
                 describe(st));
    last_alarms = st.alarms;
    for (int i = 0; i < kNumSensors; ++i) {
      if (st.isolated[i] && !out.first_isolated_s[i]) out.first_isolated_s[i] = s.t_s;
      out.ever_isolated[i] = out.ever_isolated[i] || st.isolated[i];
    }
    for (int r = 0; r < kNumResiduals; ++r) {
      if (st.residual[r] > out.worst[r]) {
        out.worst[r] = st.residual[r];
        out.worst_t[r] = s.t_s;
        out.worst_threshold[r] = det.threshold()[r];
      }
    }
    if (k < n && !sim.finish_step().ok) break;
  }
  out.seconds = out.samples * sc.sample_period_s;
  return out;
}

[[noreturn]] void usage(const std::string& what) {
  fmt::print(stderr, "fdi_robustness: {}\n(see the comment at the top of the source)\n", what);
  std::exit(2);
}

double number(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  usage(fmt::format("{} = '{}': expected a number", what, text));
}

FaultSpec parse_fault(const std::string& text) {
  // SENSOR:KIND:VALUE:AT (VALUE may be '-' for breakdown and stuck)
  std::vector<std::string> part;
  std::size_t from = 0;
  for (std::size_t at; (at = text.find(':', from)) != std::string::npos; from = at + 1)
    part.push_back(text.substr(from, at - from));
  part.push_back(text.substr(from));
  if (part.size() != 4) usage("--fault " + text + ": expected SENSOR:KIND:VALUE:AT");
  FaultSpec f;
  const auto sensor = sensor_from_string(part[0]);
  const auto kind = fault_kind_from_string(part[1]);
  if (!sensor) usage("--fault: '" + part[0] + "' is not a sensor");
  if (!kind) usage("--fault: " + not_a_fault_kind(part[1]));
  f.sensor = *sensor;
  f.kind = *kind;
  if (part[2] != "-") f.value = number(part[2], "--fault value");
  f.start_s = number(part[3], "--fault onset");
  return f;
}

std::string road_set(char cls) {
  return std::string(1, cls);
}

struct GridCase {
  char road;
  double speed;
  int group;
  double sign;
  std::uint64_t seed;
};

std::vector<GridCase> grid() {
  std::vector<GridCase> g;
  std::uint64_t seed = 1;
  for (char road : {'A', 'B', 'C', 'D'})
    for (double speed : {15.0, 25.0})
      for (int group = 0; group < kNumParamGroups; ++group)
        for (double sign : {1.0, -1.0}) g.push_back({road, speed, group, sign, seed++});
  return g;
}

RunSpec grid_spec(const GridCase& c, double error, double stated, bool noise, double seconds) {
  RunSpec s;
  s.sets = {{"road.class", road_set(c.road)},
            {"road.speed_m_s", fmt::format("{}", c.speed)},
            {"road.seed", fmt::format("{}", 10 + (c.road - 'A'))},
            {"duration_s", fmt::format("{}", seconds)}};
  s.error.fraction[c.group] = c.sign * error;
  s.stated.fraction.fill(stated);
  s.noise = noise;
  s.noise_seed = c.seed;
  return s;
}

std::string case_name(const GridCase& c, double error) {
  return fmt::format("iso-{} {:>2.0f} m/s {:<10} {:+.0f} %", c.road, c.speed,
                     kParamGroupNames[c.group], 100.0 * c.sign * error);
}

int false_alarms(double seconds, double error, double stated, bool noise) {
  const auto t0 = std::chrono::steady_clock::now();
  double total_s = 0.0;
  double episodes = 0, alarm_samples = 0, samples = 0, saturated = 0;
  std::array<double, kNumResiduals> worst{};
  for (const GridCase& c : grid()) {
    const RunResult r = run_one(grid_spec(c, error, stated, noise, seconds));
    total_s += r.seconds;
    episodes += r.episodes;
    alarm_samples += r.alarm_samples;
    samples += r.samples;
    saturated += r.saturated_samples;
    int wr = 0;
    for (int i = 0; i < kNumResiduals; ++i) {
      worst[i] = std::max(worst[i], r.worst[i]);
      if (r.worst[i] > r.worst[wr]) wr = i;
    }
    fmt::print("{}: {} episodes, {:.3f} % alarmed, first {}, worst {} {:.2f}\n",
               case_name(c, error), r.episodes, 100.0 * r.alarm_samples / r.samples,
               r.first_alarm_s ? fmt::format("{:.4f} s", *r.first_alarm_s) : "-",
               kResidualNames[wr], r.worst[wr]);
    std::fflush(stdout);
  }
  fmt::print(
      "false-alarms: {:.0f} s driven (error {:.0f} %, stated {:.0f} %, noise {}): {} alarm "
      "episodes ({:.2f} per hour), {:.4f} % of samples alarmed, {:.4f} % saturated\n",
      total_s, 100 * error, 100 * stated, noise ? "realistic" : "none", episodes,
      episodes * 3600.0 / total_s, 100.0 * alarm_samples / samples, 100.0 * saturated / samples);
  std::string w;
  for (int i = 0; i < kNumResiduals; ++i)
    w += fmt::format(" {} {:.2f}", kResidualNames[i], worst[i]);
  fmt::print("worst residual / threshold:{}\nwall {:.0f} s\n", w,
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

int breakdowns(double error, double stated, bool noise) {
  const SensorId sensors[] = {SensorId::kHeave,   SensorId::kPitch,   SensorId::kRoll,
                              SensorId::kSpoolFr, SensorId::kSpoolFl, SensorId::kSpoolRr,
                              SensorId::kSpoolRl};
  double runs = 0, within = 0, wrong = 0;
  std::vector<double> delays;
  for (const GridCase& c : grid()) {
    for (SensorId sensor : sensors) {
      for (double onset : {0.6, 1.1}) {
        RunSpec s = grid_spec(c, error, stated, noise, onset + 0.4);
        FaultSpec f;
        f.sensor = sensor;
        f.kind = FaultKind::kBreakdown;
        f.start_s = onset;
        s.faults.push_back(f);
        const RunResult r = run_one(s);
        ++runs;
        const int si = static_cast<int>(sensor);
        bool others = false;
        for (int i = 0; i < kNumSensors; ++i) others = others || (i != si && r.ever_isolated[i]);
        const auto& at = r.first_isolated_s[si];
        const bool before = r.first_alarm_s && *r.first_alarm_s < onset - 1e-9;
        const double delay = at ? *at - onset : 1e9;
        if (at && !others && !before && delay <= 0.020 + 1e-9) {
          ++within;
        } else {
          if (others || before) ++wrong;
          fmt::print("  {} {} at {:.1f} s: {}{}{}\n", case_name(c, error), kSensorNames[si], onset,
                     at ? fmt::format("isolated after {:.1f} ms", 1e3 * delay) : "not isolated",
                     others ? ", others isolated" : "", before ? ", alarm before the onset" : "");
        }
        delays.push_back(delay);
      }
    }
    std::fflush(stdout);
  }
  std::sort(delays.begin(), delays.end());
  const auto pct = [&](double q) {
    return delays[std::min(delays.size() - 1,
                           static_cast<std::size_t>(q * static_cast<double>(delays.size())))];
  };
  fmt::print(
      "breakdowns: {} runs (error {:.0f} %, stated {:.0f} %, noise {}): {:.1f} % isolated right "
      "within 20 ms, {} wrong or early; delay median {:.1f} ms, p95 {:.1f} ms\n",
      runs, 100 * error, 100 * stated, noise ? "realistic" : "none", 100.0 * within / runs, wrong,
      1e3 * pct(0.5), pct(0.95) > 1e8 ? INFINITY : 1e3 * pct(0.95));
  return 0;
}

int single(const RunSpec& spec) {
  const RunResult r = run_one(spec);
  fmt::print("{:.3f} s: {} alarm episodes, {:.4f} % of samples alarmed, first alarm {}\n",
             r.seconds, r.episodes, 100.0 * r.alarm_samples / r.samples,
             r.first_alarm_s ? fmt::format("{:.4f} s", *r.first_alarm_s) : "-");
  fmt::print("saturated {:.4f} % of samples, ambiguous {:.4f} %\n",
             100.0 * r.saturated_samples / r.samples, 100.0 * r.ambiguous_samples / r.samples);
  for (int i = 0; i < kNumSensors; ++i)
    if (r.first_isolated_s[i])
      fmt::print("isolated {} first at {:.4f} s\n", kSensorNames[i], *r.first_isolated_s[i]);
  std::string w;
  for (int i = 0; i < kNumResiduals; ++i)
    w += fmt::format("\n  {} {:.3f} at {:.4f} s (threshold then {:.3g})", kResidualNames[i],
                     r.worst[i], r.worst_t[i], r.worst_threshold[i]);
  fmt::print("worst residual / threshold:{}\n", w);
  return 0;
}

}  // namespace
}  // namespace suspftc

int main(int argc, char** argv) {
  using namespace suspftc;
  if (argc < 2) usage("expected a command: false-alarms, breakdowns or run");
  const std::string cmd = argv[1];
  double seconds = 45.0, error = 0.1, stated = 0.1;
  bool noise = true;
  RunSpec spec;
  spec.verbose = true;
  int group = -1;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(a + ": expected a value");
      return argv[++i];
    };
    if (a == "--seconds") {
      seconds = number(next(), a);
    } else if (a == "--error") {
      error = number(next(), a);
    } else if (a == "--stated") {
      stated = number(next(), a);
    } else if (a == "--noise") {
      const std::string v = next();
      if (v != "realistic" && v != "none") usage("--noise " + v + ": expected realistic or none");
      noise = v == "realistic";
    } else if (a == "--scenario") {
      spec.scenario = next();
    } else if (a == "--set") {
      spec.sets.push_back(parse_override(next()));
    } else if (a == "--error-group") {
      const std::string v = next();
      for (int g = 0; g < kNumParamGroups; ++g)
        if (kParamGroupNames[g] == v) group = g;
      if (group < 0)
        usage("--error-group " + v + ": expected masses, springs, dampers, tyres or hydraulics");
    } else if (a == "--fault") {
      spec.faults.push_back(parse_fault(next()));
    } else if (a == "--trace") {
      const std::string v = next();
      const auto c1 = v.find(':'), c2 = v.rfind(':');
      if (c1 == std::string::npos || c2 == c1)
        usage("--trace " + v + ": expected RESIDUAL:FROM:TO");
      for (int r = 0; r < kNumResiduals; ++r)
        if (kResidualNames[r] == v.substr(0, c1)) spec.trace = r;
      spec.trace_from_s = number(v.substr(c1 + 1, c2 - c1 - 1), a);
      spec.trace_to_s = number(v.substr(c2 + 1), a);
    } else if (a == "--seed") {
      spec.noise_seed = static_cast<std::uint64_t>(number(next(), a));
    } else {
      usage("unknown option " + a);
    }
  }
  try {
    if (cmd == "false-alarms") return false_alarms(seconds, error, stated, noise);
    if (cmd == "breakdowns") return breakdowns(error, stated, noise);
    if (cmd == "run") {
      if (group >= 0) spec.error.fraction[group] = error;
      spec.stated.fraction.fill(stated);
      spec.noise = noise;
      return single(spec);
    }
  } catch (const std::exception& e) {
    usage(e.what());
  }
  usage("unknown command " + cmd);
}
