// Actuator faults: what each kind does to the plant's equations, against the
// equations written out here; the fault model's timing, composition and checks; the
// supervisor's knowledge; the scenario keys; that an actuator fault which is not acting changes
// no bit of a run; and the shipped scenarios' claims (docs/concepts.md, "Actuator faults").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "scenario_errors.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

using testing::Contains;
using testing::scenario_error_of;

constexpr double kTs = 1e-4;
const std::string kFaults = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/faults/";
const std::string kPaper = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";

// A state away from equilibrium in every actuator: pressures of both signs, open spools,
// the body moving so that every corner's suspension moves.
State busy_state() {
  State x = State::Zero();
  const double p[4] = {3e6, -2e6, 5e6, -1e6};
  const double zv[4] = {2e-3, -1e-3, 4e-3, -3e-3};
  for (int i = 0; i < kNumCorners; ++i) {
    x[idx::unsprung_height(i)] = 0.01 * (i + 1);
    x[idx::unsprung_velocity(i)] = -0.1 * (i + 1);
    x[idx::load_pressure(i)] = p[i];
    x[idx::spool_position(i)] = zv[i];
  }
  x[idx::kHeave] = 0.02;
  x[idx::kHeaveVelocity] = 0.3;
  x[idx::kPitch] = 0.01;
  x[idx::kPitchRate] = -0.2;
  x[idx::kRoll] = -0.015;
  x[idx::kRollRate] = 0.25;
  return x;
}

PlantInput input_with(int corner, const ActuatorCondition& c) {
  PlantInput in;
  in.servo_input_m << 5e-3, -5e-3, 1e-2, 2e-3;
  in.actuators[corner] = c;
  return in;
}

State rhs(const Plant& plant, const State& x, const PlantInput& in) {
  State xdot;
  plant.derivatives(x, in, Vector4(0.01, -0.01, 0.02, 0.0), xdot);
  return xdot;
}

// The corner's suspension velocity dz_s - dz_u at a state (model-reference §2.2).
double relative_velocity(const Plant& plant, const State& x, int i) {
  const CornerKinematics k = plant.corner_kinematics(BodyPose::from_state(x));
  return k.body_velocity_m_s[i] - x[idx::unsprung_velocity(i)];
}

TEST(ActuatorPlant, AHealthyConditionIsTheModelWithoutFaultsToTheBit) {
  const Plant plant{PlantParams{}};
  const State x = busy_state();
  PlantInput in = input_with(0, ActuatorCondition{});
  const State a = rhs(plant, x, in);
  // Against the three-argument pressure equation the detector and the observer use.
  for (int i = 0; i < kNumCorners; ++i) {
    EXPECT_EQ(a[idx::load_pressure(i)],
              plant.pressure_rate_pa_s(x[idx::load_pressure(i)], x[idx::spool_position(i)],
                                       relative_velocity(plant, x, i)))
        << i;
  }
  EXPECT_EQ(plant.actuator_forces_n(x, in), plant.actuator_forces_n(x, true));
}

TEST(ActuatorPlant, EachKindChangesItsOwnTermOfItsOwnCornerOnly) {
  const PlantParams params;
  const HydraulicParams& h = params.hydraulic;
  const Plant plant{params};
  const State x = busy_state();
  const int rr = 2;
  const double p = x[idx::load_pressure(rr)], zv = x[idx::spool_position(rr)];
  const double v = relative_velocity(plant, x, rr);
  const State healthy = rhs(plant, x, input_with(rr, {}));
  // The pressure equation written out: -beta P - alpha S v + gamma z_v sqrt(Ps - sgn(z_v) P)
  // (P = 5 MPa < 1.5 Ps: no relief flow).
  auto dp = [&](double beta, double gamma, double ps) {
    return -beta * p - h.alpha_n_m5 * h.piston_area_m2 * v + gamma * zv * std::sqrt(ps - p);
  };
  auto others_unchanged = [&](const State& faulty, int except_state) {
    for (int s = 0; s < kNumStates; ++s) {
      if (s != except_state) {
        EXPECT_EQ(faulty[s], healthy[s]) << "state " << s + 1;
      }
    }
  };
  ActuatorCondition leak;
  leak.added_leakage_per_s = 2000.0;
  State f = rhs(plant, x, input_with(rr, leak));
  EXPECT_NEAR(f[idx::load_pressure(rr)],
              dp(h.leakage_beta_per_s + 2000.0, h.flow_gamma, h.supply_pressure_pa),
              1e-9 * std::abs(dp(1.0, h.flow_gamma, h.supply_pressure_pa)));
  EXPECT_NEAR(f[idx::load_pressure(rr)] - healthy[idx::load_pressure(rr)], -2000.0 * p, 1.0);
  others_unchanged(f, idx::load_pressure(rr));

  ActuatorCondition supply;
  supply.supply_scale = 0.5;
  f = rhs(plant, x, input_with(rr, supply));
  EXPECT_NEAR(f[idx::load_pressure(rr)],
              dp(h.leakage_beta_per_s, h.flow_gamma, 0.5 * h.supply_pressure_pa), 1.0);
  others_unchanged(f, idx::load_pressure(rr));

  ActuatorCondition gain;
  gain.flow_gain_scale = 0.3;
  f = rhs(plant, x, input_with(rr, gain));
  EXPECT_NEAR(f[idx::load_pressure(rr)],
              dp(h.leakage_beta_per_s, 0.3 * h.flow_gamma, h.supply_pressure_pa), 1.0);
  others_unchanged(f, idx::load_pressure(rr));

  // A stuck spool: dz_v = 0 whatever u; jammed at a target, (target - z_v) / tau.
  ActuatorCondition stuck;
  stuck.spool_stuck = true;
  f = rhs(plant, x, input_with(rr, stuck));
  EXPECT_EQ(f[idx::spool_position(rr)], 0.0);
  EXPECT_NE(healthy[idx::spool_position(rr)], 0.0);
  others_unchanged(f, idx::spool_position(rr));
  stuck.stuck_at_target = true;
  stuck.stuck_spool_m = -6e-3;
  f = rhs(plant, x, input_with(rr, stuck));
  EXPECT_DOUBLE_EQ(f[idx::spool_position(rr)], (-6e-3 - zv) / h.spool_time_constant_s);
}

