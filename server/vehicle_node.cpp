#include "vehicle_node.hpp"

#include <pthread.h>
#include <spdlog/spdlog.h>

#include "suspftc/util/log_text.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;

// The message of the exception being handled (any type).
std::string current_exception_text() {
  try {
    throw;
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "an exception of unknown type";
  }
}

}  // namespace

VehicleNode::VehicleNode(const Scenario& scenario, const NodeOptions& options, VehiclePort& port,
                         Now clock)
    : now_(std::move(clock)),
      options_(options),
      world_(scenario, options.pace, options.rtf),
      publish_every_(publish_stride(options.publish_rate_hz, scenario.sample_period_s)),
      port_(port),
      clock_(*this),
      pacer_(clock_, scenario.sample_period_s, publish_every_),
      clock_pace_(options.pace),
      external_(
          {std::chrono::duration_cast<Clock::duration>(
               std::chrono::duration<double>(options.controller_timeout_s)),
           scenario.watchdog_periods, publish_every_, scenario.sample_period_s, options.vehicle_id},
          port_, world_, rejections_, now_),
      commands_(port_, world_, rejections_),
      fifo_(options.realtime_priority) {
  if (options.until_s) last_step_ = world_.sim().steps_for(*options.until_s);
  state_publisher_.emplace([this](const Sample& s) { return port_.write_state(s); },
                           options_.state_queue_depth);
  if (!options_.record_path.empty()) {
    try {
      RecordingInfo info =
          scenario_recording_info(scenario, "suspd", options_.scenario_file, options_.overrides);
      info.vehicle_id = options_.vehicle_id;
      // The scenario's record_every, or the stride of --record-rate (which replaces it).
      const std::uint64_t every =
          scenario_record_stride(scenario, options_.record_rate_hz, "--record-rate");
      recorder_ = make_recorder(options_.record_path, options_.record_format, info, every,
                                options_.record_split);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(fmt::format("--record: {}", e.what()));  // bad input
    }
  }
  if (options_.start_paused) world_.start_paused();
}

bool VehicleNode::sleep_until(Clock::time_point t) {
  // A paced wait ends early on a command or a stop (wake()): at a real-time factor of 1e-3 a
  // sample lasts 0.1 s of wall time (longer at longer sample periods), and a sleep that
  // nothing woke had left `pause` unanswered and SIGTERM ignored for as long.
  // A wait longer than the status period also ends at the next status instant, as if woken,
  // so that the status (and the claim check) keeps its period.
  const auto status_at =
      last_status_ + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(options_.status_period_s));
  if (status_at >= t) return port_.wait_for_commands_until(t);
  port_.wait_for_commands_until(status_at);
  return false;  // before the deadline either way: the caller publishes the status
}

std::string VehicleNode::at(std::uint64_t step) const {
  return "t = " + sample_instant(step, world_.scenario().sample_period_s) + " s";
}

void VehicleNode::rebase_clock() {
  // Every change of pace comes through here.
  fifo_.update(world_.pace() == Pace::kRealtime, pthread_self(), state_publisher_->native_handle(),
               to_string(world_.pace()));
  pacer_.rebase(world_.sim().step_index(), world_.rtf());
  clock_pace_ = world_.pace();
  idle_ = false;
  next_deadline_.reset();  // the next sample is due now, on the new timeline
}

void VehicleNode::publish_state(const Sample& s) {
  // Lockstep writes on this thread (the loop waits for the answer anyway; a hand-off would
  // only add latency); the other pacings leave the sends to the writer thread.
  if (world_.pace() == Pace::kLockstep) {
    state_publisher_->write_now(s);
  } else {
    // Realtime: a subscriber waits for this sample, wake the writer now. Fast: let the writer
    // collect the samples in batches.
    state_publisher_->push(s, world_.pace() == Pace::kRealtime);
  }
  if (world_.pace() == Pace::kRealtime) pacer_.published(s.step);
  ++summary_.published;
}

