#include "arbiter.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "suspftc/util/sample_time.hpp"

namespace suspftc {

ControllerArbiter::Decision ControllerArbiter::consider(const IncomingAnswer& a, std::uint64_t k) {
  Decision d;
  const std::string& id = a.header.controller_id;
  if (owner_.empty()) {
    owner_ = id;
    d.new_owner = true;
  }
  if (id != owner_) {
    d.reason = fmt::format(
        "vehicle '{}' is driven by controller '{}'; one external controller at "
        "a time",
        a.header.vehicle_id, owner_);
    return d;
  }
  if (a.header.step < k) {
    ++stale_;  // an answer to a sample already past: dropped, counted
    d.verdict = Verdict::kStale;
    return d;
  }
  if (!a.body) {
    d.reason = a.body.error();
    return d;
  }
  if (a.header.step > k) {
    d.reason = fmt::format("step {}: the current sample is {}", a.header.step, k);
    return d;
  }
  if (!a.body->value.allFinite()) {
    d.reason = "values: expected four finite numbers";
    return d;
  }
  d.verdict = Verdict::kApply;
  return d;
}

void ControllerArbiter::answered(std::uint64_t step, Clock::time_point now) {
  if (silent_periods_ > 0 && last_answer_ != Clock::time_point{})
    longest_silence_wall_ = std::max(longest_silence_wall_, now - last_answer_);
  last_answer_ = now;
  last_step_ = step;
  longest_silence_ = std::max(longest_silence_, silent_periods_);
  ++applied_;
  silent_periods_ = 0;
}

ControllerArbiter::Clock::time_point ControllerArbiter::wait_until(Clock::time_point answer_by,
                                                                   Clock::time_point now) {
  if (owner_.empty() && last_answer_ == Clock::time_point{}) last_answer_ = now;
  return std::min(last_answer_ + s_.timeout, answer_by);
}

bool ControllerArbiter::fall_back_if_silent(Clock::time_point now) {
  if (now - last_answer_ < s_.timeout) return false;
  ++fallbacks_;
  owner_.clear();
  last_answer_ = {};
  silent_periods_ = 0;
  return true;
}

void ControllerArbiter::release() {
  owner_.clear();
  last_answer_ = {};
  silent_periods_ = 0;
}

std::string ControllerArbiter::at(std::uint64_t step) const {
  return fmt::format("step {} (t = {} s)", step, sample_instant(step, s_.sample_period_s));
}

std::string ControllerArbiter::describe(const Trip& t) const {
  if (t.controller.empty()) {
    return fmt::format("no external controller answered since {}; internal smc from {}",
                       at(t.silent_since), at(t.fallback_step));
  }
  return fmt::format("controller '{}' silent since {}; internal smc from {}", t.controller,
                     at(t.silent_since), at(t.fallback_step));
}

std::string ControllerArbiter::cause_text(Cause cause) const {
  switch (cause) {
    case Cause::kSilent:
      return fmt::format("no valid answer for {} publish periods (controller.watchdog_periods)",
                         s_.watchdog_periods);
    case Cause::kWriterGone:
      return "its writer is gone (liveliness lost or deleted)";
    case Cause::kTimeout:
      break;
  }
  return fmt::format("no command for {} s (--controller-timeout)",
                     std::chrono::duration<double>(s_.timeout).count());
}

std::string ControllerArbiter::refusal_outside_external(const AnswerHeader& h) const {
  if (last_trip_ && h.controller_id == last_trip_->controller) {
    return fmt::format(
        "answer to step {} too late: controller '{}' lost vehicle '{}' at {}, silent since {}; "
        "the internal smc drives; ask for mode external to take over again",
        h.step, h.controller_id, h.vehicle_id, at(last_trip_->fallback_step),
        at(last_trip_->silent_since));
  }
  return fmt::format("vehicle '{}' is not in external mode; ask for mode external first",
                     h.vehicle_id);
}

ControllerArbiter::Outcome ControllerArbiter::fall_back(Cause cause, std::uint64_t k) {
  // Nobody drove yet: last_step_ is the first wait's, from which the silence ran.
  last_trip_ = Trip{owner_, last_step_, k, cause};
  if (cause != Cause::kTimeout) ++trips_;
  ++fallbacks_;
  owner_.clear();
  last_answer_ = {};
  silent_periods_ = 0;
  return Outcome::kFallback;
}

ControllerArbiter::Clock::time_point ControllerArbiter::begin_wait(std::uint64_t k,
                                                                   Clock::time_point answer_by,
                                                                   Clock::time_point now) {
  if (owner_.empty() && last_answer_ == Clock::time_point{}) last_step_ = k;
  return wait_until(answer_by, now);
}

std::optional<ControllerArbiter::Outcome> ControllerArbiter::take_answers(const Loop& loop,
                                                                          std::uint64_t k) {
  // Answers first: one that arrived before its writer died is still the owner's answer.
  while (std::optional<IncomingAnswer> a = loop.next_answer()) {
    const Decision d = consider(*a, k);
    if (d.new_owner) loop.claimed(owner_);
    if (d.verdict == Verdict::kStale) continue;
    if (d.verdict == Verdict::kRefuse) {
      loop.refuse(a->header, d.reason);
      continue;
    }
    if (!loop.apply(a->body.value())) {
      loop.refuse(a->header, "values: expected four finite numbers");
      continue;
    }
    answered(k, loop.now());
    return Outcome::kAnswered;
  }
  // The transport saw the owner's writer go: no answer can come, so no need to wait for the
  // count or the timeout.
  if (!owner_.empty() && loop.owner_gone && loop.owner_gone() &&
      !(loop.recovering && loop.recovering()))
    return fall_back(Cause::kWriterGone, k);
  return std::nullopt;
}

ControllerArbiter::Outcome ControllerArbiter::give_up_wait(const Loop& loop, std::uint64_t k,
                                                           bool stopping) {
  if (stopping) return Outcome::kNoAnswer;
  if (loop.recovering && loop.recovering()) return Outcome::kNoAnswer;
  // Not answered within the budget. This exchange point is one more publish period of
  // silence: the owner's last answer was at most `watchdog_periods` of them ago, or it trips.
  if (!owner_.empty() && ++silent_periods_ >= s_.watchdog_periods)
    return fall_back(Cause::kSilent, k);
  if (loop.now() - last_answer_ >= s_.timeout) return fall_back(Cause::kTimeout, k);
  return Outcome::kNoAnswer;
}

ControllerArbiter::Outcome ControllerArbiter::await(const Loop& loop, std::uint64_t k,
                                                    Clock::time_point answer_by) {
  const auto give_up = begin_wait(k, answer_by, loop.now());
  for (;;) {
    if (const std::optional<Outcome> o = take_answers(loop, k)) return *o;
    if (loop.stopping && loop.stopping()) return give_up_wait(loop, k, true);
    const auto now = loop.now();
    if (now >= give_up) break;
    loop.wait(std::min<Clock::duration>(give_up - now, std::chrono::milliseconds(100)));
  }
  return give_up_wait(loop, k, false);
}

}  // namespace suspftc
