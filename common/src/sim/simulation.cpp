#include "suspftc/sim/simulation.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "suspftc/solvers/make_integrator.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/masks.hpp"

namespace suspftc {

// The plant between two samples: road varies with t, the controller's output is held.
class Simulation::Rhs final : public OdeRhs {
 public:
  Rhs(const Plant& plant, const Road& road, const PlantInput& held)
      : plant_(plant), road_(road), held_(held) {}
  bool evaluate(double t_s, const State& x, State& xdot) const noexcept override {
    // The integrators evaluate several stages at one time (an RK step's last stage and the
    // next step's first, at every sample): the road is computed once per distinct time.
    plant_.derivatives(x, held_, road_m(t_s), xdot);
    return all_finite(xdot);
  }
  bool refresh_servo_rows(double /*t_s*/, const State& x, State& xdot) const noexcept override {
    plant_.servo_rows(x, held_, xdot);
    bool finite = true;  // the other rows were finite when evaluate() wrote them
    for (int i = 0; i < kNumCorners; ++i)
      finite = finite && std::isfinite(xdot[idx::spool_position(i)]);
    return finite;
  }
  // A unilateral tyre's contact changes where F_static + k_u (z_r - z_u) crosses zero.
  int num_switches() const noexcept override { return plant_.unilateral_tyres() ? kNumCorners : 0; }
  bool switches(double t_s, const State& x, double* g) const noexcept override {
    plant_.contact_switches(x, road_m(t_s), g);
    return true;
  }
  const Vector4& road_m(double t_s) const {
    if (t_s != road_t_s_) {
      road_t_s_ = t_s;
      road_m_ = road_.height_m(t_s);
    }
    return road_m_;
  }

