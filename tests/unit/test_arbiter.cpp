// The external-controller arbiter (server/arbiter.hpp) without DDS: the first controller to
// answer owns the vehicle, another is refused with a reason, stale answers are dropped and
// counted, answers that cannot be used are refused, and silence means fallback.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <vector>

#include "arbiter.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using Verdict = ControllerArbiter::Verdict;
using Clock = ControllerArbiter::Clock;

IncomingAnswer answer(const std::string& controller, std::uint64_t step, double u = 0.0) {
  ExternalCommand c;
  c.value.setConstant(u);
  return {{"car1", controller, step}, c};
}

TEST(Arbiter, TheFirstControllerOwnsTheVehicleAndASecondIsRefused) {
  ControllerArbiter a(1s);
  auto d = a.consider(answer("first", 10), 10);
  EXPECT_EQ(d.verdict, Verdict::kApply);
  EXPECT_TRUE(d.new_owner);
  EXPECT_EQ(a.owner(), "first");
  d = a.consider(answer("second", 10), 10);
  EXPECT_EQ(d.verdict, Verdict::kRefuse);
  EXPECT_FALSE(d.new_owner);
  EXPECT_EQ(d.reason,
            "vehicle 'car1' is driven by controller 'first'; one external controller at a time");
  EXPECT_EQ(a.consider(answer("first", 11), 11).verdict, Verdict::kApply);
}

TEST(Arbiter, StaleAnswersAreCountedAndUnusableOnesRefusedWithAReason) {
  ControllerArbiter a(1s);
  EXPECT_EQ(a.consider(answer("c", 9), 10).verdict, Verdict::kStale);
  EXPECT_EQ(a.stale(), 1u);
  auto d = a.consider(answer("c", 12), 10);
  EXPECT_EQ(d.verdict, Verdict::kRefuse);
  EXPECT_EQ(d.reason, "step 12: the current sample is 10");
  d = a.consider(answer("c", 10, std::nan("")), 10);
  EXPECT_EQ(d.verdict, Verdict::kRefuse);
  EXPECT_EQ(d.reason, "values: expected four finite numbers");
  IncomingAnswer bad{{"car1", "c", 10}, Malformed{"level 7: expected 0 (valve) or 1 (force)"}};
  d = a.consider(bad, 10);
  EXPECT_EQ(d.verdict, Verdict::kRefuse);
  EXPECT_EQ(d.reason, "level 7: expected 0 (valve) or 1 (force)");
  // A stale answer is stale whatever it holds.
  bad.header.step = 3;
  EXPECT_EQ(a.consider(bad, 10).verdict, Verdict::kStale);
}

TEST(Arbiter, SilenceForTheTimeoutMeansFallbackAndReleasesTheVehicle) {
  ControllerArbiter a(200ms);
  const Clock::time_point t0{std::chrono::seconds(50)};
  // Nobody drives yet: the first wait starts the silence clock.
  EXPECT_EQ(a.wait_until(Clock::time_point::max(), t0), t0 + 200ms);
  EXPECT_FALSE(a.fall_back_if_silent(t0 + 199ms));
  EXPECT_TRUE(a.fall_back_if_silent(t0 + 200ms));
  EXPECT_EQ(a.fallbacks(), 1u);
  // A controller answers: the clock runs from its last answer; the budget may end sooner.
  ASSERT_EQ(a.consider(answer("c", 5), 5).verdict, Verdict::kApply);
  a.answered(t0 + 1s);
  EXPECT_EQ(a.wait_until(t0 + 1s + 50us, t0 + 1s), t0 + 1s + 50us);
  EXPECT_EQ(a.wait_until(Clock::time_point::max(), t0 + 1s + 100ms), t0 + 1s + 200ms);
  EXPECT_FALSE(a.fall_back_if_silent(t0 + 1s + 150ms));
  EXPECT_TRUE(a.fall_back_if_silent(t0 + 1s + 250ms));
  EXPECT_EQ(a.fallbacks(), 2u);
  EXPECT_TRUE(a.owner().empty()) << "after a fallback another controller may take over";
  EXPECT_TRUE(a.consider(answer("other", 6), 6).new_owner);
}

// The wait for an answer, against a fake loop: time moves only in wait().
struct FakeLoop {
  Clock::time_point t{std::chrono::seconds(100)};
  std::deque<IncomingAnswer> inbox;
  std::vector<std::string> refusals, owners;
  std::vector<ExternalCommand> applied;
  bool accept = true;
  ControllerArbiter::Loop loop() {
    return {[this]() -> std::optional<IncomingAnswer> {
              if (inbox.empty()) return std::nullopt;
              IncomingAnswer a = inbox.front();
              inbox.pop_front();
              return a;
            },
            [this](Clock::duration d) { t += d; },
            [this] { return t; },
            [this](const ExternalCommand& c) {
              applied.push_back(c);
              return accept;
            },
            [this](const AnswerHeader& h, const std::string& reason) {
              refusals.push_back(h.controller_id + ": " + reason);
            },
            [this](const std::string& owner) { owners.push_back(owner); }};
  }
};

TEST(Arbiter, AwaitAppliesTheOwnersAnswerAndRefusesTheRest) {
  ControllerArbiter a(1s);
  FakeLoop f;
  f.inbox = {answer("first", 3), answer("first", 4), answer("intruder", 5),
             answer("first", 5, 0.2)};
  EXPECT_EQ(a.await(f.loop(), 5, Clock::time_point::max()), ControllerArbiter::Outcome::kAnswered);
  EXPECT_EQ(f.owners, std::vector<std::string>{"first"});
  EXPECT_EQ(a.stale(), 2u);
  ASSERT_EQ(f.refusals.size(), 1u);
  EXPECT_EQ(f.refusals[0].rfind("intruder: vehicle 'car1' is driven by controller 'first'", 0), 0u);
  ASSERT_EQ(f.applied.size(), 1u);
  EXPECT_EQ(f.applied[0].value[0], 0.2);
}

TEST(Arbiter, AwaitHoldsWithinTheBudgetAndFallsBackAfterTheTimeout) {
  ControllerArbiter a(300ms);
  FakeLoop f;
  f.inbox = {answer("c", 1)};
  ASSERT_EQ(a.await(f.loop(), 1, Clock::time_point::max()), ControllerArbiter::Outcome::kAnswered);
  // Realtime: nothing within a 0.5 ms budget, the controller not silent for long: hold.
  const auto before = f.t;
  EXPECT_EQ(a.await(f.loop(), 2, f.t + 500us), ControllerArbiter::Outcome::kNoAnswer);
  EXPECT_EQ(f.t, before + 500us);
  // Lockstep: no budget, only the timeout: it waits (in slices of at most 100 ms) and falls back.
  EXPECT_EQ(a.await(f.loop(), 3, Clock::time_point::max()), ControllerArbiter::Outcome::kFallback);
  EXPECT_EQ(f.t, before + 300ms);
  EXPECT_EQ(a.fallbacks(), 1u);
  // The simulation may still refuse an answer: refused with the reason, and it goes on waiting.
  f.accept = false;
  f.inbox = {answer("c", 4)};
  EXPECT_EQ(a.await(f.loop(), 4, f.t + 1ms), ControllerArbiter::Outcome::kNoAnswer);
  EXPECT_EQ(f.refusals.back(), "c: values: expected four finite numbers");
}

}  // namespace
}  // namespace suspftc
