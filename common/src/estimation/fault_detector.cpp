#include "suspftc/estimation/fault_detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

// The reading's body states replaced by the body model's: the pose the plant's functions take.
State with_body(const State& y, const FdiEstimates& e) {
  State s = y;
  s[idx::kHeave] = e.z_m;
  s[idx::kHeaveVelocity] = e.dz_m_s;
  s[idx::kPitch] = e.theta_rad;
  s[idx::kPitchRate] = e.dtheta_rad_s;
  s[idx::kRoll] = e.phi_rad;
  s[idx::kRollRate] = e.dphi_rad_s;
  return s;
}

// Each corner's relative velocity dz_s - dz_u: the body's from the body model (so that no body
// sensor's fault reaches the load-cell residuals), the wheel's from its sensor.
Vector4 relative_velocity(const Plant& plant, const State& y, const FdiEstimates& e) {
  const CornerKinematics k = plant.corner_kinematics(
      BodyPose{e.z_m, e.dz_m_s, e.theta_rad, e.dtheta_rad_s, e.phi_rad, e.dphi_rad_s});
  Vector4 v;
  for (int i = 0; i < kNumCorners; ++i)
    v[i] = k.body_velocity_m_s[i] - y[idx::unsprung_velocity(i)];
  return v;
}

}  // namespace

void validate(const FdiConfig& c) {
  require_non_negative("fdi.arm_after_s", c.arm_after_s);
  require_positive("fdi.heave_threshold_m", c.heave_threshold_m);
  require_positive("fdi.heave_rate_threshold_m_s", c.heave_rate_threshold_m_s);
  require_positive("fdi.pitch_threshold_rad", c.pitch_threshold_rad);
  require_positive("fdi.pitch_rate_threshold_rad_s", c.pitch_rate_threshold_rad_s);
  require_positive("fdi.roll_threshold_rad", c.roll_threshold_rad);
  require_positive("fdi.roll_rate_threshold_rad_s", c.roll_rate_threshold_rad_s);
  require_positive("fdi.spool_threshold_m", c.spool_threshold_m);
  require_positive("fdi.force_threshold_pa", c.force_threshold_pa);
  require_positive("fdi.threshold_scale", c.threshold_scale);
  require_positive("fdi.pressure_correction_s", c.pressure_correction_s);
  require_non_negative("fdi.body_correction_s", c.body_correction_s);
  require_non_negative("fdi.spool_correction_s", c.spool_correction_s);
  require_non_negative("fdi.spool_from_pressure_s", c.spool_from_pressure_s);
  require_non_negative("fdi.noise_sigmas", c.noise_sigmas);
  require_non_negative("fdi.saturation_recovery_s", c.saturation_recovery_s);
  require_at_least("fdi.hold_samples", c.hold_samples, 1);
  require_at_least("fdi.clear_samples", c.clear_samples, 1);
  require_at_least("fdi.isolation_samples", c.isolation_samples, 0);
  require(c.clear_fraction > 0.0 && c.clear_fraction <= 1.0, "fdi.clear_fraction", c.clear_fraction,
          "a number in (0, 1]");
}

std::string describe_alarms(std::uint16_t alarms) {
  std::string out;
  for (int r = 0; r < kNumResiduals; ++r) {
    if (!(alarms & (1u << r))) continue;
    if (!out.empty()) out += ';';
    out += kResidualNames[r];
  }
  return out.empty() ? "none" : out;
}

std::string describe(const FdiStatus& s) {
  std::string out;
  for (int i = 0; i < kNumSensors; ++i) {
    const int r = residual_index(static_cast<SensorId>(i));
    const char* state = s.isolated[i] == kIsolated           ? "isolated"
                        : s.isolated[i] == kCandidate        ? "candidate"
                        : (r >= 0 && (s.alarms & (1u << r))) ? "alarm"
                                                             : nullptr;
    if (!state) continue;
    out += fmt::format("{}{}:{}", out.empty() ? "" : ";", kSensorNames[i], state);
  }
  return out.empty() ? "none" : out;
}

