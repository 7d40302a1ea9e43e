// The sampled loop's guards: no accepted command may halt the vehicle. A corrupt reading is
// clipped to its sensor's range, an external command beyond the actuator is clipped to it
// (counted, one event), a non-finite one is refused with the last input held (one event).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

std::string paper_path(const char* file) {
  return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + file;
}

Scenario paper_active(const std::vector<Override>& overrides = {}) {
  return load_scenario(paper_path("active.yaml"), overrides);
}

std::vector<SimEvent> events_of(const Simulation& sim, SimEvent::Type type) {
  std::vector<SimEvent> out;
  for (const SimEvent& e : sim.events()) {
    if (e.type == type) out.push_back(e);
  }
  return out;
}

TEST(NoHalt, TheIssuesSpoolOffsetOf1e308LeavesTheCarRunning) {
  Scenario s = paper_active();
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kTruth;  // acts at the onset's sample (the detector, 5 samples later)
  Simulation sim(s);
  const std::uint64_t onset = 5000, end = 20000;  // 0.5 s, then 1.5 s of the fault
  FaultSpec f;
  f.sensor = SensorId::kSpoolRr;
  f.kind = FaultKind::kOffset;
  f.value = 1e308;
  f.start_s = 0.5;
  sim.add_fault(f);
  const HydraulicParams& h = s.plant.hydraulic;
  for (std::uint64_t k = 0; k <= end; ++k) {
    const Sample& x = sim.begin_step();
    ASSERT_TRUE(x.x.allFinite() && x.y.allFinite() && x.servo_input_m.allFinite()) << k;
    if (k >= onset) {
      ASSERT_EQ(x.y[idx::spool_position(2)], 0.015) << k;  // the LVDT's limit
      ASSERT_EQ(x.saturated_sensors, 1u << static_cast<int>(SensorId::kSpoolRr)) << k;
      // The supervisor (ground truth here) gives the controller the spool model instead.
      ASSERT_EQ(x.ftc.action, FtcAction::kCompensated) << k;
      ASSERT_EQ(x.ftc.substituted, 1u << static_cast<int>(SensorId::kSpoolRr)) << k;
    }
    ASSERT_LE(std::abs(x.x[idx::spool_position(2)]), 1.001 * h.spool_stroke_m) << k;
    if (k < end) {
      ASSERT_TRUE(sim.finish_step().ok) << "halted at step " << k;
    }
  }
  EXPECT_EQ(sim.step_index(), end);
}

class External : public ::testing::Test {
 protected:
  External() : sim_(make()) {}
  static Scenario make() {
    Scenario s = paper_active();
    s.initial_mode = ControllerMode::kExternal;
    return s;
  }
  // One sample answered with `c` (or refused), then integrated.
  bool answer(const ExternalCommand& c) {
    sim_.begin_step();
    const bool applied = sim_.apply_external(c);
    if (!applied) sim_.hold_external();
    EXPECT_TRUE(sim_.finish_step().ok);
    return applied;
  }
  Simulation sim_;
};

TEST_F(External, AValveInputBeyondTheRangeIsClippedCountedAndAnnouncedOnce) {
  const double limit = sim_.plant().params().hydraulic.servo_input_limit_m;
  ExternalCommand c;
  c.level = CommandLevel::kValve;
  c.value = Vector4(1e300, -0.001, -1e300, 0.0);
  std::size_t clip_events = 0;
  for (int k = 0; k < 50; ++k) {
    EXPECT_TRUE(answer(c));
    clip_events += events_of(sim_, SimEvent::Type::kExternalClipped).size();
    // A sample is recorded as it was published: the answer to sample k shows from k + 1.
    if (k > 0) {
      EXPECT_EQ(sim_.last_sample().servo_input_m, Vector4(limit, -0.001, -limit, 0.0));
    }
  }
  EXPECT_EQ(clip_events, 1u);
  EXPECT_EQ(sim_.run_stats().external_clip_samples, 50);
  EXPECT_EQ(sim_.run_stats().servo_input_clip_samples, 50);
  EXPECT_TRUE(sim_.state().allFinite());
}

