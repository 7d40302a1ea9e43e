// The external-controller arbiter (server/arbiter.hpp) without DDS: the first controller to
// answer owns the vehicle, another is refused with a reason, stale answers are dropped and
// counted, answers that cannot be used are refused, and silence means fallback. The watchdog:
// silence counted in publish periods at the exchange points (simulation time), a writer that
// is gone, the texts of a trip and of the refusals after it.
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
  a.answered(5, t0 + 1s);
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
  bool gone = false;      // the owner's writer, as the transport would report it
  bool stopping = false;  // the daemon's signal flag
  int waits = 0;
  ControllerArbiter::Loop loop() {
    return {[this]() -> std::optional<IncomingAnswer> {
              if (inbox.empty()) return std::nullopt;
              IncomingAnswer a = inbox.front();
              inbox.pop_front();
              return a;
            },
            [this](Clock::duration d) {
              t += d;
              ++waits;
            },
            [this] { return t; },
            [this](const ExternalCommand& c) {
              applied.push_back(c);
              return accept;
            },
            [this](const AnswerHeader& h, const std::string& reason) {
              refusals.push_back(h.controller_id + ": " + reason);
            },
            [this](const std::string& owner) { owners.push_back(owner); },
            [this] { return gone; },
            [this] { return stopping; }};
  }
};

TEST(Arbiter, AStoppingDaemonEndsTheWaitAtOnceWithoutCountingTheSilence) {
  ControllerArbiter a(30s);
  FakeLoop f;
  f.inbox = {answer("c", 1)};
  ASSERT_EQ(a.await(f.loop(), 1, Clock::time_point::max()), ControllerArbiter::Outcome::kAnswered);
  f.stopping = true;
  const auto t0 = f.t;
  EXPECT_EQ(a.await(f.loop(), 2, Clock::time_point::max()), ControllerArbiter::Outcome::kNoAnswer);
  EXPECT_EQ(f.t, t0) << "it waited";
  EXPECT_EQ(f.waits, 0);
  EXPECT_EQ(a.fallbacks(), 0u);
  EXPECT_EQ(a.owner(), "c");
}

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

// The wait in parts, as suspd's lockstep runs it: whichever thread holds the vehicle calls
// take_answers at each arrival, and the loop thread gives up at the time begin_wait gave.
TEST(Arbiter, TheWaitInPartsDecidesAsAwaitDoes) {
  ControllerArbiter a(300ms);
  FakeLoop f;
  // Nobody drives: the silence clock starts at the first wait.
  const auto give_up = a.begin_wait(7, Clock::time_point::max(), f.t);
  EXPECT_EQ(give_up, f.t + 300ms);
  EXPECT_FALSE(a.take_answers(f.loop(), 7)) << "no answer yet";
  // A stale answer and an intruder's are not the answer: still waiting.
  f.inbox = {answer("c", 6), answer("c", 7, 0.3), answer("intruder", 7)};
  EXPECT_EQ(a.take_answers(f.loop(), 7), std::optional(ControllerArbiter::Outcome::kAnswered));
  EXPECT_EQ(a.owner(), "c");
  ASSERT_EQ(f.applied.size(), 1u);
  EXPECT_EQ(f.applied[0].value[0], 0.3);
  // The intruder's answer waits for the next sample, and is refused there.
  a.begin_wait(8, Clock::time_point::max(), f.t);
  EXPECT_FALSE(a.take_answers(f.loop(), 8));
  ASSERT_EQ(f.refusals.size(), 1u);
  EXPECT_EQ(f.refusals[0].rfind("intruder: vehicle 'car1' is driven by controller 'c'", 0), 0u);
  // The owner's writer gone: the next arrival (or the loop's next look) trips at once.
  f.gone = true;
  EXPECT_EQ(a.take_answers(f.loop(), 8), std::optional(ControllerArbiter::Outcome::kFallback));
  EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kWriterGone);
  // A stopping daemon: no answer, the silence not counted. Past the give-up time: the timeout.
  f.gone = false;
  EXPECT_EQ(a.give_up_wait(f.loop(), 9, true), ControllerArbiter::Outcome::kNoAnswer);
  EXPECT_EQ(a.fallbacks(), 1u);
  const auto t9 = a.begin_wait(9, Clock::time_point::max(), f.t);
  f.t = t9;
  EXPECT_EQ(a.give_up_wait(f.loop(), 9, false), ControllerArbiter::Outcome::kFallback);
  EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kTimeout);
  EXPECT_EQ(a.fallbacks(), 2u);
}