void VehicleNode::publish_events() {
  // The sample's events so far; those of its begin_step went out already.
  const auto events = world_.sim().events();
  for (const SimEvent& e : events.subspan(std::min(events_published_, events.size()))) {
    // A fallback is the arbiter's decision: its text says who went silent and since when.
    const ControllerArbiter& arbiter = external_.arbiter();
    const auto& trip = arbiter.last_trip();
    const std::string text =
        e.type == SimEvent::Type::kFallback && trip && trip->fallback_step == e.step
            ? arbiter.describe(*trip)
            : describe(e);
    // The text may quote a controller's id: escaped, as everything from outside is.
    spdlog::info("{} (step {}): {}", at(e.step), e.step, log_safe(text, 4 * kLogTextMax));
    port_.write_event({options_.vehicle_id, e.step, e.t_s, text});
  }
  events_published_ = events.size();
}

void VehicleNode::publish_status(bool force) {
  const auto now = this->now();
  if (!force && now - last_status_ < std::chrono::duration<double>(options_.status_period_s))
    return;
  if (!force) {
    rtf_.update(now, world_.sim().time_s());
    port_.check_claim();
  }
  last_status_ = now;
  const StatePublisher::Counters pc = state_publisher_->counters();
  if (pc.failures > 0 && !publish_failure_logged_) {
    publish_failure_logged_ = true;
    spdlog::warn(
        "state publish at step {} failed ({}): a reader is not keeping up; counting, not "
        "stopping",
        pc.first_failure_step, port_.return_code_text(pc.first_failure));
  }
  ServerStatus st = world_.status();
  st.vehicle_id = options_.vehicle_id;
  st.scenario = world_.scenario().name;
  st.scenario_file = options_.scenario_file;
  st.scenario_seed = world_.scenario().seed;
  st.rtf_measured = st.paused ? 0.0 : rtf_.value();
  st.overruns = pacer_.overruns();
  st.late_samples = pacer_.late_samples();
  st.controller_fallbacks = external_.arbiter().fallbacks();
  st.watchdog_trips = external_.arbiter().watchdog_trips();
  st.external_controller = external_.arbiter().owner();
  st.state_readers = port_.state_readers();
  port_.write_status(st);
}

void VehicleNode::take_commands() {
  const int accepted = commands_.process();
  if (world_.resets() != resets_seen_) restart_run_stats();
  // The status that shows the batch goes out before its acks (CommandIntake::process).
  if (accepted > 0) publish_status(true);
  commands_.send_acks();
}

void VehicleNode::restart_run_stats() {
  // A reset starts the run again: the summary and the measured factor count from here, and
  // the deadlines from step 0 (not from the step before the reset: every sample would be
  // "late" by the sim time at the reset).
  resets_seen_ = world_.resets();
  const auto now = this->now();
  run_start_ = now;
  summary_.paused_wall_s = 0.0;
  summary_.published = 0;
  rtf_.start(now, world_.sim().time_s());
  pacer_.restart(world_.sim().step_index(), world_.rtf());
  idle_ = true;  // rebased again at the next sample
}

bool VehicleNode::advance(Drive& drive) {
  take_commands();
  if (!world_.may_advance()) {
    idle_ = true;
    publish_status(false);
    const auto paused_from = now();
    drive.unlock();
    port_.wait_for_commands(50ms);  // commands wake it
    drive.lock();
    summary_.paused_wall_s += std::chrono::duration<double>(now() - paused_from).count();
    return true;
  }
  // The deadlines start again from now after a pause (or a spent step budget) and at every
  // change of pace or rate.
  if (idle_ || world_.pace() != clock_pace_ || world_.rtf() != pacer_.rtf()) rebase_clock();
  if (next_deadline_) {
    // Woken before the deadline: the commands first (the next pass), then the same deadline.
    if (!pacer_.pace_to(next_deadline_->step, next_deadline_->exchange)) {
      publish_status(false);
      return true;
    }
    next_deadline_.reset();
  }
  return step();
}