std::string describe_residual(const FdiStatus& s, int r) {
  return fmt::format("{} {:.2g}{}", kResidualNames[r], s.residual[r],
                     (s.alarms & (1u << r)) ? "*" : "");
}

std::string describe_isolated(const FaultMask& isolated) {
  std::string out, candidates;
  for (int i = 0; i < kNumSensors; ++i) {
    std::string& to = isolated[i] == kCandidate ? candidates : out;
    if (!isolated[i]) continue;
    to += to.empty() ? "" : (isolated[i] == kCandidate ? "|" : ";");
    to += kSensorNames[i];
  }
  if (!candidates.empty()) out += (out.empty() ? "" : ";") + candidates;
  return out.empty() ? "none" : out;
}

FaultDetector::FaultDetector(const Plant& model, const FdiConfig& config,
                             const ModelUncertainty& uncertainty, const SensorNoise& noise)
    : plant_(model), config_(config), uncertainty_(uncertainty), noise_(noise) {
  validate(config_);
  // The pulls are what robustness to a stated model error or noise costs (a body sensor's fault
  // then reaches the pressure models through the body model before its own residual alarms; a drift
  // slower than the pull follows it): without one, the models stay open-loop.
  if (!uncertainty_.any() && !any_noise(noise_)) config_.body_correction_s = 0.0;
  if (uncertainty_[ParamGroup::kHydraulics] == 0.0) {
    config_.spool_correction_s = 0.0;
    config_.spool_from_pressure_s = 0.0;
  }
  for (int g = 0; g < kNumParamGroups; ++g) {
    const double f = uncertainty_.fraction[g];
    require(std::isfinite(f) && f >= 0.0 && f < 1.0,
            fmt::format("model.uncertainty.{}", kParamGroupNames[g]), f,
            "a fraction in [0, 1) (0.1: each parameter of the group within 10 % of the car's)");
    // The car's parameter is the model's over (1 + e), |e| <= f: a rate linear in the
    // parameter is off by at most f / (1 - f) of its term, a rate over a mass or a time
    // constant by f of it; the model with the group times 1 + f / (1 - f) gives both.
    if (f > 0.0)
      edge_[g].emplace(scaled(plant_.params(), static_cast<ParamGroup>(g), f / (1.0 - f)));
  }
  for (const SensorNoiseSpec& n : noise_) {
    for (double sigma : n.sigma)
      require(std::isfinite(sigma) && sigma >= 0.0, "sensor noise sigma", sigma,
              "a finite value >= 0");
  }
}

void FaultDetector::reset(const State& y) {
  est_.z_m = y[idx::kHeave];
  est_.dz_m_s = y[idx::kHeaveVelocity];
  est_.theta_rad = y[idx::kPitch];
  est_.dtheta_rad_s = y[idx::kPitchRate];
  est_.phi_rad = y[idx::kRoll];
  est_.dphi_rad_s = y[idx::kRollRate];
  for (int i = 0; i < kNumCorners; ++i) {
    est_.spool_m[i] = y[idx::spool_position(i)];
    est_.pressure_pa[i] = y[idx::load_pressure(i)];
  }
  last_relative_velocity_m_s_ = relative_velocity(plant_, y, est_);
  last_accel_ = {};  // set at the first update, with the input that acts from the start
  above_.fill(0);
  below_.fill(0);
  held_samples_.fill(0);
  frozen_samples_.fill(0);
  last_y_ = y;
  last_body_model_ = {est_.z_m,          est_.dz_m_s,  est_.theta_rad,
                      est_.dtheta_rad_s, est_.phi_rad, est_.dphi_rad_s};
  // The models start on the readings, so their errors start within the readings' noise: the
  // bounds start there (with noise 0, at 0) and carry the start's error until the pulls have
  // taken it out, the detector armed all along.
  const double k = config_.noise_sigmas;
  auto sigma = [&](SensorId sensor, int j) {
    return k * noise_[static_cast<int>(sensor)].sigma[j];
  };
  for (int j = 0; j < 3; ++j) {
    bound_pos_[j] = sigma(kResidualSensor[j], 0);
    bound_rate_[j] = sigma(kResidualSensor[j], 1);
  }
  held_bound_pos_ = bound_pos_;
  held_bound_rate_ = bound_rate_;
  for (int i = 0; i < kNumCorners; ++i) {
    bound_spool_m_[i] = sigma(kResidualSensor[kFirstSpoolResidual + i], 0);
    bound_pressure_pa_[i] = sigma(kResidualSensor[kFirstForceResidual + i], 0);
  }
  pattern_ = decided_pattern_ = first_ = 0;
  episode_samples_ = 0;
  decision_ = 0;
  ambiguous_ = false;
  started_ = false;
  status_ = FdiStatus{};
}

