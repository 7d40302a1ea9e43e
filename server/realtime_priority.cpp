#include "realtime_priority.hpp"

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstring>

namespace suspftc {

std::string set_scheduler(std::thread::native_handle_type thread, int fifo_priority) {
  sched_param sp{};
  sp.sched_priority = fifo_priority;
  const int err = pthread_setschedparam(thread, fifo_priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp);
  return err == 0 ? std::string() : std::string(std::strerror(err));
}

}  // namespace suspftc

namespace suspftc {

void FifoScheduling::update(bool realtime, std::thread::native_handle_type loop,
                            std::thread::native_handle_type writer, std::string_view pace_name) {
  const bool want = priority_ > 0 && realtime;
  if (want == active_ || (want && refused_)) return;
  const int writer_priority = want ? std::max(1, priority_ - 1) : 0;
  const std::string loop_err = set_scheduler(loop, want ? priority_ : 0);
  const std::string writer_err = set_scheduler(writer, writer_priority);
  if (!loop_err.empty() || !writer_err.empty()) {
    spdlog::warn(
        "--realtime-priority {}: SCHED_FIFO refused ({}); running at the default priority "
        "(it needs root or CAP_SYS_NICE)",
        priority_, loop_err.empty() ? writer_err : loop_err);
    refused_ = true;
    return;
  }
  active_ = want;
  if (want) {
    spdlog::info("paced loop under SCHED_FIFO priority {}, state writer {}", priority_,
                 writer_priority);
  } else {
    spdlog::info("pace {}: paced loop and state writer back on the default scheduler", pace_name);
  }
}

}  // namespace suspftc
