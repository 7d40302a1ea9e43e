// The fault detector: its evaluation logic on hand-made readings, and its residuals in the
// closed loop (the paper's scenarios, in-process): no alarm without a fault, the heave
// breakdown of Fig. 9 detected and compensated from the measurements alone, an LVDT and a
// load cell isolated by their own residuals.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/estimation/fault_detector.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario load(const std::string& relative) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/" + relative);
}

// sc with a fault of `sensor` from at_s on, as a timeline event; returns the fault, for more.
FaultSpec& add_fault(Scenario& sc, SensorId sensor, FaultKind kind, double at_s) {
  TimelineEvent e;
  e.at_s = at_s;
  e.fault = FaultSpec{};
  e.fault->sensor = sensor;
  e.fault->kind = kind;
  e.fault->start_s = at_s;
  sc.events.push_back(e);
  return *sc.events.back().fault;
}

struct ClosedLoopRun {
  RunStats stats;
  // The first sample at which the detector isolated each sensor, if it did.
  std::array<std::optional<std::uint64_t>, kNumSensors> first_isolated;
  std::array<bool, kNumSensors> ever_isolated{};
  FtcStatus last_ftc;
  double zdd_sum_sq_1_4 = 0.0;  // over 1 s <= t < 4 s
  long samples_1_4 = 0;
  double zdd_rms_1_4() const {
    return std::sqrt(zdd_sum_sq_1_4 / static_cast<double>(samples_1_4));
  }
};

ClosedLoopRun run(const Scenario& sc, double until_s) {
  Simulation sim(sc);
  ClosedLoopRun out;
  const auto n = static_cast<std::uint64_t>(std::llround(until_s / sc.sample_period_s));
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    for (int i = 0; i < kNumSensors; ++i) {
      if (s.fdi.isolated[i] && !out.first_isolated[i]) out.first_isolated[i] = k;
      out.ever_isolated[i] = out.ever_isolated[i] || s.fdi.isolated[i];
    }
    if (s.t_s >= 1.0 && s.t_s < 4.0) {
      out.zdd_sum_sq_1_4 += s.accel.heave_m_s2 * s.accel.heave_m_s2;
      ++out.samples_1_4;
    }
    out.last_ftc = s.ftc;
    if (k < n) {
      EXPECT_TRUE(sim.finish_step().ok);
    }
  }
  out.stats = sim.run_stats();
  return out;
}

constexpr int kHeave = static_cast<int>(SensorId::kHeave);

// ---------------------------------------------------------------------------------------
// The evaluation on hand-made readings: a plant at rest, the spool model against the LVDT.

class Evaluation : public ::testing::Test {
 protected:
  Plant plant_{PlantParams{}};
  FdiConfig config_;
  PlantInput held_;  // zero input: the spool model stays at 0
  const double dt_s_ = 1e-4;
  static constexpr int kSpoolRr = static_cast<int>(SensorId::kSpoolRr);
  static constexpr int kResidualSpoolRr = residual_index(SensorId::kSpoolRr);
  State reading(double spool_rr_m) const {
    State y = State::Zero();
    y[idx::spool_position(2)] = spool_rr_m;
    return y;
  }
};

TEST_F(Evaluation, AlarmsAfterHoldSamplesAndNotBeforeArming) {
  config_.arm_after_s = 0.01;
  FaultDetector d(plant_, config_);
  d.reset(reading(0.0));
  const double off_m = 3.0 * config_.spool_threshold_m;
  // Before arming: the residual is computed, no alarm.
  for (int k = 0; k < 100; ++k) {
    const FdiStatus& s = d.update(k * dt_s_, reading(off_m), held_, dt_s_);
    EXPECT_NEAR(s.residual[kResidualSpoolRr], 3.0, 1e-9);
    EXPECT_EQ(s.alarms, 0) << k;
  }
  // Armed at 0.01 s: the residual has been above the threshold for longer than hold_samples
  // already, so the alarm comes at the first armed sample.
  for (int j = 0; j < config_.hold_samples; ++j) {
    const FdiStatus& s = d.update(0.01 + j * dt_s_, reading(off_m), held_, dt_s_);
    EXPECT_TRUE(s.alarms & (1u << kResidualSpoolRr)) << "armed, held above since before arming";
    EXPECT_EQ(s.isolated[kSpoolRr], 1);
    EXPECT_EQ(describe_alarms(s.alarms), "spool_rr");
    for (int i = 0; i < kNumSensors; ++i) {
      if (i != kSpoolRr) {
        EXPECT_EQ(s.isolated[i], 0) << i;
      }
    }
  }
}

