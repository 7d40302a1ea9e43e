#pragma once
// SCHED_FIFO for the daemon's own threads (suspd --realtime-priority). Linux only, like the
// daemon. Under load (20 recorders on 2 cores) the default scheduler made 5-25 % of the
// published samples a whole period late; with the paced loop and the state writer under
// SCHED_FIFO, under 0.6 % (bench_service --only load, README).
#include <string>
#include <string_view>
#include <thread>

namespace suspftc {

// Puts `thread` under SCHED_FIFO at `fifo_priority` (1-99), or back under the default
// scheduler (SCHED_OTHER) when it is 0. Returns an empty string on success, otherwise why not
// (EPERM: FIFO needs root or CAP_SYS_NICE); the thread then keeps its scheduler, which is the
// declared fallback.
std::string set_scheduler(std::thread::native_handle_type thread, int fifo_priority);

}  // namespace suspftc

namespace suspftc {

// The daemon's two threads under SCHED_FIFO while the pacing is realtime (suspd
// --realtime-priority N: the paced loop at N, the state writer at N - 1), back under the
// default scheduler otherwise: flat out (fast, lockstep) at FIFO priority they would starve
// Cyclone's receive threads and every other process on the core. Refused once (no
// privilege), it says so and is not asked again.
class FifoScheduling {
 public:
  explicit FifoScheduling(int priority) : priority_(priority) {}
  // Called on the loop's thread, after every other thread exists, at every change of pace.
  void update(bool realtime, std::thread::native_handle_type loop,
              std::thread::native_handle_type writer, std::string_view pace_name);

 private:
  int priority_;
  bool active_ = false;
  bool refused_ = false;
};

}  // namespace suspftc
