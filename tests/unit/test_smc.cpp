// The paper's fault-free claims (Figs. 4-5) for the sliding-mode cascade, and the
// controller's own behaviour: saturation limits and a bump-free passive -> active switch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "paper_claims.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/control/smc_cascade.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

struct Trace {
  std::vector<double> t, zdd, thdd, phdd;
  std::vector<Vector4> force, desired, spool;
  RunStats stats;
  double spool_limit_m = 0.0, supply_pa = 0.0;
};

Trace run(const Scenario& s) {
  Simulation sim(s);
  Trace tr;
  tr.spool_limit_m = s.plant.hydraulic.spool_travel_limit_m;
  tr.supply_pa = s.plant.hydraulic.supply_pressure_pa;
  const std::uint64_t n = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& x = sim.begin_step();
    tr.t.push_back(x.t_s);
    tr.zdd.push_back(x.accel.heave_m_s2);
    tr.thdd.push_back(x.accel.pitch_rad_s2);
    tr.phdd.push_back(x.accel.roll_rad_s2);
    tr.force.push_back(x.actuator_force_n);
    tr.desired.push_back(x.desired_force_n);
    Vector4 zv;
    for (int i = 0; i < 4; ++i) zv[i] = x.x[idx::spool_position(i)];
    tr.spool.push_back(zv);
    if (k < n) {
      const AdvanceResult r = sim.finish_step();
      if (!r.ok) {
        ADD_FAILURE() << r.message.data();
        break;
      }
    }
  }
  tr.stats = sim.run_stats();
  return tr;
}

double rms(const std::vector<double>& v, const std::vector<double>& t, double t0 = 0,
           double t1 = 1e9) {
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
double peak(const std::vector<double>& v, const std::vector<double>& t, double t0 = 0,
            double t1 = 1e9) {
  double p = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (t[i] >= t0 && t[i] <= t1) p = std::max(p, std::abs(v[i]));
  }
  return p;
}

Scenario paper(const char* name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

class PaperFaultFree : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    passive_ = new Trace(run(paper("passive.yaml")));
    active_ = new Trace(run(paper("active.yaml")));
  }
  static void TearDownTestSuite() {
    delete passive_;
    delete active_;
  }
  static Trace* passive_;
  static Trace* active_;
};
Trace* PaperFaultFree::passive_ = nullptr;
Trace* PaperFaultFree::active_ = nullptr;

TEST_F(PaperFaultFree, Fig4ActiveBeatsPassiveInRmsAndPeakOnAllThreeAxes) {
  // Bounds at 2-3x the measured ratios (paper_claims.hpp): RMS 0.027, 0.043, 0.091; peak
  // 0.185, 0.463, 0.507 (heave, pitch, roll). The reference's K1 = 4 fails the RMS bounds.
  namespace pc = paper_claims;
  const Trace& p = *passive_;
  const Trace& a = *active_;
  const std::vector<double>* pa[3][2] = {{&p.zdd, &a.zdd}, {&p.thdd, &a.thdd}, {&p.phdd, &a.phdd}};
  const char* names[3] = {"heave", "pitch", "roll"};
  for (int ax = 0; ax < 3; ++ax) {
    const double rms_ratio = rms(*pa[ax][1], a.t) / rms(*pa[ax][0], p.t);
    const double peak_ratio = peak(*pa[ax][1], a.t) / peak(*pa[ax][0], p.t);
    RecordProperty(std::string(names[ax]) + "_rms_ratio", std::to_string(rms_ratio));
    RecordProperty(std::string(names[ax]) + "_peak_ratio", std::to_string(peak_ratio));
    EXPECT_LT(rms_ratio, pc::kFig4RmsRatioMax[ax]) << names[ax];
    EXPECT_LT(peak_ratio, pc::kFig4PeakRatioMax[ax]) << names[ax];
  }
}

