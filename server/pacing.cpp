#include "pacing.hpp"

#include <fmt/format.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include "suspftc/util/limits.hpp"

namespace suspftc {

PaceClock::time_point SteadyPaceClock::now() const {
  return std::chrono::steady_clock::now();
}

bool SteadyPaceClock::sleep_until(time_point t) {
  // A normal thread's timer slack is 50 us: the kernel may wake it that much after the
  // deadline to batch wakeups, which was most of the median lateness of a published sample
  // (76 us at the default slack). 1 ns asks for the deadline itself; it needs no privilege
  // and is per thread, so it is set on the thread that sleeps, once.
  thread_local const bool slack_set = prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0;
  (void)slack_set;
  if (wait_until_) return wait_until_(t);
  std::this_thread::sleep_until(t);
  return true;
}

PaceClock::time_point saturated_add(PaceClock::time_point t, double seconds) {
  using Ticks = std::chrono::duration<double, PaceClock::duration::period>;
  const double ticks =
      std::chrono::duration_cast<Ticks>(std::chrono::duration<double>(seconds)).count();
  // The room to either end, as doubles a little inside it (a double near 2^63 is only good to
  // ~1e3 ticks, and converting one that rounded past the end is undefined).
  // (In doubles: min() - t itself overflows.)
  const auto count = [](PaceClock::time_point p) {
    return static_cast<double>(p.time_since_epoch().count());
  };
  const double up = (count(PaceClock::time_point::max()) - count(t)) * (1 - 1e-9);
  const double down = (count(PaceClock::time_point::min()) - count(t)) * (1 - 1e-9);
  if (!(ticks < up)) return PaceClock::time_point::max();
  if (ticks <= down) return PaceClock::time_point::min();
  return t + PaceClock::duration(static_cast<PaceClock::duration::rep>(ticks));
}

std::size_t LatencyHistogram::bin_of(std::int64_t ns) {
  if (ns < 1'000'000) return static_cast<std::size_t>(ns / 1000);
  std::int64_t lo = 1'000'000, width = 10'000;
  std::size_t offset = kFirst;
  for (int d = 0; d < kDecades; ++d, offset += kDecade, lo *= 10, width *= 10) {
    if (ns < 10 * lo) return offset + static_cast<std::size_t>((ns - lo) / width);
  }
  return offset;  // the overflow bin
}

std::int64_t LatencyHistogram::upper_edge_ns(std::size_t bin) {
  if (bin < kFirst) return static_cast<std::int64_t>(bin + 1) * 1000;
  std::int64_t lo = 1'000'000, width = 10'000;
  std::size_t offset = kFirst;
  for (int d = 0; d < kDecades; ++d, offset += kDecade, lo *= 10, width *= 10) {
    if (bin < offset + kDecade) return lo + static_cast<std::int64_t>(bin - offset + 1) * width;
  }
  return std::numeric_limits<std::int64_t>::max();
}

void LatencyHistogram::record(std::chrono::nanoseconds d) {
  const std::int64_t ns = std::max<std::int64_t>(0, d.count());
  max_ = std::max(max_, std::chrono::nanoseconds(ns));
  ++count_;
  ++bins_[bin_of(ns)];
}

std::chrono::nanoseconds LatencyHistogram::quantile(double p) const {
  if (count_ == 0) return std::chrono::nanoseconds(0);
  // The smallest rank r with r >= p * count (at least 1).
  const double want = std::clamp(p, 0.0, 1.0) * static_cast<double>(count_);
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(want)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= rank) return std::min(max_, std::chrono::nanoseconds(upper_edge_ns(b)));
  }
  return max_;
}

LatenessSummary summarize(const LatencyHistogram& h) {
  const auto us = [](std::chrono::nanoseconds d) {
    return std::chrono::duration<double, std::micro>(d).count();
  };
  return {h.count(), us(h.quantile(0.5)), us(h.quantile(0.99)), us(h.max())};
}

std::uint64_t publish_stride(std::optional<double> rate_hz, double ts) {
  if (!rate_hz) return 1;
  const double r = *rate_hz;
  const double ratio = 1.0 / (ts * r);
  const double n = std::round(ratio);
  // The stride is checked as a double before it becomes an integer: 1e-20 Hz made a stride of
  // 1e24 samples, which converted to 0, and the loop's `step % stride` died of SIGFPE.
  const double max_n = static_cast<double>(limits::kMaxPublishStride);
  if (!std::isfinite(r) || r <= 0.0 || !std::isfinite(ratio) || n > max_n) {
    throw std::invalid_argument(fmt::format(
        "--publish-rate {} Hz: expected a rate from {} Hz (one sample in {}) to the sample rate "
        "{} Hz",
        r, 1.0 / (ts * max_n), limits::kMaxPublishStride, 1.0 / ts));
  }
  if (n < 1.0 || std::abs(ratio - n) > 1e-6 * n) {
    throw std::invalid_argument(fmt::format(
        "--publish-rate {} Hz: expected the sample rate {} Hz divided by a whole number", r,
        1.0 / ts));
  }
  return static_cast<std::uint64_t>(n);
}

double RtfMeter::update(time_point now, double sim_s) {
  const double wall = std::chrono::duration<double>(now - wall_mark_).count();
  if (wall <= 0.0) return value_;
  value_ = (sim_s - sim_mark_) / wall;
  start(now, sim_s);
  return value_;
}

Pacer::Pacer(PaceClock& clock, double sample_period_s, std::uint64_t publish_every)
    : clock_(clock), sample_period_s_(sample_period_s), publish_every_(publish_every) {
  base_time_ = clock_.now();
}

void Pacer::rebase(std::uint64_t step, double rtf) {
  base_time_ = clock_.now();
  base_step_ = step;
  rtf_ = rtf;
}

void Pacer::restart(std::uint64_t step, double rtf) {
  rebase(step, rtf);
  overruns_ = late_samples_ = rebases_ = 0;
  lateness_ = LatencyHistogram{};
}

Pacer::time_point Pacer::deadline(std::uint64_t step) const {
  const double period_s = sample_period_s_ / rtf_;
  return saturated_add(base_time_,
                       period_s * (static_cast<double>(step) - static_cast<double>(base_step_)));
}

Pacer::duration Pacer::publish_period() const {
  // Saturated too, at a quarter of the clock's range: a caller adds it to a time point.
  const time_point zero{};
  const double s = sample_period_s_ * static_cast<double>(publish_every_) / rtf_;
  return std::min(saturated_add(zero, s) - zero, PaceClock::duration::max() / 4);
}

bool Pacer::pace_to(std::uint64_t step, bool exchange) {
  // Every sample waits for its deadline, not only the published ones: sleeping in bursts
  // (the samples between two exchange points back to back, then one long sleep) measured a
  // worse period at the subscriber, p99 2.4 ms against 1.5 ms (bench_service, realtime).
  const time_point due = deadline(step);
  const time_point now = clock_.now();
  if (now <= due) return clock_.sleep_until(due);
  // Absolute deadlines absorb smaller lateness: the samples up to the next exchange point
  // run without sleeping.
  if (exchange) {
    ++late_samples_;
    if (now - due > publish_period()) ++overruns_;
  }
  if (now - due > std::chrono::milliseconds(100)) {
    ++rebases_;
    rebase(step, rtf_);
  }
  return true;
}

void Pacer::published(std::uint64_t step) {
  lateness_.record(clock_.now() - deadline(step));
}

}  // namespace suspftc