// 10 samples per publish period, 3 periods, a 1 ms sample (so the times print as t = 0.xxx).
ControllerArbiter::Settings watchdog(int periods = 3, Clock::duration timeout = 1s) {
  return {timeout, periods, 10, 1e-3, "car1"};
}
using Outcome = ControllerArbiter::Outcome;

// The realtime loop at the exchange points k = 10, 20, ...: each waits a 0.5 ms budget.
Outcome exchange(ControllerArbiter& a, FakeLoop& f, std::uint64_t k) {
  return a.await(f.loop(), k, f.t + 500us);
}

TEST(Watchdog, TripsAtExactlyTheConfiguredPublishPeriodsOfSilenceNotBefore) {
  for (int periods : {1, 3, 5}) {
    ControllerArbiter a(watchdog(periods));
    FakeLoop f;
    f.inbox = {answer("c", 100)};
    ASSERT_EQ(exchange(a, f, 100), Outcome::kAnswered);
    // Silent from here: periods - 1 exchange points hold the last command, the next trips.
    for (int i = 1; i < periods; ++i)
      EXPECT_EQ(exchange(a, f, 100 + 10 * i), Outcome::kNoAnswer) << periods << " / " << i;
    const std::uint64_t k = 100 + 10 * static_cast<std::uint64_t>(periods);
    EXPECT_EQ(exchange(a, f, k), Outcome::kFallback) << periods;
    ASSERT_TRUE(a.last_trip());
    EXPECT_EQ(a.last_trip()->silent_since, 100u);
    EXPECT_EQ(a.last_trip()->fallback_step, k);
    EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kSilent);
    EXPECT_EQ(a.watchdog_trips(), 1u);
    EXPECT_EQ(a.fallbacks(), 1u);
    EXPECT_TRUE(a.owner().empty());
  }
}

TEST(Watchdog, AnAnswerWithinTheCountStartsItAgain) {
  ControllerArbiter a(watchdog(3));
  FakeLoop f;
  f.inbox = {answer("c", 10)};
  ASSERT_EQ(exchange(a, f, 10), Outcome::kAnswered);
  EXPECT_EQ(exchange(a, f, 20), Outcome::kNoAnswer);
  EXPECT_EQ(exchange(a, f, 30), Outcome::kNoAnswer);
  f.inbox = {answer("c", 40)};
  EXPECT_EQ(exchange(a, f, 40), Outcome::kAnswered);
  EXPECT_EQ(exchange(a, f, 50), Outcome::kNoAnswer);
  EXPECT_EQ(exchange(a, f, 60), Outcome::kNoAnswer);
  // A stale answer (to a sample already past) is no sign of a usable controller.
  f.inbox = {answer("c", 60)};
  EXPECT_EQ(exchange(a, f, 70), Outcome::kFallback);
  EXPECT_EQ(a.last_trip()->silent_since, 40u);
}

TEST(Watchdog, WallClockTimeAloneNeverTripsIt) {
  // Paused, single-stepped or slow: no exchange point, no count. Hours between exchange points
  // count as one period each (the outer bound is a separate, long timeout: none here).
  ControllerArbiter a(watchdog(3, std::chrono::hours(1000)));
  FakeLoop f;
  f.inbox = {answer("c", 10)};
  ASSERT_EQ(exchange(a, f, 10), Outcome::kAnswered);
  f.t += std::chrono::hours(5);  // paused
  f.inbox = {answer("c", 20)};
  EXPECT_EQ(exchange(a, f, 20), Outcome::kAnswered);
  for (std::uint64_t k = 30; k <= 200; k += 10) {
    f.t += std::chrono::hours(2);  // stepped one publish period at a time, slowly
    f.inbox = {answer("c", k)};
    EXPECT_EQ(exchange(a, f, k), Outcome::kAnswered) << k;
  }
  EXPECT_EQ(a.fallbacks(), 0u);
  // Lockstep: the wait has no budget; a controller that stays alive but does not answer is
  // the outer bound's, not the watchdog's: 100 ms slices of waiting, no trip.
  ControllerArbiter b(watchdog(3, 2s));
  FakeLoop g;
  g.inbox = {answer("c", 10)};
  ASSERT_EQ(b.await(g.loop(), 10, Clock::time_point::max()), Outcome::kAnswered);
  EXPECT_EQ(b.await(g.loop(), 20, Clock::time_point::max()), Outcome::kFallback);
  EXPECT_EQ(b.last_trip()->cause, ControllerArbiter::Cause::kTimeout);
  EXPECT_EQ(b.last_trip()->fallback_step, 20u);
  EXPECT_EQ(b.watchdog_trips(), 0u) << "a timeout is counted as a fallback, not a trip";
  EXPECT_EQ(b.fallbacks(), 1u);
}

