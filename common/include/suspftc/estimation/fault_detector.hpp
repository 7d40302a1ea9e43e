#pragma once
// Fault detection and isolation from the measurements alone: a bank of residuals, each the
// difference between a sensor and a model of what it measures that does not read it, so that
// the supervisor can act on what the car's own sensors say instead of the fault model's
// ground truth (`ftc.source: detector`; `truth` reproduces the paper's assumed FDI).
//
// The models, all built on the plant's own functions (model/plant.hpp), so that they and the
// plant cannot drift apart; each advances once per sample from t_{k-1} to t_k:
//   - body model: the six body states (z, dz, theta, dtheta, phi, dphi) integrated from the
//     wheel sensors and the load cells (Heun in PEC mode: one acceleration a sample, the last
//     step's end reused as the next start), with the actuators' mode and condition of the
//     sample. It starts at the first reading, taken as healthy. Without a stated uncertainty
//     or noise it reads no body sensor (open loop: the body's damped modes forget the start).
//     With one, each axis is pulled towards its body sensor with body_correction_s while that
//     sensor's residual is quiet (innovation form, after the residual: a dedicated observer,
//     Frank 1990; Chen and Patton 1999), left free while it alarms, is isolated or saturated.
//     Why: open loop, the model error's dynamics are the body's lightly damped modes (zeta
//     ~0.14 on the passive dampers), so a few % of mass put the body model's velocity far off
//     and, through alpha S = 1.5e10 Pa/(m/s)/s, every pressure model (36x the threshold with
//     a 1500 kg model of an 1800 kg car). Pulled, the error is at most the pull's time
//     constant times the acceleration error.
//   - spool model: z_v' = (u - z_v) / tau driven by the input the loop applied, exact over
//     the sample and held within the stroke (a stuck spool, ground truth of the actuator
//     faults, stays or goes to its target as the plant's does). It reads no sensor, unless
//     the hydraulics have a stated uncertainty: then pulled towards its quiet LVDT with
//     spool_correction_s (a 10 % error of tau would otherwise be 10 % of the lag's error);
//     while that LVDT is not read, pulled by its corner's pressure innovation instead
//     (spool_from_pressure_s), through the orifice's dP'/dz_v.
//   - pressure model: each corner's load pressure integrated from the spool model and the
//     relative velocity, the body model's at that corner less the wheel sensor's, by the
//     theta method linearised (theta = 1/2 while the step is short against the pressure's
//     time constant, towards 1 near Ps), in kPressureSubsteps where the step is stiff or the
//     spool moves fast, pulled towards the load cell with time constant
//     pressure_correction_s while the load cell's residual is quiet and left free while it
//     alarms, so that an offset stays visible.
//
// Residuals, each normalised by its threshold times threshold_scale (1 at the threshold):
//   heave, pitch, roll:   the sensor's two states against the body model's (largest ratio);
//   spool_fr .. spool_rl: each LVDT against the spool model;
//   force_fr .. force_rl: each load cell against its pressure model.
// Thresholds (adaptive, Emami-Naeini, Akhter and Rock 1988; Frank and Ding 1997): each is
//   J = fixed part (FdiConfig) + noise part + model-error part.
//   Noise part: noise_sigmas standard deviations of what the stated sensor noise makes of the
//   residual: the sensor's own, and what enters the models through their inputs and pulls
//   (the wheel sensors' rate noise integrated by the pressure model at alpha S, the body
//   sensors' through the body pull into the relative velocity), each through its filter.
//   Model-error part: for each group with a stated fraction f, the models' rates with that
//   group at the edge of its uncertainty (times 1 + f / (1 - f): the largest a rate linear
//   in the parameter or over a mass or time constant can be off) against the nominal ones,
//   at the model's own state and input, summed over the groups, and passed through the
//   error's own dynamics: the comparison system e' = -lambda e + |rate error| of each model
//   (body: the pull, the springs coupling the position's bound back into the rate's; spool:
//   its lag and pull; pressure: its pull and the slope of the pressure equation, the
//   smaller of the model's and the load cell's, plus the body model's and the spool model's
//   bounds through the piston and the orifice). The bounds start at the readings' noise
//   (the models start on the readings) and carry the start's error. With uncertainty 0 and
//   noise 0 every threshold is its fixed part, and the models are open loop as before.
// Which sensor faults move which residuals (docs/fdi-robust.md, the incidence table):
//   heave, pitch, roll:   their own residual at once (with the pull: also, later and
//                         weakly, the pressure models through the body model's velocity);
//   spool_ij:             spool_ij only;
//   wheel_ij, force_ij:   force_ij at once (the wheel through the relative velocity), then,
//                         through the body model they drive, the body residuals along
//                         d_ij = (1/M, l_x,ij/I_yy, l_y,ij/I_xx) and the other corners'
//                         load-cell residuals.
// A wheel sensor and the load cell of the same corner enter every relation the measurements
// offer together (the road is unknown, so the wheel's own equation gives none): they are
// detectable and isolable to their corner, not from each other. The other 7 sensors are
// isolable.
//
// Validity: a sensor the clip holds at a range limit (update()'s `saturated`) is not valid and
// not faulty: its own residual, and those of the models it feeds (a wheel sensor or load cell:
// the body model, and through it every pressure model), are not evaluated (counters held, no
// new alarm, none cleared) while it lasts and saturation_recovery_s after; the pressure models
// and the body axes are re-synchronised to their own readings meanwhile. FdiStatus::saturated
// says which. Plausibility first: a reading at its range limit while the detector's own model
// of that state sits below half of the range (set_sensor_ranges) is not a true value beyond
// the range but an impossible one (an LVDT at 15 mm with a 12 mm stroke, a load cell at 2 Ps
// with relief valves at 1.5 Ps): it is evaluated as any reading, and a fault shows. Sensors
// the detector has no model of (the wheels) are taken as saturated whenever they are at the
// limit. A reading that repeats bit for bit kFrozenSamples samples in a row (not at a range
// limit) has stopped living (broken down, stuck): its residual, a wheel sensor's corner's load
// cell's, counts as kStoppedResidual (a million thresholds) off. With a stated noise, any sensor
// (noise never repeats); noise-free, a body sensor while the body model's state of its axis moves,
// a wheel sensor while the body model moves (their true values are integrated motion, which repeats
// only at rest; the hydraulics can hold an LVDT's or a load cell's exactly, so those are left out).
// This catches a breakdown whose reading of 0 is close to the truth, which no model-based
// residual can (a car at rest on a smooth road), a reading the pulls would otherwise follow,
// and a stuck wheel sensor before it moves the body model into the body residuals.
// Evaluation: a residual alarms after hold_samples samples in a row above 1, and clears after
// clear_samples in a row below clear_fraction (hysteresis). The detector arms one sample after
// its start (armed_at_s(): its models start on the readings and their bounds carry the
// start's error), or at arm_after_s if that is later.
// Isolation: an alarming spool residual isolates its LVDT at once. The others are read as a
// pattern, the union of the residuals that alarmed since the episode's first alarm, once it
// has lasted isolation_samples, and again each time it grows; the isolated set only grows
// within the episode. No load-cell residual: one or two body residuals isolate their sensors,
// all three are ambiguous; unless, with the body model pulled, the body residuals (position
// and rate, each over its threshold) lie along a corner's direction d_c within half the angle
// between d_c and its nearest body axis (directional residuals, Gertler and Monajemy 1995):
// then they point to that corner (a wheel sensor or load cell, one fault) before its load
// cell's residual, whose threshold carries the hydraulics' uncertainty, alarms. A load-cell
// residual points to a corner (its wheel sensor and load cell, both kCandidate): its own when it is
// alone, else the corner where the body model has left the body sensors furthest, or the load cell
// that alarmed first; a body residual in the pattern then isolates its own sensor too (two faults
// at once) when it alarmed before any load cell, or when a body residual at least 1.5 times as
// sensitive to that corner (|d_b| / threshold_b) has not alarmed: the corner does not explain it. A
// pattern that needs more than a corner and one body sensor is ambiguous (FdiStatus::ambiguous:
// detected, not isolated further). The episode ends when every alarm of it has cleared. Knows
// nothing of DDS or SUNDIALS; allocates nothing per sample.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "suspftc/estimation/status.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/faults/sensors.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

