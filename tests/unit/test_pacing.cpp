// The daemon's realtime pacing (server/pacing.hpp) on a fake clock: absolute deadlines,
// lateness and overruns counted at the exchange points only, the 100 ms re-base, and the
// lateness histogram of the published samples.
#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <stdexcept>
#include <vector>

#include "pacing.hpp"
#include "stall_watch.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;

// Time moves only when the test moves it, or when the pacer sleeps.
class FakeClock final : public PaceClock {
 public:
  time_point now() const override { return now_; }
  bool sleep_until(time_point t) override {
    sleeps.push_back(t);
    if (wake_at && *wake_at < t) {
      // Woken before the deadline (a command): time moves to the wake-up only.
      now_ = std::max(now_, *wake_at);
      wake_at.reset();
      return false;
    }
    if (t > now_) now_ = t;
    return true;
  }
  std::optional<time_point> wake_at;  // the next sleep is woken at this instant
  void advance(duration d) { now_ += d; }
  std::vector<time_point> sleeps;

 private:
  time_point now_{std::chrono::seconds(1000)};
};

TEST(Pacing, DeadlinesAreAbsoluteFromTheBaseAtTheRealTimeFactor) {
  FakeClock clock;
  Pacer p(clock, 1e-4, 10);
  const auto t0 = clock.now();
  p.rebase(500, 2.0);  // twice real time: 50 us a sample
  EXPECT_EQ(p.deadline(500), t0);
  EXPECT_EQ(p.deadline(600), t0 + 5ms);
  EXPECT_EQ(p.publish_period(), 500us);
  EXPECT_EQ(p.answer_budget(), 250us);
  // On time: it sleeps until the deadline and counts nothing.
  p.pace_to(501, true);
  ASSERT_EQ(clock.sleeps.size(), 1u);
  EXPECT_EQ(clock.sleeps.back(), t0 + 50us);
  // A late sample does not push the later ones back.
  clock.advance(120us);  // now 170 us after the base; sample 502 was due at 100 us
  p.pace_to(502, false);
  EXPECT_EQ(clock.sleeps.size(), 1u) << "a late sample must not sleep";
  p.pace_to(504, false);
  EXPECT_EQ(clock.sleeps.back(), t0 + 200us);
  EXPECT_EQ(p.late_samples(), 0u) << "only exchange points are counted";
}

TEST(Pacing, LatenessIsCountedAtExchangePointsAndOverrunsPastAPublishPeriod) {
  FakeClock clock;
  Pacer p(clock, 1e-4, 10);  // publish every 10th sample: a publish period of 1 ms
  const auto t0 = clock.now();
  p.rebase(0, 1.0);
  clock.advance(10ms + 300us);  // sample 100 is 300 us late: late, not an overrun
  p.pace_to(100, true);
  EXPECT_EQ(p.late_samples(), 1u);
  EXPECT_EQ(p.overruns(), 0u);
  clock.advance(2ms);  // sample 110 (due at 11 ms) at 12.3 ms: more than a period late
  p.pace_to(110, true);
  EXPECT_EQ(p.late_samples(), 2u);
  EXPECT_EQ(p.overruns(), 1u);
  EXPECT_EQ(p.rebases(), 0u);
  EXPECT_EQ(p.deadline(0), t0);
}

TEST(Pacing, FarBehindItRebasesInsteadOfRacingToCatchUp) {
  FakeClock clock;
  Pacer p(clock, 1e-4, 1);
  p.rebase(0, 1.0);
  clock.advance(150ms);  // a debugger, a stalled machine
  p.pace_to(10, true);
  EXPECT_EQ(p.rebases(), 1u);
  EXPECT_EQ(p.overruns(), 1u);
  EXPECT_EQ(p.deadline(10), clock.now());
  p.pace_to(11, true);  // the next one is due a period later again
  EXPECT_EQ(clock.sleeps.back(), p.deadline(11));
  EXPECT_EQ(p.late_samples(), 1u);
}

