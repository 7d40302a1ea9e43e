#pragma once
// Who drives a vehicle in external mode, and when the server takes it back. Transport-free:
// the loop hands it every actuator command that arrives, the wall clock and whether the
// owner's writer is still alive; it decides.
//   - the first controller to answer owns the vehicle; another one is refused, with a reason;
//   - the owner's answer to a sample already past is stale: dropped and counted;
//   - an answer to a later sample, one that cannot be read (an unknown level) or one with
//     values that are not finite numbers is refused, with a reason;
//   - the watchdog: once a controller owns the vehicle, it loses it (a trip, counted) when
//       - no valid answer came for `watchdog_periods` publish periods, counted in simulation
//         time at the exchange points (the published samples): a paused vehicle has none, a
//         stepped one only the ones it steps through, and the wall clock plays no part, so
//         realtime, fast and lockstep count alike; or
//       - its writer is gone (the transport saw its liveliness lost, or it was deleted): at
//         once, at the next exchange point or during the wait at one;
//   - the outer bound: silent for `timeout` of wall-clock time (from its last applied answer,
//     or from the first wait when nobody drives yet), the owner loses the vehicle too. In
//     lockstep this is what catches a controller that never answers at all, or one that hangs
//     with its process (and so its liveliness) alive: the simulation waits, so no simulation
//     time passes to count.
// After a fallback the loop refuses any answer until a controller asks for external mode
// again (a new handshake); the reason names the trip.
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
  struct Settings {
    Clock::duration timeout = std::chrono::seconds(1);  // --controller-timeout
    int watchdog_periods = 20;                          // controller.watchdog_periods
    std::uint64_t publish_every = 1;                    // samples per publish period
    double sample_period_s = 1e-4;                      // for the times in the texts
    std::string vehicle_id = "car1";
  };
  explicit ControllerArbiter(Settings settings) : s_(std::move(settings)) {}
  // The wall-clock bound alone (tests of the ownership rules).
  explicit ControllerArbiter(Clock::duration timeout) : ControllerArbiter(Settings{timeout}) {}

  enum class Verdict { kApply, kStale, kRefuse };
  struct Decision {
    Verdict verdict = Verdict::kRefuse;
    std::string reason;      // kRefuse: why, for the refusal's acknowledgement
    bool new_owner = false;  // this answer made its controller the owner
  };
  // An answer that arrived while the loop waits for the answer to sample `current_step`.
  Decision consider(const IncomingAnswer& answer, std::uint64_t current_step);
  // The owner's answer to sample `step` was applied at `now`.
  void answered(std::uint64_t step, Clock::time_point now);

  // When to stop waiting for the answer to the current sample: at `answer_by` (the pacing's
  // budget), or sooner when the silence timeout runs out first. The first wait with nobody
  // driving starts the silence clock.
  Clock::time_point wait_until(Clock::time_point answer_by, Clock::time_point now);
  // True when the controller has been silent for the timeout: it loses the vehicle (counted)
  // and the loop falls back.
  bool fall_back_if_silent(Clock::time_point now);
  // The vehicle left external mode by a command (a mode switch): its owner, if any, loses it
  // without a fallback, and the next handshake's first answer claims it.
  void release();

  // What the arbiter needs of the loop while it waits for an answer: the answers that arrive,
  // a way to wait for more, the clock, the simulation that takes an answer, the refusals and
  // the new owner to report, and whether the owner's writer is gone. (suspd: the DDS port and
  // the World; the tests: fakes.)
  struct Loop {
    std::function<std::optional<IncomingAnswer>()> next_answer;
    std::function<void(Clock::duration)> wait;  // until an answer may have arrived, or this
    std::function<Clock::time_point()> now;
    std::function<bool(const ExternalCommand&)> apply;  // false: the simulation refused it
    std::function<void(const AnswerHeader&, const std::string& reason)> refuse;
    std::function<void(const std::string& owner)> claimed;
    std::function<bool()> owner_gone;  // empty: never (no transport to ask)
    // The daemon is stopping (a signal): the wait ends at once, as kNoAnswer, and the silence
    // is not counted. Empty: never. Without it a lockstep vehicle waiting for an absent
    // controller ignored SIGTERM for its whole --controller-timeout.
    std::function<bool()> stopping;
    // The daemon itself stalled just now (stall_watch.hpp): an exchange point unanswered
    // meanwhile is not counted as the controller's silence, nor a lost writer believed, since
    // neither is the controller's doing. Empty: never.
    std::function<bool()> recovering;
  };
  enum class Outcome {
    kAnswered,  // the owner's answer to the sample was applied
    kNoAnswer,  // not within the budget: the caller holds the last command
    kFallback,  // a trip or the timeout: the caller falls back to the internal controller
  };
  // Waits until `answer_by` (or the silence timeout, or the owner's writer is gone) for the
  // answer to sample k, an exchange point.
  Outcome await(const Loop& loop, std::uint64_t k, Clock::time_point answer_by);

  // The same wait in three parts, for a loop that does not block in it (suspd's lockstep:
  // whichever thread holds the vehicle when an answer arrives completes the sample).
  // begin_wait once per exchange point: returns when the wait gives up (the earlier of
  // `answer_by` and the silence timeout). take_answers at every arrival: the outcome once the
  // owner's answer was applied or its writer is gone, nothing while still waiting (a refused
  // or stale answer, or none). give_up_wait when the wait ends unanswered: the budget or the
  // timeout ran out, or the daemon stops (`stopping`: kNoAnswer, the silence not counted).
  // await(loop, k, answer_by) is exactly begin_wait, then take_answers and loop.wait in turn
  // until the answer or the give-up time, then give_up_wait.
  Clock::time_point begin_wait(std::uint64_t k, Clock::time_point answer_by, Clock::time_point now);
  std::optional<Outcome> take_answers(const Loop& loop, std::uint64_t k);
  Outcome give_up_wait(const Loop& loop, std::uint64_t k, bool stopping);

  // Why the vehicle fell back, for the event, the log and later refusals.
  enum class Cause { kSilent, kWriterGone, kTimeout };
  struct Trip {
    std::string controller;       // "" when nobody drove yet (only the timeout)
    std::uint64_t silent_since;   // the last answered step (or the first wait's)
    std::uint64_t fallback_step;  // the internal smc acts from this sample on
    Cause cause;
  };
  const std::optional<Trip>& last_trip() const { return last_trip_; }
  // "controller 'X' silent since step J (t = ...); internal smc from step K (t = ...)"
  std::string describe(const Trip& trip) const;
  // Why a cause trips, for the log: "no valid answer for 20 publish periods
  // (controller.watchdog_periods)".
  std::string cause_text(Cause cause) const;
  // The reason an answer is refused while the vehicle is not in external mode (after a trip,
  // or before any handshake).
  std::string refusal_outside_external(const AnswerHeader& answer) const;

  const std::string& owner() const { return owner_; }
  std::uint64_t stale() const { return stale_; }
  std::uint64_t fallbacks() const { return fallbacks_; }   // every fallback, timeouts included
  std::uint64_t watchdog_trips() const { return trips_; }  // of which the watchdog's
  // The most publish periods in a row that an owner left unanswered and then answered again:
  // the watchdog setting that would have tripped is one more. What a run at a generous setting
  // reports about the smallest one this machine holds.
  int longest_silence_periods() const { return longest_silence_; }
  Clock::duration longest_silence_wall() const { return longest_silence_wall_; }  // the same, wall
  std::uint64_t answers_applied() const { return applied_; }
  Clock::duration timeout() const { return s_.timeout; }
  const Settings& settings() const { return s_; }

 private:
  std::string at(std::uint64_t step) const;
  Outcome fall_back(Cause cause, std::uint64_t k);

  Settings s_;
  std::string owner_;
  Clock::time_point last_answer_{};  // epoch: nobody answered since the last fallback
  std::uint64_t last_step_ = 0;      // the owner's last applied answer (or the first wait)
  // Exchange points since the owner's last valid answer: the watchdog's count. Counted, not
  // computed from step numbers, so a reset or a mode switch in between cannot fake a silence.
  int silent_periods_ = 0;
  int longest_silence_ = 0;
  Clock::duration longest_silence_wall_{};
  std::uint64_t applied_ = 0;
  std::optional<Trip> last_trip_;
  std::uint64_t stale_ = 0;
  std::uint64_t fallbacks_ = 0;
  std::uint64_t trips_ = 0;
};

}  // namespace suspftc
