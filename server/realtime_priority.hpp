#pragma once
// SCHED_FIFO for the daemon's own threads (suspd --realtime-priority). Linux only, like the
// daemon. Under load (20 recorders on 2 cores) the default scheduler made ~11 % of the
// published samples a whole period late; with the paced loop and the state writer under
// SCHED_FIFO they are on time (bench_service --only load, README).
#include <string>
#include <thread>

namespace suspftc {

// Puts `thread` under SCHED_FIFO at `priority` (1-99). Returns an empty string on success,
// otherwise why not (EPERM: the process needs root or CAP_SYS_NICE); the thread then keeps
// its scheduler, which is the declared fallback.
std::string set_fifo_priority(std::thread::native_handle_type thread, int priority);

}  // namespace suspftc