TEST_F(PaperFaultFree, Fig5EachActuatorTracksItsDesiredForceWithin1PercentAfterTheFirstTransient) {
  // "The desired force is perfectly tracked". The run starts engaged, as the paper's do (no
  // engagement ramp), so from t = 0 the first transient counts too. Measured
  // (paper_claims.hpp): the first transient, where the demand sits on its +-0.9 Ps S
  // plateau, ends at 0.1308 s; from there 0.42 % of the peak demand at the worst corner (rr),
  // bound 1 % (K1 = 4: 1.9 %, fails). From t = 0: 13.3 % (fr, at 0.056 s), which the paper's
  // wording does not cover; held below 30 % so that a worse start-up fails.
  namespace pc = paper_claims;
  const Scenario s = paper("active.yaml");
  const pc::Tracking tk = pc::tracking(pc::run(s), pc::demand_limit_n(s));
  RecordProperty("tracking_error_pct_after_first_transient",
                 std::to_string(tk.after_transient_pct));
  RecordProperty("tracking_error_pct_from_t0", std::to_string(tk.from_start_pct));
  RecordProperty("first_transient_end_s", std::to_string(tk.transient_end_s));
  std::printf(
      "Fig. 5: worst corner %.3f %% from t = 0, %.3f %% from the end of the first transient "
      "(%.4f s)\n",
      tk.from_start_pct, tk.after_transient_pct, tk.transient_end_s);
  EXPECT_GT(tk.transient_end_s, 0.0) << "the demand was never clipped: the plateau is gone";
  EXPECT_LT(tk.transient_end_s, pc::kFig5FirstTransientEndMax_s);
  EXPECT_LT(tk.after_transient_pct, pc::kFig5TrackingPctMax);
  EXPECT_LT(tk.from_start_pct, pc::kFig5FromStartPctMax);
  // And corner by corner from the transient's end, every corner demanding something.
  const Trace& a = *active_;
  for (int c = 0; c < 4; ++c) {
    double max_err = 0, max_fd = 0;
    for (std::size_t i = 0; i < a.t.size(); ++i) {
      if (a.t[i] < tk.transient_end_s) continue;
      max_err = std::max(max_err, std::abs(a.force[i][c] - a.desired[i][c]));
      max_fd = std::max(max_fd, std::abs(a.desired[i][c]));
    }
    ASSERT_GT(max_fd, 500.0) << "corner " << c << " demanded almost nothing";
    EXPECT_LT(100 * max_err / max_fd, pc::kFig5TrackingPctMax) << "corner " << c;
  }
}

TEST_F(PaperFaultFree, SpoolsStayWithinTravelAndPressureOverrunsAreReported) {
  const Trace& a = *active_;
  double max_spool = 0;
  for (const auto& zv : a.spool) max_spool = std::max(max_spool, zv.cwiseAbs().maxCoeff());
  // The demand z_v,d is clipped to the travel; the spool itself overshoots it slightly
  // through the layer-3 lag. The paper's car does reach the travel limit (measured: the
  // spool at 1.0049x it, the demand clipped in some samples), so both are asserted as facts
  // of this run, not under a condition: the overshoot within 3x the measured 0.49 %, and the
  // clipping reported.
  EXPECT_GT(a.stats.spool_clip_samples, 0);
  EXPECT_GT(max_spool, a.spool_limit_m);
  EXPECT_LT(max_spool, 1.015 * a.spool_limit_m);
  RecordProperty("spool_clip_samples", std::to_string(a.stats.spool_clip_samples));
  RecordProperty("max_spool_m", std::to_string(max_spool));
  // Piston pumping may push |P| a little past Ps; when it does, the run must say so.
  EXPECT_LT(a.stats.max_abs_pressure_pa, 1.05 * a.supply_pa);
  EXPECT_EQ(a.stats.max_abs_pressure_pa > a.supply_pa, a.stats.pressure_over_supply_samples > 0);
  // The passive run never engages the actuators.
  EXPECT_EQ(passive_->stats.max_abs_pressure_pa, 0.0);
}

