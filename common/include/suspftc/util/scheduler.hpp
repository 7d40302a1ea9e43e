#pragma once
// SCHED_FIFO for a thread (Linux). A process that needs its deadlines kept on a loaded machine
// (the daemon's paced loop, an external controller answering every publish period) asks for
// it; a CPU hog under the default scheduler then cannot delay it. Threads the caller creates
// afterwards inherit the policy (glibc's default attributes inherit it), Cyclone's included.
#include <pthread.h>

#include <string>

namespace suspftc {

// Puts `thread` under SCHED_FIFO at `fifo_priority` (1-99), or back under the default
// scheduler (SCHED_OTHER) when it is 0. Returns an empty string on success, otherwise why not
// (EPERM: FIFO needs root or CAP_SYS_NICE); the thread then keeps its scheduler, which is the
// declared fallback.
std::string set_scheduler(pthread_t thread, int fifo_priority);

}  // namespace suspftc
