// The supervisor's safe degraded mode (ftc.critical: safe) and its saturation rule: each
// degraded law for its case, `continue` as the label-only behaviour, and end to end through
// the Simulation against the passive car.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <variant>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario paper(const char* name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

constexpr std::uint16_t bit(SensorId s) {
  return static_cast<std::uint16_t>(1u << static_cast<int>(s));
}
void set(FaultMask& m, SensorId s, std::uint8_t v = kIsolated) {
  m[static_cast<int>(s)] = v;
}

FtcSupervisor supervisor(FtcCritical critical) {
  FtcConfig c;
  c.enabled = true;
  c.critical = critical;
  return FtcSupervisor(c);
}

FtcSupervisor supervisor(const ModelUncertainty& uncertainty, RebuildTolerance tolerance = {}) {
  FtcConfig c;
  c.enabled = true;
  c.rebuild_tolerance = tolerance;
  return FtcSupervisor(c, uncertainty);
}

// A corner's pair, as the detector isolates it: both candidates.
FaultMask corner(int c) {
  FaultMask m{};
  m[static_cast<int>(SensorId::kWheelFr) + c] = kCandidate;
  m[static_cast<int>(SensorId::kForceFr) + c] = kCandidate;
  return m;
}

TEST(SafeMode, ACornerWhoseWheelSensorOrLoadCellIsLostGoesPassive) {
  FtcSupervisor sup = supervisor(FtcCritical::kSafe);
  const FtcStatus st = sup.update(0.0, corner(2));
  EXPECT_EQ(st.action, FtcAction::kDegraded);
  EXPECT_EQ(st.corners_passive, 0b0100);
  EXPECT_EQ(st.degraded_sensors, bit(SensorId::kWheelRr) | bit(SensorId::kForceRr));
  EXPECT_EQ(st.critical_sensors, 0);
  EXPECT_FALSE(st.car_passive);
  EXPECT_EQ(st.axes_dropped, 0);
  EXPECT_EQ(describe(st), "corner_rr->passive");
  // The wheel sensor alone (ground truth names it) is the same law.
  FaultMask wheel{};
  set(wheel, SensorId::kWheelFl);
  EXPECT_EQ(describe(sup.update(0.1, wheel)), "corner_fl->passive");
}

TEST(SafeMode, ABodySensorWhoseRebuildDoesNotStandIsDroppedFromLayer1) {
  // Ground truth names two faults at once; the detector's word for the same sets is below.
  FtcConfig truth;
  truth.enabled = true;
  truth.source = FtcSource::kTruth;
  FtcSupervisor sup(truth);
  // Heave with pitch: the observer reads the pitch rate, the body model rebuilds pitch.
  FaultMask m{};
  set(m, SensorId::kHeave);
  set(m, SensorId::kPitch);
  FtcStatus st = sup.update(0.0, m);
  EXPECT_EQ(st.action, FtcAction::kDegraded);
  EXPECT_EQ(st.axes_dropped, 0b001);
  EXPECT_EQ(st.substituted, bit(SensorId::kPitch));
  EXPECT_EQ(describe(st), "pitch->estimate;heave->dropped");
  // Heave with a corner (the two faults at once): the observer and the body model read
  // the corner, so heave is dropped and the corner goes passive.
  m = corner(2);
  set(m, SensorId::kHeave);
  st = sup.update(0.1, m);
  EXPECT_EQ(st.axes_dropped, 0b001);
  EXPECT_EQ(st.corners_passive, 0b0100);
  EXPECT_EQ(describe(st), "corner_rr->passive;heave->dropped");
  // Roll with a corner: roll is dropped, heave and pitch are kept.
  m = corner(0);
  set(m, SensorId::kRoll);
  EXPECT_EQ(describe(sup.update(0.2, m)), "corner_fr->passive;roll->dropped");
}

// The detector isolates one fault at a time: a set across several axes, corners or LVDTs is
// its hypothesis broken (on the closed-loop matrix with the model off, a wheel gain isolated
// with roll and another corner), the floor; a corner's own pair is one unit.
TEST(SafeMode, ADetectorIsolationAcrossSeveralUnitsIsTheFloor) {
  FtcSupervisor sup = supervisor(FtcCritical::kSafe);
  ASSERT_EQ(sup.source(), FtcSource::kDetector);
  FaultMask m = corner(2);
  set(m, SensorId::kHeave);
  EXPECT_EQ(describe(sup.update(0.0, m)), "car->passive");
  m = corner(0);
  set(m, SensorId::kRoll);
  EXPECT_EQ(describe(sup.update(0.1, m)), "car->passive");
  m = {};
  set(m, SensorId::kPitch);
  set(m, SensorId::kSpoolRl);
  EXPECT_TRUE(sup.update(0.2, m).car_passive);
  // One unit each: the laws of one fault.
  EXPECT_EQ(describe(sup.update(0.3, corner(1))), "corner_fl->passive");
  m = {};
  set(m, SensorId::kSpoolRl);
  EXPECT_EQ(describe(sup.update(0.4, m)), "spool_rl->model");
}

