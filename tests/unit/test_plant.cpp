// Physics of the 22-state plant: the paper's printed constants, the rigid-tyre modes,
// energy decay of the unforced passive system, the input-affine structure, the sign
// conventions, and parameter validation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "suspftc/model/plant.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

double round_to(double v, int decimals) {
  const double s = std::pow(10.0, decimals);
  return std::round(v * s) / s;
}

TEST(PaperConstants, ObserverErrorDynamicsMatchPrintedValues) {
  // Paper eqs. (10)-(14) print 97.3, 2.8, 14.44 and 0.4352; computed here from the struct.
  const HeavePitchConstants c = heave_pitch_constants(VehicleParams{});
  EXPECT_DOUBLE_EQ(round_to(c.stiffness_over_mass_per_s2, 1), 97.3);
  EXPECT_DOUBLE_EQ(round_to(c.damping_over_mass_per_s, 1), 2.8);
  EXPECT_DOUBLE_EQ(round_to(c.pitch_stiffness_coupling_per_m_s2, 2), 14.44);
  EXPECT_DOUBLE_EQ(round_to(c.pitch_damping_coupling_per_m_s, 4), 0.4352);
}

TEST(PaperConstants, CarSetDampingWouldNotReproduceThem) {
  // The public car set has c_sr = 1000: the check must be able to tell.
  VehicleParams v;
  v.suspension_damping_n_s_m = {1000, 1000, 1000, 1000};
  const HeavePitchConstants c = heave_pitch_constants(v);
  EXPECT_NE(round_to(c.damping_over_mass_per_s, 1), 2.8);
  EXPECT_NE(round_to(c.pitch_damping_coupling_per_m_s, 4), 0.4352);
}

// Numerical Jacobian of the passive plant at the equilibrium.
Eigen::Matrix<double, kNumStates, kNumStates> passive_jacobian(const Plant& plant) {
  Eigen::Matrix<double, kNumStates, kNumStates> a;
  PlantInput in;
  in.actuators_engaged = false;
  const State x0 = State::Zero();
  for (int j = 0; j < kNumStates; ++j) {
    const double h = 1e-7;
    State xp = x0, xm = x0, fp, fm;
    xp[j] += h;
    xm[j] -= h;
    plant.derivatives(xp, in, Vector4::Zero(), fp);
    plant.derivatives(xm, in, Vector4::Zero(), fm);
    a.col(j) = (fp - fm) / (2 * h);
  }
  return a;
}

