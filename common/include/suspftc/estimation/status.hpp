#pragma once
// What the estimation layer reports at each sample, as data: the heave observer's estimate,
// the fault detector's residuals, alarms and isolations (estimation/fault_detector.hpp), and
// the supervisor's decision (estimation/ftc_supervisor.hpp). A recording, a status or a
// command names these without the observers and the detector behind them.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "suspftc/faults/fault_spec.hpp"
#include "suspftc/faults/sensors.hpp"

namespace suspftc {

// The heave observer's rebuild of z and dz (estimation/heave_observer.hpp).
struct HeaveEstimate {
  double z_m = 0.0;
  double zd_m_s = 0.0;
};

// The fault detector (estimation/fault_detector.hpp).
inline constexpr int kNumResiduals = 11;
// The sensor each residual watches; a residual is named after its sensor and indexed by its
// place here (body first, then the LVDTs, then the load cells).
inline constexpr std::array<SensorId, kNumResiduals> kResidualSensor = {
    SensorId::kHeave,   SensorId::kPitch,   SensorId::kRoll,    SensorId::kSpoolFr,
    SensorId::kSpoolFl, SensorId::kSpoolRr, SensorId::kSpoolRl, SensorId::kForceFr,
    SensorId::kForceFl, SensorId::kForceRr, SensorId::kForceRl};
inline constexpr int kFirstSpoolResidual = 3;
inline constexpr int kFirstForceResidual = 7;
inline constexpr std::array<std::string_view, kNumResiduals> kResidualNames = [] {
  std::array<std::string_view, kNumResiduals> names{};
  for (int r = 0; r < kNumResiduals; ++r)
    names[r] = kSensorNames[static_cast<int>(kResidualSensor[r])];
  return names;
}();
// The residual that watches `sensor`, or -1 when none does (the wheel sensors).
constexpr int residual_index(SensorId sensor) {
  for (int r = 0; r < kNumResiduals; ++r)
    if (kResidualSensor[r] == sensor) return r;
  return -1;
}

// What the detector holds of each sensor (FdiStatus::isolated).
inline constexpr std::uint8_t kIsolated = 1;   // this sensor is the faulty one
inline constexpr std::uint8_t kCandidate = 2;  // this sensor or the other one of its corner

// FdiStatus::residual of a reading that has stopped living (fault_detector.hpp, "Validity"):
// a million thresholds, beyond any model-based residual, and finite, so that every recorded,
// published and summarised value stays a number.
inline constexpr double kStoppedResidual = 1e6;

struct FdiStatus {
  std::array<double, kNumResiduals> residual{};  // |r| / (threshold * threshold_scale)
  std::uint16_t alarms = 0;                      // bit r: residual r in alarm
  // Per sensor: 0, kIsolated or kCandidate (non-zero: held faulty, for the supervisor).
  FaultMask isolated{};
  // Bit s = SensorId s reads at a limit of its range: "saturated, not valid", never a fault;
  // the residuals that read it are not evaluated while it lasts.
  std::uint16_t saturated = 0;
  // The alarms form a pattern that no isolable fault (or pair of faults) explains: detected,
  // not isolated; the supervisor acts safely on it.
  bool ambiguous = false;
  bool operator==(const FdiStatus&) const = default;
};
// "none", or the alarming residuals joined by ';' ("heave;spool_rr").
std::string describe_alarms(std::uint16_t alarms);
// The detector's view per sensor, the CSV's `fdi` column: "none", or entries
// "sensor:isolated", "sensor:candidate" (one of a corner's pair) and "sensor:alarm" (its
// residual alarms, not isolated) joined by ';'.
std::string describe(const FdiStatus& status);
// One residual against its threshold as susp and the web page show it: "heave 1.2e-05", with
// a '*' when it alarms ("spool_rr 1.7e+02*").
std::string describe_residual(const FdiStatus& status, int r);
// The isolations alone: "none", "heave", "wheel_fr|force_fr" (a corner's candidates).
std::string describe_isolated(const FaultMask& isolated);

// The supervisor (estimation/ftc_supervisor.hpp).
// Where the supervisor learns which sensors are faulty: the fault model's ground truth
// (the paper's assumed FDI, acting detection_delay_s after a fault begins), or the
// FaultDetector's isolations from the measurements (estimation/fault_detector.hpp), acted on
// at once: the detector's own hold time is its delay.
enum class FtcSource : std::uint8_t { kTruth, kDetector };
std::string_view to_string(FtcSource source);  // "truth", "detector"

// What the supervisor does with an isolated fault that no rebuild covers (see above).
enum class FtcCritical : std::uint8_t { kSafe, kContinue };
std::string_view to_string(FtcCritical critical);  // "safe", "continue"

enum class FtcAction : std::uint8_t {
  kOff = 0,        // supervisor disabled
  kNominal,        // no isolated fault
  kHeaveObserver,  // z, dz replaced by the estimate
  kCritical,       // an isolated fault that no observer covers
  kReallocated,    // no sensor action; an actuator fault is handled by the allocation
  kCompensated,    // sensors other than (or besides) heave replaced by their estimates
  kDegraded,       // a degraded law acts (ftc.critical: safe): a corner, an axis or the car
};
inline constexpr int kNumFtcActions = 7;
inline constexpr std::array<std::string_view, kNumFtcActions> kFtcActionNames = {
    "off", "nominal", "heave->observer", "critical", "reallocated", "compensated", "degraded"};
std::string_view to_string(FtcAction action);

struct FtcStatus {
  FtcAction action = FtcAction::kOff;
  bool heave_substituted = false;      // bit heave of `substituted`, kept for the wire
  std::uint16_t substituted = 0;       // bit s = SensorId s replaced by its estimate
  std::uint16_t critical_sensors = 0;  // bit s = SensorId s is isolated and uncompensated
  // Bit c = corner c (fr, fl, rr, rl): its actuator is lost (stuck, bypassed) and its share
  // reallocated over the others; its actuator is derated (kept, with its known fault).
  std::uint8_t actuators_reallocated = 0;
  std::uint8_t actuators_derated = 0;
  // Of `substituted`, those replaced because their reading is saturated, not faulty.
  std::uint16_t saturated_substituted = 0;
  // ftc.critical: safe. The sensors isolated with no rebuild that a degraded law covers (what
  // critical_sensors holds with `continue`), and the laws: bit c = corner c's actuator in
  // bypass and reallocated; bit a = layer 1's axis a (heave, pitch, roll) dropped; the whole
  // car passive (every actuator bypassed; the corner and axis bits are then 0).
  std::uint16_t degraded_sensors = 0;
  std::uint8_t corners_passive = 0;
  std::uint8_t axes_dropped = 0;
  bool car_passive = false;
  bool operator==(const FtcStatus&) const = default;
};
// "off", "nominal", "heave->observer", "pitch->estimate", "spool_rr->model",
// "pitch->estimate(saturated)", "critical:force_fr", "car->passive", "corner_rr->passive",
// "heave->dropped", "actuator_rr->reallocated", "actuator_fl->derated", joined by ';' when
// several act.
std::string describe(const FtcStatus& status);

}  // namespace suspftc
