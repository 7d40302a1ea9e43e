#pragma once
// The nonlinear 22-state full-vehicle model with four electro-hydraulic actuators
// (model-reference §1-4), in input-affine form  xdot = f(x) + G u + F d,  y = C x, C = I,
// inside the actuators' hardware limits: a spool at its end stop (|z_v| = spool_stroke_m)
// moves no further out, and the relief valves bleed |P| beyond relief_pressure_ratio * Ps.
//
// The tyre (VehicleParams::tyre_contact, parameters.hpp states the force and its signs): the
// paper's linear spring, or a unilateral contact that carries the static wheel load and lets
// the wheel leave the road. Unilateral, the wheel rows of f have a kink where the contact force
// crosses zero (f stays continuous); the input-affine form (the F matrix) is then that of the
// wheels on the road only.
//
// Plant is a constant description: it holds parameters and precomputed geometry and
// nothing that changes during a run; every method is a pure function of its arguments.
// It knows nothing of integrators or transport.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "suspftc/model/parameters.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

// The condition of one corner's actuator over a sample: what an actuator fault
// (faults/actuator_faults.hpp) does to the hydraulics. The defaults are the healthy actuator,
// and each is an exact identity in the equations (a leakage added as + 0, scales as * 1), so a
// healthy condition leaves every result unchanged bit for bit.
struct ActuatorCondition {
  // Added to beta in the pressure equation [1/s], like beta itself (worn seals: more internal
  // leakage across the piston). >= 0.
  double added_leakage_per_s = 0.0;
  double supply_scale = 1.0;     // the valve sees supply_scale * Ps (a pump or line failing)
  double flow_gain_scale = 1.0;  // the orifice law's gamma scaled (a contaminated valve)
  // The spool no longer follows u: without a target it stays where it is (dz_v = 0); with one
  // it goes to stuck_spool_m at the spool's own pace, dz_v = (stuck_spool_m - z_v) / tau, and
  // stays there (a pilot stage jammed at that command). Inside the end stops either way.
  bool spool_stuck = false;
  bool stuck_at_target = false;
  double stuck_spool_m = 0.0;
  // The actuator carries no force, as in passive: S*P == 0 on body and wheel, and the load
  // pressure relaxes to zero with bypass_time_constant_s (a failed bypass valve stuck open).
  bool bypassed = false;
  bool operator==(const ActuatorCondition&) const = default;
};
using ActuatorConditions = std::array<ActuatorCondition, kNumCorners>;  // fr, fl, rr, rl

// What the plant receives from the controller, held between samples (zero-order hold).
struct PlantInput {
  Vector4 servo_input_m = Vector4::Zero();  // u_ij, the spool position command [m]
  // false: passive suspension. The actuators are bypassed: no actuator force
  // (S*P == 0) and the load pressure relaxes to zero. A closed valve is *not* passive.
  bool actuators_engaged = true;
  // The actuators' condition (faults) over the sample; not the controller's to set: the
  // sampled loop writes the fault model's state here at every sample instant.
  ActuatorConditions actuators{};
};

// Body pose and rates: the six body states in the paper's order.
// sign(a) * sqrt(|a|): the valve orifice law evaluated without NaN when |P| briefly exceeds Ps
// through piston pumping (model-reference §4).
double signed_sqrt(double a);

struct BodyPose {
  double z_m, dz_m_s, theta_rad, dtheta_rad_s, phi_rad, dphi_rad_s;
  static BodyPose from_state(const State& x);
};

// Per-corner suspension quantities at a state.
struct CornerKinematics {
  Vector4 body_height_m;      // z_s,ij = z + lx sin(theta) + ly sin(phi)
  Vector4 body_velocity_m_s;  // dz_s,ij
  double cos_theta, cos_phi;  // of the pose they were computed at (the body dynamics use them)
};

class Plant {
 public:
  explicit Plant(const PlantParams& params);  // validates; throws std::invalid_argument

  const PlantParams& params() const { return params_; }
  const Vector4& lever_x_m() const { return lever_x_m_; }  // +a front, -b rear
  const Vector4& lever_y_m() const { return lever_y_m_; }  // -c right, +d left

  CornerKinematics corner_kinematics(const BodyPose& body) const;

  // The load pressure's rate with the actuator engaged [Pa/s], the pressure equation of one
  // corner (model-reference §3): leakage, piston flow for the relative velocity dz_s - dz_u
  // (extension lowers the pressure), orifice flow through the spool opening, relief valves.
  double pressure_rate_pa_s(double pressure_pa, double spool_m,
                            double relative_velocity_m_s) const {
    return pressure_rate_pa_s(pressure_pa, spool_m, relative_velocity_m_s, ActuatorCondition{});
  }
  // The same for an actuator in `condition`: beta + added leakage, supply_scale * Ps,
  // flow_gain_scale * gamma (the relief valves keep their absolute setting). Healthy, it is
  // the equation above to the bit.
  double pressure_rate_pa_s(double pressure_pa, double spool_m, double relative_velocity_m_s,
                            const ActuatorCondition& condition) const {
    // One equation, below; inlined here, the slope it also computes is dead code.
    return pressure_rate_and_slope(pressure_pa, spool_m, relative_velocity_m_s, condition)
        .rate_pa_s;
  }

