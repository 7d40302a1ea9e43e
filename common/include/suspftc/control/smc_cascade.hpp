#pragma once
// The paper's three-level sliding-mode cascade (model-reference §5):
//   layer 1  body heave, pitch, roll  -> desired load pressures P_d   (paper eqs. 2-4)
//   layer 2  pressure P_d             -> desired spool position z_v,d (Alleyne-Hedrick)
//   layer 3  spool position z_v,d     -> servo-valve input u
// The reference is P_d = [z, theta, phi]_d = 0. Every value here is [suggested] by the
// reference and configurable.
//
// For any finite measurement, however corrupt, the cascade's states and outputs stay finite
// and within the hardware's ranges: P_d within +-pressure_limit_fraction Ps, z_v,d within the
// spool travel, u within the valve's input range (HydraulicParams::servo_input_limit_m), each
// clip reported in the ControlOutput; divisions and square roots are guarded.
#include "suspftc/control/controller.hpp"

namespace suspftc {

struct SmcGains {
  enum class Layer1Law {
    kPaper,  // A_d = G1+ [Pdd_d - K1 sat(s1/sigma1)]  (paper eq. 3, the default)
    kFull,   // A_d = G1+ [Pdd_d - f_P(x) - lambda de1 - K1 sat(s1/sigma1)]  (with equivalent
             // control)
  };
  Layer1Law layer1_law = Layer1Law::kPaper;
  Vector3 lambda_per_s{5.0, 5.0, 5.0};  // s1 = de1 + lambda e1
  Vector3 k1{4.0, 4.0, 4.0};            // switching gains [m/s^2, rad/s^2, rad/s^2]
  Vector3 sigma1{0.05, 0.05, 0.05};     // boundary layers [m/s, rad/s, rad/s]
  // |P_d| <= fraction * Ps. Chosen from the hydraulics, not 1.0 (the reference's "clip to
  // +/-Ps"): the valve's flow, and with it the pressure rate it can make, goes as
  // sqrt(Ps - |P|), so a demand at Ps is one the valve cannot reach. At 0.9 Ps the fully open
  // valve still makes gamma z_v,max sqrt(0.1 Ps) = 1.57e10 Pa/s, above the piston pumping
  // alpha S |dz_s - dz_u| = 1.36e10 Pa/s at the paper road's 0.9 m/s peak suspension
  // velocity (0.925 Ps is where the two meet); and the orifice's stiffness
  // gamma |z_v| / (2 sqrt(Ps - |P|)) stays below 7 600 /s, where a 1e-4 s explicit step is
  // stable. At 1.0 the demand sits on the singular edge: tracking errors of 33 % (README).
  double pressure_limit_fraction = 0.9;
  double k2_pa_s = 5e8;             // layer-2 switching gain
  double sigma2_pa = 2e5;           // layer-2 boundary layer
  double pressure_filter_s = 2e-3;  // dynamic-surface filter giving dP_d
  double sqrt_floor_pa = 1e3;       // floor of Ps - sgn(N) P in the valve inversion
  double k3_m_s = 2.0;              // layer-3 switching gain
  // Layer-3 boundary layer. The reference suggests 1e-4 m; sampled at Ts the loop inside the
  // layer has gain Ts k3 / sigma3, which must stay below 1 or z_v chatters at Nyquist
  // (at 10 kHz, 1e-4 m gives exactly 2). 2e-4 m keeps it at 1 at the default rate.
  double sigma3_m = 2e-4;
  double spool_filter_s = 1e-3;  // filter giving dz_v,d
  // Bump-free engagement after passive (bypassed) operation. Closing the bypass on a moving
  // piston with the spool at rest would lock a ~5 MN/m oil column and spike the pressure.
  // So the cascade first keeps the bypass open for engage_delay_s while layers 2-3 steer the
  // spool to the flow that follows the piston (P_d = 0), then closes it and ramps the
  // layer-1 demand in over engage_ramp_s. Both [suggested].
  double engage_delay_s = 0.05;
  double engage_ramp_s = 0.2;
  // The fault-tolerant allocation (an actuator lost or derated, control/force_allocation.hpp)
  // minimises the body-acceleration error sum_i (w_i e_i)^2 over heave [m/s^2], pitch and roll
  // [rad/s^2] when the actuators left cannot meet the demand: these are the w_i. Within the
  // limits the demand is met exactly and they do not matter [suggested].
  Vector3 allocation_weights{1.0, 1.0, 1.0};
};

// Throws std::invalid_argument naming the bad gain (non-positive, non-finite).
void validate(const SmcGains& gains);

// What the fault-tolerance supervisor knows of the actuators, for the cascade (set at every
// sample; inactive, the cascade is the healthy one to the bit).
//   lost:  a stuck spool or a bypass. The corner takes no share of the body demand, which is
//          reallocated over the others (control/force_allocation.hpp), and layers 2-3 stop
//          commanding it (u = 0, P_d shown as 0). A stuck spool still pushes: its measured
//          pressure is part of the wrench the others complete.
//   known: each corner's known condition. Layer 2 inverts the faulty valve law (beta plus the
//          leakage, gamma and Ps scaled), and a corner on a reduced supply takes at most
//          pressure_limit_fraction * supply_scale * Ps of the demand.
struct ActuatorPlan {
  bool active = false;
  std::array<bool, kNumCorners> lost{};
  ActuatorConditions known{};
};

class SmcCascade final : public Controller {
 public:
  SmcCascade(const Plant& plant, const SmcGains& gains);  // keeps a reference to plant

