#pragma once
// What selects and commands a controller, as data: the controller modes and an external
// controller's command (control/external.hpp says how a command acts). What a command, a
// status or a recording names needs only this header.
#include <array>
#include <cstdint>
#include <string_view>

#include "suspftc/model/state.hpp"

namespace suspftc {

enum class ControllerMode : std::uint8_t { kPassive = 0, kSmc = 1, kExternal = 2 };
// The controller modes by name (ControllerMode's order), as commands and statuses spell them.
inline constexpr std::array<std::string_view, 3> kModeNames = {"passive", "smc", "external"};
std::string_view to_string(ControllerMode mode);

enum class CommandLevel : std::uint8_t { kValve = 0, kForce = 1 };

struct ExternalCommand {
  CommandLevel level = CommandLevel::kValve;
  Vector4 value = Vector4::Zero();  // u [m] or desired force [N], corners fr, fl, rr, rl
};

}  // namespace suspftc