  // The rate and its slope d(rate)/dP [1/s], from one square root (the fault detector's
  // pressure model steps it linearly implicitly): -beta - gamma |z_v| / (2 sqrt|Ps' - sgn P|)
  // less the relief gain beyond the setting. At |Ps' - sgn P| = 0 the slope is -infinity;
  // it is returned as at 1 Pa from there. The orifice term is gamma z_v sign(a) sqrt(|a|)
  // with a = Ps' - sgn P (signed_sqrt(a), to the bit).
  struct PressureRate {
    double rate_pa_s, slope_per_s;
  };
  PressureRate pressure_rate_and_slope(double pressure_pa, double spool_m,
                                       double relative_velocity_m_s,
                                       const ActuatorCondition& condition) const {
    const HydraulicParams& h = params_.hydraulic;
    const double sgn = spool_m > 0.0 ? 1.0 : (spool_m < 0.0 ? -1.0 : 0.0);
    const double beta = h.leakage_beta_per_s + condition.added_leakage_per_s;
    const double gamma = h.flow_gamma * condition.flow_gain_scale;
    const double supply = h.supply_pressure_pa * condition.supply_scale;
    const double drop = supply - sgn * pressure_pa;
    const double root = std::sqrt(std::abs(drop));
    PressureRate r;
    r.rate_pa_s = -beta * pressure_pa - h.alpha_n_m5 * h.piston_area_m2 * relative_velocity_m_s +
                  gamma * spool_m * std::copysign(root, drop);
    r.slope_per_s = -beta - gamma * std::abs(spool_m) / (2.0 * std::max(root, 1.0));
    const double excess = std::abs(pressure_pa) - relief_pressure_pa_;
    if (excess > 0.0) {
      r.rate_pa_s -= h.relief_flow_gain_per_s * std::copysign(excess, pressure_pa);
      r.slope_per_s -= h.relief_flow_gain_per_s;
    }
    return r;
  }

  // Upward force on the body at each corner [N]:
  //   F_ij = -k_s (z_s - z_u) - c_s (dz_s - dz_u) + S P_ij   (the S P term only when engaged).
  Vector4 body_forces_n(const BodyPose& body, const Vector4& unsprung_height_m,
                        const Vector4& unsprung_velocity_m_s, const Vector4& load_pressure_pa,
                        bool actuators_engaged) const;

  // Body accelerations produced by a set of corner forces (the rigid-body part of §2.3).
  BodyAcceleration body_acceleration(const BodyPose& body, const Vector4& body_forces_n) const;

  // Full right-hand side: xdot = f(x) + G u + F d, with the actuator mode and the actuators'
  // condition (faults) of `input`.
  void derivatives(const State& x, const PlantInput& input, const Vector4& road_height_m,
                   State& xdot) const;
  // The rows of derivatives() that the servo command u enters: the four spool rates. The rest
  // of xdot is untouched; each row written is derivatives()' own, to the bit.
  void servo_rows(const State& x, const PlantInput& input, State& xdot) const;

  // Outputs the paper plots, at any state (a bypassed actuator carries no force).
  BodyAcceleration body_acceleration(const State& x, const PlantInput& input) const;
  Vector4 actuator_forces_n(const State& x, bool actuators_engaged) const;  // S*P_ij
  Vector4 actuator_forces_n(const State& x, const PlantInput& input) const;

  // Input-affine pieces. f(x) includes the road-free part only (d = 0, u = 0).
  using InputMatrix = Eigen::Matrix<double, kNumStates, kNumCorners>;
  InputMatrix input_matrix() const;        // G: 1/tau in rows 4, 8, 12, 16 (1-based)
  InputMatrix disturbance_matrix() const;  // F: k_u/m_u in rows 2, 6, 10, 14 (wheels on the road)

