#include "vehicle_node.hpp"

#include <pthread.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "realtime_priority.hpp"

namespace suspftc {
namespace {

using Clock = std::chrono::steady_clock;

// The state writer's keep-last depth: 0.5 s at 10 kHz, 5 s at 1 kHz. Cyclone keeps that many
// samples per writer (~1.7 KB each, so ~8.5 MB at most); a reader further behind loses the
// oldest, which susp record marks. Keep-all would instead let a reader that died unseen
// stall every write until its lease expired.
constexpr int kStateWriterDepth = 5000;
// The hand-off ring between the paced loop and the state writer's thread (~0.6 KB a sample):
// 0.4 s at 10 kHz, 4 s at 1 kHz before the loop has to wait for the writes.
constexpr std::size_t kStateQueueDepth = 4096;

std::uint64_t publish_every(const NodeOptions& o, double ts) {
  if (!o.publish_rate_hz) return 1;
  const double r = *o.publish_rate_hz;
  const double ratio = 1.0 / (ts * r);
  const double n = std::round(ratio);
  if (!std::isfinite(r) || r <= 0.0 || n < 1.0 || std::abs(ratio - n) > 1e-6 * n) {
    throw std::invalid_argument(fmt::format(
        "--publish-rate {} Hz: expected the sample rate {} Hz divided by a whole number", r,
        1.0 / ts));
  }
  return static_cast<std::uint64_t>(n);
}

}  // namespace

VehicleNode::VehicleNode(const Scenario& scenario, const NodeOptions& options)
    : options_(options),
      world_(scenario, options.pace, options.rtf),
      publish_every_(publish_every(options, scenario.sample_period_s)),
      participant_(options.domain),
      state_topic_(participant_, &suspftc_msg_VehicleState_desc, "suspftc/state",
                   dds::TopicKind::kState),
      fault_topic_(participant_, &suspftc_msg_FaultCommand_desc, "suspftc/fault_command",
                   dds::TopicKind::kCommand),
      control_topic_(participant_, &suspftc_msg_ControlCommand_desc, "suspftc/control_command",
                     dds::TopicKind::kCommand),
      ack_topic_(participant_, &suspftc_msg_CommandAck_desc, "suspftc/ack", dds::TopicKind::kAck),
      event_topic_(participant_, &suspftc_msg_SimEventMsg_desc, "suspftc/event",
                   dds::TopicKind::kEvent),
      status_topic_(participant_, &suspftc_msg_ServerStatus_desc, "suspftc/status",
                    dds::TopicKind::kStatus),
      state_writer_(participant_, state_topic_, dds::TopicKind::kState, kStateWriterDepth),
      ack_writer_(participant_, ack_topic_, dds::TopicKind::kAck),
      event_writer_(participant_, event_topic_, dds::TopicKind::kEvent),
      status_writer_(participant_, status_topic_, dds::TopicKind::kStatus),
      fault_reader_(participant_, fault_topic_, dds::TopicKind::kCommand),
      control_reader_(participant_, control_topic_, dds::TopicKind::kCommand),
      actuator_topic_(participant_, &suspftc_msg_ActuatorCommand_desc, "suspftc/actuator_command",
                      dds::TopicKind::kActuator),
      actuator_reader_(participant_, actuator_topic_, dds::TopicKind::kActuator, 16),
      waitset_(participant_),
      actuator_waitset_(participant_),
      clock_pace_(options.pace),
      clock_rtf_(options.rtf) {
  state_publisher_.emplace(state_writer_, kStateQueueDepth);
  fault_reader_.watch_arrivals();
  control_reader_.watch_arrivals();
  waitset_.attach_reader(fault_reader_.get());
  waitset_.attach_reader(control_reader_.get());
  actuator_waitset_.attach_reader(actuator_reader_.get());
  if (!options_.record_path.empty()) recorder_.emplace(options_.record_path);
  if (options_.start_paused) world_.start_paused();
}

VehicleNode::~VehicleNode() {
  // Clean shutdown: every queued state goes out, then readers see the vehicle's instances
  // disposed, not just gone.
  state_publisher_.reset();
  dds::put_string(state_msg_.vehicle_id, options_.vehicle_id);
  state_writer_.dispose(state_msg_);
  suspftc_msg_ServerStatus st{};
  dds::put_string(st.vehicle_id, options_.vehicle_id);
  status_writer_.dispose(st);
}

void VehicleNode::rebase_clock() {
  update_scheduling();  // every change of pace comes through here
  base_time_ = Clock::now();
  base_step_ = world_.sim().step_index();
  clock_pace_ = world_.pace();
  clock_rtf_ = world_.rtf();
}

Clock::time_point VehicleNode::deadline(std::uint64_t step) const {
  const double period_s = world_.scenario().sample_period_s / clock_rtf_;
  return base_time_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                          period_s * static_cast<double>(step - base_step_)));
}