void FaultDetector::set_rates(double dt_s) {
  if (dt_s == decay_dt_s_) return;  // the sample period, constant in a run: once
  const HydraulicParams& h = plant_.params().hydraulic;
  const VehicleParams& v = plant_.params().vehicle;
  decay_dt_s_ = dt_s;
  spool_decay_ = std::exp(-dt_s / h.spool_time_constant_s);
  bypass_decay_ = std::exp(-dt_s / h.bypass_time_constant_s);
  for (int j = 0; j < kPressureSubsteps; ++j)
    substep_decay_[j] = std::exp(-(j + 0.5) / kPressureSubsteps * dt_s / h.spool_time_constant_s);
  half_decay_ = std::exp(-0.5 * dt_s / h.spool_time_constant_s);
  recovery_samples_ = static_cast<int>(std::ceil(config_.saturation_recovery_s / dt_s - 1e-9));

  // Each body axis's stiffness and damping over its inertia (the error dynamics' own terms).
  const Vector4& lx = plant_.lever_x_m();
  const Vector4& ly = plant_.lever_y_m();
  const std::array<double, 3> inertia = {v.sprung_mass_kg, v.pitch_inertia_kg_m2,
                                         v.roll_inertia_kg_m2};
  for (int j = 0; j < 3; ++j) {
    double k = 0.0, c = 0.0;
    for (int i = 0; i < kNumCorners; ++i) {
      const double arm = j == 0 ? 1.0 : (j == 1 ? lx[i] : ly[i]);
      k += v.suspension_stiffness_n_m[i] * arm * arm;
      c += v.suspension_damping_n_s_m[i] * arm * arm;
    }
    stiffness_per_s2_[j] = k / inertia[j];
    damping_per_s_[j] = c / inertia[j];
  }

  // The noise part of the thresholds (what the stated sigmas make of each residual; a sum of
  // variances, each source through the filter it passes, as the header says).
  const double k = config_.noise_sigmas;
  const double lambda_b = config_.body_correction_s > 0.0 ? 1.0 / config_.body_correction_s : 0.0;
  const double g_b = lambda_b * dt_s;  // the body pull's gain per sample
  auto sigma = [&](SensorId sensor, int j) { return noise_[static_cast<int>(sensor)].sigma[j]; };
  std::array<double, 3> model_rate_var{};  // the body model's rate noise, per axis
  for (int j = 0; j < 3; ++j) {
    const SensorId sensor = kResidualSensor[j];
    // The wheels and load cells drive the body model: their noise as a force at each corner.
    double force_var = 0.0;
    for (int i = 0; i < kNumCorners; ++i) {
      const double arm = j == 0 ? 1.0 : (j == 1 ? lx[i] : ly[i]);
      const auto wheel = static_cast<SensorId>(static_cast<int>(SensorId::kWheelFr) + i);
      const auto cell = static_cast<SensorId>(static_cast<int>(SensorId::kForceFr) + i);
      const double fz = v.suspension_stiffness_n_m[i] * sigma(wheel, 0);
      const double fv = v.suspension_damping_n_s_m[i] * sigma(wheel, 1);
      const double fp = h.piston_area_m2 * sigma(cell, 0);
      force_var += arm * arm * (fz * fz + fv * fv + fp * fp);
    }
    const double accel_var = force_var / (inertia[j] * inertia[j]);
    const double lambda = lambda_b + damping_per_s_[j];
    model_rate_var[j] =
        accel_var * dt_s / (2.0 * lambda) + 0.5 * g_b * sigma(sensor, 1) * sigma(sensor, 1);
    const double model_pos_var =
        model_rate_var[j] / (lambda * lambda) + 0.5 * g_b * sigma(sensor, 0) * sigma(sensor, 0);
    rate_noise_floor_[j] = k * std::sqrt(sigma(sensor, 1) * sigma(sensor, 1) + model_rate_var[j]);
    noise_floor_[j] = k * std::sqrt(sigma(sensor, 0) * sigma(sensor, 0) + model_pos_var);
  }
  const double lambda_p = 1.0 / config_.pressure_correction_s;
  const double alpha_s = h.alpha_n_m5 * h.piston_area_m2;
  for (int i = 0; i < kNumCorners; ++i) {
    const auto lvdt = static_cast<SensorId>(static_cast<int>(SensorId::kSpoolFr) + i);
    const auto wheel = static_cast<SensorId>(static_cast<int>(SensorId::kWheelFr) + i);
    const auto cell = static_cast<SensorId>(static_cast<int>(SensorId::kForceFr) + i);
    noise_floor_[kFirstSpoolResidual + i] = k * sigma(lvdt, 0);
    // The pressure model integrates the relative velocity: the wheel sensor's rate noise
    // (white) and the body model's at the corner (coloured by the body pull) enter at alpha S.
    const double body_v_var =
        model_rate_var[0] + lx[i] * lx[i] * model_rate_var[1] + ly[i] * ly[i] * model_rate_var[2];
    const double wheel_v = sigma(wheel, 1);
    const double rate_var = alpha_s * alpha_s *
                            (wheel_v * wheel_v * dt_s / (2.0 * lambda_p) +
                             body_v_var / (lambda_p * (lambda_p + lambda_b)));
    const double cell_var = sigma(cell, 0) * sigma(cell, 0) * (1.0 + 0.5 * dt_s * lambda_p);
    noise_floor_[kFirstForceResidual + i] = k * std::sqrt(cell_var + rate_var);
  }
}

