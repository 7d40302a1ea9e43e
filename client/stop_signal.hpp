#pragma once
// The one stop flag of susp's long-running verbs (record, dash, web, control, echo): SIGINT
// or SIGTERM sets it, and the verb's loop ends cleanly at its next check (a recording is
// closed, the terminal restored). Installing it twice is harmless.
#include <atomic>
#include <csignal>

namespace suspftc::cli {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}
extern "C" inline void on_stop_signal(int) {
  stop_flag().store(true);
}
// Installs the handlers; returns the flag to poll.
inline const std::atomic<bool>& stop_on_signals() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  return stop_flag();
}

}  // namespace suspftc::cli