TEST(LinearisedModes, RigidTyreHeavePitchRollMatchAnalytic) {
  PlantParams p;
  p.vehicle.tyre_stiffness_n_m = {1e11, 1e11, 1e11, 1e11};  // the rigid-tyre limit
  const Plant plant(p);
  const auto a = passive_jacobian(plant);
  Eigen::EigenSolver<Eigen::Matrix<double, kNumStates, kNumStates>> es(a);

  // Analytic rigid-tyre body modes: M^-1 K of heave/pitch/roll with the wheels fixed.
  const VehicleParams& v = p.vehicle;
  const auto& k = v.suspension_stiffness_n_m;
  const Vector4 lx = plant.lever_x_m(), ly = plant.lever_y_m();
  Eigen::Matrix3d kk = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d g(1.0, lx[i], ly[i]);
    kk += k[i] * g * g.transpose();
  }
  const Eigen::Vector3d m(v.sprung_mass_kg, v.pitch_inertia_kg_m2, v.roll_inertia_kg_m2);
  const Eigen::Matrix3d mk = m.cwiseInverse().asDiagonal() * kk;
  Eigen::EigenSolver<Eigen::Matrix3d> body(mk);
  std::vector<double> analytic;
  for (int i = 0; i < 3; ++i) analytic.push_back(std::sqrt(body.eigenvalues()[i].real()));
  std::sort(analytic.begin(), analytic.end());
  // Against the closed form, independent of the eigen-solver: roll is uncoupled
  // (w^2 = k_phi/Ixx, k_phi = sum k ly^2), and heave and pitch couple through
  // k_ztheta = sum k lx (-31 200 N with set A), so that
  //   w^2 = (w_z^2 + w_th^2)/2 -+ sqrt(((w_z^2 - w_th^2)/2)^2 + k_ztheta^2/(M Iyy)),
  // w_z^2 = sum k/M, w_th^2 = sum k lx^2/Iyy. Set A (docs/model-reference.md §3): 9.652,
  // 13.014, 13.362 rad/s; the reference's uncoupled values are 9.87, 12.9, 13.4 rad/s.
  double kz = 0, kzt = 0, kth = 0, kph = 0;
  for (int i = 0; i < 4; ++i) {
    kz += k[i];
    kzt += k[i] * lx[i];
    kth += k[i] * lx[i] * lx[i];
    kph += k[i] * ly[i] * ly[i];
  }
  const double wz2 = kz / v.sprung_mass_kg, wth2 = kth / v.pitch_inertia_kg_m2;
  const double split = std::sqrt(0.25 * (wz2 - wth2) * (wz2 - wth2) +
                                 kzt * kzt / (v.sprung_mass_kg * v.pitch_inertia_kg_m2));
  std::vector<double> closed = {std::sqrt(0.5 * (wz2 + wth2) - split),
                                std::sqrt(0.5 * (wz2 + wth2) + split),
                                std::sqrt(kph / v.roll_inertia_kg_m2)};
  std::sort(closed.begin(), closed.end());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(analytic[i], closed[i], 1e-9 * closed[i]) << i;
  EXPECT_NEAR(analytic[0], 9.652, 5e-4);  // set A's heave mode, by hand from the numbers above

  std::vector<double> numeric;
  for (int i = 0; i < kNumStates; ++i) {
    const auto l = es.eigenvalues()[i];
    if (l.imag() > 1.0 && std::abs(l) < 30.0) numeric.push_back(std::abs(l));
  }
  std::sort(numeric.begin(), numeric.end());
  ASSERT_EQ(numeric.size(), 3u) << "expected three lightly damped body modes below 30 rad/s";
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(numeric[i], analytic[i], 0.02 * analytic[i]) << "mode " << i;
  }
}

TEST(LinearisedModes, WheelHopNearReferenceValue) {
  const Plant plant(PlantParams{});
  const auto a = passive_jacobian(plant);
  Eigen::EigenSolver<Eigen::Matrix<double, kNumStates, kNumStates>> es(a);
  // sqrt((k_s + k_u)/m_u) = 61.8 rad/s at the front (reference §3).
  int found = 0;
  for (int i = 0; i < kNumStates; ++i) {
    const auto l = es.eigenvalues()[i];
    if (l.imag() > 0 && std::abs(std::abs(l) - 61.8) < 1.5) ++found;
  }
  EXPECT_GE(found, 2);
}

double mechanical_energy_j(const Plant& plant, const State& x) {
  const VehicleParams& v = plant.params().vehicle;
  const BodyPose b = BodyPose::from_state(x);
  const CornerKinematics k = plant.corner_kinematics(b);
  double e = 0.5 * v.sprung_mass_kg * b.dz_m_s * b.dz_m_s +
             0.5 * v.pitch_inertia_kg_m2 * b.dtheta_rad_s * b.dtheta_rad_s +
             0.5 * v.roll_inertia_kg_m2 * b.dphi_rad_s * b.dphi_rad_s;
  for (int i = 0; i < 4; ++i) {
    const double zu = x[idx::unsprung_height(i)], dzu = x[idx::unsprung_velocity(i)];
    const double defl = k.body_height_m[i] - zu;
    e += 0.5 * v.unsprung_mass_kg[i] * dzu * dzu +
         0.5 * v.suspension_stiffness_n_m[i] * defl * defl +
         0.5 * v.tyre_stiffness_n_m[i] * zu * zu;
  }
  return e;
}