void FaultDetector::advance_models(const State& y, const PlantInput& held, double dt_s) {
  const HydraulicParams& h = plant_.params().hydraulic;
  // Body: Heun over the sample, the wheels and load cells linear between the two readings.
  // The start's acceleration is the last sample's end-of-step one (Heun in PEC mode: taken
  // at the predicted pose, O(dt^2) from the corrected one), one evaluation per sample.
  const BodyAcceleration a0 = last_accel_;
  FdiEstimates p = est_;
  p.z_m += dt_s * est_.dz_m_s;
  p.dz_m_s += dt_s * a0.heave_m_s2;
  p.theta_rad += dt_s * est_.dtheta_rad_s;
  p.dtheta_rad_s += dt_s * a0.pitch_rad_s2;
  p.phi_rad += dt_s * est_.dphi_rad_s;
  p.dphi_rad_s += dt_s * a0.roll_rad_s2;
  const BodyAcceleration a1 = plant_.body_acceleration(with_body(y, p), held);
  last_accel_ = a1;
  const double half = 0.5 * dt_s;
  FdiEstimates b = est_;
  b.z_m += half * (est_.dz_m_s + p.dz_m_s);
  b.dz_m_s += half * (a0.heave_m_s2 + a1.heave_m_s2);
  b.theta_rad += half * (est_.dtheta_rad_s + p.dtheta_rad_s);
  b.dtheta_rad_s += half * (a0.pitch_rad_s2 + a1.pitch_rad_s2);
  b.phi_rad += half * (est_.dphi_rad_s + p.dphi_rad_s);
  b.dphi_rad_s += half * (a0.roll_rad_s2 + a1.roll_rad_s2);
  // A non-finite step (faulty readings far out of range) leaves the model where it was.
  if (std::isfinite(b.z_m + b.dz_m_s + b.theta_rad + b.dtheta_rad_s + b.phi_rad + b.dphi_rad_s)) {
    est_.z_m = b.z_m;
    est_.dz_m_s = b.dz_m_s;
    est_.theta_rad = b.theta_rad;
    est_.dtheta_rad_s = b.dtheta_rad_s;
    est_.phi_rad = b.phi_rad;
    est_.dphi_rad_s = b.dphi_rad_s;
  }

  const Vector4 v_now = relative_velocity(plant_, y, est_);
  Vector4 target, spool_before;
  for (int i = 0; i < kNumCorners; ++i) {
    const ActuatorCondition& cond = held.actuators[i];
    // Spool: the first-order lag with the input held, exact; a stuck spool as the plant's.
    spool_before[i] = est_.spool_m[i];
    target[i] = !cond.spool_stuck      ? held.servo_input_m[i]
                : cond.stuck_at_target ? cond.stuck_spool_m
                                       : spool_before[i];
    est_.spool_m[i] = std::clamp(target[i] + (spool_before[i] - target[i]) * spool_decay_,
                                 -h.spool_stroke_m, h.spool_stroke_m);
    if (!held.actuators_engaged || cond.bypassed) est_.pressure_pa[i] *= bypass_decay_;
  }
  // Pressure: the theta method linearised over the sample, theta = 1/2 (the trapezoid, second
  // order) while the step is short against the pressure's time constant, towards 1 (implicit
  // Euler, which does not ring) where it is not (near Ps, beyond the relief setting); the
  // spool on its exact lag and the relative velocity linear between the two readings. A
  // corner whose pressure is stiff over the sample, or whose spool moves more than 1 % of its
  // travel in it (the loop driving it hard), is stepped again in kPressureSubsteps.
  const double travel_m = plant_.params().hydraulic.spool_travel_limit_m;
  auto step = [&](int i, double p0, double step_s, double frac, double decay) {
    const double spool = std::clamp(target[i] + (spool_before[i] - target[i]) * decay,
                                    -h.spool_stroke_m, h.spool_stroke_m);
    const double v =
        last_relative_velocity_m_s_[i] + frac * (v_now[i] - last_relative_velocity_m_s_[i]);
    const Plant::PressureRate f = plant_.pressure_rate_and_slope(p0, spool, v, held.actuators[i]);
    const double h_slope = step_s * std::min(f.slope_per_s, 0.0);
    const double theta = h_slope > -1.0 ? 0.5 : 1.0 + 0.5 / h_slope;
    return std::pair{p0 + step_s * f.rate_pa_s / (1.0 - theta * h_slope), h_slope};
  };
  for (int i = 0; i < kNumCorners; ++i) {
    if (!held.actuators_engaged || held.actuators[i].bypassed) continue;
    double& pm = est_.pressure_pa[i];
    const auto [next, h_slope] = step(i, pm, dt_s, 0.5, half_decay_);
    const bool fast = std::abs(est_.spool_m[i] - spool_before[i]) > 0.01 * travel_m;
    if (h_slope > -0.5 && !fast) {
      if (std::isfinite(next)) pm = next;
      continue;
    }
    for (int j = 0; j < kPressureSubsteps; ++j) {
      const double sub =
          step(i, pm, dt_s / kPressureSubsteps, (j + 0.5) / kPressureSubsteps, substep_decay_[j])
              .first;
      if (std::isfinite(sub)) pm = sub;
    }
  }
  last_relative_velocity_m_s_ = v_now;
}

