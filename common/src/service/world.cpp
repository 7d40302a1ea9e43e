#include "suspftc/service/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "suspftc/util/limits.hpp"
#include "suspftc/util/names.hpp"
#include "suspftc/util/overloaded.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {
namespace {

Scenario with_seed(Scenario s, std::optional<std::uint64_t> seed) {
  if (seed) s.seed = *seed;
  return s;
}

// An answer that takes effect at the current sample.
CommandResult answer_now(bool accepted, std::string reason, const Simulation& sim) {
  CommandResult r;
  r.accepted = accepted;
  r.reason = std::move(reason);
  r.effect_step = sim.step_index();
  r.effect_time_s = sim.time_s();
  return r;
}

}  // namespace

std::string_view to_string(Pace pace) {
  return name_of(pace, kPaceNames);
}

std::optional<Pace> pace_from_string(std::string_view name) {
  return from_name<Pace>(name, kPaceNames);
}

std::string not_a_pace(std::string_view name) {
  return not_one_of(name, "a pace", kPaceNames);
}

std::optional<ControllerMode> mode_from_string(std::string_view name) {
  return from_name<ControllerMode>(name, kModeNames);
}

std::string not_a_mode(std::string_view name) {
  return not_one_of(name, "a controller mode", kModeNames);
}

std::optional<std::string> refusal(const Sender& sender, CommandChannel channel,
                                   std::string_view vehicle) {
  if (!sender.authenticated) return std::nullopt;
  const char* needed = channel == CommandChannel::kActuator ? "controller" : "operator";
  const char* what = channel == CommandChannel::kFault     ? "fault"
                     : channel == CommandChannel::kControl ? "control"
                                                           : "actuator";
  if (sender.identity.empty()) {
    return fmt::format(
        "{} command from an authenticated participant whose certificate is not one of this "
        "server's identities: refused; expected an identity of the server's --security folder "
        "with role {}",
        what, needed);
  }
  if (sender.role != needed) {
    return fmt::format("identity '{}' (role {}) may not send {} commands; expected role {}",
                       sender.identity, sender.role.empty() ? "none" : sender.role, what, needed);
  }
  // The partitions already keep a DDS writer to its vehicles; this catches a writer in a
  // granted vehicle's partition whose message names another vehicle.
  if (sender.vehicles && std::find(sender.vehicles->begin(), sender.vehicles->end(), vehicle) ==
                             sender.vehicles->end()) {
    return fmt::format(
        "identity '{}' may not command vehicle '{}'; its certificate grants vehicles {}",
        sender.identity, vehicle, fmt::join(*sender.vehicles, ", "));
  }
  return std::nullopt;
}

std::string by_sender(const Sender& sender) {
  return sender.authenticated && !sender.identity.empty() ? fmt::format(" (by {})", sender.identity)
                                                          : std::string();
}

World::World(const Scenario& scenario, Pace pace, double rtf)
    : scenario_(scenario), sim_(std::make_unique<Simulation>(scenario_)), pace_(pace), rtf_(rtf) {}

CommandResult World::reject(std::string reason) {
  ++counters_.commands_rejected;
  return answer_now(false, std::move(reason), *sim_);
}

CommandResult World::accept(std::string what) {
  ++counters_.commands_accepted;
  return answer_now(true, std::move(what), *sim_);
}

CommandResult World::apply(const Command& command) {
  const bool advancing = std::holds_alternative<Resume>(command) ||
                         std::holds_alternative<StepN>(command) ||
                         std::holds_alternative<RunUntil>(command);
  if (halted() && advancing) {
    return reject(fmt::format("vehicle halted: {}; expected a reset first", halt_reason_));
  }
  return std::visit([this](const auto& c) { return apply_one(c); }, command);
}

std::optional<CommandResult> World::refuse_start(double& start_s, bool start_now) {
  // A fault's start: now, or a time not in the past (a refusal says why).
  const double now = sim_->time_s();
  const double ts = scenario_.sample_period_s;
  if (start_now) {
    start_s = now;
  } else if (std::isfinite(start_s) && start_s > limits::kMaxSimTime_s) {
    // Beyond the horizon a start has no sample to take effect in (1e300 s had wrapped the
    // acknowledged step number).
    return reject(fmt::format(
        "fault.start_s = {}: expected a finite sim time in [0, {}] s (the horizon) or 'now'",
        start_s, limits::kMaxSimTime_s));
  } else if (start_s < now - 1e-9 * ts) {
    const std::string t = sample_instant(sim_->step_index(), ts);
    return reject(fmt::format(
        "fault.start_s = {}: in the past (sim time is {} s); expected a time >= {} s or 'now'",
        start_s, t, t));
  }
  return std::nullopt;
}

