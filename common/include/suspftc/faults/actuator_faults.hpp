#pragma once
// Actuator faults: what a failing electro-hydraulic actuator does to the plant (not to a
// measurement). Each acts on one corner's actuator, named actuator_fr, actuator_fl,
// actuator_rr, actuator_rl (corner order fr, fl, rr, rl), and turns into the plant's
// ActuatorCondition for that corner (model/plant.hpp) at every sample instant:
//   stuck_spool  the spool no longer follows u: frozen where it is, or (value [m], within the
//                spool stroke) driven to value at the spool's pace and held there
//   leakage      value [1/s] > 0 added to beta, the leakage coefficient of the pressure
//                equation dP = -beta P - ... (worn seals); the reference's beta is 1 /s
//   supply_loss  the valve sees value * Ps, value in [0, 1] (a failing pump or line)
//   gain_loss    the valve's flow gain gamma scaled by value in [0, 1] (contamination)
//   bypass       the actuator carries no force, as in passive: S*P == 0, the pressure relaxes
//                to zero (the bypass valve stuck open); no value
// A fault is active on [start_s, start_s + duration_s); no duration means until cleared. Any
// number may act at once, also with sensor faults: leakages add, scales multiply, the last
// stuck_spool to start says where the spool is held. Deterministic: nothing is random.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/faults/fault_model.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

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

class ActuatorFaultModel {
 public:
  explicit ActuatorFaultModel(std::size_t capacity = 64);

  // Adds a fault (checked with validate; throws std::invalid_argument). At most `capacity`
  // are active or pending at once.
  void add(const ActuatorFaultSpec& spec, const HydraulicParams& hydraulics);
  // Ends faults at t_s: on one actuator, or all of them when actuator is empty. Pending
  // faults (starting after t_s) are dropped too; every cleared fault frees its slot at once.
  void clear(std::optional<ActuatorId> actuator, double t_s);
  void reset();

  // The actuators' condition at t_s (dt_s: the sample period, for the start tolerance).
  // Allocates nothing, never throws.
  void apply(double t_s, double dt_s, ActuatorConditions& conditions);

  const ActuatorFaultMask& active() const { return active_; }  // as of the last apply()
  bool empty() const { return faults_.empty(); }
  // The faults that apply(t_s, dt_s) would find active, without applying them.
  ActuatorFaultMask in_force(double t_s, double dt_s) const;
  // The faults added that start after t_s: with in_force(t_s), every fault that holds one of
  // the `capacity` slots.
  ActuatorFaultMask pending(double t_s, double dt_s) const;
  std::size_t held() const { return faults_.size(); }

 private:
  struct Entry {
    ActuatorFaultSpec spec;
    double end_s;  // +inf when open-ended
  };
  std::vector<Entry> faults_;
  ActuatorFaultMask active_{};
  double applied_s_ = -std::numeric_limits<double>::infinity();  // the last apply()'s t (+eps)
};

}  // namespace suspftc
