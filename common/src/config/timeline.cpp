#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <string>

#include "sections.hpp"

namespace suspftc::sections {

FaultSpec read_fault(Reader& r, const YAML::Node& n, const std::string& p) {
  r.expect_map(n, p,
               {"sensor", "kind", "value", "sigma", "amplitude", "rate_hz", "duration_s", "seed"});
  FaultSpec f;
  if (!n["sensor"]) r.fail(p + ".sensor", n, "missing; expected one of the 15 sensor names");
  if (!n["kind"]) r.fail(p + ".kind", n, "missing; expected a fault kind");
  const std::string sensor = r.text(n["sensor"], p + ".sensor");
  if (const auto id = sensor_from_string(sensor)) {
    f.sensor = *id;
  } else {
    r.fail(p + ".sensor", n["sensor"], not_a_sensor(sensor));
  }
  const std::string kind = r.text(n["kind"], p + ".kind");
  if (const auto k = fault_kind_from_string(kind)) {
    f.kind = *k;
  } else {
    r.fail(p + ".kind", n["kind"], not_a_fault_kind(kind));
  }
  if (n["value"]) f.value = r.number(n["value"], p + ".value");
  if (n["sigma"]) f.sigma = r.number(n["sigma"], p + ".sigma");
  if (n["amplitude"]) f.amplitude = r.number(n["amplitude"], p + ".amplitude");
  if (n["rate_hz"]) f.rate_hz = r.number(n["rate_hz"], p + ".rate_hz");
  if (n["duration_s"]) f.duration_s = r.number(n["duration_s"], p + ".duration_s");
  if (n["seed"]) {
    f.seed = read_seed(r, n["seed"], p + ".seed");
  }
  return f;
}

// An actuator fault: {actuator: fr | fl | rr | rl, kind, value, duration_s}
// (faults/actuator_faults.hpp); the sensor faults' random fields do not apply.
ActuatorFaultSpec read_actuator_fault(Reader& r, const YAML::Node& n, const std::string& p) {
  r.expect_map(n, p, {"actuator", "kind", "value", "duration_s"});
  ActuatorFaultSpec f;
  if (!n["kind"]) {
    r.fail(p + ".kind", n,
           "missing; expected an actuator fault kind (stuck_spool, leakage, supply_loss, "
           "gain_loss or bypass)");
  }
  const std::string corner = r.text(n["actuator"], p + ".actuator");
  if (const auto id = actuator_from_corner(corner)) {
    f.actuator = *id;
  } else {
    r.fail(p + ".actuator", n["actuator"], not_an_actuator_corner(corner));
  }
  const std::string kind = r.text(n["kind"], p + ".kind");
  if (const auto k = actuator_fault_kind_from_string(kind)) {
    f.kind = *k;
  } else {
    r.fail(p + ".kind", n["kind"], not_an_actuator_fault_kind(kind));
  }
  if (n["value"]) f.value = r.number(n["value"], p + ".value");
  if (n["duration_s"]) f.duration_s = r.number(n["duration_s"], p + ".duration_s");
  return f;
}

// events: [{at_s, mode | clear | fault | ftc}, ...], a fault on a sensor or an actuator.
void read_events(Reader& r, const YAML::Node& ev, std::vector<TimelineEvent>& events) {
  if (!ev.IsSequence())
    r.fail("events", ev, "expected a list of {at_s, mode | clear | fault | ftc}");
  for (std::size_t i = 0; i < ev.size(); ++i) {
    const std::string p = fmt::format("events[{}]", i);
    r.expect_map(ev[i], p, {"at_s", "mode", "clear", "fault", "ftc"});
    TimelineEvent e;
    if (!ev[i]["at_s"])
      r.fail(p + ".at_s", ev[i], "missing; expected the time of the event in seconds");
    e.at_s = r.number(ev[i]["at_s"], p + ".at_s");
    if (ev[i]["mode"]) e.mode = read_mode(r, ev[i]["mode"], p + ".mode");
    if (const YAML::Node c = ev[i]["clear"]) {
      const std::string name = r.text(c, p + ".clear");
      ClearFaults clear;
      if (name.rfind("actuator_", 0) == 0) {
        const auto id = actuator_from_string(name);
        if (!id) r.fail(p + ".clear", c, not_an_actuator(name));
        clear.actuator = *id;
      } else if (name != "all") {
        const auto id = sensor_from_string(name);
        if (!id) r.fail(p + ".clear", c, not_a_sensor(name, /*or_all=*/true));
        clear.sensor = *id;
      }
      e.clear = clear;
    }
    if (const YAML::Node f = ev[i]["fault"]; f && f.IsMap() && f["actuator"]) {
      if (f["sensor"]) {
        r.fail(p + ".fault.sensor", f["sensor"],
               "a fault is on a sensor or on an actuator; expected sensor or actuator, not both");
      }
      e.actuator_fault = read_actuator_fault(r, f, p + ".fault");
      e.actuator_fault->start_s = e.at_s;
    } else if (f) {
      e.fault = read_fault(r, f, p + ".fault");
      e.fault->start_s = e.at_s;
    }
    if (ev[i]["ftc"]) e.ftc = read_bool(r, ev[i]["ftc"], p + ".ftc");
    events.push_back(e);
  }
}

}  // namespace suspftc::sections
