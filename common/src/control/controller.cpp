#include "suspftc/control/controller.hpp"

namespace suspftc {

std::string_view to_string(ControllerMode mode) {
  switch (mode) {
    case ControllerMode::kPassive:
      return "passive";
    case ControllerMode::kSmc:
      return "smc";
    case ControllerMode::kExternal:
      return "external";
  }
  return "unknown";
}

}  // namespace suspftc
