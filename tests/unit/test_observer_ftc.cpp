// The sliding-mode heave observer, the fault-tolerance supervisor and the paper's claims
// for Figs. 6-9, on the paper's scenarios.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <vector>

#include "paper_claims.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario paper(const char* name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

TEST(ObserverGains, PolePlacementMatchesTheReferenceTable) {
  // The pole-placement table of docs/model-reference.md §6 (poles -> p = h17/h20, q = h18/h20,
  // from the reduced error dynamics with set A's constants, §8), computed here from the
  // parameter struct.
  const HeavePitchConstants c = heave_pitch_constants(VehicleParams{});
  struct Row {
    double pole, p, q;
  };
  for (const Row& r : {Row{-10, 1.181, 0.343}, Row{-20, 1.937, 21.22}, Row{-30, 2.277, 55.89},
                       Row{-50, 1.710, 166.6}}) {
    ObserverConfig cfg;
    cfg.poles_per_s = {r.pole, r.pole};
    const ObserverGains g = place_observer_poles(c, cfg);
    EXPECT_NEAR(g.p, r.p, 2e-3) << "pole " << r.pole;
    EXPECT_NEAR(g.q, r.q, 0.01 * std::abs(r.q) + 2e-3) << "pole " << r.pole;
  }
  // The defaults, §6's suggestion: poles at -20, h20 = 5 rad/s^2, so h17 = h20 p = 5 x 1.937
  // = 9.68 m/s and h18 = h20 q = 5 x 21.22 = 106.1 m/s^2 (§6 rounds it to 106).
  ObserverConfig cfg;
  const ObserverGains g = place_observer_poles(c, cfg);
  EXPECT_NEAR(g.h17_m_s, 5 * 1.937, 0.01);
  EXPECT_NEAR(g.h18_m_s2, 5 * 21.22, 0.2);
}

TEST(ObserverGains, ReducedErrorDynamicsHaveThePlacedPoles) {
  // Independent check: build the reduced error matrix of eqs. (13)-(14) and take its
  // eigenvalues, for unequal poles too.
  const HeavePitchConstants c = heave_pitch_constants(VehicleParams{});
  ObserverConfig cfg;
  cfg.poles_per_s = {-15.0, -35.0};
  const ObserverGains g = place_observer_poles(c, cfg);
  Eigen::Matrix2d a;
  a << -c.pitch_stiffness_coupling_per_m_s2 * g.p, 1.0 - c.pitch_damping_coupling_per_m_s * g.p,
      -(c.stiffness_over_mass_per_s2 + c.pitch_stiffness_coupling_per_m_s2 * g.q),
      -(c.damping_over_mass_per_s + c.pitch_damping_coupling_per_m_s * g.q);
  const double tr = a.trace(), det = a.determinant();
  EXPECT_NEAR(tr, -50.0, 1e-9);
  EXPECT_NEAR(det, 525.0, 1e-9);
}

TEST(ObserverGains, BadConfigurationIsRefusedNamingTheField) {
  const HeavePitchConstants c = heave_pitch_constants(VehicleParams{});
  ObserverConfig cfg;
  cfg.poles_per_s = {-20.0, 5.0};
  try {
    place_observer_poles(c, cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("observer.poles_per_s[1]"), std::string::npos) << e.what();
  }
  cfg = {};
  cfg.sigma_rad_s = std::nan("");
  EXPECT_THROW(place_observer_poles(c, cfg), std::invalid_argument);
}

struct Recording {
  std::vector<double> t, zdd, phdd, z, zd, zhat, zdhat;
  std::vector<FtcStatus> ftc;
  std::vector<SimEvent> events;
};

Recording run(const Scenario& s) {
  Simulation sim(s);
  Recording r;
  const std::uint64_t n = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& x = sim.begin_step();
    for (const SimEvent& e : sim.events()) r.events.push_back(e);
    r.t.push_back(x.t_s);
    r.zdd.push_back(x.accel.heave_m_s2);
    r.phdd.push_back(x.accel.roll_rad_s2);
    r.z.push_back(x.x[idx::kHeave]);
    r.zd.push_back(x.x[idx::kHeaveVelocity]);
    r.zhat.push_back(x.estimate.z_m);
    r.zdhat.push_back(x.estimate.zd_m_s);
    r.ftc.push_back(x.ftc);
    if (k < n && !sim.finish_step().ok) {
      ADD_FAILURE() << "integration failed at t = " << x.t_s;
      break;
    }
  }
  return r;
}