 private:
  const Plant& plant_;
  const Road& road_;
  const PlantInput& held_;
  mutable double road_t_s_ = std::numeric_limits<double>::quiet_NaN();
  mutable Vector4 road_m_ = Vector4::Zero();
};

namespace {
const Scenario& validated(const Scenario& s) {
  validate(s);
  return s;
}

// The controller's input with each substituted sensor's states replaced by their rebuild:
// heave by the sliding-mode observer, pitch and roll by the detector's body model, an LVDT by
// the spool model (estimation/ftc_supervisor.hpp says when each stands).
void substitute(std::uint16_t sensors, const HeaveEstimate& heave, const FdiEstimates& e,
                State& y) {
  auto has = [&](SensorId s) { return (sensors & (1u << static_cast<int>(s))) != 0; };
  if (has(SensorId::kHeave)) {
    y[idx::kHeave] = heave.z_m;
    y[idx::kHeaveVelocity] = heave.zd_m_s;
  }
  if (has(SensorId::kPitch)) {
    y[idx::kPitch] = e.theta_rad;
    y[idx::kPitchRate] = e.dtheta_rad_s;
  }
  if (has(SensorId::kRoll)) {
    y[idx::kRoll] = e.phi_rad;
    y[idx::kRollRate] = e.dphi_rad_s;
  }
  for (int i = 0; i < kNumCorners; ++i) {
    if (has(static_cast<SensorId>(static_cast<int>(SensorId::kSpoolFr) + i)))
      y[idx::spool_position(i)] = e.spool_m[i];
  }
}
}  // namespace

Simulation::Simulation(const Scenario& scenario)
    : scenario_(validated(scenario)),
      plant_(scenario_.plant),
      model_(model_params(scenario_)),
      road_(scenario_.road, scenario_.plant.vehicle.wheelbase_m()),
      smc_(model_, scenario_.smc),
      external_(model_, scenario_.smc),
      faults_(scenario_.seed, plant_.params().hydraulic),
      observer_(model_, scenario_.observer),
      supervisor_(scenario_.ftc, scenario_.model_uncertainty),
      detector_(model_, scenario_.fdi, scenario_.model_uncertainty, scenario_.sensor_noise),
      clip_(scenario_.sensor_ranges),
      noise_(scenario_.sensor_noise, scenario_.seed),
      pending_mode_(scenario_.initial_mode),
      x_(scenario_.initial_state),
      stats_(plant_, scenario_.sample_period_s, scenario_.fdi.arm_after_s) {
  if (scenario_.wheels_on_road) {
    const Vector4 zr = road_.height_m(0.0);
    for (int i = 0; i < kNumCorners; ++i) x_[idx::unsprung_height(i)] = zr[i];
  }
  rhs_ = std::make_unique<Rhs>(plant_, road_, held_input_);
  integrator_ = make_integrator(*rhs_, scenario_.solver);
  active_ = &controller_for(scenario_.initial_mode);
  active_->activate(x_, /*actuators_engaged=*/true);
  observer_.reset(x_);
  integrator_->reset(0.0, x_);
  last_reading_ = x_;
  clip_to_ranges(scenario_.sensor_ranges, x_, last_reading_);
  detector_.set_sensor_ranges(scenario_.sensor_ranges);
  detector_.reset(last_reading_);
}

Simulation::~Simulation() = default;

Controller& Simulation::controller_for(ControllerMode mode) {
  if (mode == ControllerMode::kSmc) return smc_;
  if (mode == ControllerMode::kExternal) return external_;
  return passive_;
}

std::uint64_t Simulation::steps_for(double duration_s) const {
  if (!limits::sim_time_ok(duration_s)) {
    throw std::invalid_argument(
        fmt::format("t = {} s: expected a finite sim time in [0, {}] s (the horizon)", duration_s,
                    limits::kMaxSimTime_s));
  }
  return static_cast<std::uint64_t>(std::llround(duration_s / scenario_.sample_period_s));
}

void Simulation::set_mode(ControllerMode mode) {
  pending_mode_ = mode;
  mode_change_pending_ = true;
}

// The sample of instant t_k, its steps in the order they happen (the header's 1-3).
const Sample& Simulation::begin_step() {
  const double t = time_s();
  num_events_ = 0;
  apply_timeline(t);
  State y = x_;
  const SaturationMask saturated = measure(t, y);
  const FdiStatus& fdi = detect(t, y, saturated);
  // The actuators' condition over [t_k, t_k+1), part of the plant's held input (written there
  // by supervise, with the supervisor's bypasses).
  note(faults_.apply_actuators(step_, t, scenario_.sample_period_s, actuator_conditions_));
  const HeaveEstimate est = observer_.estimate();
  bool reengage = false;
  const FtcStatus ftc = supervise(t, fdi, saturated, reengage);
  // The controller sees the substituted input.
  State y_ctrl = y;
  if (ftc.substituted) substitute(ftc.substituted, est, detector_.estimates(), y_ctrl);
  // Out of the passive floor: the controller takes over as from passive (the cascade's
  // bump-free engagement).
  if (reengage) active_->activate(y_ctrl, held_input_.actuators_engaged);
  switch_mode(t, y_ctrl);
  const ControlOutput out = control(y_ctrl);
  // The observer advances over [t_k, t_k+1) with the force that will act there.
  observer_.step(y, held_input_.actuators_engaged, scenario_.sample_period_s);
  Sample& s = fill_sample(t, y, y_ctrl, est, ftc, fdi, saturated);
  const std::uint8_t off_road = plant_.off_road_mask(x_, s.road_height_m);
  s.airborne = plant_.unilateral_tyres() ? off_road : std::uint8_t{0};
  note_wheels(t, s.airborne);
  stats_.count(s, off_road, out);
  return s;
}

void Simulation::apply_timeline(double t) {
  // Timeline events due at this instant (quantised to the first sample at or after at_s).
  const auto& events = scenario_.events;
  const double ts = scenario_.sample_period_s;
  while (next_event_ < events.size() && events[next_event_].at_s <= t + 1e-9 * ts) {
    const TimelineEvent& e = events[next_event_];
    if (e.mode) set_mode(*e.mode);
    if (e.clear) faults_.clear(e.clear->sensor, e.clear->actuator, t);
    if (e.fault) {
      FaultSpec f = *e.fault;
      f.start_s = e.at_s;
      faults_.add(f);
    }
    if (e.actuator_fault) {
      ActuatorFaultSpec f = *e.actuator_fault;
      f.start_s = e.at_s;
      faults_.add(f);
    }
    if (e.ftc) supervisor_.set_enabled(*e.ftc);
    ++next_event_;
  }
}

SaturationMask Simulation::measure(double t, State& y) {
  // Sensors: y = C x with C = I, plus their nominal noise, then the faults (a stuck sensor
  // holds a noisy reading; a broken one reads 0, noise and all), then what the sensors can
  // report: a corrupt reading, however large, reads at most the limit of its sensor's range.
  if (noise_.any()) noise_.apply(y);
  note(faults_.apply_sensors(step_, t, scenario_.sample_period_s, y));
  const SaturationMask saturated = clip_(last_reading_, y);
  last_reading_ = y;
  return saturated;
}

const FdiStatus& Simulation::detect(double t, const State& y, SaturationMask saturated) {
  // The detector reads what the controller reads, and the input that acted over
  // [t_k-1, t_k): before the actuators' condition for the next sample is written into it.
  const FdiStatus& fdi = detector_.update(t, y, held_input_, scenario_.sample_period_s, saturated);
  if (fdi.alarms != last_fdi_.alarms || !same_masks(fdi.isolated, last_fdi_.isolated)) {
    note({SimEvent::Type::kFdiChanged, step_, t, {}, {}, 0, {}, fdi.alarms, {}, fdi.isolated});
    last_fdi_ = fdi;
  }
  return fdi;
}

FtcStatus Simulation::supervise(double t, const FdiStatus& fdi, SaturationMask saturated,
                                bool& reengage) {
  // Fault tolerance: the supervisor decides on the faults it is told of.
  const bool from_detector = supervisor_.source() == FtcSource::kDetector;
  const FtcStatus ftc =
      supervisor_.update(t, from_detector ? fdi.isolated : faults_.sensors_active(),
                         faults_.actuators_active(), saturated, from_detector && fdi.ambiguous);
  if (!(ftc == last_ftc_)) note({SimEvent::Type::kFtcChanged, step_, t, {}, {}, 0, ftc});
  // The supervisor's degraded law (ftc.critical: safe). A passive corner's actuator is put in
  // bypass, part of the held input as a fault's condition is, so that the plant and the
  // detector's models both see it; the whole car passive is the passive controller's output
  // (commit), and the cascade engages again bump-free once it ends.
  ActuatorConditions conditions = actuator_conditions_;
  for (int c = 0; c < kNumActuators; ++c) {
    if (ftc.corners_passive & (1u << c)) conditions[c].bypassed = true;
  }
  if (held_input_.actuators != conditions) {
    held_input_.actuators = conditions;
    input_jumped_ = true;  // restarts the integrator as a jump of the controller's output does
  }
  reengage = last_ftc_.car_passive && !ftc.car_passive;
  car_passive_ = ftc.car_passive;
  last_ftc_ = ftc;
  smc_.set_layer1_degradation(ftc.axes_dropped, ftc.corners_passive != 0);
  plan_actuators(ftc, conditions);
  return ftc;
}

void Simulation::plan_actuators(const FtcStatus& ftc, const ActuatorConditions& conditions) {
  // What the supervisor knows of the actuators, for the cascade's allocation and layer 2: the
  // faulty ones, and the corners it put in bypass (lost, their share reallocated). (An
  // inactive plan is the default one: it is set once, when the last handled fault ends.)
  const std::uint8_t handled =
      ftc.actuators_reallocated | ftc.actuators_derated | ftc.corners_passive;
  if (!handled && !smc_.actuator_plan().active) return;
  ActuatorPlan plan;
  if (handled) {
    plan.active = true;
    for (int c = 0; c < kNumActuators; ++c) {
      if (!(handled & (1u << c))) continue;
      plan.known[c] = conditions[c];
      plan.lost[c] = ((ftc.actuators_reallocated | ftc.corners_passive) & (1u << c)) != 0;
    }
  }
  smc_.set_actuator_plan(plan);
}

void Simulation::switch_mode(double t, const State& y_ctrl) {
  if (!mode_change_pending_) return;
  mode_change_pending_ = false;
  if (pending_mode_ == active_->mode()) return;
  active_ = &controller_for(pending_mode_);
  external_clip_noted_ = false;
  active_->activate(y_ctrl, held_input_.actuators_engaged);
  note({SimEvent::Type::kModeChanged, step_, t, pending_mode_, {}, 0, {}});
}

ControlOutput Simulation::control(const State& y_ctrl) {
  // An external controller answers this sample later (apply_external, or a fallback); until
  // then the previous input stays held.
  y_ctrl_ = y_ctrl;
  external_pending_ = active_->mode() == ControllerMode::kExternal;
  ControlOutput out;
  if (!external_pending_) {
    // While the car is passive the controller rests (activated again when it ends).
    const double ts = scenario_.sample_period_s;
    out = car_passive_ ? passive_.step(y_ctrl, ts) : active_->step(y_ctrl, ts);
    if (commit(out)) input_held_ = false;
  }
  return out;
}

Sample& Simulation::fill_sample(double t, const State& y, const State& y_ctrl,
                                const HeaveEstimate& est, const FtcStatus& ftc,
                                const FdiStatus& fdi, SaturationMask saturated) {
  Sample& s = sample_;
  s.step = step_;
  s.t_s = t;
  s.x = x_;
  s.y = y;
  s.y_ctrl = y_ctrl;
  // The body's accelerations at (t, x): the rows of f that the integrator kept, when it kept
  // them and the actuators' part of the input has not changed since (the servo command does
  // not enter these rows, and f computes them as body_acceleration does, to the bit).
  if (const State* f = input_jumped_ ? nullptr : integrator_->derivative_at(t, x_)) {
    s.accel = {(*f)[idx::kHeaveVelocity], (*f)[idx::kPitchRate], (*f)[idx::kRollRate]};
  } else {
    s.accel = plant_.body_acceleration(x_, held_input_);
  }
  s.actuator_force_n = plant_.actuator_forces_n(x_, held_input_);
  // The controller's demand, as it states it: its pressures on its model's piston.
  s.desired_force_n = model_.params().hydraulic.piston_area_m2 * desired_pressure_pa_;
  s.servo_input_m = held_input_.servo_input_m;
  s.road_height_m = rhs_->road_m(t);
  s.mode = active_->mode();
  s.estimate = est;
  s.faults = faults_.sensors_active();
  s.actuator_faults = faults_.actuators_active();
  s.ftc = ftc;
  s.fdi = fdi;
  s.saturated_sensors = saturated;
  s.tyre_load_n = plant_.tyre_load_n(x_, s.road_height_m);
  return s;
}

void Simulation::note_wheels(double t, std::uint8_t airborne) {
  for (int c = 0; airborne != last_airborne_ && c < kNumCorners; ++c) {
    const unsigned bit = 1u << c;
    if ((airborne & bit) == (last_airborne_ & bit)) continue;
    SimEvent e{(airborne & bit) ? SimEvent::Type::kWheelLeftRoad : SimEvent::Type::kWheelLanded,
               step_,
               t,
               {},
               {},
               0,
               {}};
    e.wheel = static_cast<std::uint8_t>(c);
    note(e);
  }
  last_airborne_ = airborne;
}

bool Simulation::commit(const ControlOutput& asked) {
  // The supervisor's floor: the passive car, whatever the controller asked for.
  static const ControlOutput kPassive = PassiveController{}.step(State::Zero(), 0.0);
  const ControlOutput& out = car_passive_ ? kPassive : asked;
  // No controller output may stop the vehicle. A non-finite one (the internal controllers
  // cannot produce it; this is the last line of defence) is not applied: the last input
  // stays held, and the sample says so with an event.
  if (!out.input.servo_input_m.allFinite() || !out.desired_pressure_pa.allFinite()) {
    hold_input();
    return false;
  }
  // The controller's part of the input; held_input_.actuators stays the faults' part.
  Vector4 servo_m = out.input.servo_input_m;
  bool clipped = out.servo_input_clipped;
  const double limit = plant_.params().hydraulic.servo_input_limit_m;
  for (int i = 0; i < kNumCorners; ++i) servo_m[i] = clip_symmetric(servo_m[i], limit, clipped);
  stats_.count_servo_clip(clipped);
  if (out.external_command_clipped) {
    stats_.count_external_clip();
    if (!external_clip_noted_) {
      external_clip_noted_ = true;
      note({SimEvent::Type::kExternalClipped, step_, time_s(), active_->mode(), {}, 0, {}});
    }
  }
  input_jumped_ = input_jumped_ || out.input.actuators_engaged != held_input_.actuators_engaged;
  servo_jumped_ = servo_jumped_ || servo_m != held_input_.servo_input_m;
  held_input_.servo_input_m = servo_m;
  held_input_.actuators_engaged = out.input.actuators_engaged;
  desired_pressure_pa_ = out.desired_pressure_pa;
  return true;
}

void Simulation::commit_late(const ControlOutput& out) {
  // sample_ stays as begin_step made it: the published state and both recorders show it.
  commit(out);
  stats_.count_late(out, held_input_.servo_input_m);
  external_pending_ = false;
}

void Simulation::hold_input() {
  stats_.count_held_input();
  // One event when the holding starts, not one per sample while it lasts.
  if (!input_held_) note({SimEvent::Type::kInputHeld, step_, time_s(), active_->mode(), {}, 0, {}});
  input_held_ = true;
}

bool Simulation::apply_external(const ExternalCommand& command) {
  if (!external_pending_) return false;
  if (!command.value.allFinite()) {
    // Refused (the caller says so to the controller); the sample goes on with the last input.
    hold_input();
    return false;
  }
  input_held_ = false;
  external_.set_command(command);
  commit_late(external_.step(y_ctrl_, scenario_.sample_period_s));
  return true;
}

void Simulation::hold_external() {
  if (!external_pending_) return;
  if (external_.has_command()) {
    commit_late(external_.step(y_ctrl_, scenario_.sample_period_s));
  } else {
    external_pending_ = false;  // begin_step already holds the previous input
  }
}

void Simulation::fallback_to_internal() {
  if (active_->mode() != ControllerMode::kExternal) return;
  active_ = &smc_;
  external_clip_noted_ = false;
  smc_.activate(y_ctrl_, held_input_.actuators_engaged);
  note({SimEvent::Type::kFallback, step_, time_s(), ControllerMode::kSmc, {}, 0, {}});
  if (external_pending_) commit_late(smc_.step(y_ctrl_, scenario_.sample_period_s));
}

AdvanceResult Simulation::finish_step() {
  const double t0 = time_s();
  const double t1 = static_cast<double>(step_ + 1) * scenario_.sample_period_s;
  // When the held input jumped at t0, restart the multistep history there: a BDF history
  // that straddles the jump is wrong. A constant input (passive) needs no restart.
  // A jump of the servo command alone moves only the spool rows of f: an integrator that kept
  // f(t0, x0) refreshes those (the same restart, one right-hand side fewer).
  if (input_jumped_) {
    integrator_->reset(t0, x_);
  } else if (servo_jumped_) {
    integrator_->servo_jumped(t0, x_);
  }
  input_jumped_ = servo_jumped_ = false;
  State x_next;
  AdvanceResult r = integrator_->advance_to(t1, x_next);
  if (r.ok) {
    x_ = x_next;
    ++step_;
  }
  return r;
}

std::string describe(const SimEvent& e) {
  std::string kinds;
  for (int k = 0; k < kNumFaultKinds; ++k) {
    if (e.kinds & (1u << k)) {
      if (!kinds.empty()) kinds += '+';
      kinds += kFaultKindNames[k];
    }
  }
  switch (e.type) {
    case SimEvent::Type::kModeChanged:
      return fmt::format("mode -> {}", to_string(e.mode));
    case SimEvent::Type::kFaultStarted:
      return fmt::format("fault started: {} {}", to_string(e.sensor), kinds);
    case SimEvent::Type::kFallback:
      return "external controller silent: fell back to the internal smc";
    case SimEvent::Type::kFaultEnded:
      return fmt::format("fault ended: {} {}", to_string(e.sensor), kinds);
    case SimEvent::Type::kActuatorFaultStarted:
    case SimEvent::Type::kActuatorFaultEnded: {
      std::string akinds;
      for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
        if (e.kinds & (1u << k)) {
          if (!akinds.empty()) akinds += '+';
          akinds += kActuatorFaultKindNames[k];
        }
      }
      return fmt::format("fault {}: {} {}",
                         e.type == SimEvent::Type::kActuatorFaultStarted ? "started" : "ended",
                         to_string(e.actuator), akinds);
    }
    case SimEvent::Type::kFtcChanged:
      return fmt::format("ftc -> {}", describe(e.ftc));
    case SimEvent::Type::kFdiChanged:
      return fmt::format("fdi: residuals in alarm -> {}; isolated -> {}", describe_alarms(e.alarms),
                         describe_isolated(e.isolated));
    case SimEvent::Type::kInputHeld:
      return fmt::format("{} controller output not finite: refused, the last input is held",
                         to_string(e.mode));
    case SimEvent::Type::kWheelLeftRoad:
      return fmt::format("wheel {} left the road", kCornerNames[e.wheel & 3]);
    case SimEvent::Type::kWheelLanded:
      return fmt::format("wheel {} back on the road", kCornerNames[e.wheel & 3]);
    case SimEvent::Type::kExternalClipped:
      return "external command beyond the actuator's range: clipped (and counted from now on)";
  }
  return "unknown event";
}

}  // namespace suspftc