TEST(SafeMode, TheFloorIsThePassiveCar) {
  FtcSupervisor sup = supervisor(FtcCritical::kSafe);
  // Two corners: two actuators cannot hold heave, pitch and roll.
  FaultMask two = corner(0);
  two[static_cast<int>(SensorId::kWheelRl)] = kCandidate;
  FtcStatus st = sup.update(0.0, two);
  EXPECT_TRUE(st.car_passive);
  EXPECT_EQ(st.corners_passive, 0);
  EXPECT_EQ(st.action, FtcAction::kDegraded);
  EXPECT_EQ(describe(st), "car->passive");
  // An ambiguous pattern, nothing isolated: the detector's word alone.
  st = sup.update(0.1, FaultMask{}, {}, 0, /*ambiguous=*/true);
  EXPECT_TRUE(st.car_passive);
  EXPECT_EQ(describe(st), "car->passive");
  // Every body axis lost (their rebuilds read the faulty corner).
  FaultMask all = corner(1);
  set(all, SensorId::kHeave);
  set(all, SensorId::kPitch);
  set(all, SensorId::kRoll);
  EXPECT_EQ(describe(sup.update(0.2, all)), "car->passive");
  // A rebuilt fault alone degrades nothing.
  FaultMask spool{};
  set(spool, SensorId::kSpoolRl);
  EXPECT_EQ(describe(sup.update(0.3, spool)), "spool_rl->model");
  EXPECT_EQ(sup.update(0.4, FaultMask{}).action, FtcAction::kNominal);
}

// ftc.critical: continue is the supervisor as it was before the safe mode: the same statuses,
// field by field, for every case above.
TEST(SafeMode, ContinueKeepsTheLabelOnlyStatuses) {
  FtcSupervisor sup = supervisor(FtcCritical::kContinue);
  FtcStatus st = sup.update(0.0, corner(2));
  FtcStatus expected;
  expected.action = FtcAction::kCritical;
  expected.critical_sensors = bit(SensorId::kWheelRr) | bit(SensorId::kForceRr);
  EXPECT_EQ(st, expected);
  EXPECT_EQ(describe(st), "critical:wheel_rr;critical:force_rr");
  FaultMask m{};
  set(m, SensorId::kHeave);
  set(m, SensorId::kPitch);
  st = sup.update(0.1, m);
  expected = {};
  expected.action = FtcAction::kCritical;
  expected.substituted = bit(SensorId::kPitch);
  expected.critical_sensors = bit(SensorId::kHeave);
  EXPECT_EQ(st, expected);
  // An ambiguous pattern changes nothing, as before.
  st = sup.update(0.2, FaultMask{}, {}, 0, true);
  EXPECT_EQ(st.action, FtcAction::kNominal);
  EXPECT_FALSE(st.car_passive);
}

// Saturated, not faulty: the rebuild while it lasts, where one exists and stands; a wheel sensor
// and a load cell are used as they read; never critical, never a degraded law.
TEST(SafeMode, ASaturatedReadingIsRebuiltNotTreatedAsAFault) {
  for (FtcCritical critical : {FtcCritical::kSafe, FtcCritical::kContinue}) {
    FtcSupervisor sup = supervisor(critical);
    FtcStatus st =
        sup.update(0.0, FaultMask{}, {}, bit(SensorId::kPitch) | bit(SensorId::kWheelFr));
    EXPECT_EQ(st.substituted, bit(SensorId::kPitch));
    EXPECT_EQ(st.saturated_substituted, bit(SensorId::kPitch));
    EXPECT_EQ(st.action, FtcAction::kCompensated);
    EXPECT_EQ(st.critical_sensors | st.degraded_sensors, 0);
    EXPECT_EQ(describe(st), "pitch->estimate(saturated)");
    // The body model reads the wheels: with one faulty the saturated pitch reading is kept.
    FaultMask wheel{};
    set(wheel, SensorId::kWheelRl);
    st = sup.update(0.1, wheel, {}, bit(SensorId::kPitch));
    EXPECT_EQ(st.saturated_substituted, 0);
    EXPECT_EQ(st.substituted & bit(SensorId::kPitch), 0);
    FtcSupervisor off(FtcConfig{});
    EXPECT_EQ(off.update(0.0, FaultMask{}, {}, bit(SensorId::kPitch)).action, FtcAction::kOff);
  }
}