TEST(SmcSaturation, DemandsAreClippedToSupplyPressureAndReported) {
  Scenario s = paper("active.yaml");
  s.duration_s = 0.5;
  s.smc.k1 = Vector3(40, 40, 40);  // far beyond what the actuators can give
  const Trace tr = run(s);
  EXPECT_GT(tr.stats.pressure_clip_samples, 0);
  for (const auto& fd : tr.desired) {
    EXPECT_LE(fd.cwiseAbs().maxCoeff(), s.plant.hydraulic.piston_area_m2 *
                                            s.plant.hydraulic.supply_pressure_pa * (1 + 1e-12));
  }
}

// Deviation of a switched run from the passive one over [t_switch, t_end] on each axis.
Vector3 deviation_from(const Trace& sw, const Trace& p, double t_switch, double t_end) {
  Vector3 dev = Vector3::Zero();
  for (std::size_t i = 0; i < sw.t.size(); ++i) {
    if (sw.t[i] < t_switch || sw.t[i] > t_end) continue;
    dev = dev.cwiseMax(Vector3(std::abs(sw.zdd[i] - p.zdd[i]), std::abs(sw.thdd[i] - p.thdd[i]),
                               std::abs(sw.phdd[i] - p.phdd[i])));
  }
  return dev;
}

TEST_F(PaperFaultFree, PassiveToActiveSwitchIsBumpFree) {
  // Passive until 2 s, then the cascade. A bump is what the switch itself does to the car:
  // the departure from the passive trajectory while the engagement acts (bypass open, then
  // closed, plus 10 ms of hydraulic transient), before the ramped-in control has had time
  // to change the motion. It must stay below the active steady state's peak. The control's
  // intended effect afterwards is not a bump.
  Scenario s = paper("passive.yaml");
  s.events.push_back(TimelineEvent::switch_mode(2.0, ControllerMode::kSmc));
  const double window_end = 2.0 + s.smc.engage_delay_s + 0.01;
  const Trace sw = run(s);
  const Trace& p = *passive_;
  const Trace& a = *active_;
  const Vector3 steady_peak(peak(a.zdd, a.t, 1.0, 4.0), peak(a.thdd, a.t, 1.0, 4.0),
                            peak(a.phdd, a.t, 1.0, 4.0));
  const Vector3 dev = deviation_from(sw, p, 2.0, window_end);
  for (int ax = 0; ax < 3; ++ax) {
    EXPECT_LT(dev[ax], steady_peak[ax]) << "axis " << ax;
    RecordProperty("bump_axis_" + std::to_string(ax), std::to_string(dev[ax]));
  }
  // Before the switch the run is exactly the passive one.
  EXPECT_DOUBLE_EQ(sw.zdd[19999], p.zdd[19999]);

  // The criterion has teeth: closing the bypass at once on the moving pistons spikes the
  // accelerations several times beyond the steady peak. (An order of magnitude before the
  // cross-port relief valves, hydraulics.relief_pressure_ratio 1.5: they now cap the locked
  // oil column's pressure, and the worst axis measured 5.9x.)
  s.smc.engage_delay_s = 0.0;
  s.smc.engage_ramp_s = 1e-4;
  s.duration_s = 2.2;
  const Trace hard = run(s);
  const Vector3 hard_dev = deviation_from(hard, p, 2.0, window_end);
  for (int ax = 0; ax < 3; ++ax) EXPECT_GT(hard_dev[ax], 4.0 * steady_peak[ax]) << "axis " << ax;
}