TEST_F(External, AForceBeyondTheActuatorIsClippedToSPs) {
  const HydraulicParams& h = sim_.plant().params().hydraulic;
  ExternalCommand c;
  c.level = CommandLevel::kForce;
  c.value = Vector4(1e300, -1e300, 100.0, -std::numeric_limits<double>::max());
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(answer(c));
  const double fmax = h.piston_area_m2 * h.supply_pressure_pa;
  const Vector4 fd = sim_.last_sample().desired_force_n;
  EXPECT_DOUBLE_EQ(fd[0], fmax);
  EXPECT_DOUBLE_EQ(fd[1], -fmax);
  EXPECT_NEAR(fd[2], 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(fd[3], -fmax);
  EXPECT_EQ(sim_.run_stats().external_clip_samples, 20);
  EXPECT_TRUE(sim_.last_sample().servo_input_m.allFinite());
}

TEST_F(External, ANonFiniteCommandIsRefusedTheLastGoodOneActsAndOneEventSaysSo) {
  ExternalCommand good;
  good.value = Vector4(0.001, 0.002, -0.001, 0.0);
  EXPECT_TRUE(answer(good));
  ExternalCommand bad = good;
  bad.value[1] = std::numeric_limits<double>::quiet_NaN();
  std::size_t held_events = 0;
  for (int k = 0; k < 30; ++k) {
    bad.value[3] = (k % 2) ? std::numeric_limits<double>::infinity() : 0.0;
    EXPECT_FALSE(answer(bad));
    held_events += events_of(sim_, SimEvent::Type::kInputHeld).size();
    EXPECT_EQ(sim_.last_sample().servo_input_m, good.value) << k;
  }
  EXPECT_EQ(held_events, 1u);
  EXPECT_EQ(sim_.run_stats().held_input_samples, 30);
  // A good command again ends the holding; the next bad one is announced again.
  EXPECT_TRUE(answer(good));
  EXPECT_FALSE(answer(bad));
  EXPECT_EQ(events_of(sim_, SimEvent::Type::kInputHeld).size(), 1u);
  EXPECT_EQ(describe(events_of(sim_, SimEvent::Type::kInputHeld)[0]),
            "external controller output not finite: refused, the last input is held");
}

// --- The model apart from the car, and the sensors' noise. ---

// The first n samples of a run: the true state and the readings of each.
struct Trace {
  std::vector<State> x, y;
};
Trace trace_of(const Scenario& s, int n) {
  Simulation sim(s);
  Trace t;
  for (int k = 0; k < n; ++k) {
    const Sample& smp = sim.begin_step();
    t.x.push_back(smp.x);
    t.y.push_back(smp.y);
    EXPECT_TRUE(sim.finish_step().ok) << k;
  }
  return t;
}

// The first sample where two traces differ in x or y, or -1.
int first_difference(const Trace& a, const Trace& b) {
  for (std::size_t k = 0; k < a.x.size() && k < b.x.size(); ++k) {
    if (!(a.x[k] == b.x[k]) || !(a.y[k] == b.y[k])) return static_cast<int>(k);
  }
  return a.x.size() == b.x.size() ? -1 : static_cast<int>(std::min(a.x.size(), b.x.size()));
}

// A model: section that restates every value of the car, written as the file would.
std::string restating(const PlantParams& p) {
  const VehicleParams& v = p.vehicle;
  const HydraulicParams& h = p.hydraulic;
  auto c = [](const CornerArray& a) {
    return fmt::format("[{}, {}, {}, {}]", a[0], a[1], a[2], a[3]);
  };
  return fmt::format(
      "{{vehicle: {{sprung_mass_kg: {}, pitch_inertia_kg_m2: {}, roll_inertia_kg_m2: {}, "
      "cg_to_front_axle_m: {}, cg_to_rear_axle_m: {}, cg_to_right_wheels_m: {}, "
      "cg_to_left_wheels_m: {}, suspension_stiffness_n_m: {}, suspension_damping_n_s_m: {}, "
      "unsprung_mass_kg: {}, tyre_stiffness_n_m: {}}}, "
      "hydraulics: {{alpha_n_m5: {}, leakage_beta_per_s: {}, flow_gamma: {}, piston_area_m2: {}, "
      "supply_pressure_pa: {}, spool_time_constant_s: {}, spool_travel_limit_m: {}, "
      "servo_input_limit_m: {}, spool_stroke_m: {}, spool_stop_time_constant_s: {}, "
      "relief_pressure_ratio: {}, relief_flow_gain_per_s: {}, bypass_time_constant_s: {}}}, "
      "error: {{masses: 0, springs: 0, dampers: 0, tyres: 0, hydraulics: 0}}}}",
      v.sprung_mass_kg, v.pitch_inertia_kg_m2, v.roll_inertia_kg_m2, v.cg_to_front_axle_m,
      v.cg_to_rear_axle_m, v.cg_to_right_wheels_m, v.cg_to_left_wheels_m,
      c(v.suspension_stiffness_n_m), c(v.suspension_damping_n_s_m), c(v.unsprung_mass_kg),
      c(v.tyre_stiffness_n_m), h.alpha_n_m5, h.leakage_beta_per_s, h.flow_gamma, h.piston_area_m2,
      h.supply_pressure_pa, h.spool_time_constant_s, h.spool_travel_limit_m, h.servo_input_limit_m,
      h.spool_stroke_m, h.spool_stop_time_constant_s, h.relief_pressure_ratio,
      h.relief_flow_gain_per_s, h.bypass_time_constant_s);
}

constexpr int kSamples = 5000;  // 0.5 s: the cascade engaged (0.05 s) and its ramp over (0.25 s)

TEST(ModelSplit, NoModelAnEmptyOneAndOneRestatingTheCarRunTheSameBits) {
  const Scenario none = paper_active();
  const Trace base = trace_of(none, kSamples);

  const Scenario empty = paper_active({parse_override("model={}")});
  EXPECT_EQ(first_difference(base, trace_of(empty, kSamples)), -1);

  const Scenario restated = paper_active({parse_override("model=" + restating(none.plant))});
  ASSERT_TRUE(restated.model);
  ASSERT_TRUE(*restated.model == restated.plant);
  EXPECT_EQ(first_difference(base, trace_of(restated, kSamples)), -1);

  // The paper's file as a Scenario built in code from the defaults: no model set, as every
  // scenario that code made before there was one.
  Scenario code;
  code.name = "paper-active";
  code.duration_s = 4.0;
  code.duration_given = true;
  code.road = SineRoad{};
  code.initial_mode = ControllerMode::kSmc;
  code.smc.k1 = Vector3(7, 7, 7);
  code.wheels_on_road = true;
  EXPECT_EQ(first_difference(base, trace_of(code, kSamples)), -1);
  // A model set in code to the car's values: the same bits too.
  code.model = code.plant;
  EXPECT_EQ(first_difference(base, trace_of(code, kSamples)), -1);
}

TEST(ModelSplit, AModelErrorLeavesAPassiveRunAsItWasAndChangesAnActiveOne) {
  // Passive mode reads no model: the car and its readings are the same to the bit.
  const Scenario passive = load_scenario(paper_path("passive.yaml"));
  const Scenario passive_off = load_scenario(paper_path("passive.yaml"),
                                             {parse_override("model.error.masses=0.1"),
                                              parse_override("model.vehicle.sprung_mass_kg=1650")});
  ASSERT_TRUE(model_differs(passive_off));
  EXPECT_EQ(first_difference(trace_of(passive, kSamples), trace_of(passive_off, kSamples)), -1);
  // The observer and the detector run in passive mode too, on the model: what they make of
  // the same readings differs.
  {
    Simulation a(passive), b(passive_off);
    bool estimate_differs = false, residual_differs = false;
    for (int k = 0; k < kSamples; ++k) {
      const Sample& sa = a.begin_step();
      const Sample& sb = b.begin_step();
      estimate_differs = estimate_differs || sa.estimate.z_m != sb.estimate.z_m;
      residual_differs = residual_differs || sa.fdi.residual != sb.fdi.residual;
      ASSERT_TRUE(a.finish_step().ok && b.finish_step().ok);
    }
    EXPECT_TRUE(estimate_differs) << "the heave observer is not built on the model";
    EXPECT_TRUE(residual_differs) << "the fault detector is not built on the model";
  }

  // The cascade is built on the model: the active car moves otherwise.
  const Trace active = trace_of(paper_active(), kSamples);
  const Trace active_off =
      trace_of(paper_active({parse_override("model.error.masses=0.1")}), kSamples);
  const int k = first_difference(active, active_off);
  EXPECT_GE(k, 0) << "a 10 % mass error changed nothing";
  // And the car is the same car: the state differs only once the controller has acted on it.
  EXPECT_TRUE(active.x[0] == active_off.x[0]);
}

TEST(ModelSplit, TheSimulationsModelIsTheScaledCarAndItsCarTheCar) {
  const Scenario s = paper_active({parse_override("model.error.masses=0.1")});
  const Simulation sim(s);
  EXPECT_TRUE(sim.model().params() == scaled(s.plant, ParamGroup::kMasses, 0.1));
  EXPECT_TRUE(sim.plant().params() == s.plant);
  EXPECT_TRUE(sim.plant().params() == PlantParams{});
  // Without a model, both are the car's values.
  const Simulation same(paper_active({parse_override("vehicle.sprung_mass_kg=1800")}));
  EXPECT_EQ(same.plant().params().vehicle.sprung_mass_kg, 1800.0);
  EXPECT_TRUE(same.model().params() == same.plant().params());
  // A model key moves the model alone.
  const Simulation apart(paper_active({parse_override("vehicle.sprung_mass_kg=1800"),
                                       parse_override("model.vehicle.sprung_mass_kg=1650")}));
  EXPECT_EQ(apart.plant().params().vehicle.sprung_mass_kg, 1800.0);
  EXPECT_EQ(apart.model().params().vehicle.sprung_mass_kg, 1650.0);
}

TEST(SensorNoise, TheGeneratorIsAStandardNormalToItsTails) {
  // 10^6 draws: the moments and the tail fractions of N(0, 1), each within 5 standard errors
  // (the ziggurat's layers, wedges and tail beyond 3.44 all take part).
  const int n = 1000000;
  std::uint64_t state = 12345;
  double m1 = 0, m2 = 0, m4 = 0;
  int beyond2 = 0, beyond3 = 0, beyond_r = 0;
  for (int k = 0; k < n; ++k) {
    const double z = standard_normal(state);
    m1 += z;
    m2 += z * z;
    m4 += z * z * z * z;
    beyond2 += std::abs(z) > 2.0;
    beyond3 += std::abs(z) > 3.0;
    beyond_r += std::abs(z) > 3.5;
  }
  const double N = n;
  EXPECT_LE(std::abs(m1 / N), 5.0 / std::sqrt(N));
  EXPECT_NEAR(m2 / N, 1.0, 5.0 * std::sqrt(2.0 / N));
  EXPECT_NEAR(m4 / N, 3.0, 5.0 * std::sqrt(96.0 / N));
  auto near_count = [&](int count, double p) {
    EXPECT_NEAR(count, p * N, 5.0 * std::sqrt(p * (1 - p) * N)) << "P(|z| beyond) = " << p;
  };
  near_count(beyond2, 0.0455003);
  near_count(beyond3, 0.0026998);
  near_count(beyond_r, 0.00046525);
}

TEST(SensorNoise, TheRealisticPresetHasItsSigmaAndNoMeanOnEveryState) {
  // Fault-free and passive: nothing clips, and y - x is the noise alone.
  const int n = 20000;
  const Scenario s =
      load_scenario(paper_path("passive.yaml"), {parse_override("sensors.noise=realistic")});
  Simulation sim(s);
  std::array<double, kNumStates> sum{}, sum_sq{};
  for (int k = 0; k < n; ++k) {
    const Sample& smp = sim.begin_step();
    ASSERT_EQ(smp.saturated_sensors, 0u) << k;
    const State e = smp.y - smp.x;
    for (int i = 0; i < kNumStates; ++i) {
      sum[i] += e[i];
      sum_sq[i] += e[i] * e[i];
    }
    ASSERT_TRUE(sim.finish_step().ok) << k;
  }
  const SensorNoise preset = realistic_sensor_noise();
  int checked = 0;
  for (int sensor = 0; sensor < kNumSensors; ++sensor) {
    const SensorStates st = states_of(static_cast<SensorId>(sensor));
    for (int j = 0; j < st.count; ++j) {
      const int i = st.index[j];
      const double sigma = preset[sensor].sigma[j];
      ASSERT_GT(sigma, 0.0) << kSensorNames[sensor];  // the preset covers every state
      const double mean = sum[i] / n;
      const double sd = std::sqrt((sum_sq[i] - n * mean * mean) / (n - 1));
      EXPECT_NEAR(sd, sigma, 0.05 * sigma) << kSensorNames[sensor] << " state " << i;
      EXPECT_LE(std::abs(mean), 4.0 * sigma / std::sqrt(static_cast<double>(n)))
          << kSensorNames[sensor] << " state " << i;
      ++checked;
    }
  }
  EXPECT_EQ(checked, kNumStates);
}

TEST(SensorNoise, TheSameSeedGivesTheSameNoiseBitForBitAnotherSeedOther) {
  const std::vector<Override> noisy = {parse_override("sensors.noise=realistic")};
  const Scenario s = load_scenario(paper_path("passive.yaml"), noisy);
  const Trace a = trace_of(s, 2000), b = trace_of(s, 2000);
  EXPECT_EQ(first_difference(a, b), -1);
  Scenario other = s;
  other.seed = s.seed + 1;
  const Trace c = trace_of(other, 2000);
  EXPECT_TRUE(a.x[1999] == c.x[1999]);  // passive, a sine road: the seed moves only the noise
  EXPECT_FALSE(a.y[0] == c.y[0]);
  // The active car too: its readings are noisy, and so is what it does.
  const Trace d = trace_of(paper_active(noisy), 2000), e = trace_of(paper_active(noisy), 2000);
  EXPECT_EQ(first_difference(d, e), -1);
}

TEST(SensorNoise, NoNoiseDrawsNothingAndAFaultsStreamIsItsOwn) {
  const Trace base = trace_of(paper_active(), 2000);
  EXPECT_EQ(
      first_difference(base, trace_of(paper_active({parse_override("sensors.noise=none")}), 2000)),
      -1);
  EXPECT_EQ(first_difference(
                base, trace_of(paper_active({parse_override("sensors.heave.noise_m=0")}), 2000)),
            -1);
  SensorNoiseSource silent(no_sensor_noise(), 1);
  EXPECT_FALSE(silent.any());
  State y = State::Constant(0.25);
  silent.apply(y);
  EXPECT_TRUE(y == State::Constant(0.25));

  // A noise fault on heave draws from its own stream: noise on another sensor (and its draws)
  // does not change the heave readings of a passive car.
  const std::string fault =
      "events=[{at_s: 0.01, fault: {sensor: heave, kind: noise, sigma: 0.001}}]";
  const Trace f =
      trace_of(load_scenario(paper_path("passive.yaml"), {parse_override(fault)}), 2000);
  const Trace g = trace_of(
      load_scenario(paper_path("passive.yaml"),
                    {parse_override(fault), parse_override("sensors.force_fr.noise_pa=20000")}),
      2000);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(f.y[k][idx::kHeave], g.y[k][idx::kHeave]) << k;
    ASSERT_EQ(f.y[k][idx::kHeaveVelocity], g.y[k][idx::kHeaveVelocity]) << k;
  }
  EXPECT_NE(f.y[1999][idx::load_pressure(0)], g.y[1999][idx::load_pressure(0)]);
}