// Body accelerations' RMS over [t0, t1] of a run.
// `isolated`: every sensor the detector isolated at some sample (bit s); `force_rr_after`: the
// largest gap between the rear-right load cell and its pressure model, over its threshold,
// from t1 - 2 s on.
Vector3 rms(const Scenario& s, double t0, double t1, bool* degraded = nullptr,
            bool* critical = nullptr, std::uint16_t* isolated = nullptr,
            double* force_rr_after = nullptr) {
  Simulation sim(s);
  Vector3 sum = Vector3::Zero();
  int n = 0;
  const std::uint64_t steps = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const Sample& x = sim.begin_step();
    if (x.t_s >= t0 - 1e-9 && x.t_s <= t1 + 1e-9) {
      sum += Vector3(x.accel.heave_m_s2, x.accel.pitch_rad_s2, x.accel.roll_rad_s2).cwiseAbs2();
      ++n;
    }
    if (degraded && x.ftc.action == FtcAction::kDegraded) *degraded = true;
    if (critical && x.ftc.action == FtcAction::kCritical) *critical = true;
    if (force_rr_after && x.t_s >= t1 - 2.0) {
      // The load cell against the pressure model, over the residual's threshold (the
      // residual itself also carries a stopped wheel sensor of the corner, at kStoppedResidual).
      const int r = residual_index(SensorId::kForceRr);
      const int rr = static_cast<int>(Corner::kRearRight);
      const double gap_pa =
          std::abs(x.y[idx::load_pressure(rr)] - sim.detector().estimates().pressure_pa[rr]);
      *force_rr_after = std::max(*force_rr_after, gap_pa / sim.detector().threshold()[r]);
    }
    for (int i = 0; isolated && i < kNumSensors; ++i) {
      if (x.fdi.isolated[i]) *isolated = static_cast<std::uint16_t>(*isolated | (1u << i));
    }
    if (k < steps && !sim.finish_step().ok) {
      ADD_FAILURE() << "integration failed at t = " << x.t_s;
      break;
    }
  }
  return (sum / n).cwiseSqrt();
}

void add_fault(Scenario& s, SensorId sensor, FaultKind kind, double at_s,
               std::optional<double> value = std::nullopt) {
  TimelineEvent e;
  e.at_s = at_s;
  FaultSpec f;
  f.sensor = sensor;
  f.kind = kind;
  f.value = value;
  e.fault = f;
  s.events.push_back(e);
}

// The rear-right wheel sensor breaking down at 10 m/s on the paper's road: with the label-only
// supervisor the car runs on worse than passive (measured 7.5x in roll); the safe mode puts
// that corner in bypass and is better than passive on every axis.
TEST(SafeMode, AWheelSensorBreakdownIsNoWorseThanPassive) {
  Scenario s = paper("active.yaml");
  s.duration_s = 3.0;
  std::get<SineRoad>(s.road).speed_m_s = 10.0;
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 3.0);
  add_fault(s, SensorId::kWheelRr, FaultKind::kBreakdown, 0.5);
  s.ftc.enabled = true;
  s.ftc.critical = FtcCritical::kContinue;
  bool critical = false;
  const Vector3 labelled = rms(s, 0.5, 3.0, nullptr, &critical);
  EXPECT_TRUE(critical);
  const Vector3 before = labelled.cwiseQuotient(floor);
  RecordProperty("labelled_vs_passive",
                 fmt::format("{:.3f} {:.3f} {:.3f}", before[0], before[1], before[2]));
  EXPECT_GT(before.maxCoeff(), 1.0) << "the case the safe mode is for";
  s.ftc.critical = FtcCritical::kSafe;
  bool degraded = false;
  std::uint16_t isolated = 0;
  double force_rr = 0.0;
  const Vector3 safe = rms(s, 0.5, 3.0, &degraded, nullptr, &isolated, &force_rr);
  EXPECT_TRUE(degraded);
  // The detector's models see the bypass as the plant does: nothing but the corner's pair is
  // ever isolated, and the healthy load cell of the passive corner agrees with the pressure
  // model (both relax to 0; a model that did not know of the bypass would integrate the valve).
  EXPECT_EQ(isolated, bit(SensorId::kWheelRr) | bit(SensorId::kForceRr));
  EXPECT_LT(force_rr, 1.0);
  const Vector3 ratio = safe.cwiseQuotient(floor);
  RecordProperty("vs_passive", fmt::format("{:.3f} {:.3f} {:.3f}", ratio[0], ratio[1], ratio[2]));
  EXPECT_LT(ratio[0], 1.0) << "zdd";
  EXPECT_LT(ratio[1], 1.0) << "thetadd";
  EXPECT_LT(ratio[2], 1.0) << "phidd";
}

// Two faults at once: a 5 mm heave offset with a rear-right wheel gain of 1.1, on the paper's
// road. Label-only, roll is 1.16x passive; the safe mode keeps it below passive (0.09x).
TEST(SafeMode, HeaveOffsetWithAWheelGainIsNoWorseThanPassiveInRoll) {
  Scenario s = paper("active.yaml");
  s.duration_s = 3.0;
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 3.0);
  add_fault(s, SensorId::kHeave, FaultKind::kOffset, 0.5, 5e-3);
  add_fault(s, SensorId::kWheelRr, FaultKind::kGain, 0.5, 1.1);
  s.ftc.enabled = true;
  const Vector3 safe = rms(s, 0.5, 3.0);
  RecordProperty("roll_vs_passive", fmt::format("{:.3f}", safe[2] / floor[2]));
  EXPECT_LT(safe[2] / floor[2], 1.0);
}

