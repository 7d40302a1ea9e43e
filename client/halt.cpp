// A halted vehicle, as the susp clients report it: the sample instant it stopped at, and the
// reason its server published on the event topic (the status only says `halted`).
#include <fmt/format.h>

#include <cmath>

#include "susp.hpp"

namespace suspftc::cli {

std::string sample_instant(std::uint64_t step, double sample_period_s) {
  const double t = static_cast<double>(step) * sample_period_s;
  if (!std::isfinite(sample_period_s) || sample_period_s <= 0.0) return fmt::format("{}", t);
  // As many decimals as the period has: 1e-4 s -> 4, 0.00025 s -> 5, 0.5 s -> 1.
  int decimals = 0;
  for (double scaled = sample_period_s;
       decimals < 12 && std::abs(scaled - std::round(scaled)) > 1e-9 * std::max(1.0, scaled);
       scaled *= 10.0)
    ++decimals;
  return fmt::format("{:.{}f}", t, decimals);
}

std::string halt_text(const Halt& h, double sample_period_s) {
  return "halted " + halt_details(h, sample_period_s);
}

std::string halt_details(const Halt& h, double sample_period_s) {
  return fmt::format("at step {} (t = {} s): {}", h.step, sample_instant(h.step, sample_period_s),
                     h.reason.empty()
                         ? "reason not seen (the vehicle halted before this client subscribed to "
                           "its events)"
                         : h.reason);
}

void take_halt_events(dds::ServiceClient& client, std::optional<Halt>& last) {
  static constexpr std::string_view kPrefix = "halted: ";
  suspftc_msg_SimEventMsg e;
  while (client.take_event(e)) {
    const std::string_view text = dds::get_string(e.text);
    if (text.substr(0, kPrefix.size()) == kPrefix)
      last = Halt{e.step, std::string(text.substr(kPrefix.size()))};
  }
}

}  // namespace suspftc::cli
