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

#include "suspftc/faults/fault_spec.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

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
