#pragma once
// What the sampled loop (sim/simulation.hpp) produces, as data: the sample of each instant,
// the events that changed at it, and the run's statistics. Recorders, statuses and the state
// publisher name these without the loop behind them.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "suspftc/control/mode.hpp"
#include "suspftc/estimation/status.hpp"
#include "suspftc/faults/fault_spec.hpp"
#include "suspftc/faults/sensors.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

struct Sample {
  std::uint64_t step = 0;
  double t_s = 0.0;
  State x = State::Zero();  // true state
  State y = State::Zero();  // measured outputs (faults applied, clipped to the sensor ranges)
  BodyAcceleration accel;   // at x_k with the held input
  Vector4 actuator_force_n = Vector4::Zero();  // S * P_ij (0 when bypassed)
  Vector4 desired_force_n = Vector4::Zero();   // S * P_d,ij
  Vector4 servo_input_m = Vector4::Zero();
  Vector4 road_height_m = Vector4::Zero();
  ControllerMode mode = ControllerMode::kPassive;
  HeaveEstimate estimate;               // the observer's zhat, zdhat at t_k
  FaultMask faults{};                   // faults acting on the sensors at t_k
  ActuatorFaultMask actuator_faults{};  // faults acting on the actuators on [t_k, t_k+1)
  FtcStatus ftc;                        // what the supervisor did at t_k
  FdiStatus fdi;                        // the detector's residuals and alarms at t_k
  // What the controller reads at t_k: y with each sensor the supervisor substitutes
  // (ftc.substituted) replaced by its rebuild. An external controller is handed this.
  State y_ctrl = State::Zero();
  // Sensors whose reading in y sits at a limit of their range (bit s = SensorId s).
  SaturationMask saturated_sensors = 0;
  // The tyres at t_k: bit c = wheel c (fr, fl, rr, rl) in the air (a unilateral tyre's only;
  // a linear tyre never leaves the road), and each tyre's force less its static load [N]
  // (Plant::tyre_load_n: > 0 presses the wheel up harder than at rest).
  std::uint8_t airborne = 0;
  Vector4 tyre_load_n = Vector4::Zero();
};

// Something that changed at a sample instant, for logs and event streams.
struct SimEvent {
  enum class Type : std::uint8_t {
    kModeChanged,
    kFaultStarted,
    kFaultEnded,
    kFtcChanged,
    kFallback,
    kInputHeld,        // a controller's output was not finite: refused, the last input held
    kExternalClipped,  // an external command beyond the actuator: clipped (once per takeover)
    kFdiChanged,       // the detector's alarms or isolations changed
    kActuatorFaultStarted,
    kActuatorFaultEnded,
    kWheelLeftRoad,  // a unilateral tyre's wheel left the road at this sample (wheel: which)
    kWheelLanded,    // and came back onto it
  };
  Type type;
  std::uint64_t step;
  double t_s;
  ControllerMode mode;       // kModeChanged: the new mode
  SensorId sensor;           // kFault*: which sensor
  std::uint8_t kinds;        // kFault*: FaultKind bits (kActuatorFault*: ActuatorFaultKind)
  FtcStatus ftc;             // kFtcChanged: the new status
  std::uint16_t alarms = 0;  // kFdiChanged: the residual bits in alarm
  ActuatorId actuator = ActuatorId::kFr;  // kActuatorFault*: which actuator
  FaultMask isolated{};                   // kFdiChanged: the detector's isolations
  std::uint8_t wheel = 0;                 // kWheel*: the corner, 0..3 (fr, fl, rr, rl)
};
std::string describe(const SimEvent& event);