TEST(ActuatorPlant, ABypassedActuatorCarriesNoForceAndItsPressureRelaxes) {
  const PlantParams params;
  const Plant plant{params};
  const State x = busy_state();
  const int rr = 2;
  ActuatorCondition bypass;
  bypass.bypassed = true;
  const PlantInput in = input_with(rr, bypass);
  const State healthy = rhs(plant, x, input_with(rr, {}));
  const State f = rhs(plant, x, in);
  const double sp = params.hydraulic.piston_area_m2 * x[idx::load_pressure(rr)];  // 1675 N
  const VehicleParams& v = params.vehicle;
  // The body loses S*P at rr: heave by S P / M, pitch by (-b) S P / Iyy cos(theta), roll by
  // (-c) S P / Ixx cos(phi); the wheel gains it back.
  EXPECT_NEAR(f[idx::kHeaveVelocity] - healthy[idx::kHeaveVelocity], -sp / v.sprung_mass_kg, 1e-12);
  EXPECT_NEAR(f[idx::kPitchRate] - healthy[idx::kPitchRate],
              std::cos(x[idx::kPitch]) * v.cg_to_rear_axle_m * sp / v.pitch_inertia_kg_m2, 1e-12);
  EXPECT_NEAR(f[idx::kRollRate] - healthy[idx::kRollRate],
              std::cos(x[idx::kRoll]) * v.cg_to_right_wheels_m * sp / v.roll_inertia_kg_m2, 1e-12);
  EXPECT_NEAR(f[idx::unsprung_velocity(rr)] - healthy[idx::unsprung_velocity(rr)],
              sp / v.unsprung_mass_kg[rr], 1e-9);
  EXPECT_EQ(f[idx::load_pressure(rr)],
            -x[idx::load_pressure(rr)] / params.hydraulic.bypass_time_constant_s);
  for (int i : {0, 1, 3}) {
    EXPECT_EQ(f[idx::load_pressure(i)], healthy[idx::load_pressure(i)]);
    EXPECT_EQ(f[idx::unsprung_velocity(i)], healthy[idx::unsprung_velocity(i)]);
  }
  const Vector4 forces = plant.actuator_forces_n(x, in);
  EXPECT_EQ(forces[rr], 0.0);
  EXPECT_EQ(forces[0], params.hydraulic.piston_area_m2 * x[idx::load_pressure(0)]);
  // The body acceleration output agrees with the right-hand side.
  const BodyAcceleration acc = plant.body_acceleration(x, in);
  EXPECT_DOUBLE_EQ(acc.heave_m_s2, f[idx::kHeaveVelocity]);
  EXPECT_DOUBLE_EQ(acc.roll_rad_s2, f[idx::kRollRate]);
}

ActuatorFaultSpec spec(ActuatorId a, ActuatorFaultKind k, double start_s,
                       std::optional<double> value = std::nullopt,
                       std::optional<double> duration_s = std::nullopt) {
  ActuatorFaultSpec s;
  s.actuator = a;
  s.kind = k;
  s.start_s = start_s;
  s.value = value;
  s.duration_s = duration_s;
  return s;
}

std::uint8_t bit(ActuatorFaultKind k) {
  return static_cast<std::uint8_t>(1u << static_cast<int>(k));
}

