#include "suspftc/sim/run_stats.hpp"

#include <algorithm>
#include <cmath>

namespace suspftc {

RunStatsCounter::RunStatsCounter(const Plant& plant, double sample_period_s, double fdi_arm_after_s)
    : plant_(plant), sample_period_s_(sample_period_s), fdi_arm_after_s_(fdi_arm_after_s) {
  // Half of the hop's half period, pi / sqrt((k_s + k_u) / m_u) / 2 (HopDecay).
  const VehicleParams& v = plant_.params().vehicle;
  for (int c = 0; c < kNumCorners; ++c) {
    const double w_hop = std::sqrt((v.suspension_stiffness_n_m[c] + v.tyre_stiffness_n_m[c]) /
                                   v.unsprung_mass_kg[c]);
    hop_crossing_gap_s_[c] = 0.5 * M_PI / w_hop;
  }
}

void RunStatsCounter::count(const Sample& s, std::uint8_t off_road, const ControlOutput& out) {
  const State& x = s.x;
  const double t = s.t_s;
  const double ts = sample_period_s_;
  // Road holding.
  const CornerKinematics kin = plant_.corner_kinematics(BodyPose::from_state(x));
  for (int c = 0; c < kNumCorners; ++c) {
    auto& off_road_samples =
        plant_.unilateral_tyres() ? stats_.airborne_samples : stats_.tyre_pulling_samples;
    if (off_road & (1u << c)) ++off_road_samples[c];
    stats_.travel_peak_m[c] = std::max(stats_.travel_peak_m[c],
                                       std::abs(kin.body_height_m[c] - x[idx::unsprung_height(c)]));
  }
  stats_.tyre_load_sum_sq += s.tyre_load_n.cwiseAbs2();
  for (int c = 0; c < kNumCorners; ++c) {
    stats_.hop[c].update(t, s.road_height_m[c], x[idx::unsprung_velocity(c)], ts,
                         hop_crossing_gap_s_[c]);
  }

  // The actuators' peaks and clips.
  const double ps = plant_.params().hydraulic.supply_pressure_pa;
  bool over_supply = false;
  for (int i = 0; i < kNumCorners; ++i) {
    const double p = std::abs(x[idx::load_pressure(i)]);
    stats_.max_abs_pressure_pa = std::max(stats_.max_abs_pressure_pa, p);
    stats_.max_abs_spool_m = std::max(stats_.max_abs_spool_m, std::abs(x[idx::spool_position(i)]));
    stats_.max_abs_servo_input_m =
        std::max(stats_.max_abs_servo_input_m, std::abs(s.servo_input_m[i]));
    over_supply = over_supply || p > ps;
  }
  stats_.pressure_clip_samples += out.pressure_demand_clipped ? 1 : 0;
  stats_.spool_clip_samples += out.spool_demand_clipped ? 1 : 0;
  stats_.pressure_over_supply_samples += over_supply ? 1 : 0;
  stats_.saturated_reading_samples += s.saturated_sensors ? 1 : 0;

  // The detector's margins, once armed.
  if (t >= fdi_arm_after_s_ - 1e-12) {
    for (int r = 0; r < kNumResiduals; ++r) {
      stats_.max_armed_residual[r] = std::max(stats_.max_armed_residual[r], s.fdi.residual[r]);
    }
  }
  stats_.fdi_alarm_samples += s.fdi.alarms ? 1 : 0;

  // The body's accelerations.
  const Vector3 acc(s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2);
  ++stats_.samples;
  stats_.accel_sum_sq += acc.cwiseAbs2();
  stats_.accel_peak = stats_.accel_peak.cwiseMax(acc.cwiseAbs());
}

void RunStatsCounter::count_late(const ControlOutput& out, const Vector4& servo_input_m) {
  stats_.pressure_clip_samples += out.pressure_demand_clipped ? 1 : 0;
  stats_.spool_clip_samples += out.spool_demand_clipped ? 1 : 0;
  stats_.max_abs_servo_input_m =
      std::max(stats_.max_abs_servo_input_m, servo_input_m.cwiseAbs().maxCoeff());
}

void HopDecay::update(double t_s, double road_m, double velocity_m_s, double ts, double min_gap_s) {
  const bool flat = road_m == last_road_m;
  last_road_m = road_m;
  const double last_velocity = last_velocity_m_s;
  last_velocity_m_s = velocity_m_s;
  if (!flat) {
    half_cycles = -1;  // the road moves: no free decay (yet)
    return;
  }
  if (half_cycles > kHalfSwings) return;  // measured
  const double accel = (velocity_m_s - last_velocity) / ts;
  if (half_cycles < 0) {  // the road has just stood still: the partial half cycle starts
    half_cycles = 0;
    start_s = last_crossing_s = t_s;
    sign = accel >= 0.0 ? 1 : -1;
    peak_m_s2 = 0.0;
    return;
  }
  const int now = accel >= 0.0 ? 1 : -1;
  if (now != sign && t_s - last_crossing_s >= min_gap_s) {
    if (half_cycles > 0) amplitude[static_cast<std::size_t>(half_cycles - 1)] = peak_m_s2;
    ++half_cycles;
    sign = now;
    last_crossing_s = t_s;
    peak_m_s2 = 0.0;
    if (half_cycles == kHalfSwings + 1) {
      const double first = amplitude[0], last = amplitude[kHalfSwings - 1];
      if (first > 0.0 && last > 0.0) {
        const double delta = 2.0 * std::log(first / last) / (kHalfSwings - 1);
        damping_ratio = delta / std::sqrt(4.0 * M_PI * M_PI + delta * delta);
        flat_since_s = start_s;
      }
      return;
    }
  }
  peak_m_s2 = std::max(peak_m_s2, std::abs(accel));
}

}  // namespace suspftc