Clock::duration VehicleNode::publish_period() const {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
      world_.scenario().sample_period_s * static_cast<double>(publish_every_) / clock_rtf_));
}

Clock::duration VehicleNode::answer_budget() const {
  // Half a publish period from the moment the state went out: the other half is for the
  // samples up to the next exchange point, so that a late answer does not make it late too.
  return publish_period() / 2;
}

void VehicleNode::pace_to(std::uint64_t step, bool exchange) {
  // Every sample waits for its deadline, not only the published ones: sleeping in bursts
  // (the samples between two exchange points back to back, then one long sleep) measured a
  // worse period at the subscriber, p99 2.4 ms against 1.5 ms (bench_service, realtime).
  const auto due = deadline(step);
  const auto now = Clock::now();
  if (now <= due) {
    std::this_thread::sleep_until(due);
    return;
  }
  // Lateness is counted at the exchange points, the only samples seen from outside: late at
  // all, and an overrun when a whole publish period late (absolute deadlines absorb smaller
  // lateness: the samples up to the next exchange point run without sleeping).
  if (exchange) {
    ++late_samples_;
    if (now - due > publish_period()) ++overruns_;
  }
  // Far behind (a debugger, a stalled machine): re-base instead of racing to catch up.
  if (now - due > std::chrono::milliseconds(100)) rebase_clock();
}

void VehicleNode::process_commands() {
  suspftc_msg_FaultCommand fc;
  // Each reader is taken only after an arrival (see Reader::watch_arrivals), until empty.
  const bool faults_waiting = fault_reader_.may_have_data();
  while (faults_waiting && fault_reader_.take(fc)) {
    const std::string_view vid = dds::get_string(fc.vehicle_id);
    if (vid != options_.vehicle_id) continue;  // another vehicle's server answers that
    const dds::Parsed parsed = dds::from_msg(fc);
    const auto* why = std::get_if<std::string>(&parsed);
    const CommandResult r = why ? world_.refuse(*why) : world_.apply(std::get<Command>(parsed));
    if (!r.accepted) log_rejection("fault", fc.command_id, dds::get_string(fc.client_id), r.reason);
    suspftc_msg_CommandAck ack{};
    dds::to_msg(r, options_.vehicle_id, fc.command_id, dds::get_string(fc.client_id), ack);
    ack_writer_.write(ack);
  }
  suspftc_msg_ControlCommand cc;
  const bool controls_waiting = control_reader_.may_have_data();
  while (controls_waiting && control_reader_.take(cc)) {
    if (dds::get_string(cc.vehicle_id) != options_.vehicle_id) continue;
    const dds::Parsed parsed = dds::from_msg(cc);
    const bool was_paused = world_.paused();
    const Pace was_pace = world_.pace();
    const double was_rtf = world_.rtf();
    const auto* why = std::get_if<std::string>(&parsed);
    const CommandResult r = why ? world_.refuse(*why) : world_.apply(std::get<Command>(parsed));
    if (r.accepted) {
      spdlog::info("t = {:.4f} s: {} ({})", r.effect_time_s, r.reason,
                   dds::get_string(cc.client_id));
    } else {
      log_rejection("control", cc.command_id, dds::get_string(cc.client_id), r.reason);
    }
    if (world_.paused() != was_paused || world_.pace() != was_pace || world_.rtf() != was_rtf)
      rebase_clock();
    suspftc_msg_CommandAck ack{};
    dds::to_msg(r, options_.vehicle_id, cc.command_id, dds::get_string(cc.client_id), ack);
    ack_writer_.write(ack);
    publish_status(true);
  }
}