// A pitch gyro whose range the body's pitch exceeds: the controller reads the body model's
// pitch while the reading is clipped, the status says so, and nothing is critical or degraded.
TEST(SafeMode, ASaturatedPitchReadingIsSubstitutedAndNothingIsCritical) {
  Scenario s = paper("active.yaml");
  s.duration_s = 1.5;
  s.ftc.enabled = true;
  s.sensor_ranges[static_cast<int>(SensorId::kPitch)].limit[0] = 2e-3;  // rad
  Simulation sim(s);
  int saturated = 0, rebuilt = 0;
  const std::uint64_t steps = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const Sample& x = sim.begin_step();
    ASSERT_NE(x.ftc.action, FtcAction::kCritical) << "t = " << x.t_s;
    ASSERT_NE(x.ftc.action, FtcAction::kDegraded) << "t = " << x.t_s;
    if (x.saturated_sensors & bit(SensorId::kPitch)) {
      ++saturated;
      ASSERT_TRUE(x.ftc.substituted & bit(SensorId::kPitch)) << "t = " << x.t_s;
      EXPECT_NE(x.y_ctrl[idx::kPitch], x.y[idx::kPitch]) << "t = " << x.t_s;
      if (x.fdi.isolated[static_cast<int>(SensorId::kPitch)] == 0) {
        ++rebuilt;
        EXPECT_TRUE(x.ftc.saturated_substituted & bit(SensorId::kPitch));
        EXPECT_NE(describe(x.ftc).find("pitch->estimate(saturated)"), std::string::npos);
      }
    } else {
      EXPECT_FALSE(x.ftc.saturated_substituted & bit(SensorId::kPitch)) << "t = " << x.t_s;
    }
    if (k < steps) {
      ASSERT_TRUE(sim.finish_step().ok);
    }
  }
  EXPECT_GT(saturated, 100);
  EXPECT_GT(rebuilt, 0);
}

TEST(SafeMode, ABadCriticalSettingIsAClearError) {
  try {
    parse_scenario("ftc: {critical: stop}\n", "bad.yaml");
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ftc.critical"), std::string::npos) << what;
    EXPECT_NE(what.find("safe"), std::string::npos) << what;
    EXPECT_NE(what.find("continue"), std::string::npos) << what;
  }
  EXPECT_EQ(parse_scenario("ftc: {critical: continue}\n", "ok.yaml").ftc.critical,
            FtcCritical::kContinue);
  EXPECT_EQ(parse_scenario("ftc: {enabled: true}\n", "ok.yaml").ftc.critical, FtcCritical::kSafe);
}

// Under a declared model uncertainty the rebuilds whose models it reaches do not stand (by
// default), and a fault they would have covered is one no rebuild covers: its axis dropped.
TEST(SafeMode, UnderADeclaredModelUncertaintyTheObserverAndTheBodyModelDoNotStand) {
  ModelUncertainty u{};
  u[ParamGroup::kDampers] = 0.05;
  FaultMask heave{}, roll{}, spool{};
  set(heave, SensorId::kHeave);
  set(roll, SensorId::kRoll);
  set(spool, SensorId::kSpoolRr);
  {
    FtcSupervisor exact = supervisor(ModelUncertainty{});
    EXPECT_TRUE(exact.observer_stands() && exact.body_model_stands() && exact.spool_model_stands());
    EXPECT_EQ(describe(exact.update(0.0, heave)), "heave->observer");
    EXPECT_EQ(describe(exact.update(0.1, roll)), "roll->estimate");
  }
  FtcSupervisor sup = supervisor(u);
  EXPECT_FALSE(sup.observer_stands());
  EXPECT_FALSE(sup.body_model_stands());
  EXPECT_TRUE(sup.spool_model_stands()) << "hydraulics are not declared off, and by default the "
                                           "spool model stands at any uncertainty";
  FtcStatus st = sup.update(0.0, heave);
  EXPECT_EQ(describe(st), "heave->dropped");
  EXPECT_EQ(st.substituted, 0);
  EXPECT_EQ(describe(sup.update(0.1, roll)), "roll->dropped");
  EXPECT_EQ(describe(sup.update(0.2, spool)), "spool_rr->model");
  // A tolerance at the declared fraction lets the rebuild stand again; hydraulics declared
  // beyond the spool model's tolerance put the corner in bypass.
  u[ParamGroup::kHydraulics] = 0.1;
  FtcSupervisor tolerant = supervisor(u, RebuildTolerance{0.05, 0.05, 0.05});
  EXPECT_EQ(describe(tolerant.update(0.0, heave)), "heave->observer");
  EXPECT_EQ(describe(tolerant.update(0.1, roll)), "roll->estimate");
  EXPECT_EQ(describe(tolerant.update(0.2, spool)), "corner_rr->passive");
}

