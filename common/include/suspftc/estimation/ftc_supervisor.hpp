#pragma once
// The fault-tolerance supervisor (paper §V). The paper assumes an FDI module that has isolated
// the fault after "a sufficient delay"; here the supervisor is told which sensors are faulty,
// by the fault detector (estimation/fault_detector.hpp) or by the fault model's ground truth
// detection_delay_s after each fault began, and compensates every sensor whose states the
// others can rebuild:
//   - heave: z, dz in the controller's input are replaced by the sliding-mode observer's
//     estimate (the paper's), as long as every sensor the observer reads is healthy and the
//     model is no more uncertain than the observer is trusted to (RebuildTolerance below;
//     the same holds for the body model and the spool model);
//   - pitch, roll: the angle and its rate are replaced by the detector's body model, which
//     integrates the body from the wheel sensors and load cells, as long as those are healthy;
//   - spool LVDTs: z_v is replaced by the spool model driven by the applied input;
//   - a wheel sensor or a load cell cannot be rebuilt (the wheel's equation needs the unknown
//     road; the detector cannot tell a corner's two apart), nor can a body sensor whose
//     rebuild reads a faulty sensor. What happens to such a fault is FtcConfig::critical:
//       continue  the paper's "critical": the controller keeps the faulty reading, the status
//                 says critical:<sensor> (a faulty wheel reading at 10 m/s makes the car 8x
//                 worse than passive);
//       safe      (default) a degraded law that never does worse than passive, the paper's
//                 "safe degraded mode" until the car can be repaired, announced in the status:
//         corner_<c>->passive  a corner's wheel sensor or load cell: that corner's actuator is
//                  put in bypass (a passive damper there, known zero actuator force) and its
//                  share of layer 1's demand is reallocated over the other three (any three
//                  corners span heave, pitch and roll; control/force_allocation.hpp). Only the
//                  corner's own layer 2 reads its wheel sensor and load cell, and layer 1 (the
//                  paper's law) reads the body states alone, so nothing else reads them;
//         <axis>->dropped  a body sensor (heave, pitch, roll) whose rebuild does not stand:
//                  layer 1 makes no demand on that axis (no demand from a lost state); the
//                  other axes keep theirs;
//         car->passive     the floor: an ambiguous pattern (the detector saw a fault that no
//                  isolable one explains, or isolated sensors of more than one axis, corner
//                  or LVDT at once), two corners or more, or all three body axes lost:
//                  every actuator bypassed, the passive car, until the fault is gone.
//     The choice was measured on the shipped sensor-fault, monte-carlo and parameter campaigns
//     (docs/safe-mode.md).
//   - an actuator fault (faults/actuator_faults.hpp), ground truth with either source (no
//     residual isolates an actuator yet), acted on detection_delay_s after it began: a stuck
//     spool or a bypass takes the actuator out of layer 1's allocation and the others carry
//     its share ("reallocated"); a leakage, supply or gain loss keeps it in, with its known
//     condition in layer 2's valve model and its pressure limit ("derated").
// Saturation: a reading at a limit of its sensor's range (Sample::saturated_sensors) is not a
// fault; it is only not the true value. Where a rebuild exists and stands (heave: the
// observer; pitch, roll: the body model; an LVDT: the spool model) the controller reads the
// rebuild while the reading is saturated ("pitch->estimate(saturated)"). A wheel sensor and
// a load cell have none (the wheel's own equation needs the road; the pressure model is pulled
// towards the load cell it would replace), and a clipped reading still has the right sign and
// the largest magnitude the sensor can give: it is used as it is. A saturated input does not
// stop a rebuild from standing, for the same reason: only an isolated fault does.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "suspftc/estimation/status.hpp"
#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/faults/sensors.hpp"
#include "suspftc/model/parameters.hpp"