double rms(const std::vector<double>& v, const std::vector<double>& t, double t0, double t1) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (t[i] >= t0 && t[i] <= t1) {
      s += v[i] * v[i];
      ++n;
    }
  }
  return std::sqrt(s / n);
}

// The paper's runs, computed once for the suite.
class PaperFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    passive_ = new Recording(run(paper("passive.yaml")));
    active_ = new Recording(run(paper("active.yaml")));
  }
  static void TearDownTestSuite() {
    delete passive_;
    delete active_;
  }
  static Recording* passive_;
  static Recording* active_;
};
Recording* PaperFaults::passive_ = nullptr;
Recording* PaperFaults::active_ = nullptr;

TEST_F(PaperFaults, Fig6HeaveSensorBreakdownAtLeastDoublesHeaveAcceleration) {
  // Measured 3.38x fault-free (paper_claims.hpp); the reference's K1 = 4 gives 0.53x, the
  // fault improving heave, which this bound fails.
  const Recording f = run(paper("heave-fault.yaml"));
  const double ratio = rms(f.zdd, f.t, 0.5, 4.0) / rms(active_->zdd, active_->t, 0.5, 4.0);
  RecordProperty("heave_rms_ratio_fault_over_fault_free", std::to_string(ratio));
  EXPECT_GE(ratio, paper_claims::kFig6RatioMin);
  // Before the fault the two runs are the same car.
  EXPECT_DOUBLE_EQ(f.zdd[4999], active_->zdd[4999]);
}

double peak(const std::vector<double>& v, const std::vector<double>& t, double t0, double t1) {
  double p = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (t[i] >= t0 && t[i] <= t1) p = std::max(p, std::abs(v[i]));
  }
  return p;
}

TEST_F(PaperFaults, Fig7ForceSensorBreakdownMakesRollWorseThanPassive) {
  // The paper: the effect of the fr load-cell breakdown on roll "is even worse than the
  // passive suspension". Its Fig. 7 is a time history, so the metric is the trace's amplitude
  // after the fault: peak |phidd| over 0.5-4 s, measured 1.216x passive, asserted > 1 as
  // the paper words it. On RMS the claim is NOT reproduced (0.836x passive): that ratio is
  // held at >= 0.8 so that a regression shows (K1 = 4: 0.68x; its peak, 1.16x, would pass),
  // and the report says "not reproduced".
  namespace pc = paper_claims;
  const Recording f = run(paper("force-fault.yaml"));
  const double peak_ratio =
      peak(f.phdd, f.t, 0.5, 4.0) / peak(passive_->phdd, passive_->t, 0.5, 4.0);
  const double ratio = rms(f.phdd, f.t, 0.5, 4.0) / rms(passive_->phdd, passive_->t, 0.5, 4.0);
  const double vs_fault_free =
      rms(f.phdd, f.t, 0.5, 4.0) / rms(active_->phdd, active_->t, 0.5, 4.0);
  RecordProperty("roll_peak_ratio_fault_over_passive", std::to_string(peak_ratio));
  RecordProperty("roll_rms_ratio_fault_over_passive", std::to_string(ratio));
  EXPECT_GT(peak_ratio, pc::kFig7PeakRatioMin);
  EXPECT_GE(ratio, pc::kFig7RmsRatioMin);
  EXPECT_GT(vs_fault_free, pc::kFig7VsFaultFreeMin);  // "hardly damaged": measured 10.3x
}

