#include "suspftc/service/status.hpp"

#include <fmt/format.h>

#include <ctime>

namespace suspftc {

std::string describe(const ServerIdentity& s) {
  const std::time_t secs = static_cast<std::time_t>(s.claimed_unix_ns / 1'000'000'000);
  std::tm utc{};
  gmtime_r(&secs, &utc);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &utc);
  return fmt::format("suspd pid {} on host '{}', serving since {} UTC", s.pid, s.host, when);
}

}  // namespace suspftc
