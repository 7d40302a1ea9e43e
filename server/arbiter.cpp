#include "arbiter.hpp"

#include <fmt/format.h>

#include <algorithm>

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

ControllerArbiter::Clock::time_point ControllerArbiter::wait_until(Clock::time_point answer_by,
                                                                   Clock::time_point now) {
  if (owner_.empty() && last_answer_ == Clock::time_point{}) last_answer_ = now;
  return std::min(last_answer_ + timeout_, answer_by);
}

bool ControllerArbiter::fall_back_if_silent(Clock::time_point now) {
  if (now - last_answer_ < timeout_) return false;
  ++fallbacks_;
  owner_.clear();
  last_answer_ = {};
  return true;
}

ControllerArbiter::Outcome ControllerArbiter::await(const Loop& loop, std::uint64_t k,
                                                    Clock::time_point answer_by) {
  const auto give_up = wait_until(answer_by, loop.now());
  for (;;) {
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
      answered(loop.now());
      return Outcome::kAnswered;
    }
    const auto now = loop.now();
    if (now >= give_up) break;
    loop.wait(std::min<Clock::duration>(give_up - now, std::chrono::milliseconds(100)));
  }
  return fall_back_if_silent(loop.now()) ? Outcome::kFallback : Outcome::kNoAnswer;
}

}  // namespace suspftc