void FaultDetector::bound_model_error(const State& y, const PlantInput& held, double dt_s) {
  // What the stated uncertainty can make of each model over this sample: the difference of the
  // models' rates with each group at its edge (at the model's own state and input, where the
  // car's would be), summed over the groups, through the model error's own dynamics, the
  // comparison system e' = -lambda e + |rate error| of each model (its pull and its own decay).
  // A bound on |e| while e started at zero (the models start on the readings), first order in
  // the uncertainty. Nothing here when no group has one.
  if (!uncertainty_.any() && !any_noise(noise_)) return;
  const HydraulicParams& h = plant_.params().hydraulic;
  const State pose = with_body(y, est_);
  const BodyAcceleration a = plant_.body_acceleration(pose, held);
  std::array<double, 3> d{};
  for (const auto& e : edge_) {
    if (!e) continue;
    const BodyAcceleration ae = e->body_acceleration(pose, held);
    d[0] += std::abs(ae.heave_m_s2 - a.heave_m_s2);
    d[1] += std::abs(ae.pitch_rad_s2 - a.pitch_rad_s2);
    d[2] += std::abs(ae.roll_rad_s2 - a.roll_rad_s2);
  }
  const double lambda_b = config_.body_correction_s > 0.0 ? 1.0 / config_.body_correction_s : 0.0;
  for (int j = 0; j < 3; ++j) {
    // Position and rate pulled alike; the springs couple the position's error back into the
    // rate's (the dampers only take from it: left out, the bound is the safer for it). Implicit
    // Euler: it decays no faster than the exact exponential.
    // An axis left free (its residual alarms, its sensor is isolated or saturated) runs open
    // loop: its bound grows (no decay is claimed for the body's lightly damped modes), and the
    // pressure models' thresholds with it; its own residual keeps the threshold it had when
    // it was freed (evaluate()), or the bound would clear the alarm that froze it.
    if (lambda_b > 0.0 && body_pulled_[j]) {
      held_bound_pos_[j] = bound_pos_[j];
      held_bound_rate_[j] = bound_rate_[j];
    }
    const double lambda = body_pulled_[j] ? lambda_b : 0.0;
    bound_rate_[j] = (bound_rate_[j] + dt_s * (d[j] + stiffness_per_s2_[j] * bound_pos_[j])) /
                     (1.0 + lambda * dt_s);
    bound_pos_[j] = (bound_pos_[j] + dt_s * bound_rate_[j]) / (1.0 + lambda * dt_s);
  }
  const std::optional<Plant>& hyd = edge_[static_cast<int>(ParamGroup::kHydraulics)];
  const Vector4& lx = plant_.lever_x_m();
  const Vector4& ly = plant_.lever_y_m();
  const double alpha_s = h.alpha_n_m5 * h.piston_area_m2;
  const double lambda_p = 1.0 / config_.pressure_correction_s;
  const Vector4 v = relative_velocity(plant_, y, est_);
  for (int i = 0; i < kNumCorners; ++i) {
    const ActuatorCondition& cond = held.actuators[i];
    const double target = !cond.spool_stuck      ? held.servo_input_m[i]
                          : cond.stuck_at_target ? cond.stuck_spool_m
                                                 : est_.spool_m[i];
    double spool_rate_error = 0.0;
    if (hyd && !(cond.spool_stuck && !cond.stuck_at_target)) {
      const double tau_edge = hyd->params().hydraulic.spool_time_constant_s;
      spool_rate_error = std::abs(target - est_.spool_m[i]) *
                         std::abs(1.0 / tau_edge - 1.0 / h.spool_time_constant_s);
    }
    // The spool's error decays with its lag and the pull towards its quiet LVDT.
    const bool spool_pulled = spool_pulled_[i];
    const double lambda_s =
        1.0 / h.spool_time_constant_s +
        (spool_pulled && config_.spool_correction_s > 0.0 ? 1.0 / config_.spool_correction_s : 0.0);
    bound_spool_m_[i] = (bound_spool_m_[i] + dt_s * spool_rate_error) / (1.0 + lambda_s * dt_s);
    if (!held.actuators_engaged || cond.bypassed) {
      bound_pressure_pa_[i] *= bypass_decay_;
      continue;
    }
    const double p = est_.pressure_pa[i];
    const Plant::PressureRate f = plant_.pressure_rate_and_slope(p, est_.spool_m[i], v[i], cond);
    double rate_error = 0.0;
    if (hyd) {
      rate_error = std::abs(hyd->pressure_rate_and_slope(p, est_.spool_m[i], v[i], cond).rate_pa_s -
                            f.rate_pa_s);
    }
    // The body model's rate error at the corner, and the spool model's, enter through the
    // piston (alpha S) and the orifice (gamma sqrt(Ps + |P|) at most).
    const double body_v =
        bound_rate_[0] + std::abs(lx[i]) * bound_rate_[1] + std::abs(ly[i]) * bound_rate_[2];
    const double orifice = h.flow_gamma * cond.flow_gain_scale *
                           std::sqrt(h.supply_pressure_pa * cond.supply_scale + std::abs(p));
    rate_error += alpha_s * body_v + orifice * bound_spool_m_[i];
    const bool pulled = !(status_.alarms & (1u << (kFirstForceResidual + i)));
    // The error decays at the pressure equation's slope somewhere between the model's pressure
    // and the car's: the smaller of the two ends' (the slope is monotone in between), the
    // load cell standing for the car's.
    const double slope_car =
        plant_.pressure_rate_and_slope(y[idx::load_pressure(i)], est_.spool_m[i], v[i], cond)
            .slope_per_s;
    const double lambda = (pulled ? lambda_p : 0.0) +
                          std::min(-std::min(f.slope_per_s, 0.0), -std::min(slope_car, 0.0));
    bound_pressure_pa_[i] = (bound_pressure_pa_[i] + dt_s * rate_error) / (1.0 + lambda * dt_s);
  }
}

