// The integrators against each other and against analytic solutions:
// - CVODE against a fixed-step RK4 at a tiny step on the paper's scenarios: two independent
//   integrators must produce the same body accelerations;
// - the embedded pairs (the default bs32, and dopri5) against an exact solution: the error
//   follows the tolerance, and the fixed-step RK4 converges at order 4;
// - the default against CVODE at a tight tolerance on the closed loop, including the stiff
//   case of a demand up to Ps, where only the error control keeps the answer right.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "paper_claims.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"
#include "suspftc/solvers/explicit_rk.hpp"
#include "suspftc/solvers/make_integrator.hpp"

namespace suspftc {
namespace {

// Runs the scenario for its duration, calling on_sample at every sample; returns the
// simulation at the end (for its statistics).
template <typename OnSample>
std::unique_ptr<Simulation> run(const Scenario& s, OnSample on_sample) {
  auto sim = std::make_unique<Simulation>(s);
  const std::uint64_t n = sim->steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    on_sample(sim->begin_step());
    if (k < n) {
      const AdvanceResult r = sim->finish_step();
      EXPECT_TRUE(r.ok) << r.message.data();
      if (!r.ok) break;
    }
  }
  return sim;
}

std::vector<double> heave_acceleration(const Scenario& s) {
  std::vector<double> zdd;
  run(s, [&](const Sample& smp) { zdd.push_back(smp.accel.heave_m_s2); });
  return zdd;
}

double relative_rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return std::sqrt(num / den);
}