// The active car driven by an external controller at force level (the smc law's desired
// forces at 1 kHz, the server's inner loops tracking them at every 0.1 ms sample), as
// `susp control --level force` does. With `silent_from`, it answers nothing from that sample
// on, and after `periods` publish periods of silence the server's watchdog falls back to the
// internal cascade, as suspd does.
Trace run_external(const Scenario& base, std::uint64_t silent_from, int periods) {
  Scenario s = base;
  s.initial_mode = ControllerMode::kExternal;
  Simulation sim(s);
  SmcCascade law(sim.plant(), s.smc);
  Trace tr;
  const std::uint64_t n = sim.steps_for(s.duration_s), stride = 10;
  std::uint64_t last_answer = 0;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& x = sim.begin_step();
    tr.t.push_back(x.t_s);
    tr.zdd.push_back(x.accel.heave_m_s2);
    tr.thdd.push_back(x.accel.pitch_rad_s2);
    tr.phdd.push_back(x.accel.roll_rad_s2);
    if (sim.external_pending() && k % stride == 0) {
      if (k < silent_from) {
        if (k == 0) law.activate(x.y, true);
        ExternalCommand c;
        c.level = CommandLevel::kForce;
        c.value = s.plant.hydraulic.piston_area_m2 * law.desired_pressures_pa(x.y);
        EXPECT_TRUE(sim.apply_external(c));
        last_answer = k;
      } else if (k - last_answer >= static_cast<std::uint64_t>(periods) * stride) {
        sim.fallback_to_internal();
      }
    }
    sim.hold_external();
    if (k < n && !sim.finish_step().ok) {
      ADD_FAILURE() << "solver failed at step " << k;
      break;
    }
  }
  return tr;
}

TEST_F(PaperFaultFree, AWatchdogFallbackFromAForceLevelControllerIsBumpFree) {
  // The controller goes silent at 2 s; three publish periods later the internal cascade takes
  // over the engaged actuators (no engagement ramp: they are engaged). The bump is the
  // departure from the run in which the controller goes on, over the engagement window of a
  // passive -> smc switch: below the active steady state's peak, as for that switch.
  Scenario s = paper("active.yaml");
  s.duration_s = 2.2;
  const Trace healthy = run_external(s, std::numeric_limits<std::uint64_t>::max(), 3);
  const Trace tripped = run_external(s, 20000, 3);
  const Trace& a = *active_;
  const Vector3 steady_peak(peak(a.zdd, a.t, 1.0, 4.0), peak(a.thdd, a.t, 1.0, 4.0),
                            peak(a.phdd, a.t, 1.0, 4.0));
  const Vector3 dev = deviation_from(tripped, healthy, 2.0, 2.0 + s.smc.engage_delay_s + 0.01);
  for (int ax = 0; ax < 3; ++ax) {
    EXPECT_LT(dev[ax], steady_peak[ax]) << "axis " << ax;
    RecordProperty("fallback_bump_axis_" + std::to_string(ax), std::to_string(dev[ax]));
  }
  // Up to the silence the two runs are the same run.
  EXPECT_DOUBLE_EQ(tripped.zdd[20000], healthy.zdd[20000]);
}

TEST(SmcLayer1, FullLawOptionDiffersFromPaperLaw) {
  Scenario s = paper("active.yaml");
  const Plant plant(s.plant);
  SmcGains full = s.smc;
  full.layer1_law = SmcGains::Layer1Law::kFull;
  SmcCascade paper_law(plant, s.smc), full_law(plant, full);
  State y = State::Zero();
  y[idx::kHeave] = 0.01;
  y[idx::unsprung_height(0)] = 0.02;
  // Paper law: only the switching term; heave error up gives a downward demand.
  const Vector4 pd = paper_law.desired_pressures_pa(y);
  EXPECT_LT(pd.sum(), 0.0);
  EXPECT_GT((full_law.desired_pressures_pa(y) - pd).norm(), 1e3);
}

// --- Robustness: a controller that cannot produce a non-finite or out-of-range input ----

