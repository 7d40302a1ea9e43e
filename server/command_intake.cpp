#include "command_intake.hpp"

#include <spdlog/spdlog.h>

#include "suspftc/util/log_text.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {

CommandIntake::CommandIntake(VehiclePort& port, World& world, RejectionLog& rejections)
    : port_(port), world_(world), rejections_(rejections) {
  acks_.reserve(kBatch);
}

void CommandIntake::send_acks() {
  for (const CommandAck& a : acks_) port_.write_ack(a);
  acks_.clear();
}

int CommandIntake::process() {
  int accepted = 0;
  send_acks();  // a caller that did not send the last batch's: they go out before any other
  while (acks_.size() < kBatch) {
    std::optional<IncomingCommand> in = port_.next_command();
    if (!in) break;
    const bool fault = in->body && is_fault_command(*in->body);
    // Secure: the sender's role and vehicles first (fault and control commands both need an
    // operator, so a malformed body does not change the answer).
    const Sender& sender = port_.last_command_sender();
    const std::optional<std::string> refused = refusal(
        sender, fault ? CommandChannel::kFault : CommandChannel::kControl, in->header.vehicle_id);
    CommandResult r = refused    ? world_.refuse(*refused)
                      : in->body ? world_.apply(*in->body)
                                 : world_.refuse(in->body.error());
    const std::string& vehicle = in->header.vehicle_id;
    if (r.accepted && sender.authenticated) {
      // Who did what, for the log and every dashboard: "... (by operator)".
      r.reason += by_sender(sender);
      port_.write_event({vehicle, world_.sim().step_index(), world_.sim().time_s(), r.reason});
    }
    acks_.push_back({in->header, r});
    if (!r.accepted) {
      rejections_.log(fault ? "fault" : "control", in->header.command_id, in->header.client_id,
                      r.reason);
      continue;
    }
    ++accepted;
    if (!fault || sender.authenticated) {
      // Secure, every accepted command is logged: who did what. Capped: a flood of accepted
      // commands logs the first few of each window and then one line that counts the rest
      // (every command is still acked, counted in the status and, secure, an event).
      const auto d = accepted_log_.admit("accepted", std::chrono::steady_clock::now());
      if (const std::string more = LogLimiter::summary(d); !more.empty())
        spdlog::info("accepted commands: {}", more);
      if (d.log) {
        spdlog::info("t = {} s: {} ({})",
                     sample_instant(r.effect_step, world_.scenario().sample_period_s),
                     log_safe(r.reason, 2 * kLogTextMax), log_safe(in->header.client_id));
      }
    }
  }
  return accepted;
}

}  // namespace suspftc
