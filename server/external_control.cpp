#include "external_control.hpp"

#include <spdlog/spdlog.h>

#include "suspftc/util/sample_time.hpp"

namespace suspftc {

using Clock = std::chrono::steady_clock;

ExternalControl::ExternalControl(const ControllerArbiter::Settings& settings, dds::ServerPort& port,
                                 World& world, RejectionLog& rejections)
    : arbiter_(settings), port_(port), world_(world), rejections_(rejections) {}

void ExternalControl::refuse(const AnswerHeader& h, const std::string& reason) {
  rejections_.log("actuator", h.step, h.controller_id, reason);
  port_.write_ack(
      {{arbiter_.settings().vehicle_id, h.step, h.controller_id}, world_.refuse(reason)});
}

bool ExternalControl::await(Clock::time_point answer_by) {
  Simulation& sim = world_.sim();
  const std::uint64_t k = sim.step_index();
  const std::string at = "t = " + sample_instant(k, world_.scenario().sample_period_s) + " s";
  const std::string owner = arbiter_.owner().empty() ? "(none)" : arbiter_.owner();
  const ControllerArbiter::Loop loop{
      [this] { return next_answer(); },
      [this](Clock::duration d) { port_.wait_for_answers(d); },
      [] { return Clock::now(); },
      [this, &sim](const ExternalCommand& c) {
        if (!sim.apply_external(c)) return false;
        // Only the owner's answers are applied: its writer is the one to watch.
        owner_writer_ = port_.last_answer_writer();
        return true;
      },
      [this](const AnswerHeader& h, const std::string& reason) { refuse(h, reason); },
      [&](const std::string& id) {
        spdlog::info("{}: external controller '{}' drives vehicle '{}'", at, id,
                     arbiter_.settings().vehicle_id);
      },
      [this] { return port_.writer_gone(owner_writer_); },
      [this] { return stop_ && stop_->load(); }};
  if (arbiter_.await(loop, k, answer_by) != ControllerArbiter::Outcome::kFallback) return false;
  spdlog::warn("{}: external controller '{}': {}: falling back to the internal smc", at, owner,
               arbiter_.cause_text(arbiter_.last_trip()->cause));
  owner_writer_ = 0;
  sim.fallback_to_internal();
  return true;
}

std::optional<IncomingAnswer> ExternalControl::next_answer() {
  while (std::optional<IncomingAnswer> a = port_.next_answer()) {
    if (const auto why = refusal(port_.last_answer_sender(), CommandChannel::kActuator)) {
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
