#include "stall_watch.hpp"

#include <algorithm>

namespace suspftc {

void StallMeter::beat(Clock::time_point now) {
  if (now <= last_beat_) return;
  const Clock::duration gap = now - last_beat_;
  if (gap > kTolerance) {
    stalled_ += gap - kTolerance;
    last_stall_end_ = now;
  }
  last_beat_ = now;
}

bool StallMeter::recovering(Clock::time_point now, Clock::duration grace) const {
  if (now - last_beat_ > kTolerance) return true;  // under way (the beat has not run yet)
  return last_stall_end_ && now - *last_stall_end_ < grace;
}

StallMeter::Clock::time_point StallMeter::attentive(Clock::time_point now) const {
  const Clock::duration ongoing = std::max(Clock::duration::zero(), now - last_beat_ - kTolerance);
  return now - stalled_ - ongoing;
}

StallWatch& StallWatch::instance() {
  static StallWatch watch;
  return watch;
}

StallWatch::StallWatch() : meter_(Clock::now()) {
  thread_ = std::thread([this] {
    while (!stop_.load()) {
      std::this_thread::sleep_for(kBeat);
      const std::lock_guard<std::mutex> lock(m_);
      meter_.beat(Clock::now());
    }
  });
}

StallWatch::~StallWatch() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

StallWatch::Clock::time_point StallWatch::attentive_now() const {
  const std::lock_guard<std::mutex> lock(m_);
  return meter_.attentive(Clock::now());
}

}  // namespace suspftc

namespace suspftc {
bool StallWatch::recovering() const {
  const std::lock_guard<std::mutex> lock(m_);
  return meter_.recovering(Clock::now(), kGrace);
}
}  // namespace suspftc
