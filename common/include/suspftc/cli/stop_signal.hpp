#pragma once
// The one stop flag of the programs' long runs (suspd's vehicles, suspsim's runs and
// campaigns, susp's record, dash, web, control, discover): SIGINT or SIGTERM sets it, and the
// run's loop ends cleanly at its next check (a recording is closed, the terminal restored, a
// campaign's finished runs kept). Installing it twice is harmless.
#include <unistd.h>

#include <atomic>
#include <csignal>

namespace suspftc::cli {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}
// A file descriptor the handler also writes one byte (1) to at each signal, or -1: the write
// end of a self-pipe, for a thread that waits on a signal rather than polling the flag
// (write is async-signal-safe; notifying a condition variable is not). Make it non-blocking:
// a full pipe then only drops a byte.
inline std::atomic<int>& stop_wake_fd() {
  static std::atomic<int> fd{-1};
  return fd;
}
extern "C" inline void on_stop_signal(int) {
  stop_flag().store(true);
  if (const int fd = stop_wake_fd().load(); fd >= 0) {
    const char one = 1;
    (void)!write(fd, &one, 1);
  }
}
// Installs the handlers; returns the flag to poll.
inline std::atomic<bool>& stop_on_signals() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  return stop_flag();
}

}  // namespace suspftc::cli
