#pragma once
// One vehicle's faults, on one path: both fault models (the sensors', faults/fault_model.hpp,
// and the actuators', faults/actuator_faults.hpp), the one rule of what a clear ends, and the
// events of the faults that started and ended at a sample. The scenario's timeline
// (Simulation::begin_step) and a live command (World::apply) both add and clear through it,
// so that the same faults at the same samples give the same run, whichever way they came.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

class FaultBank {
 public:
  // `hydraulics`: what an actuator fault's values are checked against (a stuck spool's
  // position lies within the stroke).
  FaultBank(std::uint64_t scenario_seed, const HydraulicParams& hydraulics);

  // Adds a fault (checked; throws std::invalid_argument naming the field). Each model holds
  // at most 64 faults active or pending; one more is refused.
  void add(const FaultSpec& spec) { sensors_.add(spec); }
  void add(const ActuatorFaultSpec& spec) { actuators_.add(spec, hydraulics_); }
  // Ends faults at t_s, pending ones included: an actuator's when `actuator` is given, else a
  // sensor's when `sensor` is given, else every fault, on the sensors and on the actuators
  // (a "clear all" that left an actuator failing would not be one).
  void clear(std::optional<SensorId> sensor, std::optional<ActuatorId> actuator, double t_s);

  // Sample `step` at t_s (dt_s the sample period): the sensor faults acting applied to y
  // (which holds the fault-free measurement). Returns the kinds that started and ended on
  // each sensor since the last call, as kFaultStarted / kFaultEnded events in sensor order.
  // Allocates nothing, never throws.
  std::span<const SimEvent> apply_sensors(std::uint64_t step, double t_s, double dt_s, State& y);
  // The same for the actuators: their condition over [t_s, t_s + dt_s) written into
  // `conditions`, and kActuatorFaultStarted / kActuatorFaultEnded events in corner order.
  std::span<const SimEvent> apply_actuators(std::uint64_t step, double t_s, double dt_s,
                                            ActuatorConditions& conditions);

  // The faults acting, as of the last apply_sensors / apply_actuators.
  const FaultMask& sensors_active() const { return sensors_.active(); }
  const ActuatorFaultMask& actuators_active() const { return actuators_.active(); }
  // The faults that the next apply at t_s would find acting, and those still to start after
  // t_s (FaultModel::in_force, pending): what a status between two samples shows.
  FaultMask sensors_in_force(double t_s, double dt_s) const { return sensors_.in_force(t_s, dt_s); }
  ActuatorFaultMask actuators_in_force(double t_s, double dt_s) const {
    return actuators_.in_force(t_s, dt_s);
  }
  FaultMask sensors_pending(double t_s, double dt_s) const { return sensors_.pending(t_s, dt_s); }
  ActuatorFaultMask actuators_pending(double t_s, double dt_s) const {
    return actuators_.pending(t_s, dt_s);
  }

 private:
  FaultModel sensors_;
  ActuatorFaultModel actuators_;
  HydraulicParams hydraulics_;
  FaultMask last_sensors_{};                        // as of the last apply_sensors, for the events
  ActuatorFaultMask last_actuators_{};              // as of the last apply_actuators
  std::array<SimEvent, 2 * kNumSensors> events_{};  // two per sensor at most: started, ended
};

}  // namespace suspftc