void VehicleNode::log_rejection(const char* what, std::uint64_t id, std::string_view client,
                                const std::string& reason) {
  // Each distinct reason is logged once (then only counted, in the status), so a flood of
  // bad commands cannot flood the log. The set is bounded.
  if (logged_reasons_.size() < 1000 && logged_reasons_.insert(reason).second) {
    spdlog::warn(
        "{} command {} from '{}' rejected: {} (further rejections for this reason are only "
        "counted)",
        what, id, client, reason);
  }
}

void VehicleNode::refuse_controller(const suspftc_msg_ActuatorCommand& c,
                                    const std::string& reason) {
  CommandResult r = world_.refuse(reason);
  log_rejection("actuator", c.step, dds::get_string(c.controller_id), reason);
  suspftc_msg_CommandAck ack{};
  dds::to_msg(r, options_.vehicle_id, c.step, dds::get_string(c.controller_id), ack);
  ack_writer_.write(ack);
}

void VehicleNode::await_external(Clock::time_point answer_by) {
  Simulation& sim = world_.sim();
  const std::uint64_t k = sim.step_index();
  const auto timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.controller_timeout_s));
  if (owner_.empty() && last_command_wall_ == Clock::time_point{})
    last_command_wall_ = Clock::now();
  const auto give_up = std::min(last_command_wall_ + timeout, answer_by);
  suspftc_msg_ActuatorCommand c;
  for (;;) {
    while (actuator_reader_.take(c)) {
      if (dds::get_string(c.vehicle_id) != options_.vehicle_id) continue;
      const std::string id(dds::get_string(c.controller_id));
      if (owner_.empty()) {
        owner_ = id;
        spdlog::info("t = {:.4f} s: external controller '{}' drives vehicle '{}'", sim.time_s(), id,
                     options_.vehicle_id);
      }
      if (id != owner_) {
        refuse_controller(
            c, fmt::format(
                   "vehicle '{}' is driven by controller '{}'; one external controller at a time",
                   options_.vehicle_id, owner_));
        continue;
      }
      if (c.step < k) {
        ++stale_commands_;  // an answer to a sample already past: dropped, counted
        continue;
      }
      if (c.step > k || c.level > 1) {
        refuse_controller(c, c.level > 1
                                 ? fmt::format("level {}: expected 0 (valve) or 1 (force)", c.level)
                                 : fmt::format("step {}: the current sample is {}", c.step, k));
        continue;
      }
      ExternalCommand cmd;
      cmd.level = c.level == 0 ? CommandLevel::kValve : CommandLevel::kForce;
      for (int i = 0; i < kNumCorners; ++i) cmd.value[i] = c.value[i];
      if (!sim.apply_external(cmd)) {
        refuse_controller(c, "values: expected four finite numbers");
        continue;
      }
      last_command_wall_ = Clock::now();
      return;
    }
    const auto now = Clock::now();
    if (now >= give_up) break;
    actuator_waitset_.wait(
        std::min<Clock::duration>(give_up - now, std::chrono::milliseconds(100)));
  }
  if (Clock::now() - last_command_wall_ >= timeout) {
    ++controller_fallbacks_;
    spdlog::warn(
        "t = {:.4f} s: no command from external controller '{}' for {} s: falling back to the "
        "internal smc",
        sim.time_s(), owner_.empty() ? std::string("(none)") : owner_,
        options_.controller_timeout_s);
    sim.fallback_to_internal();
    owner_.clear();
    last_command_wall_ = {};
    publish_status(true);
  }
  // Otherwise (realtime, no answer within the budget): the caller holds the last command.
}

