#pragma once
// SCHED_FIFO for the daemon's own threads (suspd --realtime-priority). Linux only, like the
// daemon. Under load (20 recorders on 2 cores) the default scheduler made 5-25 % of the
// published samples a whole period late; with the paced loop and the state writer under
// SCHED_FIFO, under 0.6 % (bench_service --only load, README).
#include <string>
#include <string_view>
#include <thread>

#include "suspftc/util/scheduler.hpp"

namespace suspftc {

// The daemon's two threads under SCHED_FIFO while the pacing is realtime (suspd
// --realtime-priority N: the paced loop at N, the state writer at N - 1), back under the
// default scheduler otherwise: flat out (fast, lockstep) at FIFO priority they would starve
// Cyclone's receive threads and every other process on the core. Refused once (no
// privilege), it says so and is not asked again.
// The transport's own threads under SCHED_FIFO at `fifo_priority` too (the receive thread,
// which alone takes every packet, and the timed-event and delivery threads), set through
// Cyclone's configuration before the daemon joins a domain: an external controller's answers
// arrive through them. With only the paced loop under FIFO, a CPU hog beside the daemon held
// its receive thread back long enough for the default watchdog to trip on a controller that
// had answered every sample (in about 1 run of 16). Event-driven, they cannot starve the loop.
// Adds to CYCLONEDDS_URI (whatever it names stays in force). Returns an empty string, or why
// SCHED_FIFO was refused (the transport then keeps the default scheduler: the fallback).
std::string schedule_transport_threads(int fifo_priority);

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
