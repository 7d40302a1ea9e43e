// The fault detector against a model that is not the car, readings at a range limit, a fault
// before the old fixed arming time, two faults at once and a pattern nothing explains. The
// car runs as a Simulation; a detector apart reads its samples (as tests/bench/fdi_robustness
// does), built on a model with one parameter group off and told the uncertainty it must cover.
#include <gtest/gtest.h>

#include <optional>
#include <random>
#include <string>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/estimation/fault_detector.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario load(const std::string& relative, const std::vector<Override>& sets = {}) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/" + relative, sets);
}

void add_fault(Scenario& sc, SensorId sensor, FaultKind kind, double at_s, double value) {
  TimelineEvent e;
  e.at_s = at_s;
  e.fault = FaultSpec{};
  e.fault->sensor = sensor;
  e.fault->kind = kind;
  e.fault->start_s = at_s;
  e.fault->value = value;
  sc.events.push_back(e);
}

struct Outcome {
  long alarm_samples = 0;
  std::optional<double> first_alarm_s;
};

// The car of `sc` read by a detector on scaled(car, group, error), told `stated` of every
// group, with the realistic sensor noise added to the readings (seeded).
Outcome run_apart(const Scenario& sc, ParamGroup group, double error, double stated) {
  Simulation sim(sc);
  const Plant model(scaled(sc.plant, group, error));
  ModelUncertainty u;
  u.fraction.fill(stated);
  const SensorNoise noise = realistic_sensor_noise();
  FaultDetector det(model, sc.fdi, u, noise);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  PlantInput held;
  Outcome out;
  const std::uint64_t n = sim.steps_for(sc.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    State y = s.y;
    for (int i = 0; i < kNumSensors; ++i) {
      const SensorStates st = states_of(static_cast<SensorId>(i));
      for (int j = 0; j < st.count; ++j) y[st.index[j]] += noise[i].sigma[j] * normal(rng);
    }
    if (k == 0) det.reset(y);
    const FdiStatus& f = det.update(s.t_s, y, held, sc.sample_period_s, s.saturated_sensors);
    held.servo_input_m = s.servo_input_m;
    held.actuators_engaged = s.mode != ControllerMode::kPassive;
    if (f.alarms) {
      ++out.alarm_samples;
      if (!out.first_alarm_s) out.first_alarm_s = s.t_s;
    }
    if (k < n) {
      EXPECT_TRUE(sim.finish_step().ok);
    }
  }
  return out;
}

// A model 10 % off in any group, on the ISO C road at 20 m/s with realistic noise: told of the
// 10 %, the detector stays quiet (the fixed thresholds alarmed in most samples).
TEST(RobustDetector, AModelErrorWithinTheStatedUncertaintyGivesNoAlarm) {
  const Scenario sc = load("examples/iso-road.yaml", {{"duration_s", "3"}});
  for (ParamGroup g :
       {ParamGroup::kMasses, ParamGroup::kSprings, ParamGroup::kDampers, ParamGroup::kHydraulics}) {
    for (double sign : {1.0, -1.0}) {
      const Outcome o = run_apart(sc, g, sign * 0.1, 0.1);
      EXPECT_EQ(o.alarm_samples, 0) << kParamGroupNames[static_cast<int>(g)] << " " << sign
                                    << ": first alarm at " << o.first_alarm_s.value_or(-1);
    }
  }
}

// The threshold really follows what it is told: the same 10 % error, a stated 0, alarms. (A
// 10 % mass error on this road is taken up by the body model's pull alone, below the noise
// part of the threshold: measured, so it is not one of the cases here.)
TEST(RobustDetector, AStatedUncertaintyOfZeroWithATenPercentErrorAlarms) {
  const Scenario sc = load("examples/iso-road.yaml", {{"duration_s", "3"}});
  for (ParamGroup g : {ParamGroup::kSprings, ParamGroup::kHydraulics}) {
    EXPECT_GT(run_apart(sc, g, 0.1, 0.0).alarm_samples, 0) << kParamGroupNames[static_cast<int>(g)];
  }
}