void VehicleNode::publish_events() {
  // The sample's events so far; those of its begin_step went out already.
  const auto events = world_.sim().events();
  for (const SimEvent& e : events.subspan(std::min(events_published_, events.size()))) {
    spdlog::info("t = {:.4f} s (step {}): {}", e.t_s, e.step, describe(e));
    suspftc_msg_SimEventMsg m{};
    dds::to_msg(e, options_.vehicle_id, m);
    event_writer_.write(m);
  }
  events_published_ = events.size();
}

void VehicleNode::publish_status(bool force) {
  const auto now = Clock::now();
  if (!force && now - last_status_ < std::chrono::duration<double>(options_.status_period_s))
    return;
  const double wall = std::chrono::duration<double>(now - rtf_wall_mark_).count();
  if (wall > 0.0 && !force) {
    rtf_measured_ = (world_.sim().time_s() - rtf_sim_mark_) / wall;
    rtf_wall_mark_ = now;
    rtf_sim_mark_ = world_.sim().time_s();
  }
  last_status_ = now;
  const StatePublisher::Counters pc = state_publisher_->counters();
  if (pc.failures > 0 && !publish_failure_logged_) {
    publish_failure_logged_ = true;
    spdlog::warn(
        "state publish at step {} failed ({}): a reader is not keeping up; counting, not "
        "stopping",
        pc.first_failure_step, dds_strretcode(-pc.first_failure));
  }
  const Simulation& sim = world_.sim();
  suspftc_msg_ServerStatus st{};
  dds::put_string(st.vehicle_id, options_.vehicle_id);
  dds::put_string(st.pace, to_string(world_.pace()));
  st.rtf_target = world_.pace() == Pace::kRealtime ? world_.rtf() : 0.0;
  st.rtf_measured = world_.paused() && !world_.may_advance() ? 0.0 : rtf_measured_;
  st.paused = !world_.may_advance();
  st.halted = world_.halted();
  st.step = sim.step_index();
  st.sim_time_s = sim.time_s();
  st.sample_period_s = world_.scenario().sample_period_s;
  st.controller_mode = static_cast<std::uint8_t>(sim.mode());
  st.ftc_enabled = world_.ftc_enabled();
  st.detection_delay_s = world_.detection_delay_s();
  const Sample& last = sim.last_sample();
  for (int i = 0; i < kNumSensors; ++i) st.faults[i] = last.faults[i];
  st.ftc_action = static_cast<std::uint8_t>(last.ftc.action);
  st.overruns = overruns_;
  st.late_samples = late_samples_;
  const IntegratorStats is = sim.integrator_stats();
  st.solver_steps = static_cast<std::uint64_t>(is.steps);
  st.solver_failures = world_.counters().solver_failures;
  st.commands_accepted = world_.counters().commands_accepted;
  st.commands_rejected = world_.counters().commands_rejected;
  st.controller_fallbacks = controller_fallbacks_;
  dds::put_string(st.external_controller, owner_);
  status_writer_.write(st);
}

void VehicleNode::update_scheduling() {
  const int prio = options_.realtime_priority;
  // FIFO only while pacing is realtime: there the loop sleeps most of each sample. Fast and
  // lockstep pacing run flat out, and at FIFO priority they would starve Cyclone's receive
  // threads (commands, acks) and every other process on the core.
  const bool want = prio > 0 && world_.pace() == Pace::kRealtime;
  if (want == fifo_active_ || (want && fifo_refused_)) return;
  const int writer_prio = want ? std::max(1, prio - 1) : 0;
  // Called on the loop's thread, after every other thread exists: only these two change.
  const std::string loop_err = set_scheduler(pthread_self(), want ? prio : 0);
  const std::string writer_err = set_scheduler(state_publisher_->native_handle(), writer_prio);
  if (!loop_err.empty() || !writer_err.empty()) {
    spdlog::warn(
        "--realtime-priority {}: SCHED_FIFO refused ({}); running at the default priority "
        "(it needs root or CAP_SYS_NICE)",
        prio, loop_err.empty() ? writer_err : loop_err);
    fifo_refused_ = true;
    return;
  }
  fifo_active_ = want;
  if (want) {
    spdlog::info("paced loop under SCHED_FIFO priority {}, state writer {}", prio, writer_prio);
  } else {
    spdlog::info("pace {}: paced loop and state writer back on the default scheduler",
                 to_string(world_.pace()));
  }
}

