#pragma once
// The commands of Simulation and Client built from Python's keyword arguments, with the
// domain's own name checks and wordings (faults/, control/): one builder for both, so that the
// offline and the live vehicle accept the same things. Bad names throw std::invalid_argument
// (ValueError); the values are checked where the command is applied (the World), as suspd
// checks them.
#include <cstdint>
#include <optional>
#include <string>

#include "suspftc/service/commands.hpp"

namespace suspftc::python {

struct InjectArgs {
  std::optional<std::string> sensor, actuator;
  std::string kind;
  std::optional<double> value, sigma, amplitude, rate_hz, duration, start;
  std::optional<std::uint64_t> seed;
};
Command inject_command(const InjectArgs& a);
Command clear_command(const std::optional<std::string>& sensor,
                      const std::optional<std::string>& actuator);
Command mode_command(const std::string& mode);
Command ftc_command(bool enabled, std::optional<double> delay,
                    const std::optional<std::string>& source);

}  // namespace suspftc::python
