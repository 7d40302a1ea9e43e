#include "state_publisher.hpp"

namespace suspftc {

StatePublisher::StatePublisher(const dds::Writer<Msg>& writer, std::size_t capacity)
    : writer_(writer), ring_(capacity) {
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

void StatePublisher::push(const Msg& m) {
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

void StatePublisher::write_now(const Msg& m) {
  drain();
  const dds_return_t rc = writer_.try_write(m);
  std::lock_guard lock(mutex_);
  count(rc, m.step);
}

StatePublisher::Counters StatePublisher::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void StatePublisher::count(dds_return_t rc, std::uint64_t step) {
  if (rc == DDS_RETCODE_OK) {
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
    const Msg& m = ring_[head_];
    lock.unlock();
    const dds_return_t rc = writer_.try_write(m);
    lock.lock();
    count(rc, m.step);
    busy_ = false;
    head_ = (head_ + 1) % ring_.size();
    --size_;
    not_full_.notify_all();  // a waiting push, or drain
  }
}

}  // namespace suspftc