// The wheel hop's damping, from its free decay: once the road under a wheel stops moving (a
// bump has passed it), the wheel's acceleration (its velocity's difference over a sample, in
// which the hop mode outweighs the body's by (w_hop / w_body)^2, about 40) rings down about 0.
// Each half cycle runs from a zero crossing to the next (a crossing sooner than half a half
// period of the hop, sqrt((k_s + k_u) / m_u), after the last is the actuators' chatter, not
// the hop: ignored), and its amplitude a_j is its largest |acceleration|. The first half cycle
// (from the road's stop) is dropped as partial; over the next kHalfSwings, the logarithmic
// decrement per cycle and the damping ratio are
//     delta = 2 ln(a_1 / a_last) / (kHalfSwings - 1),   zeta = delta / sqrt(4 pi^2 + delta^2).
// A road that moves again starts it over; one that never stands still gives none (NaN).
struct HopDecay {
  static constexpr int kHalfSwings = 7;  // 3 cycles measured
  double damping_ratio = std::numeric_limits<double>::quiet_NaN();
  double flat_since_s = std::numeric_limits<double>::quiet_NaN();  // of the decay measured
  // Running state.
  double last_road_m = std::numeric_limits<double>::quiet_NaN();
  double last_velocity_m_s = 0.0;
  double start_s = 0.0, last_crossing_s = 0.0, peak_m_s2 = 0.0;
  int sign = 0, half_cycles = -1;  // -1: not collecting
  std::array<double, kHalfSwings + 1> amplitude{};
  void update(double t_s, double road_m, double velocity_m_s, double sample_period_s,
              double min_crossing_gap_s);
};

// Peaks and saturation counters over a run, so a run can say whether it saturated.
struct RunStats {
  double max_abs_pressure_pa = 0.0;
  double max_abs_spool_m = 0.0;
  double max_abs_servo_input_m = 0.0;
  std::int64_t pressure_clip_samples = 0;         // samples where layer 1 clipped some |P_d|
  std::int64_t spool_clip_samples = 0;            // samples where layer 2 clipped some |z_v,d|
  std::int64_t pressure_over_supply_samples = 0;  // samples where some |P| > Ps
  std::int64_t saturated_reading_samples = 0;     // samples where some reading hit its range
  std::int64_t servo_input_clip_samples = 0;      // samples where some |u| was clipped to the valve
  std::int64_t external_clip_samples = 0;  // external commands clipped to what the actuator takes
  std::int64_t held_input_samples = 0;     // samples whose controller output was not finite
  // The detector: the largest |residual| / threshold of each residual once armed (the margin
  // a tuning has: below 1 nothing alarmed), and the samples with some residual in alarm.
  std::array<double, kNumResiduals> max_armed_residual{};
  std::int64_t fdi_alarm_samples = 0;
  // Sums of squares and peaks of the body accelerations over the samples taken so far.
  std::int64_t samples = 0;
  Vector3 accel_sum_sq = Vector3::Zero();
  Vector3 accel_peak = Vector3::Zero();  // |zdd| [m/s^2], |thetadd|, |phidd| [rad/s^2]
  // Road holding, per corner fr, fl, rr, rl, over the same samples: those with the wheel in
  // the air (unilateral tyre), those where a linear tyre pulls on the road (where a real
  // wheel would have left it), the sum of squares of the tyre load less the static load
  // (Sample::tyre_load_n) and the peak suspension travel |z_s - z_u| [m].
  std::array<std::int64_t, kNumCorners> airborne_samples{};
  std::array<std::int64_t, kNumCorners> tyre_pulling_samples{};
  Vector4 tyre_load_sum_sq = Vector4::Zero();
  Vector4 travel_peak_m = Vector4::Zero();
  std::array<HopDecay, kNumCorners> hop{};  // the wheel hop's damping after the last bump
  double airborne_fraction(int corner) const {
    return samples > 0
               ? static_cast<double>(airborne_samples[corner]) / static_cast<double>(samples)
               : 0.0;
  }
  // Each tyre's load RMS deviation from its static load [N] (the sum of squares over the samples).
  double tyre_load_rms_n(int corner) const {
    return samples > 0 ? std::sqrt(tyre_load_sum_sq[corner] / static_cast<double>(samples)) : 0.0;
  }
  Vector3 accel_rms() const {
    return samples > 0 ? Vector3((accel_sum_sq / static_cast<double>(samples)).cwiseSqrt())
                       : Vector3::Zero();
  }
};

}  // namespace suspftc
