// A halted vehicle, as the susp clients report it: the sample instant it stopped at, and the
// reason its server published on the event topic (the status only says `halted`).
#include <fmt/format.h>

#include "susp.hpp"

namespace suspftc::cli {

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

void take_halt_events(dds::ServiceClient& client, std::optional<Halt>& last,
                      std::optional<RunEnd>* end) {
  static constexpr std::string_view kPrefix = "halted: ";
  EventReport e;
  while (client.take_event(e)) {
    const std::string_view text = e.text;
    if (text.substr(0, kPrefix.size()) == kPrefix)
      last = Halt{e.step, std::string(text.substr(kPrefix.size()))};
    const bool stopped = text.starts_with("stopped: ");
    if (end && (stopped || text.starts_with("ended: "))) *end = RunEnd{e.step, e.text, stopped};
  }
}

}  // namespace suspftc::cli