TEST(Watchdog, AWriterThatIsGoneTripsAtOnceInLockstepAndInRealtime) {
  ControllerArbiter a(watchdog(3, 1s));
  FakeLoop f;
  f.inbox = {answer("c", 10)};
  ASSERT_EQ(a.await(f.loop(), 10, Clock::time_point::max()), Outcome::kAnswered);
  // Lockstep: the liveliness is lost while the loop waits for the answer to 20; the wait
  // ends at the next slice, long before the 1 s timeout.
  auto l = f.loop();
  int slices = 0;
  l.wait = [&](Clock::duration d) {
    f.t += d;
    if (++slices == 2) f.gone = true;
  };
  EXPECT_EQ(a.await(l, 20, Clock::time_point::max()), Outcome::kFallback);
  EXPECT_EQ(slices, 2);
  EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kWriterGone);
  EXPECT_EQ(a.last_trip()->silent_since, 10u);
  EXPECT_EQ(a.last_trip()->fallback_step, 20u);
  EXPECT_EQ(a.watchdog_trips(), 1u);
  // Realtime: gone before the exchange point, it trips there without waiting the budget.
  ControllerArbiter b(watchdog(3, 1s));
  FakeLoop g;
  g.inbox = {answer("c", 10)};
  ASSERT_EQ(exchange(b, g, 10), Outcome::kAnswered);
  g.gone = true;
  const auto before = g.t;
  EXPECT_EQ(exchange(b, g, 20), Outcome::kFallback);
  EXPECT_EQ(g.t, before);
  // Its last answer, queued before it died, is still taken first.
  ControllerArbiter c(watchdog(3, 1s));
  FakeLoop h;
  h.inbox = {answer("c", 10)};
  h.gone = true;
  EXPECT_EQ(exchange(c, h, 10), Outcome::kAnswered);
  EXPECT_EQ(exchange(c, h, 20), Outcome::kFallback);
}

TEST(Watchdog, NobodyDrivingIsTheTimeoutsNotTheWatchdogs) {
  ControllerArbiter a(watchdog(3, 200ms));
  FakeLoop f;
  f.gone = true;  // nothing to be gone: nobody owns the vehicle
  for (std::uint64_t k = 10; k < 100; k += 10) EXPECT_EQ(exchange(a, f, k), Outcome::kNoAnswer);
  EXPECT_EQ(a.await(f.loop(), 100, Clock::time_point::max()), Outcome::kFallback);
  EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kTimeout);
  EXPECT_EQ(a.describe(*a.last_trip()),
            "no external controller answered since step 10 (t = 0.010 s); internal smc from "
            "step 100 (t = 0.100 s)");
}

TEST(Watchdog, ATripIsDescribedAndALateAnswerRefusedWithItsReasonUntilANewHandshake) {
  ControllerArbiter a(watchdog(3));
  FakeLoop f;
  f.inbox = {answer("ctl", 4990)};
  ASSERT_EQ(exchange(a, f, 4990), Outcome::kAnswered);
  for (std::uint64_t k = 5000; k < 5020; k += 10) ASSERT_EQ(exchange(a, f, k), Outcome::kNoAnswer);
  ASSERT_EQ(exchange(a, f, 5020), Outcome::kFallback);
  EXPECT_EQ(a.describe(*a.last_trip()),
            "controller 'ctl' silent since step 4990 (t = 4.990 s); internal smc from step 5020 "
            "(t = 5.020 s)");
  // The controller comes back (it was stopped, not dead) and answers: refused, told why.
  EXPECT_EQ(a.refusal_outside_external({"car1", "ctl", 5021}),
            "answer to step 5021 too late: controller 'ctl' lost vehicle 'car1' at step 5020 "
            "(t = 5.020 s), silent since step 4990 (t = 4.990 s); the internal smc drives; ask "
            "for mode external to take over again");
  EXPECT_EQ(a.refusal_outside_external({"car1", "other", 5021}),
            "vehicle 'car1' is not in external mode; ask for mode external first");
  // A new handshake puts the vehicle in external mode again: the first answer takes it over,
  // and the count starts afresh.
  f.inbox = {answer("ctl2", 6000)};
  EXPECT_EQ(exchange(a, f, 6000), Outcome::kAnswered);
  EXPECT_EQ(f.owners.back(), "ctl2");
  EXPECT_EQ(exchange(a, f, 6010), Outcome::kNoAnswer);
  EXPECT_EQ(exchange(a, f, 6020), Outcome::kNoAnswer);
  EXPECT_EQ(exchange(a, f, 6030), Outcome::kFallback);
  EXPECT_EQ(a.watchdog_trips(), 2u);
}

