#pragma once
// Logging text that comes from outside the process (client ids, sensor and kind names,
// reasons that quote them, file names, lines of a file), and logging repeated lines.
//
// log_safe: every byte below 0x20, 0x7f and above it (not plain ASCII) is written as an
// escape (\n, \r, \t, \xNN) and a backslash as \\, so one logged line stays one line and a
// forged "\n<0>..." cannot start a journald entry of its own; the result is capped at
// max_bytes of input with "..." after it. Plain names pass unchanged.
//
// LogLimiter: a per-key rate limit. The first `burst` lines of a key in each `window` are
// logged; the rest are counted, and the next line of the key after the window says how many
// there were ("N more like this in the last T s"). Keys are bounded (kMaxKeys; beyond them
// every new key shares one), so neither the log nor the limiter grows with a flood.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

namespace suspftc {

inline constexpr std::size_t kLogTextMax = 120;  // bytes of outside text in one log line
// suspd's log of accepted commands: this many lines per window, then one that counts the rest.
inline constexpr int kAcceptedLogBurst = 20;
inline constexpr std::chrono::seconds kAcceptedLogWindow{10};
std::string log_safe(std::string_view text, std::size_t max_bytes = kLogTextMax);
// A whole log message, whose quoted parts the call site made log_safe: only the bytes that
// break a line or drive a terminal (below 0x20, and 0x7f) are escaped, so that what the call
// site escaped is not escaped twice and UTF-8 passes; capped the same way.
std::string log_line(std::string_view text, std::size_t max_bytes);

class LogLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  struct Decision {
    bool log = false;              // log this line
    std::uint64_t suppressed = 0;  // lines of this key not logged in the window before
    double window_s = 0.0;         // that window's length (for the summary line)
  };
  explicit LogLimiter(int burst = 5, Clock::duration window = std::chrono::seconds(10))
      : burst_(burst), window_(window) {}
  Decision admit(std::string_view key, Clock::time_point now);
  // "N more like this in the last T s", or "" when none was suppressed.
  static std::string summary(const Decision& d);
  // The most lines a key can log in `span`: burst lines and one summary per window begun.
  std::uint64_t max_lines(Clock::duration span) const;

  static constexpr std::size_t kMaxKeys = 256;

 private:
  struct Key {
    Clock::time_point since;
    int logged = 0;
    std::uint64_t suppressed = 0;
  };
  int burst_;
  Clock::duration window_;
  std::unordered_map<std::string, Key> keys_;
};

}  // namespace suspftc