TEST(ActuatorFaultModel, StartDurationClearAndComposition) {
  const HydraulicParams h;
  ActuatorFaultModel m;
  m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kLeakage, 0.5, 100.0, 0.25), h);
  m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kLeakage, 0.6, 50.0), h);
  m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kSupplyLoss, 0.6, 0.5), h);
  m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kSupplyLoss, 0.6, 0.5), h);
  m.add(spec(ActuatorId::kFl, ActuatorFaultKind::kBypass, 0.0), h);
  ActuatorConditions c;
  m.apply(4999 * kTs, kTs, c);  // just before 0.5 s
  EXPECT_EQ(c[2], ActuatorCondition{});
  EXPECT_TRUE(c[1].bypassed);
  EXPECT_EQ(m.active()[2], 0);
  m.apply(5000 * kTs, kTs, c);  // the sample instant 0.5 s: on
  EXPECT_EQ(c[2].added_leakage_per_s, 100.0);
  EXPECT_EQ(m.active()[2], bit(ActuatorFaultKind::kLeakage));
  m.apply(6000 * kTs, kTs, c);
  EXPECT_EQ(c[2].added_leakage_per_s, 150.0);  // leakages add
  EXPECT_EQ(c[2].supply_scale, 0.25);          // scales multiply
  EXPECT_EQ(m.active()[2], bit(ActuatorFaultKind::kLeakage) | bit(ActuatorFaultKind::kSupplyLoss));
  m.apply(7500 * kTs, kTs, c);  // 0.5 + 0.25: the first leakage is over
  EXPECT_EQ(c[2].added_leakage_per_s, 50.0);
  m.clear(ActuatorId::kRr, 0.8);
  m.apply(8000 * kTs, kTs, c);
  EXPECT_EQ(c[2], ActuatorCondition{});
  EXPECT_TRUE(c[1].bypassed) << "a clear of rr leaves fl alone";
  m.clear(std::nullopt, 0.9);
  m.apply(9000 * kTs, kTs, c);
  EXPECT_EQ(c, ActuatorConditions{});
  EXPECT_EQ(describe(m.active()), "none");
}

TEST(ActuatorFaultModel, ClearedPendingFaultsFreeTheirSlotsAndPendingOnesStay) {
  const HydraulicParams h;
  ActuatorFaultModel m(3);
  ActuatorConditions c;
  m.apply(0.0, kTs, c);
  // A pending fault that ends before a later one starts is still to act.
  m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kLeakage, 0.5, 100.0, 0.1), h);
  m.add(spec(ActuatorId::kFl, ActuatorFaultKind::kBypass, 0.9), h);
  EXPECT_EQ(m.held(), 2u);
  EXPECT_NE(m.pending(kTs, kTs)[2], 0);
  m.add(spec(ActuatorId::kFl, ActuatorFaultKind::kBypass, 0.9), h);
  EXPECT_THROW(m.add(spec(ActuatorId::kFl, ActuatorFaultKind::kBypass, 0.9), h),
               std::invalid_argument);
  m.clear(std::nullopt, kTs);
  EXPECT_EQ(m.held(), 0u);
  EXPECT_EQ(m.pending(kTs, kTs), ActuatorFaultMask{});
  for (int k = 1; k <= 10; ++k) {
    m.add(spec(ActuatorId::kRr, ActuatorFaultKind::kBypass, k * kTs), h);
    m.clear(ActuatorId::kRr, k * kTs);
  }
  EXPECT_EQ(m.held(), 0u);
}