TEST_F(PaperFaults, Fig7OverK1ThePeakIsWorseThanPassiveEverywhereTheRmsOnlyFromK1Of10) {
  // The paper's claim, "even worse than the passive suspension", on both metrics across the
  // layer-1 gain (paper_claims.hpp has the measured sweep): the peak holds at every K1; the
  // RMS does not up to K1 = 8 and does from K1 = 10. The report's Fig. 7 lines and the K1
  // table say exactly this; if the sweep moves, this fails and they must change with it.
  namespace pc = paper_claims;
  const double passive_peak = peak(passive_->phdd, passive_->t, 0.5, 4.0);
  const double passive_rms = rms(passive_->phdd, passive_->t, 0.5, 4.0);
  for (const double k1 : pc::kFig7SweepK1) {
    Scenario s = paper("force-fault.yaml");
    s.smc.k1 = Vector3::Constant(k1);
    const Recording f = run(s);
    const double peak_ratio = peak(f.phdd, f.t, 0.5, 4.0) / passive_peak;
    const double rms_ratio = rms(f.phdd, f.t, 0.5, 4.0) / passive_rms;
    std::printf("Fig. 7, K1 = %g: roll 0.5-4 s over passive, peak %.3f, RMS %.3f\n", k1, peak_ratio,
                rms_ratio);
    EXPECT_GT(peak_ratio, 1.0) << "K1 = " << k1;
    if (k1 < pc::kFig7RmsWorseFromK1) {
      EXPECT_LT(rms_ratio, 1.0) << "K1 = " << k1 << ": the RMS claim now holds; say so";
    } else {
      EXPECT_GT(rms_ratio, 1.0) << "K1 = " << k1;
    }
  }
}

TEST(PaperObserver, Fig8EstimateConvergesFromANonZeroInitialError) {
  const Scenario s = paper("observer.yaml");
  ASSERT_NE(s.observer.initial_z_hat_m, 0.0);
  ASSERT_NE(s.observer.initial_zd_hat_m_s, 0.0);
  const Recording r = run(s);
  // A real initial error that the observer must remove.
  EXPECT_GT(std::abs(r.zhat[0] - r.z[0]), 0.04);
  double ez = 0, ezd = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] < 0.5) continue;  // "after 0.5 s, and staying there"
    ez = std::max(ez, std::abs(r.zhat[i] - r.z[i]));
    ezd = std::max(ezd, std::abs(r.zdhat[i] - r.zd[i]));
  }
  RecordProperty("max_z_error_after_0p5_m", std::to_string(ez));
  RecordProperty("max_zd_error_after_0p5_m_s", std::to_string(ezd));
  // Measured 1.48e-5 m and 2.74e-4 m/s; bounds 2-3x that (paper_claims.hpp).
  EXPECT_LT(ez, paper_claims::kFig8ZErrorMax_m);
  EXPECT_LT(ezd, paper_claims::kFig8ZdErrorMax_m_s);
}

TEST_F(PaperFaults, Fig9CompensationReturnsHeaveToFaultFree) {
  // Measured 1.0015x fault-free; the bound is +-0.005 (paper_claims.hpp), 3x the deviation.
  const Recording c = run(paper("heave-fault-ftc.yaml"));
  const double ratio = rms(c.zdd, c.t, 1.0, 4.0) / rms(active_->zdd, active_->t, 1.0, 4.0);
  RecordProperty("heave_rms_ratio_compensated_over_fault_free", std::to_string(ratio));
  EXPECT_NEAR(ratio, 1.0, paper_claims::kFig9RatioTolerance);
  // The switch to the estimate is an event at the fault instant (zero detection delay).
  bool switched = false;
  for (const SimEvent& e : c.events) {
    if (e.type == SimEvent::Type::kFtcChanged && e.ftc.heave_substituted) {
      EXPECT_EQ(e.step, 5000u);
      switched = true;
    }
  }
  EXPECT_TRUE(switched);
}

TEST(Supervisor, DetectionDelayPostponesTheSubstitution) {
  Scenario s = paper("heave-fault-ftc.yaml");
  s.duration_s = 0.7;
  s.ftc.detection_delay_s = 0.05;
  const Recording r = run(s);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const bool expected = r.t[i] >= 0.55 - 1e-9;
    ASSERT_EQ(r.ftc[i].heave_substituted, expected) << "t = " << r.t[i];
  }
}

TEST(Supervisor, ForceSensorFaultIsCriticalAndNotCompensated) {
  Scenario s = paper("force-fault.yaml");
  s.duration_s = 0.6;
  s.ftc.enabled = true;
  const Recording r = run(s);
  const FtcStatus& last = r.ftc.back();
  EXPECT_EQ(last.action, FtcAction::kCritical);
  EXPECT_FALSE(last.heave_substituted);
  EXPECT_EQ(last.critical_sensors, 1u << static_cast<int>(SensorId::kForceFr));
  EXPECT_EQ(describe(last), "critical:force_fr");
}