TEST(SafeMode, ARebuildToleranceIsReadAndABadOneIsAClearError) {
  const Scenario s = parse_scenario(
      "ftc: {rebuild_tolerance: {observer: 0.02, body_model: 0.1, spool_model: 0.5}}\n", "ok.yaml");
  EXPECT_EQ(s.ftc.rebuild_tolerance, (RebuildTolerance{0.02, 0.1, 0.5}));
  EXPECT_EQ(parse_scenario("ftc: {enabled: true}\n", "ok.yaml").ftc.rebuild_tolerance,
            RebuildTolerance{});
  for (const auto& [text, key] :
       {std::pair{"ftc: {rebuild_tolerance: {observer: 1.5}}\n", "ftc.rebuild_tolerance.observer"},
        std::pair{"ftc: {rebuild_tolerance: {body_model: -0.1}}\n",
                  "ftc.rebuild_tolerance.body_model"},
        std::pair{"ftc: {rebuild_tolerance: {wheel: 0.1}}\n", "ftc.rebuild_tolerance"}}) {
    try {
      parse_scenario(text, "bad.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::exception& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(key), std::string::npos) << what;
    }
  }
}

// A roll gyro drifting (0.01 rad/s from 0.5 s) on a car whose model is 10 % light, the model
// declared 10 % uncertain, the detector as the source. Trusting the body model's roll (what
// a tolerance of 10 % does, and what the supervisor did before it weighed the uncertainty)
// runs the car far worse than passive (measured 8.9x in roll over [0.5, 4] s); by default
// the roll axis is dropped and every axis stays below passive.
TEST(SafeMode, ARollDriftOnAModelTenPercentOffIsNoWorseThanPassive) {
  Scenario s = paper("active.yaml");
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 4.0);
  s.model_error[ParamGroup::kMasses] = -0.1;
  for (auto& f : s.model_uncertainty.fraction) f = 0.1;
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kDetector;
  add_fault(s, SensorId::kRoll, FaultKind::kDrift, 0.5, 0.01);
  Scenario trusting = s;
  trusting.ftc.rebuild_tolerance.body_model = 0.1;
  const Vector3 trusted = rms(trusting, 0.5, 4.0).cwiseQuotient(floor);
  RecordProperty("trusted_vs_passive",
                 fmt::format("{:.3f} {:.3f} {:.3f}", trusted[0], trusted[1], trusted[2]));
  EXPECT_GT(trusted.maxCoeff(), 1.0) << "the case the tolerance is for";
  bool degraded = false;
  const Vector3 safe = rms(s, 0.5, 4.0, &degraded).cwiseQuotient(floor);
  RecordProperty("vs_passive", fmt::format("{:.3f} {:.3f} {:.3f}", safe[0], safe[1], safe[2]));
  EXPECT_TRUE(degraded);
  EXPECT_LT(safe.maxCoeff(), 1.0);
}

// An LVDT breaking down (front right, from 0.5 s) on a car whose model's hydraulics are 10 %
// off (alpha, leakage, gamma and tau alike; each sign), declared 10 % uncertain, the detector
// as the source: the spool model stands in for the LVDT. Open loop (no pull by the pressure)
// a 10 % error of tau is 10 % of the lag's feed-forward: with the model's hydraulics 10 % high
// the corner runs away (measured 1.51x passive in roll; 0.13x with them 10 % low). Corrected
// by its load cell through the orifice (fdi.spool_from_pressure_s), the car runs as the
// fault-free one does (measured within 0.05 % on every axis, either sign; bounded at 3 %).
TEST(SafeMode, AnLvdtLostOnAModelWithItsHydraulicsOffIsCorrectedByItsPressure) {
  Scenario s = paper("active.yaml");
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 4.0);
  for (auto& f : s.model_uncertainty.fraction) f = 0.1;
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kDetector;
  for (const double error : {0.1, -0.1}) {
    SCOPED_TRACE(fmt::format("hydraulics {:+}", error));
    Scenario healthy = s;
    healthy.model_error[ParamGroup::kHydraulics] = error;
    const Vector3 fault_free = rms(healthy, 0.5, 4.0);
    Scenario lost = healthy;
    add_fault(lost, SensorId::kSpoolFr, FaultKind::kBreakdown, 0.5);
    Scenario open_loop = lost;
    open_loop.fdi.spool_from_pressure_s = 0.0;
    const Vector3 drifted = rms(open_loop, 0.5, 4.0).cwiseQuotient(floor);
    RecordProperty(fmt::format("open_loop_vs_passive_{:+}", error),
                   fmt::format("{:.3f} {:.3f} {:.3f}", drifted[0], drifted[1], drifted[2]));
    if (error > 0.0) {
      EXPECT_GT(drifted.maxCoeff(), 1.0) << "the case the correction is for";
    }
    const Vector3 corrected = rms(lost, 0.5, 4.0);
    const Vector3 vs_fault_free = corrected.cwiseQuotient(fault_free);
    RecordProperty(
        fmt::format("corrected_vs_fault_free_{:+}", error),
        fmt::format("{:.4f} {:.4f} {:.4f}", vs_fault_free[0], vs_fault_free[1], vs_fault_free[2]));
    EXPECT_LT(corrected.cwiseQuotient(floor).maxCoeff(), 1.0);
    EXPECT_LT((vs_fault_free - Vector3::Ones()).cwiseAbs().maxCoeff(), 0.03);
  }
}