TEST(ActuatorFaultModel, BadValuesAreRefusedNamingTheFieldAndWhatIsExpected) {
  const HydraulicParams h;
  auto why = [&](const ActuatorFaultSpec& s) -> std::string {
    try {
      validate(s, h);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  using K = ActuatorFaultKind;
  const auto rr = ActuatorId::kRr;
  EXPECT_EQ(why(spec(rr, K::kLeakage, 0.5)),
            "fault.value = (none): required for kind leakage; expected a leakage coefficient "
            "[1/s] added to beta");
  EXPECT_EQ(why(spec(rr, K::kLeakage, 0.5, -1.0)),
            "fault.value = -1: expected a leakage coefficient [1/s] in (0, 1e5], added to beta "
            "(a larger one is a bypass)");
  EXPECT_EQ(why(spec(rr, K::kSupplyLoss, 0.5, 1.5)),
            "fault.value = 1.5: expected the fraction of the supply pressure left, in [0, 1]");
  EXPECT_EQ(why(spec(rr, K::kGainLoss, 0.5, std::nan(""))),
            "fault.value = nan: expected the fraction of the valve's flow gain left, in [0, 1]");
  EXPECT_EQ(why(spec(rr, K::kStuckSpool, 0.5, 0.02)),
            "fault.value = 0.02: expected a spool position [m] within the stroke +-0.012 (omit "
            "it to freeze the spool where it is)");
  EXPECT_EQ(why(spec(rr, K::kBypass, 0.5, 1.0)),
            "fault.value = 1: kind bypass takes no value; expected none");
  EXPECT_EQ(why(spec(rr, K::kBypass, -1.0)), "fault.start_s = -1: expected a finite time >= 0 s");
  EXPECT_EQ(why(spec(rr, K::kBypass, 0.5, std::nullopt, 0.0)),
            "fault.duration_s = 0: expected a finite duration > 0 s (omit it for a fault that "
            "lasts until cleared)");
  EXPECT_EQ(why(spec(rr, K::kStuckSpool, 0.5, -0.012)), "(accepted)");
  EXPECT_EQ(not_an_actuator_corner("rx"),
            "'rx' is not an actuator corner; expected one of: fr, fl, rr, rl");
}

TEST(ActuatorFaultModel, TheFaultsTextNamesSensorsThenActuators) {
  FaultMask s{};
  ActuatorFaultMask a{};
  EXPECT_EQ(describe_faults(s, a), "none");
  s[0] = 1;  // heave breakdown
  EXPECT_EQ(describe_faults(s, a), "heave:breakdown");
  a[2] = bit(ActuatorFaultKind::kBypass) | bit(ActuatorFaultKind::kLeakage);
  EXPECT_EQ(describe_faults(s, a), "heave:breakdown;actuator_rr:leakage;actuator_rr:bypass");
  s[0] = 0;
  EXPECT_EQ(describe_faults(s, a), "actuator_rr:leakage;actuator_rr:bypass");
}

TEST(ActuatorSupervisor, KnowsAnActuatorFaultAfterTheDelayAndSaysWhatItDoes) {
  FtcConfig cfg;
  cfg.enabled = true;
  cfg.detection_delay_s = 0.01;
  FtcSupervisor sup(cfg);
  ActuatorFaultMask a{};
  EXPECT_EQ(sup.update(0.0, FaultMask{}, a).action, FtcAction::kNominal);
  a[2] = bit(ActuatorFaultKind::kBypass);
  a[1] = bit(ActuatorFaultKind::kLeakage);
  FtcStatus st = sup.update(0.5, FaultMask{}, a);
  EXPECT_EQ(st.actuators_reallocated, 0) << "not before the detection delay";
  st = sup.update(0.5099, FaultMask{}, a);
  EXPECT_EQ(st.actuators_reallocated, 0);
  st = sup.update(0.51, FaultMask{}, a);
  EXPECT_EQ(st.actuators_reallocated, 0b0100);
  EXPECT_EQ(st.actuators_derated, 0b0010);
  EXPECT_EQ(st.action, FtcAction::kReallocated);
  EXPECT_EQ(describe(st), "actuator_fl->derated;actuator_rr->reallocated");
  // Off: nothing is done, however long the fault has been known.
  sup.set_enabled(false);
  EXPECT_EQ(sup.update(0.6, FaultMask{}, a), FtcStatus{});
}

TEST(ActuatorSupervisor, AKindLeftToTheOthersIsNeitherReallocatedNorDerated) {
  // ftc.actuator_response.<kind> = leave: the supervisor commands that corner as a healthy one. A
  // corner with a second fault whose plan is to reallocate is handled for that one alone.
  FtcConfig cfg;
  cfg.enabled = true;
  cfg.actuator_response[static_cast<int>(ActuatorFaultKind::kBypass)] = ActuatorResponse::kLeave;
  cfg.actuator_response[static_cast<int>(ActuatorFaultKind::kSupplyLoss)] =
      ActuatorResponse::kLeave;
  FtcSupervisor sup(cfg);
  ActuatorFaultMask a{};
  a[2] = bit(ActuatorFaultKind::kBypass);
  a[1] = bit(ActuatorFaultKind::kSupplyLoss);
  a[0] = bit(ActuatorFaultKind::kLeakage);
  FtcStatus st = sup.update(0.5, FaultMask{}, a);
  EXPECT_EQ(st.actuators_reallocated, 0);
  EXPECT_EQ(st.actuators_derated, 0b0001) << "only the leakage, whose plan is the default";
  EXPECT_EQ(describe(st), "actuator_fr->derated");
  a[0] = 0;
  EXPECT_EQ(sup.update(0.6, FaultMask{}, a).action, FtcAction::kNominal);
  // A left bypass beside a stuck spool at the same corner: the stuck spool still loses it.
  a[2] = bit(ActuatorFaultKind::kBypass) | bit(ActuatorFaultKind::kStuckSpool);
  st = sup.update(0.7, FaultMask{}, a);
  EXPECT_EQ(st.actuators_reallocated, 0b0100);
  EXPECT_EQ(st.actuators_derated, 0);
}

TEST(ActuatorScenario, TheKeysLoadAndBadOnesNameFileLineKeyAndWhatIsAllowed) {
  const Scenario s = parse_scenario(
      "events:\n"
      "  - {at_s: 0.5, fault: {actuator: rr, kind: supply_loss, value: 0.5, duration_s: 1}}\n"
      "  - {at_s: 1.0, clear: actuator_rr}\n",
      "a.yaml");
  ASSERT_EQ(s.events.size(), 2u);
  ASSERT_TRUE(s.events[0].actuator_fault);
  EXPECT_FALSE(s.events[0].fault);
  EXPECT_EQ(*s.events[0].actuator_fault,
            spec(ActuatorId::kRr, ActuatorFaultKind::kSupplyLoss, 0.5, 0.5, 1.0));
  ASSERT_TRUE(s.events[1].clear);
  EXPECT_EQ(s.events[1].clear->actuator, ActuatorId::kRr);

  auto error = [](const std::string& fault) {
    return scenario_error_of("events:\n  - at_s: 0.5\n    fault: " + fault + "\n", "b.yaml");
  };
  std::string e = error("{actuator: rx, kind: bypass}");
  EXPECT_TRUE(Contains(e,
                       "b.yaml line 3: events[0].fault.actuator: 'rx' is not an actuator "
                       "corner; expected one of: fr, fl, rr, rl"));
  e = error("{actuator: rr, kind: breakdown}");
  EXPECT_TRUE(Contains(e,
                       "events[0].fault.kind: 'breakdown' is not an actuator fault kind; "
                       "expected one of: stuck_spool, leakage"));
  e = error("{actuator: rr, kind: leakage, sigma: 1}");
  EXPECT_TRUE(Contains(e, "b.yaml line 3"));
  EXPECT_TRUE(Contains(e, "sigma"));
  e = error("{actuator: rr, kind: leakage}");
  EXPECT_TRUE(Contains(e,
                       "b.yaml line 3: events[0].fault.value = (none): required for kind "
                       "leakage"));
  e = error("{actuator: rr, sensor: heave, kind: leakage}");
  EXPECT_TRUE(Contains(e, "expected sensor or actuator, not both"));
  e = error("{actuator: rr, kind: stuck_spool, value: 0.05}");
  EXPECT_TRUE(Contains(e,
                       "events[0].fault.value = 0.05: expected a spool position [m] within "
                       "the stroke"));
  e = scenario_error_of("events:\n  - {at_s: 1, clear: actuator_rx}\n", "c.yaml");
  EXPECT_TRUE(Contains(e,
                       "c.yaml line 2: events[0].clear: 'actuator_rx' is not an actuator; "
                       "expected one of: actuator_fr"));
}

// --- runs --------------------------------------------------------------------------------

struct RunResult {
  std::vector<Sample> samples;
  RunStats stats;
  bool ok = true;
  std::string failure;
};

RunResult run(const Scenario& s, double until_s) {
  Simulation sim(s);
  RunResult r;
  const std::uint64_t n = sim.steps_for(until_s);
  r.samples.reserve(n + 1);
  for (std::uint64_t k = 0; k <= n; ++k) {
    r.samples.push_back(sim.begin_step());
    if (k == n) break;
    const AdvanceResult a = sim.finish_step();
    if (!a.ok) {
      r.ok = false;
      r.failure = a.message.data();
      break;
    }
  }
  r.stats = sim.run_stats();
  return r;
}

bool same_bits(const Sample& a, const Sample& b) {
  return a.x == b.x && a.y == b.y && a.accel.heave_m_s2 == b.accel.heave_m_s2 &&
         a.accel.pitch_rad_s2 == b.accel.pitch_rad_s2 &&
         a.accel.roll_rad_s2 == b.accel.roll_rad_s2 && a.actuator_force_n == b.actuator_force_n &&
         a.desired_force_n == b.desired_force_n && a.servo_input_m == b.servo_input_m &&
         a.estimate.z_m == b.estimate.z_m && a.ftc == b.ftc && a.faults == b.faults;
}

TEST(ActuatorRuns, AFaultThatIsNotActingChangesNoBit) {
  // The heave-fault-ftc experiment (a sensor fault, the observer substituted, ftc on) with an
  // actuator fault from 0.3 s: every sample before it is the same to the bit.
  const Scenario base = load_scenario(kPaper + "heave-fault-ftc.yaml");
  Scenario with = base;
  TimelineEvent e;
  e.at_s = 0.3;
  e.actuator_fault = spec(ActuatorId::kRr, ActuatorFaultKind::kBypass, 0.3);
  with.events.push_back(e);
  std::stable_sort(with.events.begin(), with.events.end(),
                   [](const TimelineEvent& a, const TimelineEvent& b) { return a.at_s < b.at_s; });
  const RunResult a = run(base, 0.35);
  const RunResult b = run(with, 0.35);
  ASSERT_TRUE(a.ok && b.ok);
  const std::size_t start = 3000;
  for (std::size_t k = 0; k < start; ++k) {
    ASSERT_TRUE(same_bits(a.samples[k], b.samples[k])) << "sample " << k;
  }
  // And from the start on, the fault acts: the rr force goes to zero in the sample.
  EXPECT_EQ(b.samples[start].actuator_force_n[2], 0.0);
  EXPECT_NE(a.samples[start].actuator_force_n[2], 0.0);
  EXPECT_EQ(describe_faults(b.samples[start].faults, b.samples[start].actuator_faults),
            "actuator_rr:bypass");
}

// RMS of the body accelerations over [t0, t1].
Vector3 rms(const RunResult& r, double t0, double t1) {
  Vector3 sum = Vector3::Zero();
  int n = 0;
  for (const Sample& s : r.samples) {
    if (s.t_s < t0 - 1e-12 || s.t_s > t1 + 1e-12) continue;
    const Vector3 a(s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2);
    sum += a.cwiseAbs2();
    ++n;
  }
  return (sum / n).cwiseSqrt();
}

struct Comparison {
  Vector3 passive, active, no_realloc, realloc;
  RunResult faulty, faulty_realloc;
};

Comparison compare(const std::string& kind) {
  const Scenario fault = load_scenario(kFaults + "actuator-" + kind + ".yaml");
  Comparison c;
  // The two fault-free baselines, once per process.
  static const Vector3 passive = rms(run(load_scenario(kPaper + "passive.yaml"), 4.0), 1.0, 4.0);
  static const Vector3 active = rms(run(load_scenario(kPaper + "active.yaml"), 4.0), 1.0, 4.0);
  c.passive = passive;
  c.active = active;
  Scenario off = fault;
  off.ftc.enabled = false;
  c.faulty = run(off, 4.0);
  c.faulty_realloc = run(fault, 4.0);
  EXPECT_TRUE(c.faulty.ok) << kind << ": " << c.faulty.failure;
  EXPECT_TRUE(c.faulty_realloc.ok) << kind << ": " << c.faulty_realloc.failure;
  c.no_realloc = rms(c.faulty, 1.0, 4.0);
  c.realloc = rms(c.faulty_realloc, 1.0, 4.0);
  std::printf(
      "%-12s passive %.3f %.3f %.3f | active %.3f %.3f %.3f | no realloc %.3f %.3f %.3f "
      "| realloc %.3f %.3f %.3f\n",
      kind.c_str(), c.passive[0], c.passive[1], c.passive[2], c.active[0], c.active[1], c.active[2],
      c.no_realloc[0], c.no_realloc[1], c.no_realloc[2], c.realloc[0], c.realloc[1], c.realloc[2]);
  return c;
}

// Every sample: the shipped fault with reallocation keeps each healthy actuator's demand
// within its limit (0.9 Ps), and the failed corner is not commanded once the fault is known.
void expect_bounded(const RunResult& r, int corner, bool lost, double limit_n) {
  for (const Sample& s : r.samples) {
    for (int i = 0; i < kNumCorners; ++i) {
      ASSERT_LE(std::abs(s.desired_force_n[i]), limit_n * (1 + 1e-12)) << s.t_s << " " << i;
    }
    if (lost && s.t_s >= 0.5) {
      ASSERT_EQ(s.desired_force_n[corner], 0.0) << s.t_s;
      ASSERT_EQ(s.servo_input_m[corner], 0.0) << s.t_s;
    }
    ASSERT_TRUE(s.x.allFinite()) << s.t_s;
  }
}

TEST(ActuatorRuns,
     BypassRearRightWithReallocationHalvesPassiveAndBeatsNoReallocationInPitchAndRoll) {
  // The target is "each axis below no reallocation and <= 0.5x passive". Holding the
  // body still with three actuators would take 5.9-6.5 kN at fr and rl against the 3.1 kN
  // limit (docs/concepts.md, "Actuator faults": scripts/actuator_report.py), so the allocation
  // trades the axes against each other; at the default weights it halves passive on every axis and
  // beats no reallocation in pitch and roll, while heave is worse than without reallocation.
  const Comparison c = compare("bypass");
  const PlantParams p;
  const double limit_n = 0.9 * p.hydraulic.supply_pressure_pa * p.hydraulic.piston_area_m2;
  expect_bounded(c.faulty_realloc, 2, true, limit_n);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_LE(c.realloc[axis], 0.5 * c.passive[axis]) << "axis " << axis;
  }
  EXPECT_LT(c.realloc[1], c.no_realloc[1]) << "pitch";
  EXPECT_LT(c.realloc[2], 0.2 * c.no_realloc[2]) << "roll";
  EXPECT_EQ(describe(c.faulty_realloc.samples.back().ftc), "actuator_rr->reallocated");
}

TEST(ActuatorRuns, EveryShippedKindStaysBoundedWithAndWithoutReallocation) {
  const PlantParams p;
  const double limit_n = 0.9 * p.hydraulic.supply_pressure_pa * p.hydraulic.piston_area_m2;
  for (const char* kind : {"stuck_spool", "leakage", "supply_loss", "gain_loss"}) {
    const Comparison c = compare(kind);
    const bool lost = std::string(kind) == "stuck_spool";
    expect_bounded(c.faulty_realloc, 2, lost, limit_n);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_LT(c.realloc[axis], c.passive[axis]) << kind << " axis " << axis;
    }
  }
}