NodeSummary VehicleNode::run(const std::atomic<bool>& stop) {
  NodeSummary summary;
  const auto wall_start = Clock::now();
  rtf_wall_mark_ = wall_start;
  rebase_clock();
  publish_status(true);
  const double ts = world_.scenario().sample_period_s;
  const std::optional<std::uint64_t> last_step =
      options_.until_s ? std::optional<std::uint64_t>(world_.sim().steps_for(*options_.until_s))
                       : std::nullopt;

  while (!stop.load()) {
    process_commands();
    if (!world_.may_advance()) {
      publish_status(false);
      const auto paused_from = Clock::now();
      waitset_.wait(std::chrono::milliseconds(50));  // commands wake it
      summary.paused_wall_s += std::chrono::duration<double>(Clock::now() - paused_from).count();
      continue;
    }
    if (world_.pace() != clock_pace_ || world_.rtf() != clock_rtf_) rebase_clock();

    const Sample& s = world_.begin_step();
    events_published_ = 0;
    publish_events();
    // Exchange points: the samples that are published. Only they are seen from outside, so
    // only their lateness is counted and only they wait for an external controller's answer.
    const bool exchange = s.step % publish_every_ == 0;
    if (exchange) {
      dds::to_msg(s, options_.vehicle_id, ts, state_msg_);
      // Lockstep writes on this thread (the loop waits for the answer anyway; a hand-off
      // would only add latency); the other pacings leave the sends to the writer thread.
      if (world_.pace() == Pace::kLockstep) {
        state_publisher_->write_now(state_msg_);
      } else {
        state_publisher_->push(state_msg_);
      }
      ++summary.published;
    }
    if (world_.sim().external_pending()) {
      if (exchange) {
        await_external(world_.pace() == Pace::kRealtime ? Clock::now() + answer_budget()
                                                        : Clock::time_point::max());
      }
      world_.sim().hold_external();  // not answered (or not asked): the last command acts on
      publish_events();              // a fallback, a clipped command or a held input is an event
    }
    if (recorder_ && s.step % static_cast<std::uint64_t>(world_.scenario().record_every) == 0)
      recorder_->write(s);
    if (last_step && s.step >= *last_step) break;

    const AdvanceResult r = world_.finish_step();
    if (!r.ok) {
      // The daemon stays up: the vehicle halts, says why, and waits for a reset. A batch run
      // (--until) ends with exit code 5 instead.
      spdlog::error("{}: vehicle '{}' halted; send reset to continue", world_.halt_reason(),
                    options_.vehicle_id);
      suspftc_msg_SimEventMsg m{};
      dds::put_string(m.vehicle_id, options_.vehicle_id);
      m.step = s.step;
      m.sim_time_s = s.t_s;
      dds::put_string(m.text, "halted: " + world_.halt_reason());
      event_writer_.write(m);
      publish_status(true);
      if (last_step) {
        summary.solver_failed = true;
        break;
      }
      continue;
    }
    if (world_.pace() == Pace::kRealtime) {
      const std::uint64_t next = world_.sim().step_index();
      pace_to(next, next % publish_every_ == 0);
    }
    publish_status(false);
  }
  if (recorder_) recorder_->flush();
  state_publisher_->drain();  // the final status follows the last state
  publish_status(true);
  summary.steps = world_.sim().step_index();
  summary.sim_time_s = world_.sim().time_s();
  summary.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
  summary.overruns = overruns_;
  const StatePublisher::Counters pc = state_publisher_->counters();
  summary.publish_failures = pc.failures;
  summary.publish_waits = pc.full_waits;
  return summary;
}

}  // namespace suspftc
