#include "suspftc/model/plant.hpp"

#include <algorithm>
#include <cmath>

namespace suspftc {

double signed_sqrt(double a) {
  return a >= 0.0 ? std::sqrt(a) : -std::sqrt(-a);
}

HeavePitchConstants heave_pitch_constants(const VehicleParams& v) {
  const auto& k = v.suspension_stiffness_n_m;
  const auto& c = v.suspension_damping_n_s_m;
  const double a = v.cg_to_front_axle_m, b = v.cg_to_rear_axle_m;
  const double kf = k[0] + k[1], kr = k[2] + k[3], cf = c[0] + c[1], cr = c[2] + c[3];
  return HeavePitchConstants{(kf + kr) / v.sprung_mass_kg, (cf + cr) / v.sprung_mass_kg,
                             (b * kr - a * kf) / v.pitch_inertia_kg_m2,
                             (b * cr - a * cf) / v.pitch_inertia_kg_m2};
}

BodyPose BodyPose::from_state(const State& x) {
  return BodyPose{x[idx::kHeave],     x[idx::kHeaveVelocity], x[idx::kPitch],
                  x[idx::kPitchRate], x[idx::kRoll],          x[idx::kRollRate]};
}

Plant::Plant(const PlantParams& params)
    : params_(params),
      relief_pressure_pa_(params.hydraulic.relief_pressure_ratio *
                          params.hydraulic.supply_pressure_pa),
      inv_spool_time_constant_per_s_(1.0 / params.hydraulic.spool_time_constant_s),
      inv_spool_stop_time_constant_per_s_(1.0 / params.hydraulic.spool_stop_time_constant_s) {
  validate(params_);
  const VehicleParams& v = params_.vehicle;
  const double a = v.cg_to_front_axle_m, b = v.cg_to_rear_axle_m;
  const double c = v.cg_to_right_wheels_m, d = v.cg_to_left_wheels_m;
  lever_x_m_ << a, a, -b, -b;
  lever_y_m_ << -c, d, -c, d;
  for (int i = 0; i < kNumCorners; ++i) {
    ks_[i] = v.suspension_stiffness_n_m[i];
    cs_[i] = v.suspension_damping_n_s_m[i];
    mu_[i] = v.unsprung_mass_kg[i];
    ku_[i] = v.tyre_stiffness_n_m[i];
  }
  const CornerArray load = suspftc::static_wheel_load_n(v);
  for (int i = 0; i < kNumCorners; ++i) static_load_n_[i] = load[i];
  unilateral_ = v.tyre_contact == TyreContact::kUnilateral;
}

inline Vector4 Plant::forces_at(const CornerKinematics& k, const Vector4& zu, const Vector4& dzu,
                                const Vector4& pressure, bool engaged) const {
  Vector4 f = -ks_.cwiseProduct(k.body_height_m - zu) - cs_.cwiseProduct(k.body_velocity_m_s - dzu);
  if (engaged) f += params_.hydraulic.piston_area_m2 * pressure;
  return f;
}

inline Vector4 Plant::forces_at(const CornerKinematics& k, const Vector4& zu, const Vector4& dzu,
                                const Vector4& pressure, const PlantInput& input) const {
  Vector4 f = forces_at(k, zu, dzu, pressure, input.actuators_engaged);
  if (input.actuators_engaged) {
    // A bypassed actuator pushes with nothing: its corner carries the spring and damper alone
    // (the same expression forces_at uses; the other corners are untouched).
    for (int i = 0; i < kNumCorners; ++i) {
      if (input.actuators[i].bypassed) {
        f[i] = -ks_[i] * (k.body_height_m[i] - zu[i]) - cs_[i] * (k.body_velocity_m_s[i] - dzu[i]);
      }
    }
  }
  return f;
}

Vector4 Plant::body_forces_n(const BodyPose& body, const Vector4& zu, const Vector4& dzu,
                             const Vector4& pressure, bool engaged) const {
  return forces_at(corner_kinematics(body), zu, dzu, pressure, engaged);
}

BodyAcceleration Plant::body_acceleration(const BodyPose& body, const Vector4& forces) const {
  CornerKinematics k;
  double unused;
  body_angle_sincos(body.theta_rad, unused, k.cos_theta);
  body_angle_sincos(body.phi_rad, unused, k.cos_phi);
  return acceleration_at(k, forces);
}

inline BodyAcceleration Plant::acceleration_at(const CornerKinematics& k,
                                               const Vector4& forces) const {
  const VehicleParams& v = params_.vehicle;
  BodyAcceleration acc;
  acc.heave_m_s2 = forces.sum() / v.sprung_mass_kg;
  acc.pitch_rad_s2 = k.cos_theta * lever_x_m_.dot(forces) / v.pitch_inertia_kg_m2;
  acc.roll_rad_s2 = k.cos_phi * lever_y_m_.dot(forces) / v.roll_inertia_kg_m2;
  return acc;
}

inline double Plant::spool_rate_m_s(int i, double spool_m, const PlantInput& input) const {
  const HydraulicParams& h = params_.hydraulic;
  const ActuatorCondition& cond = input.actuators[i];
  const double inv_tau = inv_spool_time_constant_per_s_;
  const double inv_tau_stop = inv_spool_stop_time_constant_per_s_;
  // The end stops: the spool cannot close on a stop faster than its distance to it over the
  // stop's time constant, so it comes to rest there whatever the input asks (and, if a step
  // carried it past, goes back). A clamp, not a switch: the right-hand side stays continuous,
  // and implicit integrators (CVODE) do not step across the stop.
  // A stuck spool ignores u: it stays put, or goes to its jammed target.
  const double dzv = !cond.spool_stuck
                         ? (input.servo_input_m[i] - spool_m) * inv_tau
                         : (cond.stuck_at_target ? (cond.stuck_spool_m - spool_m) * inv_tau : 0.0);
  return std::clamp(dzv, (-h.spool_stroke_m - spool_m) * inv_tau_stop,
                    (h.spool_stroke_m - spool_m) * inv_tau_stop);
}

void Plant::servo_rows(const State& x, const PlantInput& input, State& xdot) const {
  for (int i = 0; i < kNumCorners; ++i) {
    xdot[idx::spool_position(i)] = spool_rate_m_s(i, x[idx::spool_position(i)], input);
  }
}

void Plant::derivatives(const State& x, const PlantInput& input, const Vector4& road,
                        State& xdot) const {
  const HydraulicParams& h = params_.hydraulic;
  const BodyPose body = BodyPose::from_state(x);
  const CornerKinematics k = corner_kinematics(body);

  Vector4 zu, dzu, pressure, spool;
  for (int i = 0; i < kNumCorners; ++i) {
    zu[i] = x[idx::unsprung_height(i)];
    dzu[i] = x[idx::unsprung_velocity(i)];
    pressure[i] = x[idx::load_pressure(i)];
    spool[i] = x[idx::spool_position(i)];
  }
  const bool engaged = input.actuators_engaged;
  const Vector4 forces = forces_at(k, zu, dzu, pressure, input);

  for (int i = 0; i < kNumCorners; ++i) {
    xdot[idx::unsprung_height(i)] = dzu[i];
    // m_u zdd_u = -F_ij - k_u (z_u - z_r): the tyre is a linear spring (the paper's).
    xdot[idx::unsprung_velocity(i)] = (-forces[i] - ku_[i] * (zu[i] - road[i])) / mu_[i];
    const ActuatorCondition& cond = input.actuators[i];
    if (engaged && !cond.bypassed) {
      xdot[idx::load_pressure(i)] =
          pressure_rate_pa_s(pressure[i], spool[i], k.body_velocity_m_s[i] - dzu[i], cond);
    } else {
      xdot[idx::load_pressure(i)] = -pressure[i] / h.bypass_time_constant_s;
    }
    xdot[idx::spool_position(i)] = spool_rate_m_s(i, spool[i], input);
  }

  if (unilateral_) {
    // m_u zdd_u = -F_ij + N_ij - F_static,ij with N = max(0, F_static + k_u (z_r - z_u)):
    // off the road the wheel feels only the suspension, its weight and the springs' preload.
    // (A loop of its own: the linear tyre's loop above stays as it was, to the bit and the ns.)
    for (int i = 0; i < kNumCorners; ++i) {
      xdot[idx::unsprung_velocity(i)] =
          (-forces[i] + std::max(-static_load_n_[i], ku_[i] * (road[i] - zu[i]))) / mu_[i];
    }
  }
  const BodyAcceleration acc = acceleration_at(k, forces);
  xdot[idx::kHeave] = body.dz_m_s;
  xdot[idx::kHeaveVelocity] = acc.heave_m_s2;
  xdot[idx::kPitch] = body.dtheta_rad_s;
  xdot[idx::kPitchRate] = acc.pitch_rad_s2;
  xdot[idx::kRoll] = body.dphi_rad_s;
  xdot[idx::kRollRate] = acc.roll_rad_s2;
}

BodyAcceleration Plant::body_acceleration(const State& x, const PlantInput& input) const {
  const BodyPose body = BodyPose::from_state(x);
  Vector4 zu, dzu, pressure;
  for (int i = 0; i < kNumCorners; ++i) {
    zu[i] = x[idx::unsprung_height(i)];
    dzu[i] = x[idx::unsprung_velocity(i)];
    pressure[i] = x[idx::load_pressure(i)];
  }
  const CornerKinematics k = corner_kinematics(body);
  return acceleration_at(k, forces_at(k, zu, dzu, pressure, input));
}

Vector4 Plant::actuator_forces_n(const State& x, const PlantInput& input) const {
  Vector4 f = actuator_forces_n(x, input.actuators_engaged);
  for (int i = 0; i < kNumCorners; ++i) {
    if (input.actuators[i].bypassed) f[i] = 0.0;
  }
  return f;
}

Vector4 Plant::actuator_forces_n(const State& x, bool engaged) const {
  Vector4 f = Vector4::Zero();
  if (!engaged) return f;
  for (int i = 0; i < kNumCorners; ++i) {
    f[i] = params_.hydraulic.piston_area_m2 * x[idx::load_pressure(i)];
  }
  return f;
}

void Plant::contact_switches(const State& x, const Vector4& road, double* g) const {
  for (int i = 0; i < kNumCorners; ++i) {
    g[i] = static_load_n_[i] + ku_[i] * (road[i] - x[idx::unsprung_height(i)]);
  }
}

Vector4 Plant::contact_force_n(const State& x, const Vector4& road) const {
  Vector4 n;
  contact_switches(x, road, n.data());
  if (unilateral_) n = n.cwiseMax(0.0);
  return n;
}

Vector4 Plant::tyre_load_n(const State& x, const Vector4& road) const {
  Vector4 f;
  for (int i = 0; i < kNumCorners; ++i) {
    f[i] = ku_[i] * (road[i] - x[idx::unsprung_height(i)]);
    if (unilateral_) f[i] = std::max(-static_load_n_[i], f[i]);
  }
  return f;
}

std::uint8_t Plant::off_road_mask(const State& x, const Vector4& road) const {
  Vector4 g;
  contact_switches(x, road, g.data());
  std::uint8_t mask = 0;
  for (int i = 0; i < kNumCorners; ++i) {
    if (g[i] < 0.0) mask = static_cast<std::uint8_t>(mask | (1u << i));
  }
  return mask;
}

Plant::InputMatrix Plant::input_matrix() const {
  InputMatrix g = InputMatrix::Zero();
  for (int i = 0; i < kNumCorners; ++i) {
    g(idx::spool_position(i), i) = inv_spool_time_constant_per_s_;
  }
  return g;
}

Plant::InputMatrix Plant::disturbance_matrix() const {
  InputMatrix f = InputMatrix::Zero();
  for (int i = 0; i < kNumCorners; ++i) f(idx::unsprung_velocity(i), i) = ku_[i] / mu_[i];
  return f;
}

}  // namespace suspftc