const FdiStatus& FaultDetector::update(double t_s, const State& y, const PlantInput& held,
                                       double dt_s, SaturationMask saturated) {
  set_rates(dt_s);
  if (started_) {
    advance_models(y, held, dt_s);
    bound_model_error(y, held, dt_s);
  } else {
    last_relative_velocity_m_s_ = relative_velocity(plant_, y, est_);
    last_accel_ = plant_.body_acceleration(y, held);
    start_s_ = t_s;
    // The models start on the readings: their errors start at zero, and so do the bounds on
    // them. What the first sample cannot know is the input that acted before it (ignored):
    // the first step, one sample on, is the first the models make from a known input.
    armed_at_s_ = std::max(config_.arm_after_s, t_s + dt_s);
    for (int j = 0; j < 3; ++j) body_pulled_[j] = config_.body_correction_s > 0.0;
    spool_pulled_.fill(config_.spool_correction_s > 0.0);
  }
  evaluate(t_s, y, saturated);
  started_ = true;
  correct(y, held, dt_s);
  isolate(y);
  return status_;
}

void FaultDetector::correct_spools_from_pressure(
    const Vector4& innovation_pa, const std::array<bool, kNumCorners>& load_cell_read,
    const PlantInput& held, double dt_s) {
  // An LVDT that is not read leaves its spool model open loop. The orifice makes the spool
  // observable through the pressure: over one sample the pressure model's innovation is about
  // dt * dP'/dz_v times the spool model's error, dP'/dz_v = gamma sqrt(Ps -+ P) (the valve law
  // of plant.hpp), taken here as the model's own central difference at its state. Where the
  // orifice has almost no gain (|P| near Ps, or a valve that lost it) the pressure says nothing
  // of the spool: no correction. Each correction is bounded to a tenth of the travel, so that
  // one corrupt sample cannot throw the model across the stroke.
  if (config_.spool_from_pressure_s <= 0.0) return;
  const HydraulicParams& h = plant_.params().hydraulic;
  const double gain = std::min(1.0, dt_s / config_.spool_from_pressure_s);
  const double travel_m = h.spool_travel_limit_m;
  const double probe_m = 1e-3 * travel_m;
  // 5 % of the orifice's gain at rest (P = 0, full supply) is the least it must have.
  const double least_slope = 0.05 * h.flow_gamma * std::sqrt(h.supply_pressure_pa);
  for (int i = 0; i < kNumCorners; ++i) {
    const ActuatorCondition& cond = held.actuators[i];
    if (spool_pulled_[i] || !load_cell_read[i] || !held.actuators_engaged || cond.bypassed ||
        cond.spool_stuck)
      continue;
    const double p = est_.pressure_pa[i];
    const double z = est_.spool_m[i];
    const double v = last_relative_velocity_m_s_[i];
    const double slope = (plant_.pressure_rate_and_slope(p, z + probe_m, v, cond).rate_pa_s -
                          plant_.pressure_rate_and_slope(p, z - probe_m, v, cond).rate_pa_s) /
                         (2.0 * probe_m);
    if (!(std::abs(slope) >= least_slope)) continue;
    const double dz =
        std::clamp(gain * innovation_pa[i] / (dt_s * slope), -0.1 * travel_m, 0.1 * travel_m);
    est_.spool_m[i] = std::clamp(z + dz, -h.spool_stroke_m, h.spool_stroke_m);
  }
}

