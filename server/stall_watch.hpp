#pragma once
// Stalls of the daemon itself (SIGSTOP, a debugger, a machine that did not schedule it), told
// apart from a controller's silence. Every thread of a stopped process stops, so a heartbeat
// thread that beats every kBeat sees a stall as one long gap between two beats. The attentive
// clock is the steady clock less those gaps (beyond kTolerance each): it stands still while
// the process cannot run. The arbiter measures a controller's silence on it, so that the
// seconds the server itself was stopped are not blamed on the controller: after a SIGCONT the
// controller gets its whole --controller-timeout again, counted from the server's resumption.
#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <thread>

namespace suspftc {

// The arithmetic, on any clock (the unit tests drive it by hand).
class StallMeter {
 public:
  using Clock = std::chrono::steady_clock;
  // Gaps up to this long are the beat's own period and the scheduler's slack, not a stall.
  static constexpr Clock::duration kTolerance = std::chrono::milliseconds(50);
  explicit StallMeter(Clock::time_point start) : last_beat_(start) {}
  void beat(Clock::time_point now);
  // `now` less every stall so far, the one under way included (a gap since the last beat
  // longer than kTolerance): continuous, and never decreasing for a non-decreasing `now`.
  Clock::time_point attentive(Clock::time_point now) const;
  Clock::duration stalled(Clock::time_point now) const { return now - attentive(now); }
  // A stall is under way, or one ended less than `grace` ago. Right after one the transport
  // has not yet heard the peers again (Cyclone checked the controller's 250 ms liveliness
  // lease before reading the packets that had waited, and declared its writer lost).
  bool recovering(Clock::time_point now, Clock::duration grace) const;

 private:
  Clock::time_point last_beat_;
  Clock::duration stalled_{};
  std::optional<Clock::time_point> last_stall_end_;
};

// The process's heartbeat thread (one, however many vehicles), started at the first use.
class StallWatch {
 public:
  using Clock = StallMeter::Clock;
  static constexpr Clock::duration kBeat = std::chrono::milliseconds(10);
  static StallWatch& instance();
  Clock::time_point attentive_now() const;
  // StallMeter::recovering, now, with kGrace.
  static constexpr Clock::duration kGrace = std::chrono::seconds(1);
  bool recovering() const;
  ~StallWatch();

 private:
  StallWatch();
  mutable std::mutex m_;
  StallMeter meter_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace suspftc