// The worst axis of a run, each axis as a fraction of passive.
double worst_of_passive(const Vector3& run, const Vector3& passive) {
  return run.cwiseQuotient(passive).maxCoeff();
}

TEST(ActuatorRuns, WithReallocationEveryKindIsAtMost0p45OfPassiveOnEveryAxis) {
  // The documented figure (docs/actuator/table.md): with reallocation, every shipped kind is at
  // most 0.44x passive on every axis; the worst is the stuck spool's pitch, 0.442x. Bound
  // 0.45. And in every kind reallocation lowers the worst axis against leaving the corner to
  // the others: measured 0.40 against 1.25 (bypass), 0.44 against 0.91 (stuck spool), 0.06
  // against 1.23 (leakage), 0.18 against 0.82 (supply loss), 0.07 against 0.96 (gain loss);
  // held at <= 0.6x, 1.25x the closest (the stuck spool's 0.48x).
  for (const char* kind : {"bypass", "stuck_spool", "leakage", "supply_loss", "gain_loss"}) {
    const Comparison c = compare(kind);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_LE(c.realloc[axis], 0.45 * c.passive[axis]) << kind << " axis " << axis;
    }
    const double with = worst_of_passive(c.realloc, c.passive);
    const double without = worst_of_passive(c.no_realloc, c.passive);
    RecordProperty(std::string(kind) + "_worst_axis_of_passive_realloc", std::to_string(with));
    RecordProperty(std::string(kind) + "_worst_axis_of_passive_no_realloc",
                   std::to_string(without));
    EXPECT_LE(with, 0.6 * without) << kind;
  }
}

