#pragma once
// The sampled-data loop that ties plant, road, controllers and integrator together.
//
// At each sample instant t_k = k * Ts (computed from k, never accumulated):
//   1. measure y_k from the true state x_k (C = I), add the sensors' nominal noise (none by
//      default: nothing is drawn then), corrupt it with the active sensor faults and clip
//      every reading to its sensor's range (what a real sensor can report),
//   2. apply timeline events due at k (they take effect exactly at sample instants),
//   3. run the active controller on y_k; its output is held on [t_k, t_k+1),
//   4. integrate the plant to exactly t_k+1, restarting the integrator because u jumps.
// begin_step() does 1-3 and returns the sample of instant k; finish_step() does 4.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string>

#include "suspftc/config/scenario.hpp"
#include "suspftc/control/controller.hpp"
#include "suspftc/control/external.hpp"
#include "suspftc/control/smc_cascade.hpp"
#include "suspftc/estimation/ftc_supervisor.hpp"
#include "suspftc/estimation/heave_observer.hpp"
#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/faults/sensor_noise.hpp"
#include "suspftc/integrate/integrator.hpp"
#include "suspftc/model/plant.hpp"
#include "suspftc/model/road.hpp"
#include "suspftc/sim/fault_bank.hpp"
#include "suspftc/sim/run_stats.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

class Simulation {
 public:
  // Validates everything the scenario holds; throws std::invalid_argument on bad values.
  explicit Simulation(const Scenario& scenario);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const Sample& begin_step();
  // Integrates to the next sample instant. On solver failure returns the result and leaves
  // the step index where it was.
  AdvanceResult finish_step();

  std::uint64_t step_index() const { return step_; }
  double time_s() const { return static_cast<double>(step_) * scenario_.sample_period_s; }
  // The number of sample periods in a span. Throws std::invalid_argument (naming the horizon)
  // for a span that is not a finite time in [0, limits::kMaxSimTime_s]: 1e300 s had wrapped
  // the 64-bit step number.
  std::uint64_t steps_for(double duration_s) const;
  const Scenario& scenario() const { return scenario_; }
  // The car (what is integrated and measured) and the model the controller, the observer and
  // the detector are built from (model_params(scenario), the car's own unless set apart).
  const Plant& plant() const { return plant_; }
  const Plant& model() const { return model_; }
  ControllerMode mode() const { return active_->mode(); }
  const State& state() const { return x_; }
  const RunStats& run_stats() const { return stats_.stats(); }
  const Sample& last_sample() const { return sample_; }  // of the last begin_step
  IntegratorStats integrator_stats() const { return integrator_->stats(); }

  void set_mode(ControllerMode mode);  // takes effect at the next begin_step
  // Faults, through the bank the scenario's timeline goes through too (sim/fault_bank.hpp).
  // Checked (an actuator's against the hydraulics); throws std::invalid_argument.
  void add_fault(const FaultSpec& spec) { faults_.add(spec); }
  void add_actuator_fault(const ActuatorFaultSpec& spec) { faults_.add(spec); }
  // Ends faults now: an actuator's when given, else a sensor's when given, else every fault,
  // on the sensors and the actuators (FaultBank::clear).
  void clear_faults(std::optional<SensorId> sensor, std::optional<ActuatorId> actuator = {}) {
    faults_.clear(sensor, actuator, time_s());
  }
  // The faults in force at the next sample (time_s()), every add and clear so far included,
  // and those still to start: what a status between two samples shows.
  FaultMask faults_in_force() const {
    return faults_.sensors_in_force(time_s(), scenario_.sample_period_s);
  }
  ActuatorFaultMask actuator_faults_in_force() const {
    return faults_.actuators_in_force(time_s(), scenario_.sample_period_s);
  }
  FaultMask pending_faults() const {
    return faults_.sensors_pending(time_s(), scenario_.sample_period_s);
  }
  ActuatorFaultMask pending_actuator_faults() const {
    return faults_.actuators_pending(time_s(), scenario_.sample_period_s);
  }
  void set_ftc(bool enabled) { supervisor_.set_enabled(enabled); }
  void set_detection_delay(double delay_s) { supervisor_.set_detection_delay(delay_s); }
  void set_ftc_source(FtcSource source) { supervisor_.set_source(source); }
  FtcSource ftc_source() const { return supervisor_.source(); }
  // What becomes of a fault that no rebuild covers (ftc.critical; no command sets it yet).
  void set_ftc_critical(FtcCritical critical) { supervisor_.set_critical(critical); }
  FtcCritical ftc_critical() const { return supervisor_.critical(); }
  // The supervisor's own setting, however it was last changed (a command or the timeline).
  bool ftc_enabled() const { return supervisor_.enabled(); }
  double detection_delay_s() const { return supervisor_.detection_delay_s(); }
  // The fault detector, read-only: its models' estimates and thresholds, for a look inside.
  const FaultDetector& detector() const { return detector_; }