  // The tyre. The static load on each tyre [N] (static_wheel_load_n of the parameters).
  const Vector4& static_wheel_load_n() const { return static_load_n_; }
  bool unilateral_tyres() const { return unilateral_; }
  // The road's normal force on each wheel [N], > 0 up: F_static + k_u (z_r - z_u), clipped at 0
  // for a unilateral tyre; a linear tyre's may be negative (it pulls the wheel down).
  Vector4 contact_force_n(const State& x, const Vector4& road_height_m) const;
  // Bit i (corner fr, fl, rr, rl): F_static + k_u (z_r - z_u) < 0 at corner i. Unilateral, the
  // wheel is in the air; linear, the tyre pulls on the road, where a real wheel would have left
  // it (off_road_mask either way; airborne_mask is 0 for a linear tyre: its wheel never leaves).
  std::uint8_t off_road_mask(const State& x, const Vector4& road_height_m) const;
  std::uint8_t airborne_mask(const State& x, const Vector4& road_height_m) const {
    return unilateral_ ? off_road_mask(x, road_height_m) : std::uint8_t{0};
  }
  // The tyre's force on the wheel less its static load [N], > 0 up, the road's term of the
  // wheel's equation: k_u (z_r - z_u) linear, max(-F_static, k_u (z_r - z_u)) unilateral.
  Vector4 tyre_load_n(const State& x, const Vector4& road_height_m) const;
  // The switching functions of the unilateral contact, g_i = F_static + k_u (z_r - z_u) [N]
  // per corner: the contact changes where one crosses zero (an integrator's root events).
  void contact_switches(const State& x, const Vector4& road_height_m, double* g) const;

 private:
  // dz_v/dt of corner i: the first-order lag towards u (or a stuck spool's target), clamped
  // by the end stops (derivatives() says why a clamp).
  double spool_rate_m_s(int corner, double spool_m, const PlantInput& input) const;
  BodyAcceleration acceleration_at(const CornerKinematics& k, const Vector4& forces) const;
  Vector4 forces_at(const CornerKinematics& k, const Vector4& zu, const Vector4& dzu,
                    const Vector4& pressure, bool engaged) const;
  Vector4 forces_at(const CornerKinematics& k, const Vector4& zu, const Vector4& dzu,
                    const Vector4& pressure, const PlantInput& input) const;

  PlantParams params_;
  double relief_pressure_pa_;                  // relief_pressure_ratio * Ps
  double inv_spool_time_constant_per_s_;       // 1 / tau_v
  double inv_spool_stop_time_constant_per_s_;  // 1 / tau_stop
  Vector4 lever_x_m_;
  Vector4 lever_y_m_;
  Vector4 ks_, cs_, mu_, ku_;
  Vector4 static_load_n_;    // F_static,ij
  bool unilateral_ = false;  // TyreContact::kUnilateral
};

// The four constants of the heave/pitch observer error dynamics (paper eqs. 7-12), from the
// parameters: sum K / M, sum C / M, (b K_r - a K_f) / Iyy and (b C_r - a C_f) / Iyy, with
// K_f = k_fr + k_fl, K_r = k_rr + k_rl and likewise for the damping.
struct HeavePitchConstants {
  double stiffness_over_mass_per_s2;         // 97.3 with the reference set
  double damping_over_mass_per_s;            // 2.8
  double pitch_stiffness_coupling_per_m_s2;  // 14.44 [1/(m s^2)] (rad/s^2 per m)
  double pitch_damping_coupling_per_m_s;     // 0.4352
};
HeavePitchConstants heave_pitch_constants(const VehicleParams& v);

// sin and cos of a body angle (pitch, roll) into s and c. The right-hand side needs them at
// every integrator stage; for |angle| <= 0.25 rad (a body tilt of 14 degrees: always, on a car)
// a degree-13/14 Taylor polynomial gives them to within an ulp of libm at a fraction of its
// cost; larger angles go to libm.
inline void body_angle_sincos(double x, double& s, double& c) {
  if (!(std::abs(x) <= 0.25)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  // The first omitted terms, x^15/15! and x^14/14!, are below 1e-19 of the result here.
  const double x2 = x * x;
  s = x * (1.0 +
           x2 * (-1.0 / 6 +
                 x2 * (1.0 / 120 + x2 * (-1.0 / 5040 +
                                         x2 * (1.0 / 362880 + x2 * (-1.0 / 39916800 +
                                                                    x2 * (1.0 / 6227020800.0)))))));
  c = 1.0 + x2 * (-1.0 / 2 +
                  x2 * (1.0 / 24 +
                        x2 * (-1.0 / 720 + x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 +
                                                                     x2 * (1.0 / 479001600.0))))));
}

// Inline: the loop calls it about ten times a sample, often for a part of it only.
inline CornerKinematics Plant::corner_kinematics(const BodyPose& body) const {
  double s_th, c_th, s_ph, c_ph;
  body_angle_sincos(body.theta_rad, s_th, c_th);
  body_angle_sincos(body.phi_rad, s_ph, c_ph);
  CornerKinematics k;
  k.body_height_m = Vector4::Constant(body.z_m) + lever_x_m_ * s_th + lever_y_m_ * s_ph;
  k.body_velocity_m_s = Vector4::Constant(body.dz_m_s) + lever_x_m_ * (c_th * body.dtheta_rad_s) +
                        lever_y_m_ * (c_ph * body.dphi_rad_s);
  k.cos_theta = c_th;
  k.cos_phi = c_ph;
  return k;
}

}  // namespace suspftc
