#include "suspftc/util/log_text.hpp"

#include <fmt/format.h>

namespace suspftc {

namespace {

std::string escaped(std::string_view text, std::size_t max_bytes, bool whole_line) {
  const bool cut = text.size() > max_bytes;
  if (cut) text = text.substr(0, max_bytes);
  std::string out;
  out.reserve(text.size() + (cut ? 3 : 0));
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\\':
        out += whole_line ? "\\" : "\\\\";
        break;
      default:
        if (c < 0x20 || c == 0x7f || (c > 0x7f && !whole_line)) {
          out += fmt::format("\\x{:02x}", c);
        } else {
          out += ch;
        }
    }
  }
  if (cut) out += "...";
  return out;
}

}  // namespace

std::string log_safe(std::string_view text, std::size_t max_bytes) {
  return escaped(text, max_bytes, false);
}

std::string log_line(std::string_view text, std::size_t max_bytes) {
  return escaped(text, max_bytes, true);
}

LogLimiter::Decision LogLimiter::admit(std::string_view key, Clock::time_point now) {
  auto it = keys_.find(std::string(key));
  if (it == keys_.end()) {
    // Bounded: beyond kMaxKeys every new key is limited as one ("").
    it = keys_.try_emplace(keys_.size() < kMaxKeys ? std::string(key) : std::string(), Key{now})
             .first;
  }
  Key& k = it->second;
  Decision d;
  if (now - k.since >= window_) {
    d.suppressed = k.suppressed;
    d.window_s = std::chrono::duration<double>(now - k.since).count();
    k = Key{now};
  }
  if (k.logged < burst_) {
    ++k.logged;
    d.log = true;
  } else {
    ++k.suppressed;
  }
  return d;
}

std::string LogLimiter::summary(const Decision& d) {
  if (d.suppressed == 0) return {};
  return fmt::format("{} more like this in the last {:.0f} s", d.suppressed, d.window_s);
}

std::uint64_t LogLimiter::max_lines(Clock::duration span) const {
  const auto windows = static_cast<std::uint64_t>(span / window_) + 1;
  return windows * static_cast<std::uint64_t>(burst_ + 1);
}

}  // namespace suspftc