// A reading held at its range limit is "saturated", not a fault: on hand-made readings, an LVDT
// far off its model while saturated raises nothing and the status says so; once it is back in
// range and the recovery time has passed, the same reading alarms.
TEST(RobustDetector, ASaturatedReadingIsNotEvaluatedAndTheStatusSaysSo) {
  const Plant plant{PlantParams{}};
  FdiConfig config;
  FaultDetector d(plant, config);
  State y = State::Zero();
  d.reset(y);
  const PlantInput held;
  const double dt = 1e-4;
  y[idx::spool_position(2)] = 5e-3;  // 50 thresholds off the model
  const auto sat = static_cast<SaturationMask>(1u << static_cast<int>(SensorId::kSpoolRr));
  for (int k = 0; k < 100; ++k) {
    const FdiStatus& s = d.update(k * dt, y, held, dt, sat);
    ASSERT_EQ(s.alarms, 0) << k;
    ASSERT_EQ(s.saturated, sat);
    ASSERT_EQ(s.isolated[static_cast<int>(SensorId::kSpoolRr)], 0);
  }
  const int recovery = static_cast<int>(config.saturation_recovery_s / dt);
  int alarm_at = -1;
  for (int k = 100; k < 100 + recovery + 50 && alarm_at < 0; ++k) {
    const FdiStatus& s = d.update(k * dt, y, held, dt, 0);
    EXPECT_EQ(s.saturated, 0);
    if (s.alarms) alarm_at = k - 100;
  }
  EXPECT_GE(alarm_at, recovery) << "held for the recovery time";
  EXPECT_LE(alarm_at, recovery + config.hold_samples + 1);
}

// Plausibility before validity: a reading at its range limit while the detector's own model
// of it is far inside the range cannot be the truth beyond the range (an LVDT at 15 mm with a
// 12 mm stroke, a load cell at 2 Ps with relief at 1.5 Ps): it is a fault, and isolated as
// one. A 1e308 LVDT offset on the running car reads exactly that.
TEST(RobustDetector, AReadingAtItsRangeThatTheModelCannotReachIsAFaultNotASaturation) {
  const Plant plant{PlantParams{}};
  FdiConfig config;
  for (const SensorId sensor : {SensorId::kSpoolRr, SensorId::kForceFl}) {
    FaultDetector d(plant, config);
    State y = State::Zero();
    d.reset(y);
    const PlantInput held;
    const double dt = 1e-4;
    const int i = static_cast<int>(sensor);
    const int state = states_of(sensor).index[0];
    y[state] = default_sensor_ranges()[i].limit[0];  // pinned at its range
    const auto sat = static_cast<SaturationMask>(1u << i);
    int isolated_at = -1;
    for (int k = 0; k < 50 && isolated_at < 0; ++k) {
      const FdiStatus& s = d.update(k * dt, y, held, dt, sat);
      EXPECT_EQ(s.saturated, 0) << kSensorNames[i] << ": not a plausible saturation";
      if (s.isolated[i]) isolated_at = k;
    }
    EXPECT_GE(isolated_at, 0) << kSensorNames[i] << " was never isolated";
    EXPECT_LE(isolated_at, config.hold_samples + config.isolation_samples + 2) << kSensorNames[i];
  }
}

// In the loop: ISO 8608 class E at 40 m/s clips wheel-velocity readings at +-5 m/s; none of
// that is taken for a fault (the fixed rule gave 8 alarm episodes in 60 s).
TEST(RobustDetector, ARoughRoadThatSaturatesTheWheelSensorsRaisesNoAlarm) {
  Scenario sc = load("examples/iso-road.yaml",
                     {{"road.class", "E"}, {"road.speed_m_s", "40"}, {"duration_s", "10"}});
  Simulation sim(sc);
  long saturated = 0, flagged = 0, alarms = 0;
  const std::uint64_t n = sim.steps_for(sc.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    saturated += s.saturated_sensors ? 1 : 0;
    flagged += s.fdi.saturated ? 1 : 0;
    alarms += s.fdi.alarms ? 1 : 0;
    if (k < n) {
      ASSERT_TRUE(sim.finish_step().ok);
    }
  }
  EXPECT_GT(saturated, 0) << "the road must reach a range limit for this test to mean anything";
  EXPECT_EQ(flagged, saturated);
  EXPECT_EQ(alarms, 0);
}

