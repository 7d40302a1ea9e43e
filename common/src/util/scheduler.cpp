#include "suspftc/util/scheduler.hpp"

#include <sched.h>

#include <cstring>

namespace suspftc {

std::string set_scheduler(pthread_t thread, int fifo_priority) {
  sched_param sp{};
  sp.sched_priority = fifo_priority;
  const int err = pthread_setschedparam(thread, fifo_priority > 0 ? SCHED_FIFO : SCHED_OTHER, &sp);
  return err == 0 ? std::string() : std::string(std::strerror(err));
}

}  // namespace suspftc
