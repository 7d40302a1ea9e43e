#pragma once
// Who drives a vehicle in external mode, and when the server takes it back. Transport-free:
// the loop hands it every actuator command that arrives and the wall clock; it decides.
//   - the first controller to answer owns the vehicle; another one is refused, with a reason;
//   - the owner's answer to a sample already past is stale: dropped and counted;
//   - an answer to a later sample, one that cannot be read (an unknown level) or one with
//     values that are not finite numbers is refused, with a reason;
//   - silent for the timeout (in any pacing: from its last applied answer, or from the first
//     wait when nobody drives yet), the owner loses the vehicle: the loop falls back to the
//     internal controller.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "suspftc/service/commands.hpp"

namespace suspftc {

class ControllerArbiter {
 public:
  using Clock = std::chrono::steady_clock;
  explicit ControllerArbiter(Clock::duration timeout) : timeout_(timeout) {}

  enum class Verdict { kApply, kStale, kRefuse };
  struct Decision {
    Verdict verdict = Verdict::kRefuse;
    std::string reason;      // kRefuse: why, for the refusal's acknowledgement
    bool new_owner = false;  // this answer made its controller the owner
  };
  // An answer that arrived while the loop waits for the answer to sample `current_step`.
  Decision consider(const IncomingAnswer& answer, std::uint64_t current_step);
  // The owner's answer was applied at `now`.
  void answered(Clock::time_point now) { last_answer_ = now; }

  // When to stop waiting for the answer to the current sample: at `answer_by` (the pacing's
  // budget), or sooner when the silence timeout runs out first. The first wait with nobody
  // driving starts the silence clock.
  Clock::time_point wait_until(Clock::time_point answer_by, Clock::time_point now);
  // True when the controller has been silent for the timeout: it loses the vehicle (counted)
  // and the loop falls back.
  bool fall_back_if_silent(Clock::time_point now);

  // What the arbiter needs of the loop while it waits for an answer: the answers that arrive,
  // a way to wait for more, the clock, the simulation that takes an answer, and the refusals
  // and the new owner to report. (suspd: the DDS port and the World; the tests: fakes.)
  struct Loop {
    std::function<std::optional<IncomingAnswer>()> next_answer;
    std::function<void(Clock::duration)> wait;  // until an answer may have arrived, or this
    std::function<Clock::time_point()> now;
    std::function<bool(const ExternalCommand&)> apply;  // false: the simulation refused it
    std::function<void(const AnswerHeader&, const std::string& reason)> refuse;
    std::function<void(const std::string& owner)> claimed;
  };
  enum class Outcome {
    kAnswered,  // the owner's answer to the sample was applied
    kNoAnswer,  // not within the budget: the caller holds the last command
    kFallback,  // silent for the timeout: the caller falls back to the internal controller
  };
  // Waits until `answer_by` (or the silence timeout) for the answer to sample k.
  Outcome await(const Loop& loop, std::uint64_t k, Clock::time_point answer_by);

  const std::string& owner() const { return owner_; }
  std::uint64_t stale() const { return stale_; }
  std::uint64_t fallbacks() const { return fallbacks_; }
  Clock::duration timeout() const { return timeout_; }

 private:
  Clock::duration timeout_;
  std::string owner_;
  Clock::time_point last_answer_{};  // epoch: nobody answered since the last fallback
  std::uint64_t stale_ = 0;
  std::uint64_t fallbacks_ = 0;
};

}  // namespace suspftc