  // External control. In external mode begin_step leaves the sample's input open, and one of
  // these closes it before finish_step:
  //   apply_external: the controller's answer for this sample (false when nothing is pending
  //     or the values are not finite). Finite values beyond the actuator are clipped to it
  //     (ExternalController), counted, and the first clip of a takeover is an event;
  //   hold_external: no answer for this sample (the controller did not see it, or answered
  //     too late): its last command goes on acting, a zero-order hold at the rate it answers.
  //     Valve inputs stay as they were; force demands are still tracked by the inner loops at
  //     every sample. Before its first command, the previous controller's input stays held;
  //   fallback_to_internal: the controller went silent; the internal cascade takes over (an
  //     event).
  // The sample of begin_step is not changed by any of them: it is what was measured and held
  // at t_k, and what the server published before the answer came. The answer's input (and a
  // fallback's mode) acts on [t_k, t_k+1) and shows in the next sample.
  bool external_pending() const { return external_pending_; }
  bool apply_external(const ExternalCommand& command);
  void hold_external();
  void fallback_to_internal();

  // What changed at the last begin_step (mode, faults, supervisor), in order.
  std::span<const SimEvent> events() const { return {events_.data(), num_events_}; }

 private:
  class Rhs;
  Controller& controller_for(ControllerMode mode);

  Scenario scenario_;
  Plant plant_;  // the car
  Plant model_;  // what the controllers and estimators believe the car is
  Road road_;
  PassiveController passive_;
  SmcCascade smc_;
  ExternalController external_;
  FaultBank faults_;  // sensors' and actuators'
  ActuatorConditions actuator_conditions_{};
  HeaveObserver observer_;
  FtcSupervisor supervisor_;
  FaultDetector detector_;
  RangeClip clip_;  // the sensors' ranges, per state
  SensorNoiseSource noise_;
  FtcStatus last_ftc_;
  FdiStatus last_fdi_;              // its alarms and isolations, for the events
  std::uint8_t last_airborne_ = 0;  // the wheels in the air at the last sample, for the events
  std::array<SimEvent, 56> events_{};
  std::size_t num_events_ = 0;
  void note(const SimEvent& e) {
    if (num_events_ < events_.size()) events_[num_events_++] = e;
  }
  void note(std::span<const SimEvent> events) {
    for (const SimEvent& e : events) note(e);
  }
  // begin_step's steps, in order.
  void apply_timeline(double t);
  SaturationMask measure(double t, State& y);  // y: x on entry, the readings on return
  const FdiStatus& detect(double t, const State& y, SaturationMask saturated);
  // reengage: the car leaves the supervisor's passive floor at this sample.
  FtcStatus supervise(double t, const FdiStatus& fdi, SaturationMask saturated, bool& reengage);
  void plan_actuators(const FtcStatus& ftc, const ActuatorConditions& conditions);
  void switch_mode(double t, const State& y_ctrl);
  ControlOutput control(const State& y_ctrl);  // default (nothing clipped) when external
  Sample& fill_sample(double t, const State& y, const State& y_ctrl, const HeaveEstimate& est,
                      const FtcStatus& ftc, const FdiStatus& fdi, SaturationMask saturated);
  void note_wheels(double t, std::uint8_t airborne);
  Controller* active_ = nullptr;
  ControllerMode pending_mode_;
  bool mode_change_pending_ = false;
  std::unique_ptr<Rhs> rhs_;
  std::unique_ptr<Integrator> integrator_;
  std::size_t next_event_ = 0;
  std::uint64_t step_ = 0;
  State x_;
  PlantInput held_input_;
  Vector4 desired_pressure_pa_ = Vector4::Zero();
  State y_ctrl_ = State::Zero();  // what the controller sees at the current sample
  State last_reading_;            // the previous sample's readings (clipped)
  bool external_pending_ = false;
  bool commit(const ControlOutput& out);  // false: not finite, the last input held
  void commit_late(const ControlOutput& out);
  bool input_jumped_ = true;          // the integrator starts fresh at t = 0 anyway
  bool servo_jumped_ = false;         // the servo command alone jumped (input_jumped_ not set)
  bool external_clip_noted_ = false;  // this takeover's first clipped command was an event
  bool input_held_ = false;           // the last output was refused: its input is held
  bool car_passive_ = false;  // the supervisor's floor acts on [t_k, t_k+1): commit is passive
  void hold_input();
  Sample sample_;
  RunStatsCounter stats_;
};

}  // namespace suspftc
