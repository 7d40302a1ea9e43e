#include "suspftc/control/smc_cascade.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "suspftc/control/force_allocation.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

Vector4 corner_values(const State& y, int (*index)(int)) {
  Vector4 v;
  for (int i = 0; i < kNumCorners; ++i) v[i] = y[index(i)];
  return v;
}

// Exact discretisation of a first-order lag over dt: the filter stays stable for any dt.
double lag_weight(double dt_s, double time_constant_s) {
  return -std::expm1(-dt_s / time_constant_s);
}

// G1 loses rank as a body angle nears 90 degrees (cos -> 0). No car gets there, but a corrupt
// reading may say so: the inversion takes cos at no less than this (84 degrees), so that the
// demand stays finite before it is clipped to the supply pressure.
constexpr double kMinBodyCos = 0.1;

}  // namespace

void validate(const SmcGains& g) {
  static constexpr const char* kAxes[3] = {"heave", "pitch", "roll"};
  for (int i = 0; i < 3; ++i) {
    require_non_negative(fmt::format("controller.smc.lambda_per_s.{}", kAxes[i]),
                         g.lambda_per_s[i]);
    require_non_negative(fmt::format("controller.smc.k1.{}", kAxes[i]), g.k1[i]);
    require_positive(fmt::format("controller.smc.sigma1.{}", kAxes[i]), g.sigma1[i]);
    require_positive(fmt::format("controller.smc.allocation_weights.{}", kAxes[i]),
                     g.allocation_weights[i]);
  }
  require(std::isfinite(g.pressure_limit_fraction) && g.pressure_limit_fraction > 0.0 &&
              g.pressure_limit_fraction <= 1.0,
          "controller.smc.pressure_limit_fraction", g.pressure_limit_fraction, "a value in (0, 1]");
  require_non_negative("controller.smc.k2_pa_s", g.k2_pa_s);
  require_positive("controller.smc.sigma2_pa", g.sigma2_pa);
  require_positive("controller.smc.pressure_filter_s", g.pressure_filter_s);
  require_positive("controller.smc.sqrt_floor_pa", g.sqrt_floor_pa);
  require_non_negative("controller.smc.k3_m_s", g.k3_m_s);
  require_positive("controller.smc.sigma3_m", g.sigma3_m);
  require_positive("controller.smc.spool_filter_s", g.spool_filter_s);
  require_non_negative("controller.smc.engage_delay_s", g.engage_delay_s);
  require_positive("controller.smc.engage_ramp_s", g.engage_ramp_s);
}

SmcCascade::SmcCascade(const Plant& plant, const SmcGains& gains) : plant_(plant), gains_(gains) {
  validate(gains_);
  Eigen::Matrix<double, 3, 4> geometry;
  geometry.row(0).setOnes();
  geometry.row(1) = plant_.lever_x_m().transpose();
  geometry.row(2) = plant_.lever_y_m().transpose();
  geometry_ = geometry;
  geometry_right_inverse_ =
      geometry.transpose() *
      (geometry * geometry.transpose()).ldlt().solve(Eigen::Matrix3d::Identity());
}

