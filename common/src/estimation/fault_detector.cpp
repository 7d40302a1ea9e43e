#include "suspftc/estimation/fault_detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

constexpr std::uint16_t kBodyBits = 0b111;
constexpr std::uint16_t kForceBits = 0b1111 << kFirstForceResidual;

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
  pattern_ = 0;
  episode_samples_ = 0;
  started_ = false;
}

void FaultDetector::advance_models(const State& y, const PlantInput& held, double dt_s) {
  const HydraulicParams& h = plant_.params().hydraulic;
  if (dt_s != decay_dt_s_) {  // the sample period, constant in a run: two exp() once
    decay_dt_s_ = dt_s;
    spool_decay_ = std::exp(-dt_s / h.spool_time_constant_s);
    bypass_decay_ = std::exp(-dt_s / h.bypass_time_constant_s);
    for (int j = 0; j < kPressureSubsteps; ++j)
      substep_decay_[j] = std::exp(-(j + 0.5) / kPressureSubsteps * dt_s / h.spool_time_constant_s);
    half_decay_ = std::exp(-0.5 * dt_s / h.spool_time_constant_s);
  }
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

const FdiStatus& FaultDetector::update(double t_s, const State& y, const PlantInput& held,
                                       double dt_s) {
  FdiStatus& s = status_;
  if (started_) {
    advance_models(y, held, dt_s);
  } else {
    last_relative_velocity_m_s_ = relative_velocity(plant_, y, est_);
    last_accel_ = plant_.body_acceleration(y, held);
  }
  const double scale = config_.threshold_scale;
  auto ratio = [&](double reading, double model, double threshold) {
    return std::abs(reading - model) / (threshold * scale);
  };
  s.residual[0] =
      std::max(ratio(y[idx::kHeave], est_.z_m, config_.heave_threshold_m),
               ratio(y[idx::kHeaveVelocity], est_.dz_m_s, config_.heave_rate_threshold_m_s));
  s.residual[1] =
      std::max(ratio(y[idx::kPitch], est_.theta_rad, config_.pitch_threshold_rad),
               ratio(y[idx::kPitchRate], est_.dtheta_rad_s, config_.pitch_rate_threshold_rad_s));
  s.residual[2] =
      std::max(ratio(y[idx::kRoll], est_.phi_rad, config_.roll_threshold_rad),
               ratio(y[idx::kRollRate], est_.dphi_rad_s, config_.roll_rate_threshold_rad_s));
  for (int i = 0; i < kNumCorners; ++i) {
    s.residual[kFirstSpoolResidual + i] =
        ratio(y[idx::spool_position(i)], est_.spool_m[i], config_.spool_threshold_m);
    s.residual[kFirstForceResidual + i] =
        ratio(y[idx::load_pressure(i)], est_.pressure_pa[i], config_.force_threshold_pa);
  }
  started_ = true;

  const bool armed = t_s >= config_.arm_after_s - 1e-12;
  for (int r = 0; r < kNumResiduals; ++r) {
    // A reading that is no number (the ranges hold the last good one, so this is defensive)
    // counts as far above the threshold.
    const double v = std::isnan(s.residual[r]) ? 1e300 : s.residual[r];
    above_[r] = v > 1.0 ? above_[r] + 1 : 0;
    below_[r] = v < config_.clear_fraction ? below_[r] + 1 : 0;
    const auto bit = static_cast<std::uint16_t>(1u << r);
    if (!(s.alarms & bit)) {
      if (armed && above_[r] >= config_.hold_samples) s.alarms |= bit;
    } else if (below_[r] >= config_.clear_samples) {
      s.alarms = static_cast<std::uint16_t>(s.alarms & ~bit);
    }
  }
  // The pressure models follow their quiet load cells (after the residual: the pull must not
  // hide the step a fault makes).
  const double pull = std::min(1.0, dt_s / config_.pressure_correction_s);
  for (int i = 0; i < kNumCorners; ++i) {
    if (s.alarms & (1u << (kFirstForceResidual + i))) continue;
    est_.pressure_pa[i] += pull * (y[idx::load_pressure(i)] - est_.pressure_pa[i]);
  }
  isolate(y);
  return s;
}

void FaultDetector::isolate(const State& y) {
  FdiStatus& s = status_;
  s.isolated.fill(0);
  for (int i = 0; i < kNumCorners; ++i) {
    if (s.alarms & (1u << (kFirstSpoolResidual + i)))
      s.isolated[static_cast<int>(kResidualSensor[kFirstSpoolResidual + i])] = kIsolated;
  }
  const std::uint16_t others = s.alarms & (kBodyBits | kForceBits);
  if (!others) {  // the episode is over when all its alarms have cleared
    pattern_ = first_ = 0;
    episode_samples_ = 0;
    decision_ = -1;
    return;
  }
  if (!pattern_) first_ = others;
  pattern_ |= others;
  ++episode_samples_;
  if (decision_ < 0 && episode_samples_ >= config_.isolation_samples) decision_ = decide(y);
  if (decision_ >= kFirstForceResidual) {
    // One corner's load-cell residual: that corner's wheel sensor or load cell.
    const int corner = decision_ - kFirstForceResidual;
    s.isolated[static_cast<int>(SensorId::kWheelFr) + corner] = kCandidate;
    s.isolated[static_cast<int>(SensorId::kForceFr) + corner] = kCandidate;
  } else if (decision_ >= 0) {
    s.isolated[static_cast<int>(kResidualSensor[decision_])] = kIsolated;
  }
}

int FaultDetector::decide(const State& y) const {
  const auto forces = static_cast<unsigned>(pattern_ & kForceBits);
  const auto bodies = static_cast<unsigned>(pattern_ & kBodyBits);
  if (forces) return kFirstForceResidual + faulty_corner(y, forces);
  // No load-cell residual: a body sensor's fault moves its own residual only.
  if (std::popcount(bodies) == 1) return std::countr_zero(bodies);
  return -1;  // detected, not isolated (yet)
}

int FaultDetector::faulty_corner(const State& y, unsigned forces) const {
  // A corner's fault moves its load-cell residual at once, and the others later through the
  // body model, which it drives with a wrong force at that corner. The body model then moves
  // most at that corner (early, as d_i = (1/M, l_x,i/I_yy, l_y,i/I_xx) integrated; late, as
  // a plate on four springs tilting towards it): the corner where the body model has left the
  // body sensors furthest, when it has left them clearly; else the load cell that alarmed
  // first. (The body sensors read true here: a body sensor's fault moves no force residual.)
  const Vector4& lx = plant_.lever_x_m();
  const Vector4& ly = plant_.lever_y_m();
  const double dz = est_.z_m - y[idx::kHeave], dzd = est_.dz_m_s - y[idx::kHeaveVelocity];
  const double dth = est_.theta_rad - y[idx::kPitch], dthd = est_.dtheta_rad_s - y[idx::kPitchRate];
  const double dph = est_.phi_rad - y[idx::kRoll], dphd = est_.dphi_rad_s - y[idx::kRollRate];
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    const double height = dz + lx[i] * dth + ly[i] * dph;
    const double rate = dzd + lx[i] * dthd + ly[i] * dphd;
    const double score = std::abs(height) / config_.heave_threshold_m +
                         std::abs(rate) / config_.heave_rate_threshold_m_s;
    if (score > best_score) {
      best_score = score;
      best = i;
    }
  }
  constexpr double kClearly = 0.05;  // of a threshold: fault-free, the model stays within 1e-3
  if (best >= 0 && best_score >= kClearly) return best;
  const unsigned first = static_cast<unsigned>(first_ & kForceBits);
  return std::countr_zero(first ? first : forces) - kFirstForceResidual;
}

}  // namespace suspftc