void FaultDetector::correct(const State& y, const PlantInput& held, double dt_s) {
  FdiStatus& s = status_;
  // The models follow their quiet sensors (after the residuals: the pull must not hide the
  // step a fault makes). A residual that alarms, or whose sensor is isolated or saturated,
  // leaves its model free, so that an offset stays visible.
  const double pull = std::min(1.0, dt_s / config_.pressure_correction_s);
  Vector4 innovation_pa = Vector4::Zero();  // a quiet load cell less its model, before the pull
  std::array<bool, kNumCorners> load_cell_read{};
  for (int i = 0; i < kNumCorners; ++i) {
    const int r = kFirstForceResidual + i;
    if (s.alarms & (1u << r)) continue;
    if (s.saturated & (1u << static_cast<int>(kResidualSensor[r]))) continue;
    if (held_samples_[r] > 0) {
      // Re-synchronised while its inputs were not valid: the load cell is.
      est_.pressure_pa[i] = y[idx::load_pressure(i)];
      bound_pressure_pa_[i] = 0.0;
      continue;
    }
    innovation_pa[i] = y[idx::load_pressure(i)] - est_.pressure_pa[i];
    load_cell_read[i] = true;
    est_.pressure_pa[i] += pull * innovation_pa[i];
  }
  const double spool_gain =
      config_.spool_correction_s > 0.0 ? std::min(1.0, dt_s / config_.spool_correction_s) : 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    const int r = kFirstSpoolResidual + i;
    spool_pulled_[i] = spool_gain > 0.0 && !(s.alarms & (1u << r)) &&
                       !(s.saturated & (1u << static_cast<int>(kResidualSensor[r])));
    if (spool_pulled_[i])
      est_.spool_m[i] += spool_gain * (y[idx::spool_position(i)] - est_.spool_m[i]);
  }
  correct_spools_from_pressure(innovation_pa, load_cell_read, held, dt_s);
  const double gain =
      config_.body_correction_s > 0.0 ? std::min(1.0, dt_s / config_.body_correction_s) : 0.0;
  std::array<double*, 3> pos = {&est_.z_m, &est_.theta_rad, &est_.phi_rad};
  std::array<double*, 3> rate = {&est_.dz_m_s, &est_.dtheta_rad_s, &est_.dphi_rad_s};
  constexpr std::array<int, 3> kPos = {idx::kHeave, idx::kPitch, idx::kRoll};
  constexpr std::array<int, 3> kRate = {idx::kHeaveVelocity, idx::kPitchRate, idx::kRollRate};
  for (int j = 0; j < 3; ++j) {
    const int sensor = static_cast<int>(kResidualSensor[j]);
    if (held_samples_[j] > 0 && !(s.alarms & (1u << j)) && !s.isolated[sensor] &&
        !(s.saturated & (1u << sensor))) {
      // A wheel sensor or load cell out of range drove the body model wrong: re-synchronised
      // to its body sensor, which is valid, the bound back at the reading's noise.
      *pos[j] = y[kPos[j]];
      *rate[j] = y[kRate[j]];
      bound_pos_[j] = config_.noise_sigmas * noise_[sensor].sigma[0];
      bound_rate_[j] = config_.noise_sigmas * noise_[sensor].sigma[1];
      body_pulled_[j] = gain > 0.0;
      continue;
    }
    body_pulled_[j] = gain > 0.0 && !(s.alarms & (1u << j)) && !s.isolated[sensor] &&
                      !(s.saturated & (1u << sensor));
    if (!body_pulled_[j]) continue;
    *pos[j] += gain * (y[kPos[j]] - *pos[j]);
    *rate[j] += gain * (y[kRate[j]] - *rate[j]);
  }
}

}  // namespace suspftc