bool VehicleNode::step() {
  const Sample& s = world_.begin_step();
  events_published_ = 0;
  publish_events();
  // Exchange points: the samples that are published. Only they are seen from outside, so
  // only their lateness is counted and only they wait for an external controller's answer.
  const bool exchange = s.step % publish_every_ == 0;
  if (exchange) publish_state(s);
  if (world_.sim().external_pending()) {
    if (exchange && world_.pace() == Pace::kLockstep) {
      // The answer completes the sample, on whichever thread holds the vehicle then.
      give_up_ = external_.begin_await(Clock::time_point::max());
      set_awaiting(true);
      return true;
    }
    return complete(exchange && external_.await(external_.now() + pacer_.answer_budget()));
  }
  if (exchange) external_.refuse_answers();
  return complete(false);
}

void VehicleNode::set_awaiting(bool awaiting) {
  if (awaiting == awaiting_) return;
  awaiting_ = awaiting;
  port_.hand_answers_over(awaiting);
}

bool VehicleNode::complete(bool fell_back) {
  set_awaiting(false);
  if (fell_back) publish_status(true);
  world_.sim().hold_external();  // not answered (or not asked): the last command acts on
  publish_events();              // a fallback, a clipped command or a held input is an event
  // The sample as published: the answer to it (and a fallback) shows in the next one.
  const Sample& s = world_.sim().last_sample();
  if (recorder_) {
    recorder_->write(s);  // thinned to record_every (or --record-rate) by the recorder
    if (recorder_->full() && !said_full_) {
      said_full_ = true;
      spdlog::warn("--record-max-size reached at {}: {} is complete, the run goes on unrecorded",
                   at(s.step), options_.record_path);
    }
  }
  if (last_step_ && s.step >= *last_step_) return false;

  if (!world_.finish_step().ok) {
    summary_.solver_failed = last_step_.has_value();
    return halt();
  }
  if (world_.pace() == Pace::kRealtime) {
    const std::uint64_t next = world_.sim().step_index();
    const bool exchange_next = next % publish_every_ == 0;
    // The wait is the next pass's (advance), after the commands that arrived meanwhile.
    if (options_.sleep_every_sample || exchange_next)
      next_deadline_ = NextDeadline{next, exchange_next};
  }
  publish_status(false);
  return true;
}

bool VehicleNode::await_answer(Drive& drive) {
  if (const std::optional<bool> fell_back = external_.try_complete()) return complete(*fell_back);
  // give_up_ is on the external controller's clock, which stands still while the daemon itself
  // is stopped: a wait that a SIGSTOP outlasted goes on for the controller's whole timeout.
  const auto now = external_.now();
  if (external_.stopping() || now >= give_up_) return complete(external_.expire());
  drive.unlock();
  port_.wait_for_answers(std::min<Clock::duration>(give_up_ - now, 100ms));
  return true;
}

bool VehicleNode::on_answers() {
  // The loop thread holds the vehicle (it is not waiting, or just woke): it takes the answer.
  const Drive drive(drive_m_, std::try_to_lock);
  if (!drive.owns_lock() || !awaiting_ || letting_go_ || over_) return false;
  try {
    std::optional<bool> fell_back = external_.try_complete();
    if (!fell_back) return true;  // a refused or stale answer: still waiting
    bool go = complete(*fell_back);
    // On to the next exchange point while nothing but its answer is due; anything else (a
    // command that pauses or changes the pace, the daemon stopping) is
    // the loop thread's, which wake() hands the vehicle back to.
    for (std::uint64_t n = 0; go && !awaiting_ && n < publish_every_; ++n) {
      take_commands();
      if (external_.stopping() || !world_.may_advance() || world_.pace() != Pace::kLockstep ||
          world_.rtf() != pacer_.rtf())
        break;
      go = step();
    }
    over_ = !go;
  } catch (...) {
    // The loop's error edge, here; nothing may leave this thread (the transport's callback).
    try {
      over_ = !fail(current_exception_text());
    } catch (...) {
      set_awaiting(false);  // the loop thread takes the vehicle from here
    }
  }
  if (!awaiting_) port_.wake();
  return true;
}

bool VehicleNode::fail(const std::string& what) {
  world_.halt(fmt::format("unexpected error at {} (step {}): {}", at(world_.sim().step_index()),
                          world_.sim().step_index(), what));
  set_awaiting(false);
  summary_.runtime_failed = last_step_.has_value();
  return halt();
}