struct FdiConfig {
  // A floor under the arming time [s]. The detector arms by itself as soon as its models have
  // converged (FaultDetector::armed_at_s: one sample after the first reading, where they start);
  // a later floor keeps a start transient the models do not know of out of the evaluation.
  double arm_after_s = 0.0;
  // The fixed part of each threshold (docs/concepts.md, "Fault detection": the margins measured
  // against them); the detector adds the noise and model-error parts (the header's comment).
  double heave_threshold_m = 1e-3;
  double heave_rate_threshold_m_s = 1e-2;
  double pitch_threshold_rad = 1e-3;
  double pitch_rate_threshold_rad_s = 1e-2;
  double roll_threshold_rad = 1e-3;
  double roll_rate_threshold_rad_s = 1e-2;
  double spool_threshold_m = 1e-4;  // 1 % of the spool travel
  double force_threshold_pa = 2e5;  // 2 % of Ps
  // Every threshold times this: one knob to trade detection against false alarms (the ROC).
  double threshold_scale = 1.0;
  // The pressure model's pull towards a quiet load cell [s]: it bounds the model's drift
  // (the closed valve integrates the velocity into pressure at alpha S = 1.5e10 Pa/(m/s)/s).
  double pressure_correction_s = 0.05;
  // The body model's pull towards each quiet body sensor [s] (both of its states; 0: none, the
  // open-loop model): it bounds what a model error can do to the body model to this time
  // constant times the error's acceleration, where the body's own modes (zeta ~0.14) would
  // ring with it. A sensor drift slower than threshold / body_correction_s is followed.
  double body_correction_s = 0.02;
  // The spool model's pull towards each quiet LVDT [s] (0: none, the open-loop lag): it
  // bounds what an error in the spool's time constant does to the model (a stated 10 % gives
  // 10 % of the 33 ms lag's error without it) and, through the orifice, to the pressure model.
  double spool_correction_s = 0.005;
  // The spool model's pull by the pressure while its LVDT is not read (its residual alarms, or
  // it is saturated) and the load cell is [s] (0: none, the open-loop lag). Over one sample the
  // pressure model's innovation is dt * dP'/dz_v times the spool model's error (the orifice
  // makes the spool observable through the pressure), so the load cell corrects it. Why: open
  // loop, a stated 10 % error of tau is 10 % of the feed-forward of the lag, and an LVDT-less
  // corner of an uncertain model drifted to 13x its fault-free heave. Only with a stated
  // hydraulic uncertainty, like spool_correction_s.
  double spool_from_pressure_s = 0.002;
  // The noise part of each threshold: this many standard deviations of what the stated sensor
  // noise makes of the residual (5: none in hours of samples, as measured).
  double noise_sigmas = 5.0;
  // After a sensor leaves its range limit, the residuals it fed stay unevaluated this long [s]
  // (the models it drove re-synchronised to the readings, and the body model's pull settles).
  double saturation_recovery_s = 0.05;
  int hold_samples = 5;       // 0.5 ms at 10 kHz
  int isolation_samples = 5;  // 0.5 ms: the pattern the isolation reads (README: measured)
  // A load cell's residual only sees some faults while the valve moves oil: 0.5 s below
  // clear_fraction before an alarm clears keeps an isolated fault isolated between strokes.
  int clear_samples = 5000;
  double clear_fraction = 0.5;
};