// The supervisor's response per kind (ftc.actuator_response, ftc_supervisor.hpp): the default is
// the better of reallocating and leaving the corner to the others by the worst body axis against
// passive. For each kind: the run with the kind left is the run of a car that does nothing
// about the fault (FTC off; these scenarios have no sensor fault), bit for bit, so that
// Comparison::no_realloc above is the `leave` plan, and the default's worst axis is below it
// (at most 0.6x, WithReallocationEveryKindIsAtMost0p45OfPassiveOnEveryAxis).
TEST(ActuatorResponse, EachKindLeftIsTheRunThatLeavesTheCornerToTheOthers) {
  for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
    const std::string kind(kActuatorFaultKindNames[k]);
    const Scenario fault = load_scenario(kFaults + "actuator-" + kind + ".yaml");
    Scenario left = fault;
    left.ftc.actuator_response[k] = ActuatorResponse::kLeave;
    Scenario off = fault;
    off.ftc.enabled = false;
    const RunResult a = run(left, 4.0), b = run(off, 4.0), c = run(fault, 4.0);
    ASSERT_TRUE(a.ok && b.ok && c.ok) << kind;
    ASSERT_EQ(a.samples.size(), b.samples.size()) << kind;
    int differing = 0;
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
      differing += a.samples[i].actuator_force_n != b.samples[i].actuator_force_n ||
                   a.samples[i].accel.heave_m_s2 != b.samples[i].accel.heave_m_s2;
    }
    EXPECT_EQ(differing, 0) << kind << ": the left plan is not the run that ignores the fault";
    EXPECT_EQ(a.samples.back().ftc.actuators_reallocated | a.samples.back().ftc.actuators_derated,
              0)
        << kind;
    // And the default plan does act on it (otherwise the comparison would be of one run).
    EXPECT_NE(c.samples.back().ftc.actuators_reallocated | c.samples.back().ftc.actuators_derated,
              0)
        << kind;
  }
}