// The floor through the Simulation: two corners' wheel sensors break down for 1 s (ground
// truth). The whole car is passive while they last (no actuator force at all), better than
// passive over the run, and the cascade engages again once they end.
TEST(SafeMode, TwoCornersMakeTheCarPassiveUntilTheFaultsEnd) {
  Scenario s = paper("active.yaml");
  s.duration_s = 2.5;
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 2.5);
  for (SensorId w : {SensorId::kWheelFr, SensorId::kWheelRl}) {
    add_fault(s, w, FaultKind::kBreakdown, 0.5);
    s.events.back().fault->duration_s = 1.0;
  }
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kTruth;
  Simulation sim(s);
  int passive_samples = 0, engaged_after = 0;
  const std::uint64_t steps = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const Sample& x = sim.begin_step();
    const bool during = x.t_s >= 0.5 - 1e-9 && x.t_s < 1.5 - 1e-9;
    ASSERT_EQ(x.ftc.car_passive, during) << "t = " << x.t_s;
    if (during) {
      EXPECT_EQ(describe(x.ftc), "car->passive");
      // From the sample after the switch: the held input is the passive car's.
      if (x.t_s > 0.5001) {
        EXPECT_EQ(x.actuator_force_n, Vector4::Zero()) << "t = " << x.t_s;
        ++passive_samples;
      }
    } else if (x.t_s > 2.0 && x.actuator_force_n.cwiseAbs().maxCoeff() > 100.0) {
      ++engaged_after;
    }
    if (k < steps) {
      ASSERT_TRUE(sim.finish_step().ok) << "t = " << x.t_s;
    }
  }
  EXPECT_GT(passive_samples, 9000);
  EXPECT_GT(engaged_after, 1000) << "the cascade took over again";
  const Vector3 ratio = rms(s, 0.5, 2.5).cwiseQuotient(floor);
  EXPECT_LT(ratio.maxCoeff(), 1.0);
}

// Layer 1's degraded law: a dropped axis gets no demand, the others theirs unchanged; a corner's
// lost readings take the full law's equivalent control out (it reads every wheel sensor).
TEST(SafeMode, ADroppedAxisGetsNoDemandAndTheOthersKeepTheirs) {
  Scenario s = paper("active.yaml");
  const Plant plant(s.plant);
  SmcCascade smc(plant, s.smc);
  State y = State::Zero();
  y[idx::kHeaveVelocity] = 0.01;
  y[idx::kPitchRate] = -0.01;
  y[idx::kRollRate] = 0.01;
  auto wrench = [&](const Vector4& pd) {
    return Vector3(pd.sum(), plant.lever_x_m().dot(pd), plant.lever_y_m().dot(pd));
  };
  const Vector3 healthy = wrench(smc.desired_pressures_pa(y));
  ASSERT_GT(std::abs(healthy[0]), 1e3);
  smc.set_layer1_degradation(0b001, false);
  const Vector3 dropped = wrench(smc.desired_pressures_pa(y));
  EXPECT_NEAR(dropped[0], 0.0, 1e-6 * std::abs(healthy[0]));
  EXPECT_NEAR(dropped[1], healthy[1], 1e-9 * std::abs(healthy[1]));
  EXPECT_NEAR(dropped[2], healthy[2], 1e-9 * std::abs(healthy[2]));
  // The full law with a wheel reading lost is the paper's law.
  s.smc.layer1_law = SmcGains::Layer1Law::kFull;
  SmcCascade full(plant, s.smc);
  y[idx::unsprung_velocity(0)] = 0.5;  // a faulty front-right wheel reading
  y[idx::kHeave] = 0.01;
  full.set_layer1_degradation(0, true);
  SmcGains paper_gains = s.smc;
  paper_gains.layer1_law = SmcGains::Layer1Law::kPaper;
  SmcCascade reference(plant, paper_gains);
  EXPECT_EQ(full.desired_pressures_pa(y), reference.desired_pressures_pa(y));
  full.set_layer1_degradation(0, false);
  EXPECT_NE(full.desired_pressures_pa(y), reference.desired_pressures_pa(y));
}

