#pragma once
// The state stream's writer thread. On loopback without multicast Cyclone sends one packet per
// matched reader from the thread that calls dds_write: with 20 reliable recorders that was
// 20 sendmsg calls per sample, half of the daemon's CPU, and it made the paced loop fall to
// 0.7x real time (bench_service, load section). Here the loop only copies the sample into a
// preallocated ring; this thread writes it.
//
// Promises: samples go out in the order they were queued; none is dropped (a full ring makes
// the loop wait, and the wait is counted); the destructor writes what is queued before it
// returns. write_now() is for lockstep, where the loop waits for the answer anyway and a
// thread hand-off would only add latency: it drains the ring first, so order still holds.
//
// The ring is single-producer, single-consumer, on atomic indices: a push is a copy and a
// store, with no lock. The writer thread sleeps only when the ring is empty, and a push wakes
// it (a futex call) only when it sleeps and the push is urgent (realtime pacing: a subscriber
// waits for this sample) or a batch of kWakeBatch has built up; otherwise the writer's own
// timer (kIdleWait) picks the samples up. In fast pacing a wake-up per published sample cost
// a quarter of the run in the kernel (perf, --publish-rate 1000). The timer backs off (to
// kMaxIdleWait) while it finds nothing: a realtime writer, woken by every push, otherwise woke
// 1000 times a second for nothing, which a fleet of vehicles (a writer each) paid N times.
//
// Capacity 0 is the inline mode, without a thread: each sample is written on the caller's
// thread. A fleet (suspd --vehicles) uses it: a hand-off per sample and vehicle was two
// context switches each, where the many vehicles' loops already keep the cores busy.
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "suspftc/sim/sample.hpp"

namespace suspftc {

class StatePublisher {
 public:
  // Writes one sample; returns 0 on success, else the transport's error code.
  using Sink = std::function<int(const Sample&)>;
  StatePublisher(Sink sink, std::size_t capacity);
  ~StatePublisher();
  StatePublisher(const StatePublisher&) = delete;
  StatePublisher& operator=(const StatePublisher&) = delete;

  // Queues a copy; waits while the ring is full. urgent: wake the writer now if it sleeps.
  void push(const Sample& s, bool urgent = true);
  // Drains the ring, then writes s on the caller's thread.
  void write_now(const Sample& s);
  // Waits until every queued sample has been written.
  void drain();

  struct Counters {
    std::uint64_t written = 0;     // the sink returned 0
    std::uint64_t failures = 0;    // the sink failed (a reliable reader that stalls)
    std::uint64_t full_waits = 0;  // push found the ring full and waited
    int first_failure = 0;         // the first failure's code, for the log
    std::uint64_t first_failure_step = 0;
  };
  Counters counters() const;
  // The writer thread, for its scheduling (suspd --realtime-priority); in the inline mode
  // the calling thread's.
  std::thread::native_handle_type native_handle() {
    return thread_.joinable() ? thread_.native_handle() : pthread_self();
  }
  bool inline_mode() const { return ring_.empty(); }

 private:
  static constexpr std::size_t kWakeBatch = 64;
  static constexpr std::chrono::milliseconds kIdleWait{1};
  static constexpr std::chrono::milliseconds kMaxIdleWait{64};
  void run();
  void count(int rc, std::uint64_t step);  // on the thread that wrote
  void wake_writer();

  Sink sink_;
  std::vector<Sample> ring_;
  // Monotonic counts: head_ samples written out (advanced by the writer after the write),
  // tail_ samples queued (advanced by push). Slot of count n: n % ring_.size().
  std::atomic<std::uint64_t> head_{0}, tail_{0};
  std::atomic<bool> writer_sleeping_{false};
  std::atomic<int> waiters_{0};  // a push waiting on a full ring, or drain
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0}, failures_{0}, full_waits_{0};
  std::atomic<int> first_failure_{0};
  std::atomic<std::uint64_t> first_failure_step_{0};
  mutable std::mutex mutex_;  // only for the condition variables' sleeps
  bool notified_ = false;     // under mutex_: the writer's last wake-up was a notification
  std::condition_variable not_empty_, not_full_;
  std::thread thread_;
};

}  // namespace suspftc