TEST(Arbiter, LeavingExternalModeReleasesTheOwnerWithoutAFallback) {
  ControllerArbiter a(watchdog(3));
  FakeLoop f;
  f.inbox = {answer("first", 10)};
  ASSERT_EQ(exchange(a, f, 10), Outcome::kAnswered);
  ASSERT_EQ(a.owner(), "first");
  a.release();  // e.g. `susp mode smc`
  EXPECT_TRUE(a.owner().empty());
  EXPECT_EQ(a.fallbacks(), 0u);
  // Back in external mode, another controller's handshake claims the vehicle.
  f.inbox = {answer("second", 20)};
  EXPECT_EQ(exchange(a, f, 20), Outcome::kAnswered);
  EXPECT_EQ(a.owner(), "second");
  EXPECT_TRUE(f.refusals.empty());
}

TEST(Watchdog, TheLongestAnsweredSilenceIsCountedInPublishPeriods) {
  // What a run at a generous setting tells of the smallest one that would have held.
  ControllerArbiter a(watchdog(10));
  FakeLoop f;
  f.inbox = {answer("c", 10)};
  ASSERT_EQ(exchange(a, f, 10), Outcome::kAnswered);
  EXPECT_EQ(a.longest_silence_periods(), 0);
  for (std::uint64_t k : {20u, 30u, 40u}) ASSERT_EQ(exchange(a, f, k), Outcome::kNoAnswer);
  f.inbox = {answer("c", 50)};
  ASSERT_EQ(exchange(a, f, 50), Outcome::kAnswered);
  EXPECT_EQ(a.longest_silence_periods(), 3);
  ASSERT_EQ(exchange(a, f, 60), Outcome::kNoAnswer);
  f.inbox = {answer("c", 70)};
  ASSERT_EQ(exchange(a, f, 70), Outcome::kAnswered);
  EXPECT_EQ(a.longest_silence_periods(), 3);  // the longest, not the last
  EXPECT_EQ(a.answers_applied(), 3u);
  EXPECT_EQ(a.cause_text(ControllerArbiter::Cause::kSilent),
            "no valid answer for 10 publish periods (controller.watchdog_periods)");
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

TEST(Watchdog, RightAfterTheDaemonsOwnStallNeitherSilenceNorALostWriterIsBlamed) {
  // suspd SIGSTOPped: at SIGCONT Cyclone declared the live controller's writer lost (its lease
  // ran out while nobody read its packets) and the exchange points went unanswered while the
  // transport caught up. While the daemon recovers (stall_watch.hpp) neither counts.
  ControllerArbiter a(watchdog(3, 1s));
  FakeLoop f;
  bool recovering = true;
  auto l = f.loop();
  l.recovering = [&] { return recovering; };
  f.inbox = {answer("c", 10)};
  ASSERT_EQ(a.await(l, 10, f.t + 1ms), Outcome::kAnswered);
  f.gone = true;
  for (int i = 1; i <= 10; ++i)
    EXPECT_EQ(a.await(l, 10 + 10 * i, f.t + 1ms), Outcome::kNoAnswer) << i;
  EXPECT_EQ(a.fallbacks(), 0u);
  EXPECT_EQ(a.owner(), "c");
  // Recovered: the writer is still gone, so it trips at the next exchange point.
  recovering = false;
  EXPECT_EQ(a.await(l, 120, f.t + 1ms), Outcome::kFallback);
  EXPECT_EQ(a.last_trip()->cause, ControllerArbiter::Cause::kWriterGone);
}

}  // namespace
}  // namespace suspftc
