#pragma once
// The faults as data: the sensor and actuator fault kinds, the specs a scenario, a command or
// a campaign states a fault with, and the masks of the faults acting at a sample. What each
// kind does is the fault models' (faults/fault_model.hpp for the sensors,
// faults/actuator_faults.hpp for the actuators); what a recording, a status or a command
// names needs only this header.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "suspftc/faults/sensors.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

// Sensor faults (faults/fault_model.hpp).
enum class FaultKind : std::uint8_t {
  kBreakdown = 0,
  kStuck,
  kOffset,
  kGain,
  kDrift,
  kNoise,
  kOutliers
};
inline constexpr int kNumFaultKinds = 7;
inline constexpr std::array<std::string_view, kNumFaultKinds> kFaultKindNames = {
    "breakdown", "stuck", "offset", "gain", "drift", "noise", "outliers"};
inline std::string_view to_string(FaultKind k) {
  return kFaultKindNames[static_cast<int>(k)];
}
std::optional<FaultKind> fault_kind_from_string(std::string_view name);
// The one wording of a bad fault kind: "'broken' is not a fault kind; expected one of: ...".
std::string not_a_fault_kind(std::string_view name);

struct FaultSpec {
  SensorId sensor = SensorId::kHeave;
  FaultKind kind = FaultKind::kBreakdown;
  double start_s = 0.0;
  std::optional<double> duration_s;   // none: until cleared
  std::optional<double> value;        // stuck (optional), offset, gain, drift (required)
  double sigma = 0.0;                 // noise: standard deviation (> 0)
  double amplitude = 0.0;             // outliers: spike size (> 0)
  double rate_hz = 0.0;               // outliers: mean spikes per second (> 0)
  std::optional<std::uint64_t> seed;  // random kinds: default derives from the fault's ordinal
  bool operator==(const FaultSpec&) const = default;
};

// Throws std::invalid_argument naming the field ("fault.sigma = -1: expected ...").
void validate(const FaultSpec& spec);

// Active faults per sensor, as bit masks of FaultKind (bit k = kind k): what the recorder
// and the supervisor read. Fixed size: no allocation.
using FaultMask = std::array<std::uint8_t, kNumSensors>;
std::string describe(const FaultMask& mask);  // "heave:breakdown;force_fr:offset" or "none"

// Actuator faults (faults/actuator_faults.hpp).
// One actuator per corner, in the corners' order (the index is the corner index).
enum class ActuatorId : std::uint8_t { kFr = 0, kFl, kRr, kRl };
inline constexpr int kNumActuators = kNumCorners;
inline constexpr std::array<std::string_view, kNumActuators> kActuatorNames = {
    "actuator_fr", "actuator_fl", "actuator_rr", "actuator_rl"};
inline std::string_view to_string(ActuatorId a) {
  return kActuatorNames[static_cast<int>(a)];
}
inline int corner_of(ActuatorId a) {
  return static_cast<int>(a);
}
std::optional<ActuatorId> actuator_from_string(std::string_view name);  // "actuator_rr"
// The corner alone (model/state.hpp's kCornerNames), as `susp inject --actuator rr` and a
// scenario's `actuator: rr` name it.
std::optional<ActuatorId> actuator_from_corner(std::string_view name);  // "rr"
// "'actuator_rx' is not an actuator; expected one of: actuator_fr, ...".
std::string not_an_actuator(std::string_view name);
// The one wording of a bad corner: "'rx' is not an actuator corner; expected one of: fr, ...".
std::string not_an_actuator_corner(std::string_view name);

enum class ActuatorFaultKind : std::uint8_t {
  kStuckSpool = 0,
  kLeakage,
  kSupplyLoss,
  kGainLoss,
  kBypass
};
inline constexpr int kNumActuatorFaultKinds = 5;
inline constexpr std::array<std::string_view, kNumActuatorFaultKinds> kActuatorFaultKindNames = {
    "stuck_spool", "leakage", "supply_loss", "gain_loss", "bypass"};
inline std::string_view to_string(ActuatorFaultKind k) {
  return kActuatorFaultKindNames[static_cast<int>(k)];
}
std::optional<ActuatorFaultKind> actuator_fault_kind_from_string(std::string_view name);
// "'broken' is not an actuator fault kind; expected one of: stuck_spool, ...".
std::string not_an_actuator_fault_kind(std::string_view name);

// The kinds that take the actuator out of the allocation (its force is not the controller's
// to set any more), against those that leave it working with less authority.
inline constexpr bool loses_actuator(ActuatorFaultKind k) {
  return k == ActuatorFaultKind::kStuckSpool || k == ActuatorFaultKind::kBypass;
}

struct ActuatorFaultSpec {
  ActuatorId actuator = ActuatorId::kFr;
  ActuatorFaultKind kind = ActuatorFaultKind::kBypass;
  double start_s = 0.0;
  std::optional<double> duration_s;  // none: until cleared
  std::optional<double> value;       // per kind, see above (unit of the kind)
  bool operator==(const ActuatorFaultSpec&) const = default;
};

// Throws std::invalid_argument naming the field ("fault.value = 2: expected a supply fraction
// in [0, 1]"); the hydraulics bound a stuck spool's position to the stroke.
void validate(const ActuatorFaultSpec& spec, const HydraulicParams& hydraulics);

// Active actuator faults per corner, bit k = ActuatorFaultKind k. Fixed size: no allocation.
using ActuatorFaultMask = std::array<std::uint8_t, kNumActuators>;
std::string describe(const ActuatorFaultMask& mask);  // "actuator_rr:bypass" or "none"
// Sensor and actuator faults in one text, as the CSV `faults` column shows them:
// "heave:breakdown;actuator_rr:leakage", or "none".
std::string describe_faults(const FaultMask& sensors, const ActuatorFaultMask& actuators);

}  // namespace suspftc