FtcConfig truth_config() {
  FtcConfig c;
  c.enabled = true;
  c.source = FtcSource::kTruth;
  return c;
}

// Ground truth as the source: two faults at once are two faults (the detector's isolation
// across several units is the floor instead, tests/unit/test_safe_mode.cpp).
TEST(Supervisor, HeaveFaultIsNotRebuiltWhenAnObserverInputIsFaultyToo) {
  FtcSupervisor sup(truth_config());
  FaultMask m{};
  m[static_cast<int>(SensorId::kHeave)] = 1;
  EXPECT_EQ(sup.update(0.0, m).action, FtcAction::kHeaveObserver);
  m[static_cast<int>(SensorId::kPitch)] = 1;  // the observer reads the pitch rate
  const FtcStatus st = sup.update(0.1, m);
  EXPECT_FALSE(st.heave_substituted);
  // Not rebuilt: the safe mode's degraded law, no heave demand (tests/unit/test_safe_mode.cpp).
  EXPECT_EQ(st.action, FtcAction::kDegraded);
  EXPECT_EQ(describe(st), "pitch->estimate;heave->dropped");
  m[static_cast<int>(SensorId::kPitch)] = 0;
  m[static_cast<int>(SensorId::kSpoolFr)] = 1;  // spools do not enter the observer
  EXPECT_TRUE(sup.update(0.2, m).heave_substituted);
  FtcConfig disabled;
  FtcSupervisor off(disabled);
  EXPECT_EQ(off.update(0.0, m).action, FtcAction::kOff);
}

// Each rebuild and what it reads: pitch and roll from the body model (wheels, load cells), an
// LVDT from the spool model (no sensor); wheels and load cells have none.
TEST(Supervisor, EachSensorIsRebuiltOnlyWhileWhatItsRebuildReadsIsHealthy) {
  FtcSupervisor sup(truth_config());  // several faults named at once
  auto bit = [](SensorId s) { return static_cast<std::uint16_t>(1u << static_cast<int>(s)); };
  FaultMask m{};
  m[static_cast<int>(SensorId::kPitch)] = 1;
  FtcStatus st = sup.update(0.0, m);
  EXPECT_EQ(st.action, FtcAction::kCompensated);
  EXPECT_EQ(st.substituted, bit(SensorId::kPitch));
  EXPECT_EQ(describe(st), "pitch->estimate");
  m[static_cast<int>(SensorId::kSpoolRl)] = 1;
  st = sup.update(0.1, m);
  EXPECT_EQ(st.substituted, bit(SensorId::kPitch) | bit(SensorId::kSpoolRl));
  EXPECT_EQ(describe(st), "pitch->estimate;spool_rl->model");
  m[static_cast<int>(SensorId::kWheelRr)] = 1;  // the body model reads it
  st = sup.update(0.2, m);
  EXPECT_EQ(st.action, FtcAction::kDegraded);
  EXPECT_EQ(st.substituted, bit(SensorId::kSpoolRl));
  EXPECT_EQ(st.degraded_sensors, bit(SensorId::kPitch) | bit(SensorId::kWheelRr));
  EXPECT_EQ(describe(st), "spool_rl->model;corner_rr->passive;pitch->dropped");
  FaultMask roll{};
  roll[static_cast<int>(SensorId::kRoll)] = 1;
  EXPECT_EQ(describe(sup.update(0.3, roll)), "roll->estimate");
  FaultMask heave{};
  heave[static_cast<int>(SensorId::kHeave)] = 1;
  st = sup.update(0.4, heave);
  EXPECT_EQ(st.action, FtcAction::kHeaveObserver);
  EXPECT_TRUE(st.heave_substituted);
}

TEST(Supervisor, FtcCanBeSwitchedOnByATimelineEvent) {
  Scenario s = paper("heave-fault.yaml");
  s.duration_s = 1.0;
  TimelineEvent on;
  on.at_s = 0.8;
  on.ftc = true;
  s.events.push_back(on);
  const Recording r = run(s);
  EXPECT_FALSE(r.ftc[7999].heave_substituted);
  EXPECT_TRUE(r.ftc[8000].heave_substituted);
}

}  // namespace
}  // namespace suspftc