TEST(ActuatorRuns, LeakageAndGainLossAreCompensatedToTheFaultFreeCar) {
  // The actuator can still deliver; only its valve law was wrong in layer 2, and reallocation
  // corrects it. Measured against the fault-free active car (RMS 1-4 s): leakage 0.92, 0.94,
  // 0.73x; gain loss 0.94, 0.98, 0.81x (heave, pitch, roll). Bound: within 10 % of it (no
  // more than 1.1x) on every axis; without reallocation the same faults are 4-14x it.
  for (const char* kind : {"leakage", "gain_loss"}) {
    const Comparison c = compare(kind);
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_LE(c.realloc[axis], 1.1 * c.active[axis]) << kind << " axis " << axis;
      EXPECT_GT(c.no_realloc[axis], 2.0 * c.active[axis]) << kind << " axis " << axis;
    }
  }
}

// The fraction of a run's samples in which layer 1 could not reproduce its body demand
// (RunStats::pressure_clip_samples: some corner at its limit, or the wrench not met).
double limited_fraction(const RunResult& r) {
  return static_cast<double>(r.stats.pressure_clip_samples) / static_cast<double>(r.samples.size());
}

// Where the corners left cannot hold the body within their limits, the allocation minimises
// the weighted body-acceleration error of each sample (force_allocation.hpp) and trades the
// axes. Measured (docs/claims.md, "Actuator faults"): layer 1 is limited in 94 % of the
// reallocated bypass run's samples (91 % stuck spool, 91 % supply loss; the runs without
// reallocation 92-94 %), and in 83-93 % of the samples after the fault the chosen plan's heave
// error is larger than the no-reallocation plan's at the same state. Neither weights nor a per-axis
// guard removes the trade in the closed loop (docs/claims.md: [3, 1, 1] leaves the stuck spool's
// pitch and roll worse than no reallocation; a guard that never lets any axis's error exceed the
// no-reallocation plan's, sample by sample, still ends with heave 1.2x worse for the bypass
// and roll at 0.55x passive); nor do a direction-preserving allocation, a layer-1 demand derated
// or reshaped (K1, sigma1, the full law) or a heave-first allocation (docs/claims.md, the
// measured table of each). These three tests pin the trade, one per lost or derated kind:
// the worse axes within 10 % of their measured ratio to no reallocation (a worse trade
// fails), the better ones at about twice their measured ratio. Should the allocation improve,
// they fail and the documentation must change with them.
struct Trade {
  Vector3 ratio;  // reallocation / no reallocation, per axis
  double limited;
};