namespace suspftc {

// How far the model may be declared off (model.uncertainty.<group>) for each rebuild to stand:
// a rebuild reads the model, and under a model error its estimate is biased (the heave
// observer, the body model) or integrates the error open loop (the body model with its own
// sensor lost). Measured on the sensor-fault matrix in closed loop, the model 5-10 % off one
// group at a time (docs/fdi/robustness.md): the controller on the heave observer's estimate
// was up to 1.9x the passive car, on the body model's pitch or roll up to 8.9x; dropping the
// axis instead kept every roll fault under passive. A rebuild stands when the declared
// uncertainty of every parameter group it depends on is at most its fraction here:
//   observer    heave (masses, springs, dampers: the body's heave equation);
//   body_model  pitch and roll (masses, springs, dampers);
//   spool_model an LVDT (hydraulics). Its alternative, the corner in bypass, measured worse
//               (up to 2.8x passive against 1.6x), so by default it always stands.
// The defaults: the observer and the body model stand on an exact model only (the paper's),
// the spool model always. A rebuild that does not stand is a fault no rebuild covers
// (ftc.critical says what then: the axis dropped, by default).
struct RebuildTolerance {
  double observer = 0.0;
  double body_model = 0.0;
  double spool_model = 1.0;
  bool operator==(const RebuildTolerance&) const = default;
};

// What the supervisor does once an actuator fault of a kind is known
// (ftc.actuator_response.<kind>):
//   reallocate  the corner's share goes to the corners left (a stuck spool or a bypass: the
//               corner is lost; a leakage, a supply loss or a gain loss: the corner derated,
//               its valve law corrected and its limit lowered), the default for every kind;
//   leave       the corner to the others: it is commanded as a healthy one and the corners left
//               answer for what it does not deliver through the closed loop alone.
// No plan is better on every axis for a lost corner or a supply loss: the corners left are at
// their limits in 91-97 % of the samples, and reallocation buys roll with heave (docs/claims.md,
// "Actuator faults"). The default is the better plan by the worst body axis against the
// passive car, the figure a fault must not push above 1: reallocation's worst axis is 0.40x
// passive against 1.25x left (bypass), 0.44 against 0.91 (stuck spool), 0.18 against 0.82
// (supply loss), and it is better on every axis for a leakage and a gain loss. `leave` is the
// choice of a study, or of a car whose heave comfort counts more than its roll.
enum class ActuatorResponse : std::uint8_t { kReallocate, kLeave };

struct FtcConfig {
  bool enabled = false;
  double detection_delay_s = 0.0;  // truth only [suggested]: the paper leaves it unspecified
  FtcSource source = FtcSource::kDetector;    // truth: the paper's assumption, the upper bound
  FtcCritical critical = FtcCritical::kSafe;  // continue: the paper's "critical", labelled only
  RebuildTolerance rebuild_tolerance;         // fractions in [0, 1]
  // Indexed by ActuatorFaultKind.
  std::array<ActuatorResponse, kNumActuatorFaultKinds> actuator_response{};  // all reallocate
};

void validate(const FtcConfig& config);

class FtcSupervisor {
 public:
  // `uncertainty`: what the model is declared to be off by (Scenario::model_uncertainty),
  // against config.rebuild_tolerance: which rebuilds stand on this model.
  explicit FtcSupervisor(const FtcConfig& config, const ModelUncertainty& uncertainty = {});
  // Whether each rebuild stands on the model (RebuildTolerance): the heave observer, the
  // body model (pitch, roll), the spool model.
  bool observer_stands() const { return observer_stands_; }
  bool body_model_stands() const { return body_model_stands_; }
  bool spool_model_stands() const { return spool_model_stands_; }

  void set_enabled(bool enabled) { config_.enabled = enabled; }
  void set_detection_delay(double delay_s) { config_.detection_delay_s = delay_s; }
  void set_source(FtcSource source) { config_.source = source; }
  void set_critical(FtcCritical critical) { config_.critical = critical; }
  FtcCritical critical() const { return config_.critical; }
  bool enabled() const { return config_.enabled; }
  FtcSource source() const { return config_.source; }
  double detection_delay_s() const { return config_.detection_delay_s; }
  void reset();

  // One sample: `faulty` are the sensors held faulty now (non-zero entries): the faults
  // acting (source truth) or the detector's isolations (source detector); `actuators` the
  // actuator faults acting (ground truth); `saturated` the sensors whose reading sits at a
  // limit of its range; `ambiguous` the detector's word that a fault is there that no
  // isolable one explains (source detector). Returns what to do.
  FtcStatus update(double t_s, const FaultMask& faulty, const ActuatorFaultMask& actuators = {},
                   SaturationMask saturated = 0, bool ambiguous = false);

 private:
  // ftc.critical: safe: the law for the isolated sensors that no rebuild covers.
  void choose_degraded_law(std::uint16_t unrebuilt, bool ambiguous, FtcStatus& st) const;

  FtcConfig config_;
  bool observer_stands_ = true, body_model_stands_ = true, spool_model_stands_ = true;
  std::array<double, kNumSensors> faulty_since_s_{};          // < 0: healthy
  std::array<double, kNumActuators> actuator_since_s_{};      // < 0: healthy
  std::array<std::uint8_t, kNumActuators> actuator_kinds_{};  // the kinds when it began
};

}  // namespace suspftc