TEST(Energy, UnforcedPassiveSystemLosesEnergyMonotonicallyAndComesToRest) {
  Scenario s;
  s.road = BumpRoad{BumpRoad::Shape::kStep, {0, 0, 0, 0}, 0.0, 1.0, 20.0};  // flat road
  s.initial_mode = ControllerMode::kPassive;
  s.sample_period_s = 1e-3;
  s.initial_state[idx::kHeave] = 0.05;
  s.initial_state[idx::kPitch] = 0.02;
  s.initial_state[idx::kRoll] = -0.03;
  s.initial_state[idx::unsprung_height(1)] = 0.01;
  Simulation sim(s);
  const double e0 = mechanical_energy_j(sim.plant(), sim.state());
  ASSERT_GT(e0, 100.0);
  double prev = e0;
  for (int k = 0; k < 8000; ++k) {
    sim.begin_step();
    ASSERT_TRUE(sim.finish_step().ok);
    const double e = mechanical_energy_j(sim.plant(), sim.state());
    // Monotone within integrator tolerance (relative 1e-6 of the initial energy).
    ASSERT_LE(e, prev + 1e-6 * e0) << "energy grew at t = " << sim.time_s();
    prev = e;
  }
  EXPECT_LT(prev, 1e-6 * e0) << "not at rest after 8 s";
}

TEST(InputAffine, DerivativesAreDriftPlusGuPlusFd) {
  const Plant plant(PlantParams{});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(-1.0, 1.0);
  const auto g = plant.input_matrix();
  const auto f = plant.disturbance_matrix();
  for (int trial = 0; trial < 20; ++trial) {
    State x;
    for (int i = 0; i < kNumStates; ++i) x[i] = 0.05 * u01(rng);
    for (int i = 0; i < 4; ++i) {
      x[idx::load_pressure(i)] = 5e6 * u01(rng);
      x[idx::spool_position(i)] = 1e-3 * u01(rng);
    }
    PlantInput in;
    for (int i = 0; i < 4; ++i) in.servo_input_m[i] = 1e-3 * u01(rng);
    Vector4 d;
    for (int i = 0; i < 4; ++i) d[i] = 0.1 * u01(rng);
    State full, drift;
    plant.derivatives(x, in, d, full);
    PlantInput zero;
    plant.derivatives(x, zero, Vector4::Zero(), drift);
    const State affine = drift + g * in.servo_input_m + f * d;
    for (int i = 0; i < kNumStates; ++i) {
      EXPECT_NEAR(full[i], affine[i], 1e-9 * (1.0 + std::abs(full[i]))) << "state x" << i + 1;
    }
  }
  // G: 1/tau in rows 4, 8, 12, 16; F: k_u/m_u in rows 2, 6, 10, 14 (1-based).
  EXPECT_DOUBLE_EQ(g(3, 0), 30.0);
  EXPECT_DOUBLE_EQ(g(15, 3), 30.0);
  EXPECT_DOUBLE_EQ(f(1, 0), 190000.0 / 59.0);
  EXPECT_DOUBLE_EQ(f(13, 3), 190000.0 / 59.0);
  EXPECT_DOUBLE_EQ(g.sum(), 120.0);
}