Trade trade(const char* kind) {
  const Comparison c = compare(kind);
  Trade t{c.realloc.cwiseQuotient(c.no_realloc), limited_fraction(c.faulty_realloc)};
  std::printf(
      "%-12s realloc / no realloc %.3f %.3f %.3f, limited in %.3f of the samples "
      "(no realloc %.3f)\n",
      kind, t.ratio[0], t.ratio[1], t.ratio[2], t.limited, limited_fraction(c.faulty));
  return t;
}

TEST(ActuatorTrade, BypassTradesHeaveForPitchAndRoll) {
  // Measured: heave 5.096 against 2.847 m/s^2 (1.79x), pitch 2.455 against 2.628 (0.93x),
  // roll 0.319 against 3.854 (0.083x); limited in 0.939 of the samples.
  const Trade t = trade("bypass");
  EXPECT_GT(t.ratio[0], 1.0);
  EXPECT_LE(t.ratio[0], 1.1 * 1.79);
  EXPECT_LT(t.ratio[1], 1.0);
  EXPECT_LE(t.ratio[2], 2.0 * 0.083);
  EXPECT_GE(t.limited, 0.85);
}

TEST(ActuatorTrade, StuckSpoolTradesHeaveAndPitchForRoll) {
  // Measured: heave 3.912 against 2.070 m/s^2 (1.89x), pitch 2.848 against 2.501 rad/s^2
  // (1.14x), roll 1.084 against 2.807 (0.39x); limited in 0.914 of the samples.
  const Trade t = trade("stuck_spool");
  EXPECT_GT(t.ratio[0], 1.0);
  EXPECT_LE(t.ratio[0], 1.1 * 1.89);
  EXPECT_GT(t.ratio[1], 1.0);
  EXPECT_LE(t.ratio[1], 1.1 * 1.14);
  EXPECT_LE(t.ratio[2], 2.0 * 0.39);
  EXPECT_GE(t.limited, 0.85);
}

TEST(ActuatorTrade, SupplyLossTradesHeaveForPitchAndRoll) {
  // Measured: heave 1.857 against 0.663 m/s^2 (2.80x), pitch 1.165 against 2.286 (0.51x),
  // roll 0.229 against 2.527 (0.091x); limited in 0.910 of the samples.
  const Trade t = trade("supply_loss");
  EXPECT_GT(t.ratio[0], 1.0);
  EXPECT_LE(t.ratio[0], 1.1 * 2.80);
  EXPECT_LE(t.ratio[1], 2.0 * 0.51);
  EXPECT_LE(t.ratio[2], 2.0 * 0.091);
  EXPECT_GE(t.limited, 0.85);
}

}  // namespace
}  // namespace suspftc
