#include "suspftc/estimation/heave_observer.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "suspftc/control/controller.hpp"  // sat()
#include "suspftc/util/require.hpp"

namespace suspftc {

void validate(const ObserverConfig& c) {
  for (int i = 0; i < 2; ++i) {
    require_negative(fmt::format("observer.poles_per_s[{}]", i), c.poles_per_s[i]);
  }
  require_positive("observer.h20_rad_s2", c.h20_rad_s2);
  require_positive("observer.sigma_rad_s", c.sigma_rad_s);
  require_finite("observer.initial_z_hat_m", c.initial_z_hat_m);
  require_finite("observer.initial_zd_hat_m_s", c.initial_zd_hat_m_s);
}

ObserverGains place_observer_poles(const HeavePitchConstants& c, const ObserverConfig& config) {
  validate(config);
  const double a = c.stiffness_over_mass_per_s2, b = c.damping_over_mass_per_s;
  const double k = c.pitch_stiffness_coupling_per_m_s2, d = c.pitch_damping_coupling_per_m_s;
  const double l1 = config.poles_per_s[0], l2 = config.poles_per_s[1];
  // (s - l1)(s - l2) = s^2 - (l1 + l2) s + l1 l2
  Eigen::Matrix2d m;
  m << k, d, k * b - d * a, k;
  const Eigen::Vector2d rhs(-(l1 + l2) - b, l1 * l2 - a);
  if (std::abs(m.determinant()) < 1e-12) {
    throw std::invalid_argument(
        "observer: pole placement is singular for these parameters (no pitch coupling)");
  }
  const Eigen::Vector2d pq = m.partialPivLu().solve(rhs);
  ObserverGains g;
  g.p = pq[0];
  g.q = pq[1];
  g.h20_rad_s2 = config.h20_rad_s2;
  g.h17_m_s = g.p * g.h20_rad_s2;
  g.h18_m_s2 = g.q * g.h20_rad_s2;
  return g;
}

HeaveObserver::HeaveObserver(const Plant& plant, const ObserverConfig& config)
    : plant_(plant),
      config_(config),
      gains_(place_observer_poles(heave_pitch_constants(plant.params().vehicle), config)) {}

void HeaveObserver::reset(const State& y) {
  z_hat_m_ = config_.initial_z_hat_m;
  zd_hat_m_s_ = config_.initial_zd_hat_m_s;
  pitch_rate_hat_rad_s_ = y[idx::kPitchRate];
}

void HeaveObserver::step(const State& y, bool actuators_engaged, double dt_s) {
  // The plant's heave and pitch equations with z, dz replaced by their estimates.
  BodyPose body = BodyPose::from_state(y);
  body.z_m = z_hat_m_;
  body.dz_m_s = zd_hat_m_s_;
  Vector4 zu, dzu, pressure;
  for (int i = 0; i < kNumCorners; ++i) {
    zu[i] = y[idx::unsprung_height(i)];
    dzu[i] = y[idx::unsprung_velocity(i)];
    pressure[i] = y[idx::load_pressure(i)];
  }
  const Vector4 forces = plant_.body_forces_n(body, zu, dzu, pressure, actuators_engaged);
  const BodyAcceleration model = plant_.body_acceleration(body, forces);

  const double injection = sat((y[idx::kPitchRate] - pitch_rate_hat_rad_s_) / config_.sigma_rad_s);
  const double dz = zd_hat_m_s_ + gains_.h17_m_s * injection;
  const double dzd = model.heave_m_s2 + gains_.h18_m_s2 * injection;
  const double dq = model.pitch_rad_s2 + gains_.h20_rad_s2 * injection;
  // The readings are finite and within their ranges (the loop clips them) and the error
  // dynamics are stable, so the estimate stays bounded; should a step still overflow, the
  // estimate holds where it was rather than hand a non-finite value to the controller.
  const double z = z_hat_m_ + dt_s * dz;
  const double zd = zd_hat_m_s_ + dt_s * dzd;
  const double q = pitch_rate_hat_rad_s_ + dt_s * dq;
  if (!(std::isfinite(z) && std::isfinite(zd) && std::isfinite(q))) return;
  z_hat_m_ = z;
  zd_hat_m_s_ = zd;
  pitch_rate_hat_rad_s_ = q;
}

}  // namespace suspftc