CommandResult World::taking_effect_at(double start_s, CommandResult r) const {
  // The sample a fault starting at start_s first acts in.
  const double ts = scenario_.sample_period_s;
  r.effect_step = sim_->steps_for(start_s);
  if (static_cast<double>(r.effect_step) * ts < start_s - 1e-9 * ts) ++r.effect_step;
  r.effect_time_s = static_cast<double>(r.effect_step) * ts;
  return r;
}

CommandResult World::apply_one(const InjectFault& c) {
  const double ts = scenario_.sample_period_s;
  FaultSpec spec = c.spec;
  if (auto refused = refuse_start(spec.start_s, c.start_now)) return *refused;
  // The one check of the fault's values (the DDS conversion only reads names).
  try {
    sim_->add_fault(spec);
  } catch (const std::exception& e) {
    return reject(e.what());
  }
  CommandResult r = accept(fmt::format("fault {} {} from t = {} s", to_string(spec.sensor),
                                       to_string(spec.kind), sim_time_text(spec.start_s, ts)));
  return taking_effect_at(spec.start_s, std::move(r));
}

CommandResult World::apply_one(const InjectActuatorFault& c) {
  const double ts = scenario_.sample_period_s;
  ActuatorFaultSpec spec = c.spec;
  if (auto refused = refuse_start(spec.start_s, c.start_now)) return *refused;
  // The one check of the fault's values, against the plant's hydraulics.
  try {
    sim_->add_actuator_fault(spec);
  } catch (const std::exception& e) {
    return reject(e.what());
  }
  CommandResult r = accept(fmt::format("fault {} {}{} from t = {} s", to_string(spec.actuator),
                                       to_string(spec.kind),
                                       spec.value ? fmt::format(" {}", *spec.value) : std::string(),
                                       sim_time_text(spec.start_s, ts)));
  return taking_effect_at(spec.start_s, std::move(r));
}

CommandResult World::apply_one(const ClearFault& c) {
  // FaultBank::clear's rule: neither given, every fault, the actuators' too.
  sim_->clear_faults(c.sensor, c.actuator);
  if (c.actuator) return accept(fmt::format("cleared faults on {}", to_string(*c.actuator)));
  return accept(c.sensor ? fmt::format("cleared faults on {}", to_string(*c.sensor))
                         : "cleared all faults");
}

CommandResult World::apply_one(const Pause&) {
  paused_ = true;
  step_budget_.reset();
  run_until_step_.reset();
  return accept("paused");
}

CommandResult World::apply_one(const Resume&) {
  paused_ = false;
  step_budget_.reset();
  run_until_step_.reset();
  return accept("resumed");
}

CommandResult World::apply_one(const StepN& c) {
  if (c.steps < 1 || c.steps > 1'000'000'000ull) {
    return reject(fmt::format("step {}: expected a number of steps in [1, 1e9]", c.steps));
  }
  step_budget_ = c.steps;
  run_until_step_.reset();
  paused_ = true;  // paused again once the budget is spent
  return accept(fmt::format("stepping {} samples", c.steps));
}

CommandResult World::apply_one(const RunUntil& c) {
  const double now = sim_->time_s();
  const double ts = scenario_.sample_period_s;
  if (!std::isfinite(c.t_s) || c.t_s <= now) {
    return reject(fmt::format("run_until {}: expected a finite sim time after the current {} s",
                              c.t_s, sample_instant(sim_->step_index(), ts)));
  }
  if (!limits::sim_time_ok(c.t_s)) {
    return reject(
        fmt::format("run_until {}: expected a sim time of at most {} s (the "
                    "horizon)",
                    c.t_s, limits::kMaxSimTime_s));
  }
  run_until_step_ = sim_->steps_for(c.t_s);
  step_budget_.reset();
  paused_ = true;
  return accept(fmt::format("running until t = {} s", sim_time_text(c.t_s, ts)));
}

CommandResult World::apply_one(const Reset& c) {
  // Live settings of the supervisor outlive the reset, as the pace does.
  const bool ftc = sim_->ftc_enabled();
  const double delay = sim_->detection_delay_s();
  const FtcSource source = sim_->ftc_source();
  try {
    sim_ = std::make_unique<Simulation>(with_seed(scenario_, c.seed));
  } catch (const std::exception& e) {
    return reject(e.what());
  }
  sim_->set_ftc(ftc);
  sim_->set_ftc_source(source);
  sim_->set_detection_delay(delay);
  halt_reason_.clear();
  step_budget_.reset();
  run_until_step_.reset();
  ++resets_;
  return accept(c.seed ? fmt::format("reset to the initial state, seed {}", *c.seed)
                       : "reset to the initial state");
}

