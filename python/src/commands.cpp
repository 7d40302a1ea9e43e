#include "commands.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace suspftc::python {
namespace {

SensorId sensor_named(const std::string& name) {
  const auto s = sensor_from_string(name);
  if (!s) throw std::invalid_argument("sensor: " + not_a_sensor(name));
  return *s;
}

// A corner (rr), as susp inject --actuator and a scenario name it, or the actuator's name.
ActuatorId actuator_named(const std::string& name) {
  if (auto a = actuator_from_corner(name)) return *a;
  if (auto a = actuator_from_string(name)) return *a;
  throw std::invalid_argument("actuator: " + not_an_actuator_corner(name));
}

}  // namespace

Command inject_command(const InjectArgs& a) {
  if (a.sensor.has_value() == a.actuator.has_value())
    throw std::invalid_argument(
        "inject: expected one of sensor= (a sensor fault) or actuator= (an actuator fault)");
  if (a.actuator) {
    if (a.sigma || a.amplitude || a.rate_hz || a.seed)
      throw std::invalid_argument(
          "inject: sigma, amplitude, rate_hz and seed are for sensor faults; an actuator fault "
          "takes value and duration");
    InjectActuatorFault c;
    c.spec.actuator = actuator_named(*a.actuator);
    const auto k = actuator_fault_kind_from_string(a.kind);
    if (!k) throw std::invalid_argument("kind: " + not_an_actuator_fault_kind(a.kind));
    c.spec.kind = *k;
    c.spec.value = a.value;
    c.spec.duration_s = a.duration;
    c.start_now = !a.start.has_value();
    c.spec.start_s = a.start.value_or(0.0);
    return c;
  }
  InjectFault c;
  c.spec.sensor = sensor_named(*a.sensor);
  const auto k = fault_kind_from_string(a.kind);
  if (!k) throw std::invalid_argument("kind: " + not_a_fault_kind(a.kind));
  c.spec.kind = *k;
  c.spec.value = a.value;
  c.spec.sigma = a.sigma.value_or(0.0);
  c.spec.amplitude = a.amplitude.value_or(0.0);
  c.spec.rate_hz = a.rate_hz.value_or(0.0);
  c.spec.duration_s = a.duration;
  c.spec.seed = a.seed;
  c.start_now = !a.start.has_value();
  c.spec.start_s = a.start.value_or(0.0);
  return c;
}

Command clear_command(const std::optional<std::string>& sensor,
                      const std::optional<std::string>& actuator) {
  if (sensor && actuator)
    throw std::invalid_argument("clear: expected sensor= or actuator=, not both");
  ClearFault c;
  if (sensor && *sensor != "all") c.sensor = sensor_named(*sensor);
  if (actuator) c.actuator = actuator_named(*actuator);
  return c;
}

Command mode_command(const std::string& mode) {
  const auto parsed = mode_from_string(mode);
  if (!parsed) throw std::invalid_argument("mode: " + not_a_mode(mode));
  return SetMode{*parsed};
}

Command ftc_command(bool enabled, std::optional<double> delay,
                    const std::optional<std::string>& source) {
  SetFtc c;
  c.enabled = enabled;
  c.detection_delay_s = delay;
  if (source) {
    if (*source == to_string(FtcSource::kTruth)) {
      c.source = FtcSource::kTruth;
    } else if (*source == to_string(FtcSource::kDetector)) {
      c.source = FtcSource::kDetector;
    } else {
      throw std::invalid_argument(fmt::format(
          "source: '{}' is not an FTC source; expected one of: truth, detector", *source));
    }
  }
  return c;
}

}  // namespace suspftc::python
