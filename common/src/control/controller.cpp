#include "suspftc/control/controller.hpp"

#include "suspftc/util/names.hpp"

namespace suspftc {

std::string_view to_string(ControllerMode mode) {
  return name_of(mode, kModeNames);
}

}  // namespace suspftc