  void activate(const State& y, bool actuators_engaged) override;
  ControlOutput step(const State& y, double dt_s) override;
  ControllerMode mode() const override { return ControllerMode::kSmc; }

  const SmcGains& gains() const { return gains_; }

  // Layers 2-3 alone: make the load pressures track pd (clipped by the caller). The server's
  // inner hydraulic loops when an external controller commands forces.
  ControlOutput track_pressures(const State& y, const Vector4& pd, double dt_s);

  // Layer 1 alone: desired load pressures from the body states in y (exposed for tests).
  // With an active actuator plan, the demand is allocated over the corners that are left.
  Vector4 desired_pressures_pa(const State& y, bool* clipped = nullptr) const;

  // The supervisor's knowledge of the actuators from this sample on (see ActuatorPlan).
  // An inactive plan must be the default ActuatorPlan{} (the sampled loop sets one only when
  // the last handled actuator fault ends, and relies on it staying so).
  void set_actuator_plan(const ActuatorPlan& plan) { plan_ = plan; }
  const ActuatorPlan& actuator_plan() const { return plan_; }

  // The supervisor's degraded law for layer 1 (estimation/ftc_supervisor.hpp, ftc.critical:
  // safe), from this sample on: bit a of dropped_axes (heave, pitch, roll) makes no demand on
  // axis a, whose state is lost, and the cascade reads that axis's two states as 0 wherever
  // else it reads them (the full law's passive forces, each corner's body velocity in layer
  // 2), as from a sensor that reads nothing. Why: a reading that is wrong but alive (a roll
  // gain of 1.67) otherwise went on feeding the corners' valve laws, and with the roll demand
  // dropped nothing held roll back: 7.4x passive, against 0.6x for a roll sensor reading 0.
  // corner_readings_lost says a corner's wheel sensor or load
  // cell is, so the full law's equivalent control (which reads every wheel sensor) is left
  // out: the paper's law, which reads the body states alone. 0 and false: the healthy law, to
  // the bit.
  void set_layer1_degradation(std::uint8_t dropped_axes, bool corner_readings_lost) {
    dropped_axes_ = dropped_axes;
    corner_readings_lost_ = corner_readings_lost;
  }

 private:
  const Plant& plant_;
  SmcGains gains_;
  // H^T (H H^T)^-1 of the corner geometry H = [1 1 1 1; lx; ly] (see desired_pressures_pa).
  Eigen::Matrix<double, 3, 4> geometry_;
  Eigen::Matrix<double, 4, 3> geometry_right_inverse_;
  ActuatorPlan plan_;
  std::uint8_t dropped_axes_ = 0;
  bool corner_readings_lost_ = false;
  State readable(const State& y) const;  // y with the dropped axes' states read as 0
  // Dynamic-surface filter states: filtered P_d and z_v,d, whose difference to the raw
  // demand over the filter constant is the demand's derivative.
  Vector4 pressure_filter_pa_ = Vector4::Zero();
  Vector4 spool_filter_m_ = Vector4::Zero();
  // The filters' weights 1 - exp(-dt / T) for the last dt (the sample period: two expm1()
  // per run, not per sample).
  double lag_dt_s_ = -1.0;
  double pressure_lag_weight_ = 0.0, spool_lag_weight_ = 0.0;
  // Engagement sequence clock [s since activation]; >= delay + ramp once fully engaged.
  double engage_elapsed_s_ = 0.0;
  bool sequencing_ = false;

  Vector4 spool_demand_m(const State& y, const Vector4& pd, const Vector4& dpd,
                         bool* clipped) const;
};

}  // namespace suspftc