// A closed-loop run with fault tolerance on, the detector's isolations, the model `error` off
// in one group and 10 % declared: the body accelerations' RMS over [0.5 s, end] against the
// passive car's, and every sensor isolated at some sample.
std::string describe_isolated_bits(std::uint16_t bits) {
  std::string out;
  for (int i = 0; i < kNumSensors; ++i) {
    if (bits & (1u << i)) out += (out.empty() ? "" : ";") + std::string(kSensorNames[i]);
  }
  return out.empty() ? "none" : out;
}

struct FaultRun {
  Vector3 vs_passive;
  std::uint16_t isolated = 0;
};
FaultRun run_fault(SensorId sensor, FaultKind kind, std::optional<double> value,
                   std::optional<std::pair<ParamGroup, double>> error) {
  Scenario s = paper("active.yaml");
  Scenario passive = s;
  passive.initial_mode = ControllerMode::kPassive;
  const Vector3 floor = rms(passive, 0.5, 4.0);
  for (auto& f : s.model_uncertainty.fraction) f = 0.1;
  if (error) s.model_error[error->first] = error->second;
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kDetector;
  add_fault(s, sensor, kind, 0.5, value);
  FaultRun r;
  r.vs_passive = rms(s, 0.5, 4.0, nullptr, nullptr, &r.isolated).cwiseQuotient(floor);
  return r;
}

// A wheel sensor stuck at its last reading, on the model the closed-loop robustness campaign
// uses (`closed-loop-10`): before the frozen-reading rule covered noise-free wheel sensors,
// the stuck reading moved the body model first, roll was isolated and dropped, then heave,
// and the car was 1.12x passive in roll (exact model) and 1.16x (springs +10 %). A repeated
// reading while the body moves is now the wheel's own: its corner goes passive at once.
// Measured 0.39x passive (exact) and 0.39x (springs +10 %); bound 0.8x, about twice that.
TEST(SafeMode, AStuckWheelSensorIsIsolatedToItsCornerOnAnUncertainModel) {
  for (const auto& error : {std::optional<std::pair<ParamGroup, double>>{},
                            std::optional{std::pair{ParamGroup::kSprings, 0.1}}}) {
    SCOPED_TRACE(error ? "springs +10 %" : "exact model");
    const FaultRun r = run_fault(SensorId::kWheelFl, FaultKind::kStuck, std::nullopt, error);
    RecordProperty(
        error ? "vs_passive_springs" : "vs_passive_exact",
        fmt::format("{:.3f} {:.3f} {:.3f}", r.vs_passive[0], r.vs_passive[1], r.vs_passive[2]));
    EXPECT_EQ(r.isolated, bit(SensorId::kWheelFl) | bit(SensorId::kForceFl));
    EXPECT_LT(r.vs_passive.maxCoeff(), 0.8);
  }
}

// A load cell at half its gain, with the hydraulics 10 % off: its own residual's threshold
// carries that uncertainty, so the body residuals alarm first (roll). They lie along the
// front-left corner's direction, and the corner is isolated from them: 0.39x passive. Read as
// a roll fault (the rule before the directional one), roll was dropped, then the car went
// passive, 1.02x passive in roll. Bound 0.8x, about twice the measured figure.
TEST(SafeMode, ALoadCellGainIsIsolatedToItsCornerByTheBodyResidualsDirection) {
  const FaultRun r = run_fault(SensorId::kForceFl, FaultKind::kGain, 0.5,
                               std::pair{ParamGroup::kHydraulics, -0.1});
  RecordProperty("vs_passive", fmt::format("{:.3f} {:.3f} {:.3f}", r.vs_passive[0], r.vs_passive[1],
                                           r.vs_passive[2]));
  EXPECT_EQ(r.isolated, bit(SensorId::kWheelFl) | bit(SensorId::kForceFl));
  EXPECT_LT(r.vs_passive.maxCoeff(), 0.8);
}

// The directional rule must not take a body sensor's own fault for a corner's: a roll offset
// with the springs 10 % off (the model error that puts the most of the heave and pitch
// residuals beside roll's) stays the roll sensor's, and roll is dropped (0.98x passive, roll
// being then the passive car's). A slow roll drift on the same model is where the rule errs:
// it alarms at 1.26 s with the model error's heave and pitch parts within 15 degrees of the
// front-left corner's direction, and that corner is isolated instead. The corner's passive
// damper and the reallocation then make it 0.34x passive (roll dropped: 0.85x), so the
// mistake costs nothing here; docs/safe-mode.md lists it among the limits.
TEST(SafeMode, ARollOffsetStaysTheRollSensorsBesideTheCornersDirections) {
  const FaultRun offset =
      run_fault(SensorId::kRoll, FaultKind::kOffset, 0.01, std::pair{ParamGroup::kSprings, 0.1});
  EXPECT_EQ(offset.isolated, bit(SensorId::kRoll));
  EXPECT_LT(offset.vs_passive.maxCoeff(), 1.0);
  const FaultRun drift =
      run_fault(SensorId::kRoll, FaultKind::kDrift, 0.01, std::pair{ParamGroup::kSprings, 0.1});
  RecordProperty("drift_isolated", describe_isolated_bits(drift.isolated));
  EXPECT_LT(drift.vs_passive.maxCoeff(), 0.7) << "measured 0.34x: twice that";
}

