#include "realtime_priority.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

namespace suspftc {

std::string set_fifo_priority(std::thread::native_handle_type thread, int priority) {
  sched_param sp{};
  sp.sched_priority = priority;
  const int err = pthread_setschedparam(thread, SCHED_FIFO, &sp);
  return err == 0 ? std::string() : std::string(std::strerror(err));
}

}  // namespace suspftc