TEST(Pacing, ThePublishedSamplesLatenessGivesP50P99AndMax) {
  FakeClock clock;
  Pacer p(clock, 1e-3, 1);
  p.rebase(0, 1.0);
  // 1000 published samples: 980 handed over 20 us after their deadline, 19 after 400 us and
  // one 7 ms late.
  for (std::uint64_t k = 0; k < 1000; ++k) {
    p.pace_to(k, true);
    const auto late = k == 500 ? 7000us : (k % 50 == 7 ? 400us : 20us);
    clock.advance(late);
    p.published(k);
    clock.advance(-late);
  }
  const LatencyHistogram& h = p.lateness();
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.quantile(0.5), 21us);  // the upper edge of its 1 us bin
  EXPECT_EQ(h.quantile(0.99), 401us);
  EXPECT_EQ(h.max(), 7ms);
  EXPECT_EQ(h.quantile(1.0), 7ms);
}

TEST(Pacing, TheHistogramKeepsOnePercentAcrossDecades) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0ns);
  h.record(-5us);  // early: counted as on time
  EXPECT_EQ(h.quantile(1.0), 0ns);
  for (std::chrono::nanoseconds d :
       std::vector<std::chrono::nanoseconds>{999us, 1500us, 25ms, 730ms, 9s, 30s}) {
    LatencyHistogram one;
    one.record(d);
    one.record(0us);
    const auto q = one.quantile(0.75);
    EXPECT_GE(q, d);
    EXPECT_LE(q, d + d / 100 + 1us) << d.count();
  }
}

TEST(Pacing, ThePublishStrideDividesTheSampleRate) {
  EXPECT_EQ(publish_stride(std::nullopt, 1e-4), 1u);
  EXPECT_EQ(publish_stride(1000.0, 1e-4), 10u);
  EXPECT_EQ(publish_stride(10000.0, 1e-4), 1u);
  try {
    publish_stride(3000.0, 1e-4);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "--publish-rate 3000 Hz: expected the sample rate 10000 Hz divided by a whole "
                 "number");
  }
  EXPECT_THROW(publish_stride(20000.0, 1e-4), std::invalid_argument);
}

TEST(Pacing, DeadlinesSaturateInsteadOfOverflowingAtATinyRealTimeFactor) {
  // At 1e-15 real time one 0.1 ms sample lasts 1e11 s, past the clock's 292 years of 64-bit
  // nanoseconds: the deadline had wrapped into the past, and the loop ran flat out counting
  // an overrun at every exchange point (40 000 a second at 1e-14).
  FakeClock clock;
  Pacer p(clock, 1e-4, 1);
  p.rebase(0, 1e-15);
  EXPECT_GT(p.deadline(1), clock.now());
  EXPECT_EQ(p.deadline(1), PaceClock::time_point::max());
  EXPECT_GT(p.publish_period(), std::chrono::hours(24 * 365));
  // NaN saturates too, and so does the other end.
  EXPECT_EQ(saturated_add(clock.now(), std::numeric_limits<double>::quiet_NaN()),
            PaceClock::time_point::max());
  EXPECT_EQ(saturated_add(clock.now(), -1e300), PaceClock::time_point::min());
  EXPECT_EQ(saturated_add(clock.now(), 0.25), clock.now() + 250ms);
  // The sleep is until the far end: nothing counted late.
  EXPECT_TRUE(p.pace_to(1, true));
  EXPECT_EQ(clock.sleeps.back(), PaceClock::time_point::max());
  EXPECT_EQ(p.late_samples(), 0u);
  EXPECT_EQ(p.overruns(), 0u);
  // A normal factor keeps its exact deadlines (the 1e-3 floor: 0.1 s a sample).
  FakeClock other;
  Pacer q(other, 1e-4, 1);
  q.rebase(1, 1e-3);
  EXPECT_EQ(q.deadline(11), other.now() + 1s);
}