void validate(const FdiConfig& config);  // throws std::invalid_argument naming the field

// The models' current values, for the supervisor's substitutions: a sensor that is isolated
// is replaced by what the models say it should read.
struct FdiEstimates {
  double z_m = 0.0, dz_m_s = 0.0, theta_rad = 0.0, dtheta_rad_s = 0.0, phi_rad = 0.0,
         dphi_rad_s = 0.0;                // the body model
  Vector4 spool_m = Vector4::Zero();      // the spool model
  Vector4 pressure_pa = Vector4::Zero();  // the pressure model
};

class FaultDetector {
 public:
  // `model`: the plant model the detector is built from (Scenario::model, the car's own unless
  // set apart; keeps a reference). `uncertainty`: how far the designer allows that model to be
  // off, per parameter group; `noise`: the sensors' nominal noise. Both are what the
  // thresholds are told of the car.
  FaultDetector(const Plant& model, const FdiConfig& config,
                const ModelUncertainty& uncertainty = {}, const SensorNoise& noise = {});

  // Every model starts at y (the start is taken as healthy).
  void reset(const State& y);
  // The sensors' ranges, for the plausibility of a saturated reading (default: the defaults).
  void set_sensor_ranges(const SensorRanges& ranges) { ranges_ = ranges; }
  // Sample k at t_k: y the readings (faulted, clipped), held the input that acted over
  // [t_{k-1}, t_k) (its servo input, mode and actuator conditions; ignored at the first
  // sample), dt_s the sample period, saturated the sensors the clip held at a range limit
  // (RangeClip's result: their residuals, and those of the models they feed, are not
  // evaluated while it lasts and for saturation_recovery_s after).
  const FdiStatus& update(double t_s, const State& y, const PlantInput& held, double dt_s,
                          SaturationMask saturated = 0);
  const FdiStatus& status() const { return status_; }
  const FdiEstimates& estimates() const { return est_; }
  const FdiConfig& config() const { return config_; }
  // When the detector armed, or arms: the first sample after the start plus its models' own
  // settling (none: they start on the readings), not before config().arm_after_s.
  double armed_at_s() const { return armed_at_s_; }
  // Each residual's current threshold, the denominator of FdiStatus::residual, in its own
  // unit (body residuals: the position's; body_rate_threshold for the rates).
  const std::array<double, kNumResiduals>& threshold() const { return threshold_; }
  const std::array<double, 3>& body_rate_threshold() const { return rate_threshold_; }

