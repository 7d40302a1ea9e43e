#include "state_publisher.hpp"

#include <utility>

namespace suspftc {

StatePublisher::StatePublisher(Sink sink, std::size_t capacity)
    : sink_(std::move(sink)), ring_(capacity) {
  thread_ = std::thread([this] { run(); });
}

StatePublisher::~StatePublisher() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  not_empty_.notify_one();
  thread_.join();  // run() writes what is left before it returns
}

void StatePublisher::push(const Sample& m) {
  std::unique_lock lock(mutex_);
  if (size_ == ring_.size()) {
    ++counters_.full_waits;
    not_full_.wait(lock, [this] { return size_ < ring_.size(); });
  }
  ring_[tail_] = m;
  tail_ = (tail_ + 1) % ring_.size();
  ++size_;
  lock.unlock();
  not_empty_.notify_one();
}

void StatePublisher::drain() {
  std::unique_lock lock(mutex_);
  not_full_.wait(lock, [this] { return size_ == 0 && !busy_; });
}

void StatePublisher::write_now(const Sample& m) {
  drain();
  const int rc = sink_(m);
  std::lock_guard lock(mutex_);
  count(rc, m.step);
}

StatePublisher::Counters StatePublisher::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void StatePublisher::count(int rc, std::uint64_t step) {
  if (rc == 0) {
    ++counters_.written;
    return;
  }
  if (counters_.failures++ == 0) {
    counters_.first_failure = rc;
    counters_.first_failure_step = step;
  }
}

void StatePublisher::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    not_empty_.wait(lock, [this] { return size_ > 0 || stop_; });
    if (size_ == 0) return;  // stopping, and everything is out
    // The slot stays ours while busy_: push never overwrites it (size_ still counts it).
    busy_ = true;
    const Sample& m = ring_[head_];
    lock.unlock();
    const int rc = sink_(m);
    lock.lock();
    count(rc, m.step);
    busy_ = false;
    head_ = (head_ + 1) % ring_.size();
    --size_;
    not_full_.notify_all();  // a waiting push, or drain
  }
}

}  // namespace suspftc
