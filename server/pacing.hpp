#pragma once
// Realtime pacing of the sampled loop, with an injectable clock (the unit tests drive a fake
// one; suspd the steady clock).
//
// Deadlines are absolute: deadline(k) = base + (k - base_step) * Ts / rtf, measured from a base
// that moves only when the pace, the rate or the pause state changes (rebase), so a late
// sample does not push the later ones back. Every sample waits for its deadline; lateness is
// counted at the exchange points, the published samples, the only ones seen from outside:
// late at all, and an overrun when more than one publish period late. 100 ms behind (a
// debugger, a stalled machine), the clock re-bases instead of racing to catch up.
//
// Each published sample's daemon-side lateness (the instant the loop hands it to the writer,
// against its deadline) goes into a fixed histogram: p50, p99 and max for the final summary.
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>

namespace suspftc {

class PaceClock {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  using duration = std::chrono::steady_clock::duration;
  virtual ~PaceClock() = default;
  virtual time_point now() const = 0;
  // Sleeps until t; false when woken before it (a command arrived, the daemon stops).
  virtual bool sleep_until(time_point t) = 0;
};

// The steady clock; its sleeps wait in `wait_until` when given (which returns false when
// woken before its deadline: suspd's loop waits on its mailbox, so that commands and a stop
// end a paced wait, which at 1e-3 real time lasts 0.1 s a sample), otherwise they cannot be
// woken.
class SteadyPaceClock final : public PaceClock {
 public:
  using Wait = std::function<bool(time_point)>;
  SteadyPaceClock() = default;
  explicit SteadyPaceClock(Wait wait_until) : wait_until_(std::move(wait_until)) {}
  time_point now() const override;
  bool sleep_until(time_point t) override;

 private:
  Wait wait_until_;
};

// t + seconds, saturated at the clock's ends instead of overflowing its 64-bit nanoseconds
// (292 years; at a real-time factor of 1e-14 one sample's deadline was past that and wrapped
// into the past, and the loop ran flat out counting overruns). NaN saturates at the far end.
PaceClock::time_point saturated_add(PaceClock::time_point t, double seconds);

// Durations from 0 to 10 s with 1 % resolution or better (1 us bins below 1 ms, 10 us bins to
// 10 ms, ... 10 ms bins to 10 s), longer ones in one overflow bin; the maximum is exact.
// Fixed size: recording allocates nothing.
class LatencyHistogram {
 public:
  void record(std::chrono::nanoseconds d);
  std::uint64_t count() const { return count_; }
  // The upper edge of the bin holding the p-quantile (0 < p <= 1), capped at the maximum;
  // 0 when empty.
  std::chrono::nanoseconds quantile(double p) const;
  std::chrono::nanoseconds max() const { return max_; }

 private:
  static constexpr int kFirst = 1000;  // [0, 1 ms) in 1 us bins
  static constexpr int kDecade = 900;  // each later decade [a, 10a) in bins of a / 100
  static constexpr int kDecades = 4;   // 1 ms .. 10 s
  static std::size_t bin_of(std::int64_t ns);
  static std::int64_t upper_edge_ns(std::size_t bin);
  std::array<std::uint64_t, kFirst + kDecades * kDecade + 1> bins_{};
  std::uint64_t count_ = 0;
  std::chrono::nanoseconds max_{0};
};

// p50, p99 and max of a histogram [us], for the summary line.
struct LatenessSummary {
  std::uint64_t samples = 0;
  double p50_us = 0.0, p99_us = 0.0, max_us = 0.0;
};
LatenessSummary summarize(const LatencyHistogram& h);

// Every how many samples one is published (an exchange point) at `rate_hz` (none: every
// sample). Throws std::invalid_argument unless the sample rate is a whole multiple of it.
std::uint64_t publish_stride(std::optional<double> rate_hz, double sample_period_s);

// The measured real-time factor: sim seconds per wall second between two updates.
class RtfMeter {
 public:
  using time_point = PaceClock::time_point;
  void start(time_point now, double sim_s) { wall_mark_ = now, sim_mark_ = sim_s; }
  double update(time_point now, double sim_s);  // returns the new value (or the last, at once)
  double value() const { return value_; }

 private:
  time_point wall_mark_{};
  double sim_mark_ = 0.0, value_ = 0.0;
};

class Pacer {
 public:
  using time_point = PaceClock::time_point;
  using duration = PaceClock::duration;
  Pacer(PaceClock& clock, double sample_period_s, std::uint64_t publish_every);

  // Deadlines from now for `step` on, at real-time factor rtf.
  void rebase(std::uint64_t step, double rtf);
  // A new run (after a reset): rebase, and the counters and the lateness start from zero.
  void restart(std::uint64_t step, double rtf);
  time_point deadline(std::uint64_t step) const;
  duration publish_period() const;
  // Half a publish period: how long an external controller's answer may take from the moment
  // the state went out (the other half is for the samples up to the next exchange point, so
  // that a late answer does not make it late too).
  duration answer_budget() const { return publish_period() / 2; }

  // Sleeps until sample `step`'s deadline, or, when already past it, counts the lateness of an
  // exchange point (late, overrun) and re-bases when 100 ms behind. False: the sleep was woken
  // before the deadline (the caller handles what woke it, then calls again for the same step:
  // the deadline is on the same timeline, so pacing resumes where it was).
  bool pace_to(std::uint64_t step, bool exchange);
  // Published sample `step` went out now: records its lateness against its deadline.
  void published(std::uint64_t step);

  double rtf() const { return rtf_; }
  std::uint64_t overruns() const { return overruns_; }
  std::uint64_t late_samples() const { return late_samples_; }
  std::uint64_t rebases() const { return rebases_; }  // the 100 ms catch-up re-bases
  const LatencyHistogram& lateness() const { return lateness_; }

 private:
  PaceClock& clock_;
  double sample_period_s_;
  std::uint64_t publish_every_;
  double rtf_ = 1.0;
  time_point base_time_{};
  std::uint64_t base_step_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t late_samples_ = 0;
  std::uint64_t rebases_ = 0;
  LatencyHistogram lateness_;
};

}  // namespace suspftc