// A dropped axis reads nothing of its sensor. A roll sensor at 1.665 times its reading, with an
// uncertainty declared (so the body model's rebuild does not stand and roll is dropped), drove
// roll to 7.4x passive in the random-fault campaign with the whole model off
// (`monte-carlo-10`), and to 9.0x here from 0.5 s: the roll demand was dropped, but the
// corners' valve laws went on reading the live, wrong roll rate. Read as 0, as a broken roll
// sensor is: 0.22x passive in roll, against the breakdown's 0.27x. Bound: below passive, and
// at most 1.2x the breakdown's roll.
TEST(SafeMode, ADroppedAxisReadsNothingOfItsSensor) {
  const FaultRun gain = run_fault(SensorId::kRoll, FaultKind::kGain, 1.665, std::nullopt);
  const FaultRun broken =
      run_fault(SensorId::kRoll, FaultKind::kBreakdown, std::nullopt, std::nullopt);
  RecordProperty("gain_vs_passive", fmt::format("{:.3f} {:.3f} {:.3f}", gain.vs_passive[0],
                                                gain.vs_passive[1], gain.vs_passive[2]));
  EXPECT_EQ(gain.isolated, bit(SensorId::kRoll));
  EXPECT_LT(gain.vs_passive.maxCoeff(), 1.0);
  EXPECT_LT(gain.vs_passive[2], 1.2 * broken.vs_passive[2]);
}

// The frozen-reading rule on noise-free sensors reads a repeat only while the motion goes on.
// On a symmetric road the roll is exactly 0 at every sample, and so is its sensor's reading:
// that is an axis at rest, not a stopped sensor. No alarm, with the model's uncertainty
// declared (the pulled body model) and without.
TEST(FrozenReading, ARollOfExactlyZeroOnASymmetricRoadIsNoFault) {
  for (const double declared : {0.0, 0.1}) {
    SCOPED_TRACE(fmt::format("uncertainty {}", declared));
    Scenario s = paper("active.yaml");
    s.duration_s = 2.0;
    auto& road = std::get<SineRoad>(s.road);
    road.amplitude_m = {0.1, 0.1, 0.1, 0.1};
    for (auto& f : s.model_uncertainty.fraction) f = declared;
    s.ftc.enabled = true;
    s.ftc.source = FtcSource::kDetector;
    Simulation sim(s);
    int repeated = 0, alarms = 0;
    double last_roll = std::nan("");
    const std::uint64_t steps = sim.steps_for(s.duration_s);
    for (std::uint64_t k = 0; k <= steps; ++k) {
      const Sample& x = sim.begin_step();
      if (x.y[idx::kRoll] == last_roll) ++repeated;
      last_roll = x.y[idx::kRoll];
      if (x.fdi.alarms) ++alarms;
      ASSERT_TRUE(k == steps || sim.finish_step().ok);
    }
    EXPECT_EQ(repeated, static_cast<int>(steps)) << "the roll reading repeats at every sample";
    EXPECT_EQ(alarms, 0);
  }
}

// And a noise-free sensor that stops while the car moves is caught within a few samples: a
// heave sensor stuck at 1 s on the paper's road with no uncertainty declared (the open-loop
// models of the paper's own setting) is isolated before 1.001 s (kFrozenSamples 3 plus
// hold_samples 5 and isolation_samples 5: 13 samples, 1.3 ms).
TEST(FrozenReading, ANoiseFreeBodySensorThatStopsWhileTheCarMovesIsIsolatedAtOnce) {
  Scenario s = paper("active.yaml");
  s.duration_s = 1.1;
  add_fault(s, SensorId::kHeave, FaultKind::kStuck, 1.0);
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kDetector;
  Simulation sim(s);
  double isolated_at_s = std::nan("");
  const std::uint64_t steps = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const Sample& x = sim.begin_step();
    if (std::isnan(isolated_at_s) && x.fdi.isolated[static_cast<int>(SensorId::kHeave)])
      isolated_at_s = x.t_s;
    ASSERT_TRUE(k == steps || sim.finish_step().ok);
  }
  EXPECT_GE(isolated_at_s, 1.0);
  EXPECT_LE(isolated_at_s, 1.0 + 14 * 1e-4);
}

}  // namespace
}  // namespace suspftc