TEST(SensorNoise, TheFaultsActOnTheNoisyReadingAndTheRangeClipsLast) {
  Scenario s = load_scenario(
      paper_path("passive.yaml"),
      {parse_override("sensors.noise=realistic"), parse_override("sensors.spool_fr.range_m=1e-6"),
       parse_override("events=[{at_s: 0.01, fault: {sensor: heave, kind: breakdown}}, "
                      "{at_s: 0.01, fault: {sensor: pitch, kind: gain, value: 2}}]")});
  Simulation sim(s);
  int clipped = 0;
  for (int k = 0; k < 1000; ++k) {
    const Sample& smp = sim.begin_step();
    const double spool = smp.y[idx::spool_position(0)];
    EXPECT_LE(std::abs(spool), 1e-6) << k;  // noise of 2 um on a +-1 um LVDT: clipped
    if (std::abs(spool) == 1e-6) {
      ++clipped;
      EXPECT_TRUE(smp.saturated_sensors & (1u << static_cast<int>(SensorId::kSpoolFr))) << k;
    }
    if (k >= 100) {
      EXPECT_EQ(smp.y[idx::kHeave], 0.0) << k;  // a broken sensor reads 0, noise and all
      // A gain scales the reading the noise made: y / 2 - x is the noise, not x's.
      EXPECT_NE(smp.y[idx::kPitch], 2.0 * smp.x[idx::kPitch]) << k;
      EXPECT_LT(std::abs(smp.y[idx::kPitch] / 2.0 - smp.x[idx::kPitch]), 6e-4) << k;
    }
    ASSERT_TRUE(sim.finish_step().ok);
  }
  EXPECT_GT(clipped, 300);  // |n| > 0.5 sigma in 62 % of the samples
}

}  // namespace
}  // namespace suspftc