bool VehicleNode::halt() {
  // The daemon stays up: the vehicle halts, says why, and waits for a reset. A batch run
  // (--until) ends instead (exit code 5 for the integrator, 3 for anything else).
  const Simulation& sim = world_.sim();
  spdlog::error("{}: vehicle '{}' halted; send reset to continue",
                log_safe(world_.halt_reason(), 4 * kLogTextMax), options_.vehicle_id);
  port_.write_event(
      {options_.vehicle_id, sim.step_index(), sim.time_s(), "halted: " + world_.halt_reason()});
  publish_status(true);
  summary_.halt_reason = world_.halt_reason();
  return !last_step_;
}

NodeSummary VehicleNode::run(const std::atomic<bool>& stop) {
  summary_ = NodeSummary{};
  NodeSummary& summary = summary_;
  run_start_ = now();
  resets_seen_ = world_.resets();
  {
    const Drive drive(drive_m_);
    rtf_.start(run_start_, world_.sim().time_s());
    rebase_clock();
    external_.stop_waiting_when(stop);
    publish_status(true);
    over_ = false;
    letting_go_ = false;
  }
  // However run() ends, no receive thread runs the vehicle after it.
  struct LetGo {
    VehicleNode& node;
    bool done = false;
    void now() {
      if (done) return;
      done = true;
      {
        const Drive drive(node.drive_m_);
        node.letting_go_ = true;
      }
      node.port_.on_answers(nullptr);
    }
    ~LetGo() { now(); }
  } let_go{*this};
  port_.on_answers([this] { return on_answers(); });
  for (bool go = true; go;) {
    Drive drive(drive_m_);
    // A stop ends the loop between samples: a sample that awaits its answer is finished
    // first (await_answer, at once: the stop ends the wait), so the one the controller saw
    // last is recorded and counted, as in every other pace.
    if (over_ || (stop.load() && !awaiting_)) break;
    // The loop's one error edge: an unexpected error halts this vehicle, as a solver failure
    // does, instead of ending the daemon.
    try {
      go = awaiting_ ? await_answer(drive) : advance(drive);
    } catch (...) {
      if (!drive.owns_lock()) drive.lock();  // thrown while it waited
      const bool again = world_.halted();
      go = fail(current_exception_text());
      drive.unlock();
      if (again) port_.wait_for_commands(50ms);  // failing while halted: do not spin
    }
  }
  let_go.now();  // no receive thread runs the vehicle from here on
  // The file complete (a MAT file's legends and meta). A failure is the loop's kind of error:
  // logged; a batch run ends with 3, the daemon (which served on) exits as it would.
  if (recorder_) {
    try {
      recorder_->close();
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      summary.recording_failed = true;
      summary.runtime_failed = summary.runtime_failed || last_step_.has_value();
    }
  }
  state_publisher_->drain();  // the final status follows the last state
  // How the run ended, for a recorder on the stream (susp record): it has seen the run to its
  // end once it has the states up to this step. A halt said so in its own event; a server
  // that dies says nothing, and its recorder marks the loss.
  if (!world_.halted()) {
    const Sample& last = world_.sim().last_sample();
    const bool reached = last_step_ && last.step >= *last_step_;
    port_.write_event({options_.vehicle_id, last.step, last.t_s,
                       reached
                           ? fmt::format("ended: the run reached its end at {}", at(last.step))
                           : fmt::format("stopped: the server was stopped at {}", at(last.step))});
  }
  publish_status(true);
  summary.steps = world_.sim().step_index();
  summary.sim_time_s = world_.sim().time_s();
  summary.wall_s = std::chrono::duration<double>(now() - run_start_).count();
  summary.overruns = pacer_.overruns();
  const StatePublisher::Counters pc = state_publisher_->counters();
  summary.publish_failures = pc.failures;
  summary.publish_waits = pc.full_waits;
  summary.write_failures = port_.write_failures_total();
  summary.lateness = summarize(pacer_.lateness());
  summary.longest_silence_periods = external_.arbiter().longest_silence_periods();
  summary.longest_silence_wall_s =
      std::chrono::duration<double>(external_.arbiter().longest_silence_wall()).count();
  summary.external_answers = external_.arbiter().answers_applied();
  return summary;
}

}  // namespace suspftc