// Any finite number a corrupt measurement could hold: 0, denormals, 1e308, the largest
// double, and log-uniform magnitudes between them, of either sign.
double any_finite(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double sign = (rng() & 1u) ? -1.0 : 1.0;
  switch (rng() % 5) {
    case 0:
      return 0.0;
    case 1:
      return sign * std::numeric_limits<double>::denorm_min() * static_cast<double>(rng() % 1000);
    case 2:
      return sign * ((rng() & 1u) ? 1e308 : std::numeric_limits<double>::max());
    default:
      return sign * std::pow(10.0, -12.0 + 320.0 * u01(rng));
  }
}

TEST(SmcRobustness, AnyFiniteMeasurementGivesFiniteInputsWithinTheHardwareRanges) {
  const Scenario s = paper("active.yaml");
  const Plant plant(s.plant);
  const HydraulicParams& h = s.plant.hydraulic;
  std::mt19937_64 rng(11);
  for (auto law : {SmcGains::Layer1Law::kPaper, SmcGains::Layer1Law::kFull}) {
    SmcGains g = s.smc;
    g.layer1_law = law;
    for (int run = 0; run < 20; ++run) {
      SmcCascade c(plant, g);
      State y;
      for (int i = 0; i < kNumStates; ++i) y[i] = any_finite(rng);
      c.activate(y, (rng() & 1u) != 0);
      for (int k = 0; k < 500; ++k) {
        // Mostly the same corrupt reading, now and then another: the filters see both.
        if (k % 50 == 0) {
          for (int i = 0; i < kNumStates; ++i) y[i] = any_finite(rng);
        }
        const ControlOutput out = c.step(y, s.sample_period_s);
        ASSERT_TRUE(out.input.servo_input_m.allFinite()) << "run " << run << " k " << k;
        ASSERT_TRUE(out.desired_pressure_pa.allFinite()) << "run " << run << " k " << k;
        ASSERT_LE(out.input.servo_input_m.cwiseAbs().maxCoeff(), h.servo_input_limit_m);
        ASSERT_LE(out.desired_pressure_pa.cwiseAbs().maxCoeff(), h.supply_pressure_pa);
      }
    }
  }
}

TEST(SmcRobustness, ACorruptSpoolReadingIsClippedToTheValveRangeAndSaysSo) {
  const Scenario s = paper("active.yaml");
  const Plant plant(s.plant);
  SmcCascade c(plant, s.smc);
  State y = State::Zero();
  c.activate(y, true);
  y[idx::spool_position(2)] = 1e308;  // the fault, had nothing clipped the reading
  const ControlOutput out = c.step(y, s.sample_period_s);
  EXPECT_TRUE(out.servo_input_clipped);
  EXPECT_EQ(out.input.servo_input_m[2], s.plant.hydraulic.servo_input_limit_m);
  EXPECT_LT(std::abs(out.input.servo_input_m[0]), 1e-3);  // the healthy corners act as before
}

TEST_F(PaperFaultFree, TheHardwareLimitsAreNeverReached) {
  // The valve range, the spool's end stops and the relief valves bound what faults and
  // external controllers can do; the paper's car never gets near them, so they change no
  // figure (docs/concepts.md, "The model").
  const Trace& a = *active_;
  const HydraulicParams h = paper("active.yaml").plant.hydraulic;
  EXPECT_EQ(a.stats.servo_input_clip_samples, 0);
  EXPECT_LT(a.stats.max_abs_servo_input_m, 0.6 * h.servo_input_limit_m);
  EXPECT_LT(a.stats.max_abs_spool_m, h.spool_stroke_m);
  EXPECT_LT(a.stats.max_abs_pressure_pa, h.supply_pressure_pa * h.relief_pressure_ratio);
  EXPECT_EQ(a.stats.saturated_reading_samples, 0);
  EXPECT_EQ(a.stats.held_input_samples, 0);
  RecordProperty("max_servo_input_m", std::to_string(a.stats.max_abs_servo_input_m));
}

}  // namespace
}  // namespace suspftc
