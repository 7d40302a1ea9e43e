#include "suspftc/estimation/fault_detector.hpp"

#include <algorithm>
#include <cmath>

#include "suspftc/util/require.hpp"

namespace suspftc {

void validate(const FdiConfig& c) {
  require_non_negative("fdi.arm_after_s", c.arm_after_s);
  require_positive("fdi.heave_threshold_m", c.heave_threshold_m);
  require_positive("fdi.heave_rate_threshold_m_s", c.heave_rate_threshold_m_s);
  require_positive("fdi.spool_threshold_m", c.spool_threshold_m);
  require_positive("fdi.force_threshold_pa", c.force_threshold_pa);
  require_at_least("fdi.hold_samples", c.hold_samples, 1);
  require_at_least("fdi.clear_samples", c.clear_samples, 1);
  require_at_least("fdi.heave_isolation_samples", c.heave_isolation_samples, 0);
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

FaultDetector::FaultDetector(const Plant& plant, const FdiConfig& config)
    : plant_(plant), config_(config) {
  validate(config_);
}

void FaultDetector::reset(const State& y) {
  for (int i = 0; i < kNumCorners; ++i) spool_model_m_[i] = y[idx::spool_position(i)];
  status_ = {};
  above_.fill(0);
  below_.fill(0);
  heave_unexplained_ = 0;
  started_ = false;
}

const FdiStatus& FaultDetector::update(double t_s, const State& y, const HeaveEstimate& est,
                                       const PlantInput& held, double dt_s) {
  const HydraulicParams& h = plant_.params().hydraulic;
  FdiStatus& s = status_;
  if (started_) {
    // The spool's first-order lag over the sample with the input held: exact, then within
    // the end stops (where the real spool rests).
    if (dt_s != decay_dt_s_) {  // the sample period, constant in a run: two exp() once
      decay_dt_s_ = dt_s;
      spool_decay_ = std::exp(-dt_s / h.spool_time_constant_s);
      bypass_decay_ = std::exp(-dt_s / h.bypass_time_constant_s);
    }
    const double decay = spool_decay_;
    for (int i = 0; i < kNumCorners; ++i) {
      const double u = held.servo_input_m[i];
      spool_model_m_[i] =
          std::clamp(u + (spool_model_m_[i] - u) * decay, -h.spool_stroke_m, h.spool_stroke_m);
    }
  }
  s.residual[0] =
      std::max(std::abs(y[idx::kHeave] - est.z_m) / config_.heave_threshold_m,
               std::abs(y[idx::kHeaveVelocity] - est.zd_m_s) / config_.heave_rate_threshold_m_s);
  for (int i = 0; i < kNumCorners; ++i) {
    s.residual[1 + i] =
        std::abs(y[idx::spool_position(i)] - spool_model_m_[i]) / config_.spool_threshold_m;
    // One explicit step of the pressure equation over the last sample, with the input that
    // acted there (bypassed or engaged).
    double predicted_pa = last_pressure_pa_[i];
    if (held.actuators_engaged) {
      predicted_pa += dt_s * plant_.pressure_rate_pa_s(last_pressure_pa_[i], last_spool_m_[i],
                                                       last_relative_velocity_m_s_[i]);
    } else {
      predicted_pa *= bypass_decay_;
    }
    s.residual[5 + i] =
        started_ ? std::abs(y[idx::load_pressure(i)] - predicted_pa) / config_.force_threshold_pa
                 : 0.0;
  }
  // The start of the next prediction, from the readings: the load cells, the spool model
  // (not the LVDTs, so that an LVDT fault stays out of these residuals), and the relative
  // velocity from the heave sensor's dz, the gyros and the wheel sensors. Not the observer's
  // dz: it reads all four load cells, and one faulty cell would then move all four residuals.
  const CornerKinematics k = plant_.corner_kinematics(BodyPose::from_state(y));
  for (int i = 0; i < kNumCorners; ++i) {
    last_pressure_pa_[i] = y[idx::load_pressure(i)];
    last_spool_m_[i] = spool_model_m_[i];
    last_relative_velocity_m_s_[i] = k.body_velocity_m_s[i] - y[idx::unsprung_velocity(i)];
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
  s.isolated.fill(0);
  // Isolation. The heave residual also moves under a load-cell fault (the observer reads the
  // load cells): with a load-cell residual in alarm, the heave alarm is explained by it.
  bool force_alarm = false;
  for (int r = 1; r < kNumResiduals; ++r) {
    if (!(s.alarms & (1u << r))) continue;
    s.isolated[static_cast<int>(kResidualSensor[r])] = 1;
    force_alarm = force_alarm || kResidualSensor[r] >= SensorId::kForceFr;  // load cells last
  }
  heave_unexplained_ = (s.alarms & 1u) && !force_alarm ? heave_unexplained_ + 1 : 0;
  if (heave_unexplained_ >= config_.heave_isolation_samples)
    s.isolated[static_cast<int>(SensorId::kHeave)] = 1;
  return s;
}

}  // namespace suspftc