TEST_F(Evaluation, ASpikeShorterThanTheHoldTimeDoesNotAlarm) {
  config_.arm_after_s = 0.0;
  FaultDetector d(plant_, config_);
  d.reset(reading(0.0));
  double t = 0.0;
  for (int rep = 0; rep < 10; ++rep) {
    for (int j = 0; j < config_.hold_samples - 1; ++j, t += dt_s_) {
      EXPECT_EQ(d.update(t, reading(1e-3), held_, dt_s_).alarms, 0);
    }
    EXPECT_EQ(d.update(t, reading(0.0), held_, dt_s_).alarms, 0);
    t += dt_s_;
  }
  for (int j = 0; j < config_.hold_samples; ++j, t += dt_s_)
    d.update(t, reading(1e-3), held_, dt_s_);
  EXPECT_NE(d.status().alarms, 0) << "hold_samples in a row alarm";
}

TEST_F(Evaluation, AnAlarmClearsOnlyAfterClearSamplesBelowTheClearFraction) {
  config_.arm_after_s = 0.0;
  config_.clear_samples = 50;
  FaultDetector d(plant_, config_);
  d.reset(reading(0.0));
  double t = 0.0;
  for (int j = 0; j < 10; ++j, t += dt_s_) d.update(t, reading(1e-3), held_, dt_s_);
  ASSERT_NE(d.status().alarms, 0);
  // Between clear_fraction and 1: the alarm holds however long.
  const double between_m = 0.75 * config_.spool_threshold_m;
  for (int j = 0; j < 500; ++j, t += dt_s_) {
    EXPECT_NE(d.update(t, reading(between_m), held_, dt_s_).alarms, 0) << j;
  }
  // Below: it clears at the 50th sample, not before.
  for (int j = 1; j <= 50; ++j, t += dt_s_) {
    const bool alarm = d.update(t, reading(0.0), held_, dt_s_).alarms != 0;
    EXPECT_EQ(alarm, j < 50) << j;
  }
}

TEST_F(Evaluation, TheSpoolModelFollowsTheInputThroughTheLag) {
  config_.arm_after_s = 0.0;
  FaultDetector d(plant_, config_);
  d.reset(reading(0.0));
  PlantInput u;
  u.servo_input_m.fill(2e-3);
  // The true spool after k samples of a held 2 mm input from rest: 2 mm (1 - e^(-k dt/tau)).
  const double tau = plant_.params().hydraulic.spool_time_constant_s;
  d.update(0.0, reading(0.0), u, dt_s_);  // sample 0: the model starts here
  for (int k = 1; k <= 300; ++k) {
    const double truth_m = 2e-3 * (1.0 - std::exp(-k * dt_s_ / tau));
    const FdiStatus& s = d.update(k * dt_s_, reading(truth_m), u, dt_s_);
    EXPECT_LT(s.residual[kResidualSpoolRr], 1e-6) << k;
  }
}

