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
      faults_(scenario_.seed),
      observer_(model_, scenario_.observer),
      supervisor_(scenario_.ftc, scenario_.model_uncertainty),
      detector_(model_, scenario_.fdi, scenario_.model_uncertainty, scenario_.sensor_noise),
      clip_(scenario_.sensor_ranges),
      noise_(scenario_.sensor_noise, scenario_.seed),
      pending_mode_(scenario_.initial_mode),
      x_(scenario_.initial_state) {
  if (scenario_.wheels_on_road) {
    const Vector4 zr = road_.height_m(0.0);
    for (int i = 0; i < kNumCorners; ++i) x_[idx::unsprung_height(i)] = zr[i];
  }
  rhs_ = std::make_unique<Rhs>(plant_, road_, held_input_);
  // Half of the hop's half period, pi / sqrt((k_s + k_u) / m_u) / 2 (HopDecay).
  const VehicleParams& v = plant_.params().vehicle;
  for (int c = 0; c < kNumCorners; ++c) {
    const double w_hop = std::sqrt((v.suspension_stiffness_n_m[c] + v.tyre_stiffness_n_m[c]) /
                                   v.unsprung_mass_kg[c]);
    hop_crossing_gap_s_[c] = 0.5 * M_PI / w_hop;
  }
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

const Sample& Simulation::begin_step() {
  const double t = time_s();
  const double ts = scenario_.sample_period_s;
  num_events_ = 0;

  // Timeline events due at this instant (quantised to the first sample at or after at_s).
  const auto& events = scenario_.events;
  while (next_event_ < events.size() && events[next_event_].at_s <= t + 1e-9 * ts) {
    const TimelineEvent& e = events[next_event_];
    if (e.mode) set_mode(*e.mode);
    if (e.clear) {
      if (e.clear->actuator) {
        actuator_faults_.clear(e.clear->actuator, t);
      } else {
        faults_.clear(e.clear->sensor, t);
        if (!e.clear->sensor) actuator_faults_.clear(std::nullopt, t);
      }
    }
    if (e.fault) {
      FaultSpec f = *e.fault;
      f.start_s = e.at_s;
      faults_.add(f);
    }
    if (e.actuator_fault) {
      ActuatorFaultSpec f = *e.actuator_fault;
      f.start_s = e.at_s;
      actuator_faults_.add(f, plant_.params().hydraulic);
    }
    if (e.ftc) supervisor_.set_enabled(*e.ftc);
    ++next_event_;
  }

  // Sensors: y = C x with C = I, plus their nominal noise, then the faults (a stuck sensor
  // holds a noisy reading; a broken one reads 0, noise and all), then what the sensors can
  // report: a corrupt reading, however large, reads at most the limit of its sensor's range.
  State y = x_;
  if (noise_.any()) noise_.apply(y);
  faults_.apply(t, ts, y);
  const SaturationMask saturated = clip_(last_reading_, y);
  last_reading_ = y;
  const FaultMask& active = faults_.active();
  const bool faults_changed = !same_masks(active, last_faults_);
  for (int i = 0; faults_changed && i < kNumSensors; ++i) {
    const auto started = static_cast<std::uint8_t>(active[i] & ~last_faults_[i]);
    const auto ended = static_cast<std::uint8_t>(last_faults_[i] & ~active[i]);
    if (started)
      note({SimEvent::Type::kFaultStarted, step_, t, {}, static_cast<SensorId>(i), started, {}});
    if (ended)
      note({SimEvent::Type::kFaultEnded, step_, t, {}, static_cast<SensorId>(i), ended, {}});
  }
  last_faults_ = active;

  // The detector reads what the controller reads, and the input that acted over
  // [t_k-1, t_k): before the actuators' condition for the next sample is written into it.
  const FdiStatus& fdi = detector_.update(t, y, held_input_, ts, saturated);
  if (fdi.alarms != last_fdi_.alarms || !same_masks(fdi.isolated, last_fdi_.isolated)) {
    note({SimEvent::Type::kFdiChanged, step_, t, {}, {}, 0, {}, fdi.alarms, {}, fdi.isolated});
    last_fdi_ = fdi;
  }

  // Actuators: their condition over [t_k, t_k+1), part of the plant's held input (written
  // there below, with the supervisor's bypasses).
  actuator_faults_.apply(t, ts, actuator_conditions_);
  const ActuatorFaultMask& actuator_active = actuator_faults_.active();
  const bool actuators_changed = !same_masks(actuator_active, last_actuator_faults_);
  for (int c = 0; actuators_changed && c < kNumActuators; ++c) {
    const auto started = static_cast<std::uint8_t>(actuator_active[c] & ~last_actuator_faults_[c]);
    const auto ended = static_cast<std::uint8_t>(last_actuator_faults_[c] & ~actuator_active[c]);
    const auto id = static_cast<ActuatorId>(c);
    if (started)
      note({SimEvent::Type::kActuatorFaultStarted, step_, t, {}, {}, started, {}, 0, id});
    if (ended) note({SimEvent::Type::kActuatorFaultEnded, step_, t, {}, {}, ended, {}, 0, id});
  }
  last_actuator_faults_ = actuator_active;

  // Fault tolerance: the supervisor decides, the controller sees the substituted input.
  const HeaveEstimate est = observer_.estimate();
  const bool from_detector = supervisor_.source() == FtcSource::kDetector;
  const FtcStatus ftc =
      supervisor_.update(t, from_detector ? fdi.isolated : active, actuator_active, saturated,
                         from_detector && fdi.ambiguous);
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
  const bool reengage = last_ftc_.car_passive && !ftc.car_passive;
  car_passive_ = ftc.car_passive;
  last_ftc_ = ftc;
  smc_.set_layer1_degradation(ftc.axes_dropped, ftc.corners_passive != 0);
  // What the supervisor knows of the actuators, for the cascade's allocation and layer 2: the
  // faulty ones, and the corners it put in bypass (lost, their share reallocated). (An
  // inactive plan is the default one: it is set once, when the last handled fault ends.)
  const std::uint8_t handled =
      ftc.actuators_reallocated | ftc.actuators_derated | ftc.corners_passive;
  if (handled || smc_.actuator_plan().active) {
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
  State y_ctrl = y;
  if (ftc.substituted) substitute(ftc.substituted, est, detector_.estimates(), y_ctrl);
  // Out of the passive floor: the controller takes over as from passive (the cascade's
  // bump-free engagement).
  if (reengage) active_->activate(y_ctrl, held_input_.actuators_engaged);

  if (mode_change_pending_) {
    mode_change_pending_ = false;
    if (pending_mode_ != active_->mode()) {
      active_ = &controller_for(pending_mode_);
      external_clip_noted_ = false;
      active_->activate(y_ctrl, held_input_.actuators_engaged);
      note({SimEvent::Type::kModeChanged, step_, t, pending_mode_, {}, 0, {}});
    }
  }

  // An external controller answers this sample later (apply_external, or a fallback); until
  // then the previous input stays held.
  y_ctrl_ = y_ctrl;
  external_pending_ = active_->mode() == ControllerMode::kExternal;
  ControlOutput out;
  if (!external_pending_) {
    // While the car is passive the controller rests (activated again when it ends).
    out = car_passive_ ? passive_.step(y_ctrl, ts) : active_->step(y_ctrl, ts);
    if (commit(out)) input_held_ = false;
  }
  // The observer advances over [t_k, t_k+1) with the force that will act there.
  observer_.step(y, held_input_.actuators_engaged, ts);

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
  s.faults = active;
  s.actuator_faults = actuator_active;
  s.ftc = ftc;
  s.fdi = fdi;
  s.saturated_sensors = saturated;
  s.tyre_load_n = plant_.tyre_load_n(x_, s.road_height_m);
  const std::uint8_t off_road = plant_.off_road_mask(x_, s.road_height_m);
  s.airborne = plant_.unilateral_tyres() ? off_road : std::uint8_t{0};
  for (int c = 0; s.airborne != last_airborne_ && c < kNumCorners; ++c) {
    const unsigned bit = 1u << c;
    if ((s.airborne & bit) == (last_airborne_ & bit)) continue;
    SimEvent e{(s.airborne & bit) ? SimEvent::Type::kWheelLeftRoad : SimEvent::Type::kWheelLanded,
               step_,
               t,
               {},
               {},
               0,
               {}};
    e.wheel = static_cast<std::uint8_t>(c);
    note(e);
  }
  last_airborne_ = s.airborne;
  const CornerKinematics kin = plant_.corner_kinematics(BodyPose::from_state(x_));
  for (int c = 0; c < kNumCorners; ++c) {
    auto& off_road_samples =
        plant_.unilateral_tyres() ? stats_.airborne_samples : stats_.tyre_pulling_samples;
    if (off_road & (1u << c)) ++off_road_samples[c];
    stats_.travel_peak_m[c] = std::max(
        stats_.travel_peak_m[c], std::abs(kin.body_height_m[c] - x_[idx::unsprung_height(c)]));
  }
  stats_.tyre_load_sum_sq += s.tyre_load_n.cwiseAbs2();
  for (int c = 0; c < kNumCorners; ++c) {
    stats_.hop[c].update(t, s.road_height_m[c], x_[idx::unsprung_velocity(c)], ts,
                         hop_crossing_gap_s_[c]);
  }

  const double ps = plant_.params().hydraulic.supply_pressure_pa;
  bool over_supply = false;
  for (int i = 0; i < kNumCorners; ++i) {
    const double p = std::abs(x_[idx::load_pressure(i)]);
    stats_.max_abs_pressure_pa = std::max(stats_.max_abs_pressure_pa, p);
    stats_.max_abs_spool_m = std::max(stats_.max_abs_spool_m, std::abs(x_[idx::spool_position(i)]));
    stats_.max_abs_servo_input_m =
        std::max(stats_.max_abs_servo_input_m, std::abs(held_input_.servo_input_m[i]));
    over_supply = over_supply || p > ps;
  }
  stats_.pressure_clip_samples += out.pressure_demand_clipped ? 1 : 0;
  stats_.spool_clip_samples += out.spool_demand_clipped ? 1 : 0;
  stats_.pressure_over_supply_samples += over_supply ? 1 : 0;
  stats_.saturated_reading_samples += saturated ? 1 : 0;
  if (t >= scenario_.fdi.arm_after_s - 1e-12) {
    for (int r = 0; r < kNumResiduals; ++r) {
      stats_.max_armed_residual[r] = std::max(stats_.max_armed_residual[r], fdi.residual[r]);
    }
  }
  stats_.fdi_alarm_samples += fdi.alarms ? 1 : 0;
  const Vector3 acc(s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2);
  ++stats_.samples;
  stats_.accel_sum_sq += acc.cwiseAbs2();
  stats_.accel_peak = stats_.accel_peak.cwiseMax(acc.cwiseAbs());
  return s;
}

void HopDecay::update(double t_s, double road_m, double velocity_m_s, double ts, double min_gap_s) {
  const bool flat = road_m == last_road_m;
  last_road_m = road_m;
  const double last_velocity = last_velocity_m_s;
  last_velocity_m_s = velocity_m_s;
  if (!flat) {
    half_cycles = -1;  // the road moves: no free decay (yet)
    return;
  }
  if (half_cycles > kHalfSwings) return;  // measured
  const double accel = (velocity_m_s - last_velocity) / ts;
  if (half_cycles < 0) {  // the road has just stood still: the partial half cycle starts
    half_cycles = 0;
    start_s = last_crossing_s = t_s;
    sign = accel >= 0.0 ? 1 : -1;
    peak_m_s2 = 0.0;
    return;
  }
  const int now = accel >= 0.0 ? 1 : -1;
  if (now != sign && t_s - last_crossing_s >= min_gap_s) {
    if (half_cycles > 0) amplitude[static_cast<std::size_t>(half_cycles - 1)] = peak_m_s2;
    ++half_cycles;
    sign = now;
    last_crossing_s = t_s;
    peak_m_s2 = 0.0;
    if (half_cycles == kHalfSwings + 1) {
      const double first = amplitude[0], last = amplitude[kHalfSwings - 1];
      if (first > 0.0 && last > 0.0) {
        const double delta = 2.0 * std::log(first / last) / (kHalfSwings - 1);
        damping_ratio = delta / std::sqrt(4.0 * M_PI * M_PI + delta * delta);
        flat_since_s = start_s;
      }
      return;
    }
  }
  peak_m_s2 = std::max(peak_m_s2, std::abs(accel));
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
  stats_.servo_input_clip_samples += clipped ? 1 : 0;
  if (out.external_command_clipped) {
    ++stats_.external_clip_samples;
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
  stats_.pressure_clip_samples += out.pressure_demand_clipped ? 1 : 0;
  stats_.spool_clip_samples += out.spool_demand_clipped ? 1 : 0;
  stats_.max_abs_servo_input_m =
      std::max(stats_.max_abs_servo_input_m, held_input_.servo_input_m.cwiseAbs().maxCoeff());
  external_pending_ = false;
}

void Simulation::hold_input() {
  ++stats_.held_input_samples;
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
