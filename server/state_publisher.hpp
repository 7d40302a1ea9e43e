#pragma once
// The state stream's writer thread. On loopback without multicast Cyclone sends one packet per
// matched reader from the thread that calls dds_write: with 20 reliable recorders that was
// 20 sendmsg calls per sample, half of the daemon's CPU, and it made the paced loop fall to
// 0.7x real time (bench_service, load section). Here the loop only copies the sample into a
// preallocated ring; this thread converts and writes it (through the sink: the server's port).
//
// Promises: samples go out in the order they were queued; none is dropped (a full ring makes
// the loop wait, and the wait is counted); the destructor writes what is queued before it
// returns. write_now() is for lockstep, where the loop waits for the answer anyway and a
// thread hand-off would only add latency: it drains the ring first, so order still holds.
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "suspftc/sim/simulation.hpp"

namespace suspftc {

class StatePublisher {
 public:
  // Writes one sample; returns 0 on success, else the transport's error code.
  using Sink = std::function<int(const Sample&)>;
  StatePublisher(Sink sink, std::size_t capacity);
  ~StatePublisher();
  StatePublisher(const StatePublisher&) = delete;
  StatePublisher& operator=(const StatePublisher&) = delete;

  // Queues a copy; waits while the ring is full.
  void push(const Sample& s);
  // Drains the ring, then writes s on the caller's thread.
  void write_now(const Sample& s);
  // Waits until every queued sample has been written.
  void drain();

  struct Counters {
    std::uint64_t written = 0;     // the sink returned 0
    std::uint64_t failures = 0;    // the sink failed (a reliable reader that stalls)
    std::uint64_t full_waits = 0;  // push found the ring full and waited
    int first_failure = 0;         // the first failure's code, for the log
    std::uint64_t first_failure_step = 0;
  };
  Counters counters() const;
  // The writer thread, for its scheduling (suspd --realtime-priority).
  std::thread::native_handle_type native_handle() { return thread_.native_handle(); }

 private:
  void run();
  void count(int rc, std::uint64_t step);  // with mutex_ held

  Sink sink_;
  std::vector<Sample> ring_;
  std::size_t head_ = 0, tail_ = 0, size_ = 0;  // head: next to write out; tail: next free
  bool busy_ = false;                           // the thread is writing ring_[head_]
  bool stop_ = false;
  Counters counters_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::thread thread_;
};

}  // namespace suspftc
