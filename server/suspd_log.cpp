#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "suspd.hpp"
#include "suspftc/dds/log_sink.hpp"
#include "suspftc/util/log_text.hpp"

namespace suspd {
namespace {

// The message itself, escaped (log_line): whatever a message quotes from outside that a
// call site missed, one log line stays one line, and no forged "<0>" starts a journal entry.
// The call sites escape and cap what they quote themselves; this is the last line of defence.
class EscapedMessage : public spdlog::custom_flag_formatter {
 public:
  static constexpr std::size_t kMaxLineBytes = 4096;
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    const std::string s =
        suspftc::log_line(std::string_view(msg.payload.data(), msg.payload.size()), kMaxLineBytes);
    dest.append(s.data(), s.data() + s.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<EscapedMessage>();
  }
};

// Cyclone's own log (a rejected peer's failed handshake, once a second for as long as it
// tries), through the daemon's log, escaped and rate-limited per message (its numbers masked:
// the same failure with another sequence number is the same line).
void dds_log(std::string_view text) {
  static std::mutex m;
  static suspftc::LogLimiter limiter(3, std::chrono::seconds(60));
  std::string key(text.substr(0, 200));
  for (char& c : key)
    if (c >= '0' && c <= '9') c = '#';
  suspftc::LogLimiter::Decision dec;
  {
    const std::lock_guard<std::mutex> lock(m);
    dec = limiter.admit(key, std::chrono::steady_clock::now());
  }
  if (const std::string more = suspftc::LogLimiter::summary(dec); !more.empty())
    spdlog::warn("dds: {}: {}", suspftc::log_safe(text, 80), more);
  if (dec.log) spdlog::warn("dds: {}", suspftc::log_safe(text, 2 * suspftc::kLogTextMax));
}

// The syslog priority of a log level, for journald's "<N>" line prefix.
class SyslogPriority : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    int p = 6;  // info
    switch (msg.level) {
      case spdlog::level::trace:
      case spdlog::level::debug:
        p = 7;
        break;
      case spdlog::level::warn:
        p = 4;
        break;
      case spdlog::level::err:
        p = 3;
        break;
      case spdlog::level::critical:
        p = 2;
        break;
      default:
        break;
    }
    dest.push_back(static_cast<char>('0' + p));
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<SyslogPriority>();
  }
};

}  // namespace

void set_up_logging(bool quiet) {
  // Logs go to stderr: stdout stays free for data, and errors are where scripts look. Under
  // systemd (JOURNAL_STREAM names the journal's stream) each line starts with its syslog
  // priority, "<3>" for an error, which journald reads as the entry's priority (sd-daemon(3)).
  spdlog::set_default_logger(spdlog::stderr_color_mt("suspd"));
  if (std::getenv("JOURNAL_STREAM")) {
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<SyslogPriority>('*').add_flag<EscapedMessage>('&').set_pattern(
        "<%*>[suspd] [%l] %&");
    spdlog::set_formatter(std::move(formatter));
  } else {
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<EscapedMessage>('&').set_pattern("[suspd] [%l] %&");
    spdlog::set_formatter(std::move(formatter));
  }
  suspftc::dds::route_cyclone_log(&dds_log);
  if (quiet) spdlog::set_level(spdlog::level::warn);
}

}  // namespace suspd