Vector4 SmcCascade::desired_pressures_pa(const State& y, bool* clipped) const {
  const VehicleParams& v = plant_.params().vehicle;
  const HydraulicParams& h = plant_.params().hydraulic;
  const BodyPose body = BodyPose::from_state(y);

  // e1 = P - P_d with P_d = 0, so e1 = (z, theta, phi) and de1 their rates.
  const Vector3 e1(body.z_m, body.theta_rad, body.phi_rad);
  const Vector3 de1(body.dz_m_s, body.dtheta_rad_s, body.dphi_rad_s);
  const Vector3 s1 = de1 + gains_.lambda_per_s.cwiseProduct(e1);

  Vector3 accel_demand;  // desired body accelerations [m/s^2, rad/s^2, rad/s^2]
  for (int i = 0; i < 3; ++i) accel_demand[i] = -gains_.k1[i] * sat(s1[i] / gains_.sigma1[i]);
  if (gains_.layer1_law == SmcGains::Layer1Law::kFull && !corner_readings_lost_) {
    // Cancel the passive drift f_P(x) (springs and dampers, no actuator force) and -lambda de1.
    Vector4 zu = corner_values(y, idx::unsprung_height);
    Vector4 dzu = corner_values(y, idx::unsprung_velocity);
    const Vector4 passive = plant_.body_forces_n(body, zu, dzu, Vector4::Zero(), false);
    const BodyAcceleration fp = plant_.body_acceleration(body, passive);
    accel_demand -= Vector3(fp.heave_m_s2, fp.pitch_rad_s2, fp.roll_rad_s2);
    accel_demand -= gains_.lambda_per_s.cwiseProduct(de1);
  }
  for (int i = 0; i < 3; ++i) {
    if (dropped_axes_ & (1u << i)) accel_demand[i] = 0.0;  // a lost state demands nothing
  }

  // G1 maps the four pressures (fr, fl, rr, rl) to the three body accelerations. It factors
  // as G1 = D H with D = S diag(1/M, cos(theta)/Iyy, cos(phi)/Ixx) and the constant geometry
  // H = [1 1 1 1; lx; ly], so its minimum-norm right inverse G1+ = G1^T (G1 G1^T)^-1 is
  // H+ D^-1 with H+ = H^T (H H^T)^-1 computed once (the warp mode is left free).
  double unused, cth, cph;
  body_angle_sincos(body.theta_rad, unused, cth);
  body_angle_sincos(body.phi_rad, unused, cph);
  cth = std::max(cth, kMinBodyCos);
  cph = std::max(cph, kMinBodyCos);
  const double S = h.piston_area_m2;
  const Vector3 scaled(accel_demand[0] * v.sprung_mass_kg / S,
                       accel_demand[1] * v.pitch_inertia_kg_m2 / (S * cth),
                       accel_demand[2] * v.roll_inertia_kg_m2 / (S * cph));
  const double limit = gains_.pressure_limit_fraction * h.supply_pressure_pa;
  if (plan_.active) {
    // Reallocation over the corners that are left, within each one's limit; a stuck spool's
    // measured pressure is part of the wrench (the others complete it).
    AllocationProblem problem;
    for (int i = 0; i < kNumCorners; ++i) {
      problem.shared[i] = !plan_.lost[i];
      problem.fixed_pressure_pa[i] =
          plan_.lost[i] && plan_.known[i].spool_stuck && !plan_.known[i].bypassed
              ? y[idx::load_pressure(i)]
              : 0.0;
      problem.limit_pa[i] = limit * std::clamp(plan_.known[i].supply_scale, 0.0, 1.0);
    }
    const Vector3 weights(gains_.allocation_weights[0] * S / v.sprung_mass_kg,
                          gains_.allocation_weights[1] * S * cth / v.pitch_inertia_kg_m2,
                          gains_.allocation_weights[2] * S * cph / v.roll_inertia_kg_m2);
    const AllocationResult a = allocate_wrench(geometry_, weights, scaled, problem);
    Vector4 pd = a.pressure_pa;
    for (int i = 0; i < kNumCorners; ++i) {
      if (plan_.lost[i] || !std::isfinite(pd[i])) pd[i] = 0.0;  // not commanded
    }
    if (clipped) *clipped = !a.exact;
    return pd;
  }
  Vector4 pd = geometry_right_inverse_ * scaled;

  bool any_clipped = false;
  for (int i = 0; i < kNumCorners; ++i) pd[i] = clip_symmetric(pd[i], limit, any_clipped);
  if (clipped) *clipped = any_clipped;
  return pd;
}

Vector4 SmcCascade::spool_demand_m(const State& y, const Vector4& pd, const Vector4& dpd,
                                   bool* clipped) const {
  // Layer 2: make dP = dP_d - k2 sat(s2/sigma2), s2 = P - P_d, through the valve law
  // dP = -beta P - alpha S (dz_s - dz_u) + gamma z_v sqrt(Ps - sgn(z_v) P).
  const HydraulicParams& h = plant_.params().hydraulic;
  const CornerKinematics k = plant_.corner_kinematics(BodyPose::from_state(y));
  Vector4 zvd;
  for (int i = 0; i < kNumCorners; ++i) {
    const double p = y[idx::load_pressure(i)];
    const double rel_v = k.body_velocity_m_s[i] - y[idx::unsprung_velocity(i)];
    // The valve law of the actuator as the supervisor knows it (healthy: the plain constants,
    // to the bit: + 0 and * 1).
    const ActuatorCondition& known = plan_.known[i];
    const double beta = h.leakage_beta_per_s + known.added_leakage_per_s;
    const double gamma = h.flow_gamma * known.flow_gain_scale;
    const double supply = h.supply_pressure_pa * known.supply_scale;
    const double n = beta * p + h.alpha_n_m5 * h.piston_area_m2 * rel_v + dpd[i] -
                     gains_.k2_pa_s * sat((p - pd[i]) / gains_.sigma2_pa);
    // sgn(z_v,d) = sgn(N): the implicit sign of the orifice law resolves itself.
    const double arg = std::max(supply - std::copysign(1.0, n) * p, gains_.sqrt_floor_pa);
    // The demand is clipped to the travel: for any finite measurement, however corrupt (an
    // overflowing N gives +-inf or, beyond it, NaN; a valve with no gain left, +-inf), it
    // leaves layer 2 finite.
    bool c = false;
    zvd[i] = clip_symmetric(n / (gamma * std::sqrt(arg)), h.spool_travel_limit_m, c);
    if (c && clipped) *clipped = true;
  }
  return zvd;
}