CommandResult World::apply_one(const SetMode& c) {
  sim_->set_mode(c.mode);
  return accept(fmt::format("mode {}", to_string(c.mode)));
}

CommandResult World::apply_one(const SetFtc& c) {
  if (c.detection_delay_s && (!std::isfinite(*c.detection_delay_s) || *c.detection_delay_s < 0.0)) {
    return reject(
        fmt::format("ftc delay = {}: expected a finite delay >= 0 s", *c.detection_delay_s));
  }
  sim_->set_ftc(c.enabled);
  if (c.detection_delay_s) sim_->set_detection_delay(*c.detection_delay_s);
  if (c.source) sim_->set_ftc_source(*c.source);
  return accept(fmt::format("ftc {} (source {}, detection delay {} s)", c.enabled ? "on" : "off",
                            to_string(sim_->ftc_source()), sim_->detection_delay_s()));
}

CommandResult World::apply_one(const SetPace& c) {
  // A floor, not only > 0: at 1e-12 a sample's deadline lay ~3 years away, and at
  // ~1e-14 its nanoseconds overflowed (limits.hpp).
  if (c.rtf && !limits::rtf_ok(*c.rtf)) {
    return reject(fmt::format("rtf = {}: expected a real-time factor in [{}, {}]", *c.rtf,
                              limits::kMinRtf, limits::kMaxRtf));
  }
  pace_ = c.pace;
  if (c.rtf) rtf_ = *c.rtf;
  return accept(fmt::format("pace {} (rtf {})", to_string(pace_), rtf_));
}

bool World::may_advance() const {
  if (halted()) return false;
  if (step_budget_) return *step_budget_ > 0;
  if (run_until_step_) return sim_->step_index() < *run_until_step_;
  return !paused_;
}

void World::halt(std::string reason) {
  halt_reason_ = std::move(reason);
  paused_ = true;
  step_budget_.reset();
  run_until_step_.reset();
}

ServerStatus World::status() const {
  ServerStatus st;
  st.pace = pace_;
  st.rtf_target = pace_ == Pace::kRealtime ? rtf_ : 0.0;
  st.paused = !may_advance();
  st.halted = halted();
  st.step = sim_->step_index();
  st.sim_time_s = sim_->time_s();
  st.sample_period_s = scenario_.sample_period_s;
  st.mode = sim_->mode();
  st.ftc_enabled = ftc_enabled();
  st.detection_delay_s = detection_delay_s();
  // The faults in force at st.step, the next sample: an inject or clear just accepted shows
  // in the status that follows it (the sample itself shows it once it is taken).
  st.faults = sim_->faults_in_force();
  st.actuator_faults = sim_->actuator_faults_in_force();
  st.pending_faults = sim_->pending_faults();
  st.pending_actuator_faults = sim_->pending_actuator_faults();
  st.ftc_action = sim_->last_sample().ftc.action;
  st.ftc_source = sim_->ftc_source();
  st.fdi = sim_->last_sample().fdi;
  st.tyre_contact = sim_->plant().params().vehicle.tyre_contact;
  const RunStats& run = sim_->run_stats();
  const double stroke_m = sim_->plant().params().vehicle.suspension_stroke_m;
  for (int c = 0; c < kNumCorners; ++c) {
    st.airborne_fraction[c] = run.airborne_fraction(c);
    st.tyre_load_rms_over_static[c] =
        run.tyre_load_rms_n(c) / sim_->plant().static_wheel_load_n()[c];
    st.travel_peak_over_stroke[c] = run.travel_peak_m[c] / stroke_m;
  }
  st.solver_steps = static_cast<std::uint64_t>(sim_->integrator_stats().steps);
  st.solver_failures = counters_.solver_failures;
  st.commands_accepted = counters_.commands_accepted;
  st.commands_rejected = counters_.commands_rejected;
  return st;
}

const Sample& World::begin_step() {
  return sim_->begin_step();
}

AdvanceResult World::finish_step() {
  AdvanceResult r = sim_->finish_step();
  if (!r.ok) {
    ++counters_.solver_failures;
    halt(fmt::format("solver failure at t = {} s (step {}): {}",
                     sample_instant(sim_->step_index(), scenario_.sample_period_s),
                     sim_->step_index(), r.message.data()));
    return r;
  }
  if (step_budget_ && *step_budget_ > 0) --*step_budget_;
  if (step_budget_ && *step_budget_ == 0) step_budget_.reset();  // paused_ is already true
  if (run_until_step_ && sim_->step_index() >= *run_until_step_) run_until_step_.reset();
  return r;
}

}  // namespace suspftc
