#include "external_control.hpp"

#include <spdlog/spdlog.h>

#include "stall_watch.hpp"
#include "suspftc/util/log_text.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {

using Clock = std::chrono::steady_clock;

ExternalControl::ExternalControl(const ControllerArbiter::Settings& settings, VehiclePort& port,
                                 World& world, RejectionLog& rejections, Now clock)
    : now_(std::move(clock)),
      arbiter_(settings),
      port_(port),
      world_(world),
      rejections_(rejections) {
  loop_ = ControllerArbiter::Loop{
      [this] { return next_answer(); },
      [this](Clock::duration d) { port_.wait_for_answers(d); },
      [this] { return now(); },
      [this](const ExternalCommand& c) {
        if (!world_.sim().apply_external(c)) return false;
        // Only the owner's answers are applied: its writer is the one to watch.
        owner_writer_ = port_.last_answer_writer();
        return true;
      },
      [this](const AnswerHeader& h, const std::string& reason) { refuse(h, reason); },
      [this](const std::string& id) {
        spdlog::info("t = {} s: external controller '{}' drives vehicle '{}'",
                     sample_instant(world_.sim().step_index(), world_.scenario().sample_period_s),
                     log_safe(id), arbiter_.settings().vehicle_id);
      },
      [this] { return port_.writer_gone(owner_writer_); },
      [this] { return stopping(); },
      [this] { return !now_ && StallWatch::instance().recovering(); }};
}

Clock::time_point ExternalControl::now() const {
  return now_ ? now_() : StallWatch::instance().attentive_now();
}

void ExternalControl::refuse(const AnswerHeader& h, const std::string& reason) {
  rejections_.log("actuator", h.step, h.controller_id, reason);
  port_.write_ack(
      {{arbiter_.settings().vehicle_id, h.step, h.controller_id}, world_.refuse(reason)});
}

bool ExternalControl::conclude(ControllerArbiter::Outcome outcome) {
  if (outcome != ControllerArbiter::Outcome::kFallback) return false;
  const std::uint64_t k = world_.sim().step_index();
  // The owner as it was: the trip names it (the arbiter cleared its own).
  const std::string& owner = arbiter_.last_trip()->controller;
  spdlog::warn("t = {} s: external controller '{}': {}: falling back to the internal smc",
               sample_instant(k, world_.scenario().sample_period_s),
               owner.empty() ? "(none)" : log_safe(owner),
               arbiter_.cause_text(arbiter_.last_trip()->cause));
  owner_writer_ = 0;
  world_.sim().fallback_to_internal();
  return true;
}

bool ExternalControl::await(Clock::time_point answer_by) {
  return conclude(arbiter_.await(loop_, world_.sim().step_index(), answer_by));
}

Clock::time_point ExternalControl::begin_await(Clock::time_point answer_by) {
  return arbiter_.begin_wait(world_.sim().step_index(), answer_by, now());
}

std::optional<bool> ExternalControl::try_complete() {
  const std::optional<ControllerArbiter::Outcome> o =
      arbiter_.take_answers(loop_, world_.sim().step_index());
  if (!o) return std::nullopt;
  return conclude(*o);
}

bool ExternalControl::expire() {
  return conclude(arbiter_.give_up_wait(loop_, world_.sim().step_index(), stopping()));
}

std::optional<IncomingAnswer> ExternalControl::next_answer() {
  while (std::optional<IncomingAnswer> a = port_.next_answer()) {
    if (const auto why =
            refusal(port_.last_answer_sender(), CommandChannel::kActuator, a->header.vehicle_id)) {
      refuse(a->header, *why);
      continue;
    }
    return a;
  }
  return std::nullopt;
}

void ExternalControl::refuse_answers() {
  // Out of external mode (a mode command, or a fallback): nobody owns the vehicle now.
  arbiter_.release();
  owner_writer_ = 0;
  while (std::optional<IncomingAnswer> a = next_answer())
    refuse(a->header, arbiter_.refusal_outside_external(a->header));
}

}  // namespace suspftc