 private:
  void advance_models(const State& y, const PlantInput& held, double dt_s);
  void set_rates(double dt_s);
  void bound_model_error(const State& y, const PlantInput& held, double dt_s);
  void evaluate(double t_s, const State& y, SaturationMask saturated);
  // The readings that have stopped living: their residuals set to kStoppedResidual (the header's
  // "Validity"), given the fixed parts of the body thresholds (what a change is measured by).
  void mark_stopped_readings(const State& y, SaturationMask saturated,
                             const std::array<double, 3>& pos_base,
                             const std::array<double, 3>& rate_base);
  void correct(const State& y, const PlantInput& held, double dt_s);
  void correct_spools_from_pressure(const Vector4& innovation_pa,
                                    const std::array<bool, kNumCorners>& load_cell_read,
                                    const PlantInput& held, double dt_s);
  void isolate(const State& y);
  std::uint16_t decide(const State& y) const;  // the residuals the pattern points to
  int faulty_corner(const State& y, unsigned force_alarms, unsigned body_faulty) const;
  int corner_along_body_residuals(const State& y) const;

  const Plant& plant_;
  FdiConfig config_;
  ModelUncertainty uncertainty_;
  SensorNoise noise_;
  SensorRanges ranges_ = default_sensor_ranges();
  // The saturated sensors whose reading is plausible (the model could be there too).
  SaturationMask plausibly_saturated(const State& y, SaturationMask saturated) const;
  // The model with one group moved to the edge of its stated uncertainty, for the groups that
  // have one (built once: the rates' sensitivity to each group, at the model's own state).
  std::array<std::optional<Plant>, kNumParamGroups> edge_;
  FdiStatus status_;
  FdiEstimates est_;
  BodyAcceleration last_accel_{};  // the body model's at the end of the last step
  Vector4 last_relative_velocity_m_s_ = Vector4::Zero();  // from it
  bool started_ = false;
  double start_s_ = 0.0, armed_at_s_ = 0.0;
  // Bounds on the models' errors (the threshold's model-error part), per body axis (position,
  // rate) and per corner (spool, pressure).
  std::array<double, 3> bound_pos_{}, bound_rate_{};
  std::array<double, 3> held_bound_pos_{}, held_bound_rate_{};  // at the last pulled sample
  Vector4 bound_spool_m_ = Vector4::Zero(), bound_pressure_pa_ = Vector4::Zero();
  // The threshold's noise part per residual (body: position and rate), from the stated sigmas.
  std::array<double, kNumResiduals> noise_floor_{};
  std::array<double, 3> rate_noise_floor_{};
  std::array<double, kNumResiduals> threshold_{};
  std::array<double, 3> rate_threshold_{};
  std::array<int, kNumResiduals> held_samples_{};  // samples left unevaluated (saturation)
  int recovery_samples_ = 0;                       // saturation_recovery_s in samples
  State last_y_ = State::Zero();                   // the last sample's readings
  std::array<int, kNumSensors> frozen_samples_{};  // samples in a row read bit for bit again
  std::array<double, 6> last_body_model_{};        // the body model at the last evaluation
  static constexpr int kFrozenSamples = 3;
  std::array<bool, 3> body_pulled_{};             // each body axis pulled at the last sample
  std::array<bool, kNumCorners> spool_pulled_{};  // each spool model, likewise
  std::array<double, 3> stiffness_per_s2_{}, damping_per_s_{};  // per body axis, over inertia
  bool ambiguous_ = false;                  // this episode's pattern is ambiguous
  std::array<int, kNumResiduals> above_{};  // consecutive samples above 1
  std::array<int, kNumResiduals> below_{};  // consecutive samples below clear_fraction
  std::uint16_t pattern_ = 0;               // residuals alarmed in this episode
  std::uint16_t decided_pattern_ = 0;       // the pattern the decision was last made on
  std::uint16_t first_ = 0;                 // those that alarmed at its first sample
  int episode_samples_ = 0;                 // samples since the episode's first alarm
  std::uint16_t decision_ = 0;  // the residuals isolated for the episode (a set that grows)
  double decay_dt_s_ = 0.0, spool_decay_ = 1.0, bypass_decay_ = 1.0;  // exp(-dt / tau)
  static constexpr int kPressureSubsteps = 2;
  std::array<double, kPressureSubsteps> substep_decay_{};  // at each substep's middle
  double half_decay_ = 1.0;                                // at the sample's middle
};

}  // namespace suspftc