TEST(SignConventions, PitchRaisesFrontRollRaisesLeft) {
  const Plant plant(PlantParams{});
  BodyPose pitch{0, 0, 0.01, 0, 0, 0};
  const CornerKinematics kp = plant.corner_kinematics(pitch);
  EXPECT_GT(kp.body_height_m[0], 0.0);  // fr up
  EXPECT_GT(kp.body_height_m[1], 0.0);  // fl up
  EXPECT_LT(kp.body_height_m[2], 0.0);  // rr down
  BodyPose roll{0, 0, 0, 0, 0.01, 0};
  const CornerKinematics kr = plant.corner_kinematics(roll);
  EXPECT_LT(kr.body_height_m[0], 0.0);  // right side down
  EXPECT_GT(kr.body_height_m[1], 0.0);  // left side up
  // A positive pressure pushes the body up and the wheel down.
  State x = State::Zero();
  x[idx::load_pressure(0)] = 1e6;
  State xd;
  plant.derivatives(x, PlantInput{}, Vector4::Zero(), xd);
  EXPECT_GT(xd[idx::kHeaveVelocity], 0.0);
  EXPECT_LT(xd[idx::unsprung_velocity(0)], 0.0);
  EXPECT_LT(xd[idx::kRollRate], 0.0);  // fr pushes the right side up: roll negative
  // Extension lowers the pressure: body moving up relative to the wheel.
  State xe = State::Zero();
  xe[idx::kHeaveVelocity] = 0.1;
  plant.derivatives(xe, PlantInput{}, Vector4::Zero(), xd);
  EXPECT_LT(xd[idx::load_pressure(0)], 0.0);
}

TEST(Passive, BypassGivesNoActuatorForce) {
  const Plant plant(PlantParams{});
  State x = State::Zero();
  x[idx::load_pressure(2)] = 3e6;
  PlantInput bypass;
  bypass.actuators_engaged = false;
  EXPECT_EQ(plant.actuator_forces_n(x, false), Vector4::Zero());
  State xd;
  plant.derivatives(x, bypass, Vector4::Zero(), xd);
  EXPECT_DOUBLE_EQ(xd[idx::kHeaveVelocity], 0.0);  // no force on the body
  EXPECT_LT(xd[idx::load_pressure(2)], 0.0);       // pressure relaxes
  EXPECT_NEAR(plant.actuator_forces_n(x, true)[2], 3e6 * 3.35e-4, 1e-9);
}