TEST(Pacing, AWaitWokenEarlyResumesAgainstTheSameDeadline) {
  // A command wakes the paced wait: pace_to says so, counts nothing, and the next call for
  // the same sample waits for the same deadline (the timeline did not move).
  FakeClock clock;
  Pacer p(clock, 1e-4, 1);
  const auto t0 = clock.now();
  p.rebase(0, 1e-3);  // 0.1 s a sample
  clock.wake_at = t0 + 30ms;
  EXPECT_FALSE(p.pace_to(1, true));
  EXPECT_EQ(clock.now(), t0 + 30ms);
  EXPECT_TRUE(p.pace_to(1, true));
  EXPECT_EQ(clock.sleeps.back(), t0 + 100ms);
  EXPECT_EQ(clock.now(), t0 + 100ms);
  EXPECT_EQ(p.late_samples(), 0u);
  // Woken, then late when it comes back (the command took long): counted once, as lateness.
  clock.wake_at = t0 + 150ms;
  EXPECT_FALSE(p.pace_to(2, true));
  clock.advance(60ms);  // now 210 ms: sample 2 was due at 200 ms
  EXPECT_TRUE(p.pace_to(2, true));
  EXPECT_EQ(p.late_samples(), 1u);
}

TEST(Pacing, ThePublishStrideIsBoundedSoTinyRatesAreRefusedNotZero) {
  // 1e-20 Hz made a stride of 1e24 samples, converted to 0: the loop's `step % stride` died
  // of SIGFPE. A rate below one sample in a billion is refused, naming the range.
  try {
    publish_stride(1e-20, 1e-4);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "--publish-rate 1e-20 Hz: expected a rate from 1e-05 Hz (one sample in "
                 "1000000000) to the sample rate 10000 Hz");
  }
  EXPECT_THROW(publish_stride(1000.0, 1e-30), std::invalid_argument);
  EXPECT_THROW(publish_stride(std::numeric_limits<double>::quiet_NaN(), 1e-4),
               std::invalid_argument);
  EXPECT_THROW(publish_stride(std::numeric_limits<double>::infinity(), 1e-4),
               std::invalid_argument);
  EXPECT_EQ(publish_stride(1e-5, 1e-4), 1'000'000'000u);
}

TEST(StallMeter, TheAttentiveClockStandsStillWhileTheProcessIsStopped) {
  // A heartbeat every 10 ms; a gap of 2.5 s between two beats is a stall (SIGSTOP): the
  // attentive clock loses it, less the 50 ms tolerance, and a controller's silence measured
  // on it does not grow while the daemon could not listen.
  const StallMeter::Clock::time_point t0{std::chrono::seconds(50)};
  StallMeter m(t0);
  m.beat(t0 + 10ms);
  m.beat(t0 + 20ms);
  EXPECT_EQ(m.attentive(t0 + 25ms), t0 + 25ms) << "no stall yet";
  EXPECT_FALSE(m.recovering(t0 + 25ms, 1s));
  // Stopped from 20 ms on; before the next beat runs the stall is already counted.
  const auto during = m.attentive(t0 + 1s);
  EXPECT_EQ(during, t0 + 70ms);
  EXPECT_TRUE(m.recovering(t0 + 1s, 1s));
  EXPECT_EQ(m.attentive(t0 + 2520ms), t0 + 70ms) << "it stands still";
  m.beat(t0 + 2520ms);
  EXPECT_EQ(m.attentive(t0 + 2520ms), t0 + 70ms) << "continuous across the beat";
  EXPECT_EQ(m.attentive(t0 + 2530ms), t0 + 80ms) << "and runs again";
  EXPECT_EQ(m.stalled(t0 + 2530ms), 2450ms);
  EXPECT_TRUE(m.recovering(t0 + 3s, 1s)) << "within the grace after the stall";
  for (auto t = t0 + 2530ms; t <= t0 + 3530ms; t += 10ms) m.beat(t);
  EXPECT_FALSE(m.recovering(t0 + 3535ms, 1s)) << "a second of beats later";
  EXPECT_EQ(m.stalled(t0 + 3535ms), 2450ms);
}

TEST(Pacing, TheRtfMeterIsSimTimePerWallTimeBetweenUpdates) {
  RtfMeter m;
  const PaceClock::time_point t0{std::chrono::seconds(5)};
  m.start(t0, 1.0);
  EXPECT_EQ(m.update(t0, 2.0), 0.0) << "no wall time yet: the last value";
  EXPECT_DOUBLE_EQ(m.update(t0 + 500ms, 1.25), 0.5);
  EXPECT_DOUBLE_EQ(m.update(t0 + 600ms, 1.45), 2.0);
}

}  // namespace
}  // namespace suspftc
