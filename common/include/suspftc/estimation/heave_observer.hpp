#pragma once
// The reduced-order sliding-mode observer of the paper's §V and appendix (model-reference §6):
// it rebuilds the heave position z (x17) and velocity dz (x18) from the other measurements,
// carrying a copy of the pitch rate (x20) whose error drives the output injection.
//
//   dzhat  = zdhat + h17 sat(e20 / sigma)
//   dzdhat = (1/M)         sum_ij F_ij(z -> zhat, dz -> zdhat, measured rest) + h18 sat(e20 /
//   sigma) dq20   = (cos th/Iyy)  sum_ij lx_ij F_ij(same substitution)              + h20 sat(e20 /
//   sigma)
// with e20 = x20 (measured) - x20hat (convention x~ = x - xhat) and F_ij the plant's own corner
// forces, so observer and plant cannot drift apart. Gains: h17 = p h20, h18 = q h20, with (p, q)
// from pole placement on the sliding-mode reduced error dynamics, computed from the parameters.
#include <array>

#include "suspftc/estimation/status.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

struct ObserverConfig {
  std::array<double, 2> poles_per_s = {-20.0, -20.0};  // real, negative [suggested]
  double h20_rad_s2 = 5.0;       // switching gain on the pitch-rate channel [suggested]
  double sigma_rad_s = 1e-3;     // boundary layer replacing sign() [suggested]
  double initial_z_hat_m = 0.0;  // estimate at t = 0 (the true state starts at 0 unless set)
  double initial_zd_hat_m_s = 0.0;
};

void validate(const ObserverConfig& config);  // throws std::invalid_argument naming the field

struct ObserverGains {
  double p = 0.0, q = 0.0;  // h17/h20, h18/h20
  double h17_m_s = 0.0, h18_m_s2 = 0.0, h20_rad_s2 = 0.0;
};

// Solves the characteristic polynomial s^2 + (k p + c q + B) s + (A + k q + (k B - c A) p) of
// the reduced error dynamics (A = sum K/M, B = sum C/M, k, c the pitch couplings) for the two
// poles: a linear 2x2 system, since the p q terms cancel.
ObserverGains place_observer_poles(const HeavePitchConstants& c, const ObserverConfig& config);

class HeaveObserver {
 public:
  HeaveObserver(const Plant& plant, const ObserverConfig& config);  // keeps a reference to plant

  // Starts the estimate at the configured initial values and the pitch-rate copy at y's.
  void reset(const State& y);
  // One sample: uses y's unsprung states, pressures, theta, dtheta, phi, dphi (never y17, y18),
  // whether the actuators push (their force enters the model) and the sample period.
  // Forward-Euler over the sample with the measurement held. Allocates nothing.
  void step(const State& y, bool actuators_engaged, double dt_s);

  HeaveEstimate estimate() const { return {z_hat_m_, zd_hat_m_s_}; }
  const ObserverGains& gains() const { return gains_; }

 private:
  const Plant& plant_;
  ObserverConfig config_;
  ObserverGains gains_;
  double z_hat_m_ = 0.0, zd_hat_m_s_ = 0.0, pitch_rate_hat_rad_s_ = 0.0;
};

}  // namespace suspftc