void SmcCascade::activate(const State& y_read, bool actuators_engaged) {
  const State y = dropped_axes_ ? readable(y_read) : y_read;
  sequencing_ = !actuators_engaged;
  engage_elapsed_s_ = 0.0;
  // Start both dynamic-surface filters on the present demand, so their derivative
  // estimates start at zero instead of kicking the loop.
  pressure_filter_pa_ = sequencing_ ? Vector4::Zero() : desired_pressures_pa(y);
  spool_filter_m_ = spool_demand_m(y, pressure_filter_pa_, Vector4::Zero(), nullptr);
}

State SmcCascade::readable(const State& y) const {
  // A dropped axis's state is lost: read as 0 everywhere, as from a sensor that reads nothing.
  State r = y;
  constexpr std::array<std::array<int, 2>, 3> kAxisStates = {{{idx::kHeave, idx::kHeaveVelocity},
                                                              {idx::kPitch, idx::kPitchRate},
                                                              {idx::kRoll, idx::kRollRate}}};
  for (int a = 0; a < 3; ++a) {
    if (!(dropped_axes_ & (1u << a))) continue;
    for (const int i : kAxisStates[a]) r[i] = 0.0;
  }
  return r;
}

ControlOutput SmcCascade::step(const State& y_read, double dt_s) {
  // 0 dropped axes: the reading itself, to the bit.
  const State y = dropped_axes_ ? readable(y_read) : y_read;
  // Layer 1, scaled by the engagement sequence (1 once engaged).
  double demand_scale = 1.0;
  bool engaged = true;
  if (sequencing_) {
    const double t = engage_elapsed_s_;
    engaged = t >= gains_.engage_delay_s;
    demand_scale = std::clamp((t - gains_.engage_delay_s) / gains_.engage_ramp_s, 0.0, 1.0);
    engage_elapsed_s_ += dt_s;
    sequencing_ = t < gains_.engage_delay_s + gains_.engage_ramp_s;
  }
  bool clipped = false;
  const Vector4 pd = demand_scale * desired_pressures_pa(y, &clipped);
  ControlOutput out = track_pressures(y, pd, dt_s);
  out.input.actuators_engaged = engaged;
  out.pressure_demand_clipped = clipped;
  return out;
}

ControlOutput SmcCascade::track_pressures(const State& y, const Vector4& pd, double dt_s) {
  const HydraulicParams& h = plant_.params().hydraulic;
  ControlOutput out;
  out.input.actuators_engaged = true;
  out.desired_pressure_pa = pd;
  if (dt_s != lag_dt_s_) {
    lag_dt_s_ = dt_s;
    pressure_lag_weight_ = lag_weight(dt_s, gains_.pressure_filter_s);
    spool_lag_weight_ = lag_weight(dt_s, gains_.spool_filter_s);
  }
  const Vector4 dpd = (pd - pressure_filter_pa_) / gains_.pressure_filter_s;
  pressure_filter_pa_ += pressure_lag_weight_ * (pd - pressure_filter_pa_);

  // Layer 2 (while the bypass is open the pressure reads ~0 and this steers the spool to
  // the flow that follows the piston).
  const Vector4 zvd = spool_demand_m(y, pd, dpd, &out.spool_demand_clipped);
  const Vector4 dzvd = (zvd - spool_filter_m_) / gains_.spool_filter_s;
  spool_filter_m_ += spool_lag_weight_ * (zvd - spool_filter_m_);

  // Layer 3: dz_v = (u - z_v)/tau, so u = z_v + tau [dz_v,d - k3 sat(s3/sigma3)], clipped to
  // the valve's input range. With z_v,d and its filter within the travel, the bracket is
  // bounded (|dz_v,d| <= 2 travel / spool_filter_s), so only a corrupt z_v reading can take
  // u out of range, and the clip is where the valve's driver saturates.
  for (int i = 0; i < kNumCorners; ++i) {
    const double zv = y[idx::spool_position(i)];
    const double u = zv + h.spool_time_constant_s *
                              (dzvd[i] - gains_.k3_m_s * sat((zv - zvd[i]) / gains_.sigma3_m));
    out.input.servo_input_m[i] = clip_symmetric(u, h.servo_input_limit_m, out.servo_input_clipped);
    // A lost actuator (stuck, bypassed) is not commanded any more.
    if (plan_.active && plan_.lost[i]) out.input.servo_input_m[i] = 0.0;
  }
  return out;
}

}  // namespace suspftc