TEST(FdiConfigCheck, BadValuesAreRefusedNamingTheKey) {
  auto message = [](FdiConfig c) {
    try {
      validate(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  FdiConfig c;
  c.heave_threshold_m = 0.0;
  EXPECT_NE(message(c).find("fdi.heave_threshold_m"), std::string::npos) << message(c);
  c = {};
  c.hold_samples = 0;
  EXPECT_NE(message(c).find("fdi.hold_samples"), std::string::npos) << message(c);
  c = {};
  c.clear_fraction = 1.5;
  EXPECT_NE(message(c).find("fdi.clear_fraction"), std::string::npos) << message(c);
}

// ---------------------------------------------------------------------------------------
// In the closed loop

// No fault, no alarm, with a margin: the paper's fault-free runs, the passive car, a switch
// from passive to the cascade at 2 s, and an ISO 8608 class C road.
TEST(Detector, NoAlarmWithoutAFault) {
  struct Case {
    const char* file;
    double until_s;
    double margin;  // the largest residual / threshold allowed
  };
  for (const Case& c :
       {Case{"paper/active.yaml", 4.0, 0.1}, Case{"paper/observer.yaml", 4.0, 0.1},
        Case{"paper/passive.yaml", 4.0, 0.5}, Case{"examples/passive-to-active.yaml", 8.0, 0.5},
        Case{"examples/iso-road.yaml", 10.0, 0.5}}) {
    const ClosedLoopRun r = run(load(c.file), c.until_s);
    EXPECT_EQ(r.stats.fdi_alarm_samples, 0) << c.file;
    for (int i = 0; i < kNumResiduals; ++i) {
      EXPECT_LT(r.stats.max_armed_residual[i], c.margin) << c.file << ": " << kResidualNames[i];
    }
  }
}

// Fig. 9's twin: the heave breakdown at 0.5 s, fault tolerance on, the supervisor told by the
// detector instead of the fault model. Detected and isolated within 20 ms (the issue's
// target), nothing else isolated, and RMS zdd over 1-4 s within 10 % of the fault-free car.
TEST(Detector, HeaveBreakdownIsDetectedAndCompensatedFromTheMeasurementsAlone) {
  Scenario sc = load("paper/heave-fault-ftc.yaml");
  sc.ftc.source = FtcSource::kDetector;
  const ClosedLoopRun r = run(sc, 4.0);
  ASSERT_TRUE(r.first_isolated[kHeave]);
  const double delay_ms = (static_cast<double>(*r.first_isolated[kHeave]) - 5000.0) * 0.1;
  EXPECT_GE(delay_ms, 0.0);
  EXPECT_LE(delay_ms, 20.0);
  for (int i = 0; i < kNumSensors; ++i) {
    if (i != kHeave) {
      EXPECT_FALSE(r.ever_isolated[i]) << kSensorNames[i];
    }
  }
  EXPECT_TRUE(r.last_ftc.heave_substituted);
  Scenario healthy = load("paper/active.yaml");
  const ClosedLoopRun h = run(healthy, 4.0);
  EXPECT_LT(r.zdd_rms_1_4(), 1.10 * h.zdd_rms_1_4())
      << "with the detector " << r.zdd_rms_1_4() << ", fault-free " << h.zdd_rms_1_4();
  // Against ground truth: the same within 1 %.
  Scenario truth = load("paper/heave-fault-ftc.yaml");
  const ClosedLoopRun t = run(truth, 4.0);
  EXPECT_NEAR(r.zdd_rms_1_4(), t.zdd_rms_1_4(), 0.01 * t.zdd_rms_1_4());
}

// An LVDT stuck at 5 mm on the rear right: its own residual isolates it, and only it.
TEST(Detector, AStuckSpoolSensorIsIsolatedByItsOwnResidual) {
  Scenario sc = load("paper/active.yaml");
  add_fault(sc, SensorId::kSpoolRr, FaultKind::kStuck, 1.0).value = 5e-3;
  const ClosedLoopRun r = run(sc, 2.0);
  const int spool_rr = static_cast<int>(SensorId::kSpoolRr);
  ASSERT_TRUE(r.first_isolated[spool_rr]);
  EXPECT_LE((static_cast<double>(*r.first_isolated[spool_rr]) - 10000.0) * 0.1, 5.0) << "ms";
  for (int i = 0; i < kNumSensors; ++i) {
    if (i != spool_rr) {
      EXPECT_FALSE(r.ever_isolated[i]) << kSensorNames[i];
    }
  }
}

// The paper's load-cell breakdown (Figs. 7-8): its own residual alarms first, the corner is
// isolated (its wheel sensor and load cell, which no relation tells apart), and the status is
// critical, as with ground truth.
TEST(Detector, ALoadCellBreakdownIsIsolatedToItsCorner) {
  Scenario sc = load("paper/force-fault.yaml");
  sc.ftc.enabled = true;
  sc.ftc.source = FtcSource::kDetector;
  const ClosedLoopRun r = run(sc, 1.0);
  const int force_fr = static_cast<int>(SensorId::kForceFr);
  const int wheel_fr = static_cast<int>(SensorId::kWheelFr);
  ASSERT_TRUE(r.first_isolated[force_fr]);
  EXPECT_LE((static_cast<double>(*r.first_isolated[force_fr]) - 5000.0) * 0.1, 10.0) << "ms";
  EXPECT_EQ(r.first_isolated[wheel_fr], r.first_isolated[force_fr]) << "as a pair";
  EXPECT_TRUE(r.last_ftc.critical_sensors & (1u << force_fr));
  for (int i = 0; i < kNumSensors; ++i) {
    if (i != force_fr && i != wheel_fr) {
      EXPECT_FALSE(r.ever_isolated[i]) << kSensorNames[i];
    }
  }
}

// The actuator faults (scenarios/faults/): the supervisor knows them from ground truth, and so
// do the detector's models (the actuator's condition over each sample, the one that acted):
// none of them moves a residual past half its threshold, none alarms, nothing is isolated.
TEST(Detector, AnActuatorFaultMovesNoResidual) {
  for (const char* kind : {"bypass", "gain_loss", "leakage", "stuck_spool", "supply_loss"}) {
    const ClosedLoopRun r = run(load(fmt::format("faults/actuator-{}.yaml", kind)), 4.0);
    EXPECT_EQ(r.stats.fdi_alarm_samples, 0) << kind;
    for (int i = 0; i < kNumResiduals; ++i) {
      EXPECT_LT(r.stats.max_armed_residual[i], 0.5) << kind << ": " << kResidualNames[i];
    }
    for (int i = 0; i < kNumSensors; ++i) {
      EXPECT_FALSE(r.ever_isolated[i]) << kind << ": " << kSensorNames[i];
    }
  }
}

// What the README's detectability table says, fault by fault: a breakdown and a stuck reading
// of each of the 15 sensors at 0.5 s on the paper's road are detected and isolated, the 7
// isolable sensors as themselves and a wheel sensor or load cell as its corner's pair, and
// nothing else is ever isolated.
TEST(Detector, EveryBreakdownAndStuckFaultIsIsolatedAsTheReadmeSays) {
  const Scenario base = load("paper/active.yaml");
  for (int sensor = 0; sensor < kNumSensors; ++sensor) {
    for (FaultKind kind : {FaultKind::kBreakdown, FaultKind::kStuck}) {
      Scenario sc = base;
      add_fault(sc, static_cast<SensorId>(sensor), kind, 0.5);
      Simulation sim(sc);
      const std::string what = fmt::format("{} {}", kSensorNames[sensor], to_string(kind));
      // A wheel sensor (3..6) and the load cell of its corner (11..14) go as a pair.
      const bool paired = (sensor >= static_cast<int>(SensorId::kWheelFr) &&
                           sensor <= static_cast<int>(SensorId::kWheelRl)) ||
                          sensor >= static_cast<int>(SensorId::kForceFr);
      const int partner = sensor >= static_cast<int>(SensorId::kForceFr) ? sensor - 8 : sensor + 8;
      const auto corner_pair = [&](int i) { return i == partner; };
      std::optional<double> isolated_s;
      for (std::uint64_t k = 0; k <= 10000; ++k) {
        const Sample& s = sim.begin_step();
        for (int i = 0; i < kNumSensors; ++i) {
          if (!s.fdi.isolated[i]) continue;
          const bool expected = i == sensor || (paired && corner_pair(i));
          ASSERT_TRUE(expected) << what << ": isolated " << kSensorNames[i] << " at t = " << s.t_s;
          EXPECT_EQ(s.fdi.isolated[i], paired ? kCandidate : kIsolated) << what;
        }
        if (!isolated_s && s.fdi.isolated[sensor]) isolated_s = s.t_s;
        if (k < 10000) {
          ASSERT_TRUE(sim.finish_step().ok) << what;
        }
      }
      ASSERT_TRUE(isolated_s) << what << ": never isolated";
      EXPECT_LE(*isolated_s - 0.5, 0.05) << what;
    }
  }
}

struct Rms {
  Vector3 sum_sq = Vector3::Zero();
  long n = 0;
  Vector3 value() const { return (sum_sq / static_cast<double>(n)).cwiseSqrt(); }
};

// Runs sc to 4 s and returns RMS zdd, thetadd, phidd over 1-4 s, and the last status.
std::pair<Vector3, FtcStatus> rms_1_4(const Scenario& sc) {
  Simulation sim(sc);
  Rms r;
  FtcStatus last;
  for (std::uint64_t k = 0; k <= 40000; ++k) {
    const Sample& s = sim.begin_step();
    if (s.t_s >= 1.0) {
      const Vector3 a(s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2);
      r.sum_sq += a.cwiseAbs2();
      ++r.n;
    }
    last = s.ftc;
    if (k < 40000) {
      EXPECT_TRUE(sim.finish_step().ok);
    }
  }
  return {r.value(), last};
}

// Compensation beyond the paper's heave sensor, acting on the detector alone: a pitch gyro, a
// roll gyro and an LVDT breaking down at 0.5 s are rebuilt (the body model, the spool model)
// and the body accelerations stay within 10 % of the fault-free car's, where without fault
// tolerance they grow by 2x or more.
TEST(Detector, PitchRollAndSpoolBreakdownsAreCompensatedFromTheMeasurementsAlone) {
  Scenario healthy = load("paper/active.yaml");
  const Vector3 fault_free = rms_1_4(healthy).first;
  for (SensorId sensor : {SensorId::kPitch, SensorId::kRoll, SensorId::kSpoolFl}) {
    Scenario sc = healthy;
    add_fault(sc, sensor, FaultKind::kBreakdown, 0.5);
    const Vector3 off = rms_1_4(sc).first;
    sc.ftc.enabled = true;
    sc.ftc.source = FtcSource::kDetector;
    const auto [on, last] = rms_1_4(sc);
    const double worst_off = off.cwiseQuotient(fault_free).maxCoeff();
    const double worst_on = on.cwiseQuotient(fault_free).maxCoeff();
    EXPECT_GT(worst_off, 2.0) << to_string(sensor) << ": the fault matters";
    EXPECT_LT(worst_on, 1.10) << to_string(sensor) << ": compensated";
    EXPECT_EQ(last.substituted, 1u << static_cast<int>(sensor)) << to_string(sensor);
    EXPECT_EQ(last.action, FtcAction::kCompensated) << to_string(sensor);
    EXPECT_EQ(last.critical_sensors, 0) << to_string(sensor);
  }
}

// A fault with a duration: the heave sensor reads 0 from 0.5 s to 1.5 s. The detector isolates
// it, holds the isolation while the fault lasts, and releases it exactly clear_samples (0.5 s)
// after its residual last stood at clear_fraction or above (at the end of the fault, or a few
// samples before it when the true z passes by 0), not before; the supervisor returns to
// nominal with it and stays there.
TEST(Detector, AFaultThatClearsIsRecoveredFromWithHysteresis) {
  Scenario sc = load("paper/heave-fault-ftc.yaml");
  sc.ftc.source = FtcSource::kDetector;
  ASSERT_EQ(sc.events.size(), 1u);
  ASSERT_TRUE(sc.events[0].fault);
  sc.events[0].fault->duration_s = 1.0;
  Simulation sim(sc);
  const int heave = static_cast<int>(SensorId::kHeave);
  std::optional<double> released_s;
  double last_high_s = 0.0;  // the last sample with the heave residual >= clear_fraction
  bool held_throughout = true;
  for (std::uint64_t k = 0; k <= 30000; ++k) {
    const Sample& s = sim.begin_step();
    if (s.fdi.residual[residual_index(SensorId::kHeave)] >= sc.fdi.clear_fraction)
      last_high_s = s.t_s;
    if (s.t_s >= 0.51 && s.t_s < 1.5) held_throughout = held_throughout && s.ftc.heave_substituted;
    if (s.t_s >= 1.5 && !released_s && !s.fdi.isolated[heave]) released_s = s.t_s;
    if (released_s) {
      EXPECT_EQ(s.ftc.action, FtcAction::kNominal) << s.t_s;
      EXPECT_FALSE(s.fdi.isolated[heave]) << "isolated again at t = " << s.t_s;
    }
    if (k < 30000) {
      ASSERT_TRUE(sim.finish_step().ok);
    }
  }
  EXPECT_TRUE(held_throughout);
  ASSERT_TRUE(released_s);
  const double hysteresis_s = sc.fdi.clear_samples * sc.sample_period_s;
  EXPECT_GT(last_high_s, 1.49);
  EXPECT_LT(last_high_s, 1.5);
  EXPECT_NEAR(*released_s, last_high_s + hysteresis_s, 1e-9);
}

TEST(FdiText, TheFdiColumnAndTheIsolationsReadAsDocumented) {
  FdiStatus s;
  EXPECT_EQ(describe(s), "none");
  EXPECT_EQ(describe_isolated(s.isolated), "none");
  s.alarms = static_cast<std::uint16_t>(1u << residual_index(SensorId::kHeave) |
                                        1u << residual_index(SensorId::kForceRr));
  s.isolated[static_cast<int>(SensorId::kHeave)] = kIsolated;
  EXPECT_EQ(describe(s), "heave:isolated;force_rr:alarm");
  s.isolated[static_cast<int>(SensorId::kWheelRr)] = kCandidate;
  s.isolated[static_cast<int>(SensorId::kForceRr)] = kCandidate;
  EXPECT_EQ(describe(s), "heave:isolated;wheel_rr:candidate;force_rr:candidate");
  EXPECT_EQ(describe_isolated(s.isolated), "heave;wheel_rr|force_rr");
  EXPECT_EQ(describe_alarms(s.alarms), "heave;force_rr");
}

}  // namespace
}  // namespace suspftc
