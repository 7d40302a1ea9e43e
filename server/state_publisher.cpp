#include "state_publisher.hpp"

#include <algorithm>
#include <utility>

namespace suspftc {

StatePublisher::StatePublisher(Sink sink, std::size_t capacity)
    : sink_(std::move(sink)), ring_(capacity) {
  if (capacity > 0) thread_ = std::thread([this] { run(); });
}

StatePublisher::~StatePublisher() {
  if (!thread_.joinable()) return;  // inline: nothing is queued
  stop_.store(true);
  wake_writer();
  thread_.join();  // run() writes what is left before it returns
}

void StatePublisher::wake_writer() {
  // Under the mutex: the writer checks its predicate holding it, so the wake cannot fall
  // between its check and its sleep.
  std::lock_guard lock(mutex_);
  notified_ = true;
  not_empty_.notify_one();
}

void StatePublisher::push(const Sample& m, bool urgent) {
  if (inline_mode()) {
    count(sink_(m), m.step);
    return;
  }
  const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
  if (tail - head_.load(std::memory_order_acquire) == ring_.size()) {
    full_waits_.fetch_add(1, std::memory_order_relaxed);
    waiters_.fetch_add(1);
    wake_writer();
    std::unique_lock lock(mutex_);
    not_full_.wait(lock, [&] { return tail - head_.load() < ring_.size(); });
    waiters_.fetch_sub(1);
  }
  ring_[tail % ring_.size()] = m;
  // seq_cst store then load, against the writer's seq_cst store of writer_sleeping_ then load
  // of tail_: one of the two sees the other, so a sleeping writer is never missed.
  tail_.store(tail + 1);
  if (writer_sleeping_.load() &&
      (urgent || tail + 1 - head_.load(std::memory_order_relaxed) >= kWakeBatch)) {
    wake_writer();
  }
}

void StatePublisher::drain() {
  if (inline_mode()) return;
  // Nothing queued (lockstep's every write_now): no writer to wake. head_ moves only after
  // its sample was written, and only this thread moves tail_.
  if (head_.load() == tail_.load()) return;
  waiters_.fetch_add(1);
  wake_writer();
  std::unique_lock lock(mutex_);
  not_full_.wait(lock, [&] { return head_.load() == tail_.load(); });
  waiters_.fetch_sub(1);
}

void StatePublisher::write_now(const Sample& m) {
  drain();
  count(sink_(m), m.step);
}

StatePublisher::Counters StatePublisher::counters() const {
  Counters c;
  c.written = written_.load();
  c.failures = failures_.load();
  c.full_waits = full_waits_.load();
  c.first_failure = first_failure_.load();
  c.first_failure_step = first_failure_step_.load();
  return c;
}

void StatePublisher::count(int rc, std::uint64_t step) {
  if (rc == 0) {
    written_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // The writer thread and write_now (after a drain) never count at the same time.
  if (failures_.fetch_add(1) == 0) {
    first_failure_.store(rc);
    first_failure_step_.store(step);
  }
}

void StatePublisher::run() {
  std::chrono::nanoseconds idle_wait = kIdleWait;
  for (;;) {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load()) {
      if (stop_.load()) return;  // stopping, and everything is out
      std::unique_lock lock(mutex_);
      writer_sleeping_.store(true);
      // Woken by an urgent push, a batch, a waiter (drain, a full ring) or stop; otherwise the
      // timer collects the samples of a fast run.
      const bool found = not_empty_.wait_for(lock, idle_wait,
                                             [&] { return head != tail_.load() || stop_.load(); });
      writer_sleeping_.store(false);
      // The timer found samples (a fast run's): keep it short. It found nothing: back off.
      // Woken by a push: as it was.
      if (!found) {
        idle_wait = std::min<std::chrono::nanoseconds>(2 * idle_wait, kMaxIdleWait);
      } else if (!notified_) {
        idle_wait = kIdleWait;
      }
      notified_ = false;
      continue;
    }
    // The slot stays ours until head_ moves: push never overwrites it.
    const Sample& m = ring_[head % ring_.size()];
    count(sink_(m), m.step);
    head_.store(head + 1);
    if (waiters_.load() > 0) {
      std::lock_guard lock(mutex_);
      not_full_.notify_all();  // a waiting push, or drain
    }
  }
}

}  // namespace suspftc
