#pragma once
// The paper's 15 physical sensors and the states each one provides (model-reference §1).
// A fault on a sensor corrupts every state it provides: the heave accelerometer gives both
// z and dz (integrated and filtered), a gyrometer gives an angle and its rate, a wheel
// accelerometer gives z_u and dz_u, an LVDT gives z_v, a load cell gives the force (hence P).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "suspftc/model/state.hpp"

namespace suspftc {

enum class SensorId : std::uint8_t {
  kHeave = 0,
  kPitch,
  kRoll,
  kWheelFr,
  kWheelFl,
  kWheelRr,
  kWheelRl,
  kSpoolFr,
  kSpoolFl,
  kSpoolRr,
  kSpoolRl,
  kForceFr,
  kForceFl,
  kForceRr,
  kForceRl,
};
inline constexpr int kNumSensors = 15;

// Names used everywhere: scenario files, commands, CSV, logs.
inline constexpr std::array<std::string_view, kNumSensors> kSensorNames = {
    "heave",    "pitch",    "roll",     "wheel_fr", "wheel_fl", "wheel_rr", "wheel_rl", "spool_fr",
    "spool_fl", "spool_rr", "spool_rl", "force_fr", "force_fl", "force_rr", "force_rl"};

inline std::string_view to_string(SensorId s) {
  return kSensorNames[static_cast<int>(s)];
}
std::optional<SensorId> sensor_from_string(std::string_view name);
// The one wording of a bad sensor name, wherever it comes from (a scenario, a command, susp):
// "'heavy' is not a sensor; expected one of: heave, pitch, ..."; with or_all (a clear), "all"
// leads the list.
std::string not_a_sensor(std::string_view name, bool or_all = false);

// The state indices (0-based) a sensor provides: one or two of them.
struct SensorStates {
  std::array<int, 2> index{};
  int count = 0;
};
SensorStates states_of(SensorId sensor);

}  // namespace suspftc