// The detector arms with its models, not at a fixed 0.5 s: a 1 mm offset of the rear-right LVDT
// at 0.3 s is isolated before 0.35 s.
TEST(RobustDetector, AFaultAtPointThreeSecondsIsIsolatedBeforePointThreeFive) {
  Scenario sc = load("paper/active.yaml");
  add_fault(sc, SensorId::kSpoolRr, FaultKind::kOffset, 0.3, 1e-3);
  Simulation sim(sc);
  std::optional<double> isolated_s;
  for (std::uint64_t k = 0; k <= 3500 && !isolated_s; ++k) {
    const Sample& s = sim.begin_step();
    if (s.t_s < 0.3) {
      ASSERT_EQ(s.fdi.alarms, 0) << s.t_s;
    }
    if (s.fdi.isolated[static_cast<int>(SensorId::kSpoolRr)] == kIsolated) isolated_s = s.t_s;
    ASSERT_TRUE(sim.finish_step().ok);
  }
  ASSERT_TRUE(isolated_s);
  EXPECT_LT(*isolated_s, 0.35);
}

// Two faults at once: the heave sensor 5 mm off and the rear-right wheel sensor's gain 1.1.
// Both are isolated (heave as itself, the rear-right corner as its pair), nothing else, and the
// pattern is not ambiguous.
TEST(RobustDetector, AHeaveFaultAndAWheelFaultAtOnceAreBothIsolated) {
  const auto check = [](const Scenario& sc, const char* what) {
    Simulation sim(sc);
    bool heave = false, corner = false;
    for (std::uint64_t k = 0; k <= 16000; ++k) {
      const Sample& s = sim.begin_step();
      heave = heave || s.fdi.isolated[static_cast<int>(SensorId::kHeave)] == kIsolated;
      corner = corner || s.fdi.isolated[static_cast<int>(SensorId::kWheelRr)] == kCandidate;
      for (int i = 0; i < kNumSensors; ++i) {
        const auto id = static_cast<SensorId>(i);
        if (id == SensorId::kHeave || id == SensorId::kWheelRr || id == SensorId::kForceRr)
          continue;
        ASSERT_EQ(s.fdi.isolated[i], 0) << what << ": " << kSensorNames[i] << " at " << s.t_s;
      }
      EXPECT_FALSE(s.fdi.ambiguous) << what;
      if (k < 16000) {
        ASSERT_TRUE(sim.finish_step().ok);
      }
    }
    EXPECT_TRUE(heave) << what;
    EXPECT_TRUE(corner) << what;
  };
  Scenario sc = load("paper/active.yaml");
  add_fault(sc, SensorId::kHeave, FaultKind::kOffset, 1.0, 5e-3);
  add_fault(sc, SensorId::kWheelRr, FaultKind::kGain, 1.0, 1.1);
  check(sc, "heave offset and wheel_rr gain");
}

// Heave, pitch and roll all off at once, no corner: no single fault or pair explains it. It is
// detected, flagged ambiguous, and no body sensor is isolated on a guess.
TEST(RobustDetector, AnAmbiguousPatternIsFlaggedAndNotGuessed) {
  Scenario sc = load("paper/active.yaml");
  for (SensorId s : {SensorId::kHeave, SensorId::kPitch, SensorId::kRoll})
    add_fault(sc, s, FaultKind::kOffset, 1.0, 5e-3);
  Simulation sim(sc);
  bool ambiguous = false;
  for (std::uint64_t k = 0; k <= 11000; ++k) {
    const Sample& s = sim.begin_step();
    if (s.t_s < 1.0) {
      ASSERT_FALSE(s.fdi.ambiguous);
    }
    ambiguous = ambiguous || s.fdi.ambiguous;
    for (SensorId b : {SensorId::kHeave, SensorId::kPitch, SensorId::kRoll}) {
      ASSERT_EQ(s.fdi.isolated[static_cast<int>(b)], 0) << kSensorNames[static_cast<int>(b)];
    }
    if (k < 11000) {
      ASSERT_TRUE(sim.finish_step().ok);
    }
  }
  EXPECT_TRUE(ambiguous);
}

}  // namespace
}  // namespace suspftc