TEST(Validation, RejectsBadParametersNamingTheField) {
  auto expect_rejected = [](PlantParams p, const std::string& field) {
    try {
      Plant plant(p);
      FAIL() << "accepted bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  PlantParams p;
  p.vehicle.sprung_mass_kg = 0.0;
  expect_rejected(p, "vehicle.sprung_mass_kg");
  p = {};
  p.vehicle.pitch_inertia_kg_m2 = -2.0;
  expect_rejected(p, "vehicle.pitch_inertia_kg_m2");
  p = {};
  p.vehicle.suspension_stiffness_n_m[2] = -1.0;
  expect_rejected(p, "vehicle.suspension_stiffness_n_m.rr");
  p = {};
  p.vehicle.tyre_stiffness_n_m[3] = std::nan("");
  expect_rejected(p, "vehicle.tyre_stiffness_n_m.rl");
  p = {};
  p.hydraulic.supply_pressure_pa = 0.0;
  expect_rejected(p, "hydraulics.supply_pressure_pa");
  p = {};
  p.vehicle.roll_inertia_kg_m2 = INFINITY;
  expect_rejected(p, "vehicle.roll_inertia_kg_m2");
  p = {};
  p.hydraulic.servo_input_limit_m = 0.0;
  expect_rejected(p, "hydraulics.servo_input_limit_m = 0: expected a finite value > 0");
  p = {};
  p.hydraulic.spool_stroke_m = 0.009;  // inside the 1 cm demand limit
  expect_rejected(p,
                  "hydraulics.spool_stroke_m = 0.009: expected a stroke >= "
                  "hydraulics.spool_travel_limit_m (0.01 m)");
  p = {};
  p.hydraulic.relief_pressure_ratio = 0.9;
  expect_rejected(p,
                  "hydraulics.relief_pressure_ratio = 0.9: expected a ratio to the supply "
                  "pressure >= 1");
  p = {};
  p.hydraulic.relief_flow_gain_per_s = -1.0;
  expect_rejected(p, "hydraulics.relief_flow_gain_per_s");
}

// The actuator's hardware limits: the spool's end stops and the relief valves.
TEST(HardwareLimits, TheSpoolComesToRestAtItsStopAndMovesBackFreely) {
  const Plant plant(PlantParams{});
  const HydraulicParams& h = plant.params().hydraulic;
  const double stroke = h.spool_stroke_m, tau = h.spool_time_constant_s;
  const double tau_stop = h.spool_stop_time_constant_s;
  State x = State::Zero();
  PlantInput in;
  State xd;
  x[idx::spool_position(0)] = stroke;  // fr at the outer stop, asked further out: held
  in.servo_input_m[0] = 0.5;
  x[idx::spool_position(1)] = -stroke;  // fl at the inner stop, asked back in: free
  in.servo_input_m[1] = 0.0;
  x[idx::spool_position(2)] = 0.5 * stroke;  // rr far from the stop, asked out: free
  in.servo_input_m[2] = 0.5;
  x[idx::spool_position(3)] = -1.001 * stroke;  // rl past its stop (a step's overshoot)
  in.servo_input_m[3] = -0.5;
  plant.derivatives(x, in, Vector4::Zero(), xd);
  EXPECT_EQ(xd[idx::spool_position(0)], 0.0);
  EXPECT_DOUBLE_EQ(xd[idx::spool_position(1)], stroke / tau);
  EXPECT_DOUBLE_EQ(xd[idx::spool_position(2)], (0.5 - 0.5 * stroke) / tau);
  EXPECT_NEAR(xd[idx::spool_position(3)], 0.001 * stroke / tau_stop, 1e-9);  // back to the stop
  // 0.2 mm short of the stop, the fastest input cannot close on it faster than the cushion.
  x[idx::spool_position(0)] = stroke - 2e-4;
  plant.derivatives(x, in, Vector4::Zero(), xd);
  EXPECT_NEAR(xd[idx::spool_position(0)], 2e-4 / tau_stop, 1e-9);
  EXPECT_LT(xd[idx::spool_position(0)], (0.5 - x[idx::spool_position(0)]) / tau);
}

TEST(HardwareLimits, TheReliefValvesBleedOnlyBeyondTheirSetting) {
  PlantParams no_relief;
  no_relief.hydraulic.relief_flow_gain_per_s = 0.0;
  const Plant plant(PlantParams{}), bare(no_relief);
  const HydraulicParams& h = plant.params().hydraulic;
  const double setting = h.relief_pressure_ratio * h.supply_pressure_pa;
  State x = State::Zero();
  x[idx::load_pressure(0)] = 1.2 * setting;   // beyond, pushing up
  x[idx::load_pressure(1)] = -1.1 * setting;  // beyond, pulling down
  x[idx::load_pressure(2)] = 0.99 * setting;  // below: no relief
  x[idx::load_pressure(3)] = -0.5 * setting;
  x[idx::kHeaveVelocity] = 0.3;  // the pistons pump
  PlantInput in;
  in.servo_input_m = Vector4(0.5, -0.5, 0.5, 0.0);
  State with, without;
  plant.derivatives(x, in, Vector4::Zero(), with);
  bare.derivatives(x, in, Vector4::Zero(), without);
  EXPECT_DOUBLE_EQ(with[idx::load_pressure(0)],
                   without[idx::load_pressure(0)] - h.relief_flow_gain_per_s * 0.2 * setting);
  EXPECT_DOUBLE_EQ(with[idx::load_pressure(1)],
                   without[idx::load_pressure(1)] + h.relief_flow_gain_per_s * 0.1 * setting);
  EXPECT_EQ(with[idx::load_pressure(2)], without[idx::load_pressure(2)]);
  EXPECT_EQ(with[idx::load_pressure(3)], without[idx::load_pressure(3)]);
}

}  // namespace
}  // namespace suspftc
