#include "suspftc/faults/sensors.hpp"

#include "suspftc/util/names.hpp"

namespace suspftc {

std::optional<SensorId> sensor_from_string(std::string_view name) {
  for (int i = 0; i < kNumSensors; ++i) {
    if (kSensorNames[i] == name) return static_cast<SensorId>(i);
  }
  return std::nullopt;
}

std::string not_a_sensor(std::string_view name, bool or_all) {
  if (!or_all) return not_one_of(name, "a sensor", kSensorNames);
  std::array<std::string_view, kNumSensors + 1> with_all{};
  with_all[0] = "all";
  for (int i = 0; i < kNumSensors; ++i) with_all[i + 1] = kSensorNames[i];
  return not_one_of(name, "a sensor", with_all);
}

SensorStates states_of(SensorId sensor) {
  const int s = static_cast<int>(sensor);
  if (sensor == SensorId::kHeave) return {{idx::kHeave, idx::kHeaveVelocity}, 2};
  if (sensor == SensorId::kPitch) return {{idx::kPitch, idx::kPitchRate}, 2};
  if (sensor == SensorId::kRoll) return {{idx::kRoll, idx::kRollRate}, 2};
  if (s <= static_cast<int>(SensorId::kWheelRl)) {
    const int c = s - static_cast<int>(SensorId::kWheelFr);
    return {{idx::unsprung_height(c), idx::unsprung_velocity(c)}, 2};
  }
  if (s <= static_cast<int>(SensorId::kSpoolRl)) {
    return {{idx::spool_position(s - static_cast<int>(SensorId::kSpoolFr)), 0}, 1};
  }
  return {{idx::load_pressure(s - static_cast<int>(SensorId::kForceFr)), 0}, 1};
}

}  // namespace suspftc