Scenario paper(const char* name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

TEST(CvodeVsRk4, PassivePaperScenarioHeaveAccelerationAgrees) {
  Scenario s = paper("passive.yaml");
  s.solver.kind = IntegratorKind::kCvode;
  const auto cvode = heave_acceleration(s);  // default tolerances
  s.solver.kind = IntegratorKind::kRk4;
  s.solver.rk4_step_s = 1e-5;
  const auto rk4 = heave_acceleration(s);
  ASSERT_EQ(cvode.size(), rk4.size());
  ASSERT_EQ(cvode.size(), 40001u);
  const double d = relative_rms_difference(cvode, rk4);
  RecordProperty("relative_rms_difference", std::to_string(d));
  EXPECT_LT(d, 1e-3);
}

TEST(CvodeVsRk4, ActivePaperScenarioHeaveAccelerationAgrees) {
  // The closed loop (switching sliding-mode law, input jumps every sample) is the hard case:
  // with a restart every 0.1 ms, BDF's local errors add up over 10^4 restarts, so at the
  // default rtol = 1e-6 the difference is ~1.2e-3; at 1e-7 it is ~1.3e-4.
  // The reference's K1 = 4 keeps the loop out of the saturated sliding regime of the paper
  // scenarios' K1 = 7, where the two integrators part by ~3 % RMS (sensitivity of the
  // saturated switching loop, not integration error: see README).
  Scenario s = paper("active.yaml");
  s.duration_s = 1.0;
  s.smc.k1 = Vector3(4, 4, 4);
  s.solver.kind = IntegratorKind::kCvode;
  s.solver.relative_tolerance = 1e-7;
  const auto cvode = heave_acceleration(s);
  s.solver.kind = IntegratorKind::kRk4;
  s.solver.rk4_step_s = 2e-6;
  const auto rk4 = heave_acceleration(s);
  const double d = relative_rms_difference(cvode, rk4);
  RecordProperty("relative_rms_difference", std::to_string(d));
  EXPECT_LT(d, 1e-3);
}

// The paper's claims at the shipped settings (K1 = 7) under each of the three integrators a
// scenario can choose: the claims are the car's and the controller's, not one integrator's.
// At K1 = 7 the saturated switching loop makes the trajectories part by ~3 % RMS (above), so
// the integrators are compared on the claim metrics, each held to the claim tests' bounds,
// and each metric within 10 % of the default's (measured: within 2 %).
TEST(PaperClaims, HoldUnderBs32Dopri5AndCvodeAtTheShippedGains) {
  namespace pc = paper_claims;
  EXPECT_EQ(pc::paper("active.yaml").smc.k1, Vector3(7, 7, 7)) << "the shipped gains moved";
  std::vector<pc::Metrics> all;
  for (const IntegratorKind kind :
       {IntegratorKind::kBs32, IntegratorKind::kDopri5, IntegratorKind::kCvode}) {
    const pc::Metrics m = pc::measure(kind);
    const std::string name = kind == IntegratorKind::kBs32     ? "bs32"
                             : kind == IntegratorKind::kDopri5 ? "dopri5"
                                                               : "cvode";
    ASSERT_TRUE(m.ok) << name;
    std::printf(
        "%-6s fig4 rms %.4f %.4f %.4f peak %.4f %.4f %.4f | fig5 %.3f %% after %.4f s, %.3f %% "
        "from 0 | fig6 %.3f | fig7 peak %.3f rms %.3f | fig8 %.3e m %.3e m/s | fig9 %.5f\n",
        name.c_str(), m.fig4_rms_ratio[0], m.fig4_rms_ratio[1], m.fig4_rms_ratio[2],
        m.fig4_peak_ratio[0], m.fig4_peak_ratio[1], m.fig4_peak_ratio[2], m.fig5_tracking_pct,
        m.fig5_transient_end_s, m.fig5_from_start_pct, m.fig6_ratio, m.fig7_peak_ratio,
        m.fig7_rms_ratio, m.fig8_z_error_m, m.fig8_zd_error_m_s, m.fig9_ratio);
    for (int ax = 0; ax < 3; ++ax) {
      EXPECT_LT(m.fig4_rms_ratio[ax], pc::kFig4RmsRatioMax[ax]) << name << " axis " << ax;
      EXPECT_LT(m.fig4_peak_ratio[ax], pc::kFig4PeakRatioMax[ax]) << name << " axis " << ax;
    }
    EXPECT_LT(m.fig5_tracking_pct, pc::kFig5TrackingPctMax) << name;
    EXPECT_LT(m.fig5_from_start_pct, pc::kFig5FromStartPctMax) << name;
    EXPECT_GT(m.fig5_transient_end_s, 0.0) << name;
    EXPECT_LT(m.fig5_transient_end_s, pc::kFig5FirstTransientEndMax_s) << name;
    EXPECT_GE(m.fig6_ratio, pc::kFig6RatioMin) << name;
    EXPECT_GT(m.fig7_peak_ratio, pc::kFig7PeakRatioMin) << name;
    EXPECT_GE(m.fig7_rms_ratio, pc::kFig7RmsRatioMin) << name;
    EXPECT_GT(m.fig7_vs_fault_free, pc::kFig7VsFaultFreeMin) << name;
    EXPECT_LT(m.fig8_z_error_m, pc::kFig8ZErrorMax_m) << name;
    EXPECT_LT(m.fig8_zd_error_m_s, pc::kFig8ZdErrorMax_m_s) << name;
    EXPECT_NEAR(m.fig9_ratio, 1.0, pc::kFig9RatioTolerance) << name;
    all.push_back(m);
  }
  auto near = [](double v, double ref) { return std::abs(v - ref) <= 0.1 * std::abs(ref); };
  for (std::size_t k = 1; k < all.size(); ++k) {
    const pc::Metrics &m = all[k], &r = all[0];
    for (int ax = 0; ax < 3; ++ax) {
      EXPECT_PRED2(near, m.fig4_rms_ratio[ax], r.fig4_rms_ratio[ax]) << k << " axis " << ax;
      EXPECT_PRED2(near, m.fig4_peak_ratio[ax], r.fig4_peak_ratio[ax]) << k << " axis " << ax;
    }
    EXPECT_PRED2(near, m.fig6_ratio, r.fig6_ratio) << k;
    EXPECT_PRED2(near, m.fig7_peak_ratio, r.fig7_peak_ratio) << k;
    EXPECT_PRED2(near, m.fig7_rms_ratio, r.fig7_rms_ratio) << k;
    EXPECT_PRED2(near, m.fig9_ratio, r.fig9_ratio) << k;
  }
}

TEST(CvodeVsRk4, DetectsADifferentModel) {
  // The comparison has teeth: a 5 % stiffer rear spring is far outside the bound.
  Scenario s = paper("passive.yaml");
  s.duration_s = 2.0;
  const auto base = heave_acceleration(s);
  s.plant.vehicle.suspension_stiffness_n_m[2] *= 1.05;
  const auto other = heave_acceleration(s);
  EXPECT_GT(relative_rms_difference(other, base), 1e-2);
}

// x' = A x on the 22 states: eleven decoupled damped oscillators, exact solution known.
class Oscillators final : public OdeRhs {
 public:
  static constexpr double kOmega = 300.0, kZeta = 0.1;  // rad/s, ~ the oil column's frequency
  bool evaluate(double, const State& x, State& xd) const noexcept override {
    for (int i = 0; i < kNumStates; i += 2) {
      xd[i] = x[i + 1];
      xd[i + 1] = -kOmega * kOmega * x[i] - 2.0 * kZeta * kOmega * x[i + 1];
    }
    return true;
  }
  static State exact(double t) {
    const double wd = kOmega * std::sqrt(1 - kZeta * kZeta), decay = std::exp(-kZeta * kOmega * t);
    State x;
    for (int i = 0; i < kNumStates; i += 2) {
      // x(0) = 1e-2 m-like amplitude, x'(0) = 0
      const double a = 1e-2;
      x[i] = a * decay * (std::cos(wd * t) + kZeta * kOmega / wd * std::sin(wd * t));
      x[i + 1] = -a * decay * (kOmega * kOmega / wd) * std::sin(wd * t);
    }
    return x;
  }
};

// Integrates the oscillators over 0.1 s in spans of span_s, resetting at every span as the
// sampled loop does; returns the largest error relative to the amplitude.
double integrate_oscillators(IntegratorKind kind, double rtol, double span_s,
                             double step_s = 1e-5) {
  Oscillators rhs;
  SolverOptions o;
  o.kind = kind;
  o.relative_tolerance = rtol;
  o.rk4_step_s = step_s;
  // Scales of the problem's own size, so that rtol is the relative accuracy asked for.
  o.position_scale_m = o.velocity_scale_m_s = o.pressure_scale_pa = o.spool_scale_m =
      o.angle_scale_rad = o.rate_scale_rad_s = 1e-2;
  auto integ = make_integrator(rhs, o);
  State x = Oscillators::exact(0.0);
  integ->reset(0.0, x);
  const int n = static_cast<int>(std::lround(0.1 / span_s));
  for (int k = 1; k <= n; ++k) {
    const AdvanceResult r = integ->advance_to(k * span_s, x);
    if (!r.ok) return INFINITY;
    integ->reset(k * span_s, x);
  }
  return (x - Oscillators::exact(0.1)).cwiseAbs().maxCoeff() / 1e-2;
}

TEST(EmbeddedPairs, GlobalErrorIsProportionalToTheTolerance) {
  // Spans of 10 ms, so that the tolerance, not the span, limits the steps. Measured: the
  // error over the 30 periods is ~1.3e3 rtol (bs32) and ~1.8e2 rtol (dopri5) from 1e-4 to 1e-8.
  for (IntegratorKind kind : {IntegratorKind::kBs32, IntegratorKind::kDopri5}) {
    double previous = INFINITY;
    for (double rtol : {1e-4, 1e-6, 1e-8}) {
      const double err = integrate_oscillators(kind, rtol, 1e-2);
      RecordProperty(fmt::format("err_kind{}_rtol{:g}", static_cast<int>(kind), rtol),
                     std::to_string(err));
      EXPECT_LT(err, 3000 * rtol) << "kind " << static_cast<int>(kind) << " rtol " << rtol;
      // Tolerance proportionality: 100 times tighter buys at least 30 times less error.
      EXPECT_LT(err, previous / 30) << "kind " << static_cast<int>(kind) << " rtol " << rtol;
      previous = err;
    }
  }
}

TEST(FixedStepRk4, ConvergesAtOrderFour) {
  const double coarse = integrate_oscillators(IntegratorKind::kRk4, 1e-6, 1e-4, 1e-4 / 4);
  const double fine = integrate_oscillators(IntegratorKind::kRk4, 1e-6, 1e-4, 1e-4 / 8);
  RecordProperty("observed_order", std::to_string(std::log2(coarse / fine)));
  EXPECT_NEAR(std::log2(coarse / fine), 4.0, 0.3);
}

TEST(EmbeddedPairs, ANonFiniteDerivativeIsAFailureWithAMessageNotACrash) {
  struct Blows final : OdeRhs {
    bool evaluate(double t, const State& x, State& xd) const noexcept override {
      xd = x;
      return t < 5e-5;  // undefined from t = 5e-5 s on, whatever the step
    }
  } rhs;
  SolverOptions o;
  auto integ = make_integrator(rhs, o);
  State x = State::Ones();
  integ->reset(0.0, x);
  const AdvanceResult r = integ->advance_to(1e-4, x);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(std::string(r.message.data()).find("non-finite"), std::string::npos)
      << r.message.data();
}

struct BodyStats {
  Vector3 rms, peak;
  IntegratorStats integ;
};
BodyStats body_stats(const Scenario& s) {
  const auto sim = run(s, [](const Sample&) {});
  return {sim->run_stats().accel_rms(), sim->run_stats().accel_peak, sim->integrator_stats()};
}

double worst_relative(const BodyStats& a, const BodyStats& ref) {
  return std::max(((a.rms - ref.rms).cwiseAbs().cwiseQuotient(ref.rms)).maxCoeff(),
                  ((a.peak - ref.peak).cwiseAbs().cwiseQuotient(ref.peak)).maxCoeff());
}

TEST(DefaultIntegrator, AgreesWithATightCvodeOnTheClosedLoopAtOneStepPerSample) {
  Scenario s = paper("active.yaml");
  s.duration_s = 1.0;
  const BodyStats fast = body_stats(s);  // the default: bs32 at rtol 1e-6
  s.solver.kind = IntegratorKind::kCvode;
  s.solver.relative_tolerance = 1e-9;
  const BodyStats tight = body_stats(s);
  const double d = worst_relative(fast, tight);
  RecordProperty("worst_relative_difference", std::to_string(d));
  EXPECT_LT(d, 1e-4);
  // With the demand at most 0.9 Ps the loop is not stiff: about one step per sample.
  EXPECT_LT(fast.integ.steps, 10100);
}

TEST(EmbeddedPairs, TheirErrorControlConvergesAtTheValvesSingularEdgeWhereAFixedStepDoesNot) {
  // A demand up to Ps drives the valve onto sqrt(Ps - |P|) -> 0, where the pressure equation's
  // stiffness is unbounded and the saturated loop is sensitive (docs/performance.md: the
  // reason the demand is limited to 0.9 Ps). There the error control subdivides samples and,
  // at a tight tolerance, converges to the tight CVODE answer; RK4 at one step per sample
  // converges to something else.
  Scenario s = paper("active.yaml");
  s.duration_s = 1.0;
  s.smc.pressure_limit_fraction = 1.0;
  s.solver.relative_tolerance = 1e-8;
  const BodyStats adaptive = body_stats(s);
  s.solver.kind = IntegratorKind::kRk4;
  s.solver.rk4_step_s = 1e-4;
  const BodyStats fixed = body_stats(s);
  s.solver.kind = IntegratorKind::kCvode;
  s.solver.relative_tolerance = 1e-9;
  const BodyStats tight = body_stats(s);
  RecordProperty("adaptive_difference", std::to_string(worst_relative(adaptive, tight)));
  RecordProperty("fixed_difference", std::to_string(worst_relative(fixed, tight)));
  RecordProperty("adaptive_steps", std::to_string(adaptive.integ.steps));
  EXPECT_GT(adaptive.integ.steps, 10000 + 100);  // it did subdivide samples
  EXPECT_LT(worst_relative(adaptive, tight), 5e-3);
  EXPECT_GT(worst_relative(fixed, tight), 3e-2);
}

// The fast paths of the default integrator, each against the path it replaces, to the bit.
namespace fast_paths {

// The paper's car between samples, with a servo command that jumps at every sample (as the
// sampled loop holds it) on a bump road, whose height is a pure function of t.
class HeldCar final : public OdeRhs {
 public:
  explicit HeldCar(bool can_refresh)
      : scenario_(paper("active.yaml")),
        plant_(scenario_.plant),
        road_(BumpRoad{}, scenario_.plant.vehicle.wheelbase_m()),
        can_refresh_(can_refresh) {}
  bool evaluate(double t, const State& x, State& xd) const noexcept override {
    plant_.derivatives(x, input, road_.height_m(t), xd);
    return xd.allFinite();
  }
  bool refresh_servo_rows(double, const State& x, State& xd) const noexcept override {
    if (!can_refresh_) return false;
    plant_.servo_rows(x, input, xd);
    return xd.allFinite();
  }
  PlantInput input;

 private:
  Scenario scenario_;
  Plant plant_;
  Road road_;
  bool can_refresh_;
};

// A command that jumps at every sample k and drives the spools through their travel.
Vector4 command_m(int k) {
  Vector4 u;
  for (int i = 0; i < kNumCorners; ++i) u[i] = 0.004 * std::sin(0.37 * k + i);
  return u;
}

struct Trajectory {
  std::vector<State> x;
  IntegratorStats stats;
};

// 2000 samples of 0.1 ms; on_jump(integrator, t, x) restarts it after each command jump.
template <typename OnJump>
Trajectory drive(HeldCar& car, Integrator& integ, OnJump on_jump) {
  constexpr double kTs = 1e-4;
  Trajectory out;
  State x = State::Zero();
  integ.reset(0.0, x);
  for (int k = 0; k < 2000; ++k) {
    const double t0 = k * kTs;
    car.input.servo_input_m = command_m(k);
    on_jump(integ, t0, x);
    const AdvanceResult r = integ.advance_to((k + 1) * kTs, x);
    EXPECT_TRUE(r.ok) << r.message.data();
    out.x.push_back(x);
  }
  out.stats = integ.stats();
  return out;
}

std::size_t first_difference(const Trajectory& a, const Trajectory& b) {
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    if (a.x[k] != b.x[k]) return k;  // Eigen's == is exact: every bit of every state
  }
  return a.x.size();
}

// The default integrator driven through the same jumps twice: restarted at each, and told
// that only the servo command jumped.
struct RestartedAndRefreshed {
  Trajectory restarted, refreshed;
};
RestartedAndRefreshed restart_and_refresh(bool can_refresh) {
  SolverOptions o;
  HeldCar restarted_car(can_refresh), refreshed_car(can_refresh);
  auto restarted = make_integrator(restarted_car, o);
  auto refreshed = make_integrator(refreshed_car, o);
  return {drive(restarted_car, *restarted,
                [](Integrator& i, double t, const State& x) { i.reset(t, x); }),
          drive(refreshed_car, *refreshed,
                [](Integrator& i, double t, const State& x) { i.servo_jumped(t, x); })};
}

TEST(DefaultIntegratorFastPaths, AServoJumpRefreshesTheKeptStageAndGivesTheRestartsTrajectory) {
  const auto [a, b] = restart_and_refresh(true);
  EXPECT_EQ(first_difference(a, b), a.x.size());
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  // Nearly every jump kept the stage (not the first, at t = 0), one right-hand side each.
  EXPECT_GT(b.stats.servo_refreshes, 1900);
  EXPECT_EQ(a.stats.servo_refreshes, 0);
  EXPECT_EQ(a.stats.rhs_evals - b.stats.rhs_evals, b.stats.servo_refreshes);
}

TEST(DefaultIntegratorFastPaths, ASystemThatCannotRefreshIsRestartedInstead) {
  const auto [a, b] = restart_and_refresh(false);
  EXPECT_EQ(first_difference(a, b), a.x.size());
  EXPECT_EQ(b.stats.servo_refreshes, 0);
  EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
}

TEST(DefaultIntegratorFastPaths, TheWrittenOutBs32StepIsTheGenericLoopToTheBit) {
  // A copy of the tableau is not bogacki_shampine_32() itself: it takes the generic loop.
  const ButcherTableau generic_bs32 = bogacki_shampine_32();
  SolverOptions o;
  HeldCar written_car(true), generic_car(true);
  ExplicitRkIntegrator written(written_car, o, bogacki_shampine_32());
  ExplicitRkIntegrator generic(generic_car, o, generic_bs32);
  auto jump = [](Integrator& i, double t, const State& x) { i.servo_jumped(t, x); };
  const Trajectory a = drive(written_car, written, jump);
  const Trajectory b = drive(generic_car, generic, jump);
  EXPECT_EQ(first_difference(a, b), a.x.size());
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  EXPECT_EQ(a.stats.error_test_failures, b.stats.error_test_failures);
  EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
}

TEST(DefaultIntegratorFastPaths, TheKeptDerivativeIsFAtExactlyTheEndOfTheLastAdvance) {
  SolverOptions o;
  HeldCar car(true);
  car.input.servo_input_m = command_m(3);
  auto integ = make_integrator(car, o);
  State x = State::Zero();
  integ->reset(0.0, x);
  ASSERT_TRUE(integ->advance_to(1e-4, x).ok);
  const State* kept = integ->derivative_at(1e-4, x);
  ASSERT_NE(kept, nullptr);
  State fresh;
  ASSERT_TRUE(car.evaluate(1e-4, x, fresh));
  EXPECT_TRUE(*kept == fresh);
  // Anywhere else it keeps nothing: another time (by one ulp), another state.
  EXPECT_EQ(integ->derivative_at(std::nextafter(1e-4, 1.0), x), nullptr);
  State other = x;
  other[idx::kHeave] = std::nextafter(other[idx::kHeave], 1.0);
  EXPECT_EQ(integ->derivative_at(1e-4, other), nullptr);
  // CVODE keeps none.
  o.kind = IntegratorKind::kCvode;
  auto cvode = make_integrator(car, o);
  x = State::Zero();
  cvode->reset(0.0, x);
  ASSERT_TRUE(cvode->advance_to(1e-4, x).ok);
  EXPECT_EQ(cvode->derivative_at(1e-4, x), nullptr);
}

TEST(DefaultIntegratorFastPaths, TheSamplesBodyAccelerationIsThePlantsAtItsStateToTheBit) {
  // begin_step takes it from the integrator's kept stage when it can; it must be what the
  // plant computes at the sample's state and input, including across an actuator fault.
  for (const char* file : {"paper/active.yaml", "faults/actuator-bypass.yaml"}) {
    Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/" + file);
    s.duration_s = 1.0;
    const Plant plant(s.plant);
    int checked = 0, differing = 0;
    run(s, [&](const Sample& smp) {
      PlantInput in;
      in.servo_input_m = smp.servo_input_m;
      in.actuators_engaged = smp.mode != ControllerMode::kPassive;
      for (int c = 0; c < kNumActuators; ++c) {
        in.actuators[c].bypassed =
            (smp.actuator_faults[c] & (1u << static_cast<int>(ActuatorFaultKind::kBypass))) != 0;
      }
      const BodyAcceleration a = plant.body_acceleration(smp.x, in);
      ++checked;
      if (a.heave_m_s2 != smp.accel.heave_m_s2 || a.pitch_rad_s2 != smp.accel.pitch_rad_s2 ||
          a.roll_rad_s2 != smp.accel.roll_rad_s2)
        ++differing;
    });
    EXPECT_EQ(differing, 0) << file << ": of " << checked << " samples";
    EXPECT_GT(checked, 10000);
  }
}

}  // namespace fast_paths

}  // namespace
}  // namespace suspftc
