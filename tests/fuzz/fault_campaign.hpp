#pragma once
// The fault campaign shared by fault_fuzz (in-process, on Simulation) and fault_fuzz_live
// (through the daemon and the real `susp inject`): seeded random sequences of sensor faults
// that the service accepts, and the checks that no such sequence may fail.
//
// A sequence is 1-8 faults on random sensors, of all seven kinds, with random onsets within
// the run, magnitudes log-uniform over [1e-12, 1e308] of either sign, plus exact 0, exact
// +-1e308 and denormals, and random durations (or none). Sequence i of seed s is drawn from
// its own generator, so any one of them can be replayed alone (--only i).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "suspftc/faults/fault_model.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc::campaign {

struct Sequence {
  std::vector<FaultSpec> faults;  // start_s is the onset in sim time
  bool ftc = false;               // fault tolerance on for the run
};

inline std::mt19937_64 generator(std::uint64_t seed, std::uint64_t index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32)};
  return std::mt19937_64(seq);
}

// A signed magnitude: 0, a denormal, exactly +-1e308, or log-uniform in [1e-12, 1e308].
inline double draw_value(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double sign = (rng() & 1u) ? -1.0 : 1.0;
  const double pick = u01(rng);
  if (pick < 0.08) return 0.0;
  if (pick < 0.16) {
    const double k = std::floor(1.0 + u01(rng) * 4e15);  // k * 4.9e-324 < 2.2e-308
    return sign * k * std::numeric_limits<double>::denorm_min();
  }
  if (pick < 0.24) return sign * 1e308;
  return sign * std::pow(10.0, -12.0 + 320.0 * u01(rng));
}

// A magnitude > 0 (sigma, amplitude, rate): as draw_value, without the sign and the zero.
inline double draw_positive(std::mt19937_64& rng) {
  const double v = std::abs(draw_value(rng));
  return v > 0.0 ? v : std::numeric_limits<double>::denorm_min();
}

inline Sequence draw_sequence(std::mt19937_64& rng, double run_s) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Sequence seq;
  seq.ftc = (rng() & 1u) != 0;
  const int n = 1 + static_cast<int>(rng() % 8);
  for (int i = 0; i < n; ++i) {
    FaultSpec f;
    f.sensor = static_cast<SensorId>(rng() % kNumSensors);
    f.kind = static_cast<FaultKind>(rng() % kNumFaultKinds);
    f.start_s = u01(rng) < 0.1 ? 0.0 : u01(rng) * run_s;
    const double d = u01(rng);
    if (d < 0.05) {
      f.duration_s = std::numeric_limits<double>::denorm_min() * std::floor(1.0 + 1e6 * u01(rng));
    } else if (d < 0.5) {
      f.duration_s = std::pow(10.0, -4.0 + 4.0 * u01(rng));  // 0.1 ms .. 1 s
    }
    switch (f.kind) {
      case FaultKind::kOffset:
      case FaultKind::kGain:
      case FaultKind::kDrift:
        f.value = draw_value(rng);
        break;
      case FaultKind::kStuck:
        if (rng() & 1u) f.value = draw_value(rng);
        break;
      case FaultKind::kNoise:
        f.sigma = draw_positive(rng);
        break;
      case FaultKind::kOutliers:
        f.amplitude = draw_positive(rng);
        f.rate_hz = draw_positive(rng);
        break;
      case FaultKind::kBreakdown:
        break;
    }
    if ((f.kind == FaultKind::kNoise || f.kind == FaultKind::kOutliers) && (rng() & 1u))
      f.seed = rng() >> 1;
    seq.faults.push_back(f);
  }
  return seq;
}

inline std::string describe(const FaultSpec& f) {
  std::string s = fmt::format("{} {} at {} s", to_string(f.sensor), to_string(f.kind), f.start_s);
  if (f.value) s += fmt::format(" value {}", *f.value);
  if (f.kind == FaultKind::kNoise) s += fmt::format(" sigma {}", f.sigma);
  if (f.kind == FaultKind::kOutliers)
    s += fmt::format(" amplitude {} rate {} Hz", f.amplitude, f.rate_hz);
  if (f.duration_s) s += fmt::format(" for {} s", *f.duration_s);
  if (f.seed) s += fmt::format(" seed {}", *f.seed);
  return s;
}

// What the checks read from one sample (in-process, or a row of a recorded CSV).
struct Findings {
  std::uint64_t samples = 0;
  std::uint64_t non_finite_samples = 0;   // samples with any non-finite field
  std::string first_non_finite;           // "step N: field"
  double max_pressure_over_supply = 0.0;  // max |P| / Ps over the corners (true state)
  double max_spool_over_travel = 0.0;     // max |z_v| / spool travel limit (true state)
  double max_abs_servo_input_m = 0.0;
  std::uint64_t saturated_samples = 0;  // samples with some reading at its range limit

  void merge(const Findings& o) {
    if (first_non_finite.empty()) first_non_finite = o.first_non_finite;
    samples += o.samples;
    non_finite_samples += o.non_finite_samples;
    max_pressure_over_supply = std::max(max_pressure_over_supply, o.max_pressure_over_supply);
    max_spool_over_travel = std::max(max_spool_over_travel, o.max_spool_over_travel);
    max_abs_servo_input_m = std::max(max_abs_servo_input_m, o.max_abs_servo_input_m);
    saturated_samples += o.saturated_samples;
  }
};

// Every numeric field of a sample must be finite; the true pressures and spools are measured.
inline void check(const Sample& s, double supply_pa, double travel_m, Findings& f) {
  ++f.samples;
  const char* bad = nullptr;
  if (!s.x.allFinite()) bad = "x";
  if (!bad && !s.y.allFinite()) bad = "y";
  if (!bad && !(std::isfinite(s.accel.heave_m_s2) && std::isfinite(s.accel.pitch_rad_s2) &&
                std::isfinite(s.accel.roll_rad_s2)))
    bad = "body acceleration";
  if (!bad && !s.actuator_force_n.allFinite()) bad = "actuator force";
  if (!bad && !s.desired_force_n.allFinite()) bad = "desired force";
  if (!bad && !s.servo_input_m.allFinite()) bad = "servo input";
  if (!bad && !s.road_height_m.allFinite()) bad = "road height";
  if (!bad && !(std::isfinite(s.estimate.z_m) && std::isfinite(s.estimate.zd_m_s)))
    bad = "observer estimate";
  if (bad) {
    ++f.non_finite_samples;
    if (f.first_non_finite.empty()) f.first_non_finite = fmt::format("step {}: {}", s.step, bad);
  }
  for (int i = 0; i < kNumCorners; ++i) {
    f.max_pressure_over_supply =
        std::max(f.max_pressure_over_supply, std::abs(s.x[idx::load_pressure(i)]) / supply_pa);
    f.max_spool_over_travel =
        std::max(f.max_spool_over_travel, std::abs(s.x[idx::spool_position(i)]) / travel_m);
    f.max_abs_servo_input_m = std::max(f.max_abs_servo_input_m, std::abs(s.servo_input_m[i]));
  }
  f.saturated_samples += s.saturated_sensors ? 1 : 0;
}

}  // namespace suspftc::campaign
