// The command topics' messages (suspftc/fault_command, suspftc/control_command, suspftc/ack)
// and their partitions; the state, event and status messages are in messages.cpp.
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "suspftc/dds/messages.hpp"
#include "suspftc/util/names.hpp"
#include "suspftc/util/overloaded.hpp"

namespace suspftc::dds {

// --- the command topics' partitions ---------------------------------------------------------

std::string vehicle_partition(std::string_view vehicle_id) {
  if (vehicle_id.find_first_of("*?") != std::string_view::npos) {
    throw std::invalid_argument(
        fmt::format("vehicle id '{}': a '*' or '?' would make its command partition a pattern "
                    "matching other vehicles'; expected an id without them",
                    vehicle_id));
  }
  return std::string(kVehiclePartitionPrefix) + std::string(vehicle_id);
}

// --- suspftc/fault_command ----------------------------------------------------------------

namespace {

CommandHeader header_of(const auto& m) {
  return {std::string(get_string(m.vehicle_id)), m.command_id,
          std::string(get_string(m.client_id))};
}

template <typename Msg>
void put_header(const CommandHeader& h, Msg& out) {
  put_string(out.vehicle_id, h.vehicle_id);
  out.command_id = h.command_id;
  put_string(out.client_id, h.client_id);
}

// An actuator's fault: the target names an actuator (actuator_rr), the kind is an actuator
// fault kind, and the sensor faults' random fields are not set.
Decoded<Command> actuator_fault_command(const suspftc_msg_FaultCommand& m, ActuatorId actuator) {
  const std::string_view kind_name = get_string(m.kind);
  const auto kind = actuator_fault_kind_from_string(kind_name);
  if (!kind) return Malformed{"fault.kind: " + not_an_actuator_fault_kind(kind_name)};
  const auto unused = [](std::string_view field, double v) -> std::optional<std::string> {
    if (v == 0.0) return std::nullopt;
    return fmt::format("fault.{} = {}: not used by actuator faults; expected 0", field, v);
  };
  for (const auto& why :
       {unused("sigma", m.sigma), unused("amplitude", m.amplitude), unused("rate_hz", m.rate_hz)}) {
    if (why) return Malformed{*why};
  }
  if (flag(m.has_seed)) {
    return Malformed{
        fmt::format("fault.seed = {}: actuator faults are not random; expected no seed", m.seed)};
  }
  InjectActuatorFault c;
  c.spec.actuator = actuator;
  c.spec.kind = *kind;
  if (flag(m.has_value)) c.spec.value = m.value;
  c.start_now = flag(m.start_now);
  c.spec.start_s = m.start_s;  // ignored when start_now
  if (flag(m.has_duration)) c.spec.duration_s = m.duration_s;
  return Command{c};
}

Decoded<Command> fault_command(const suspftc_msg_FaultCommand& m) {
  const std::string_view sensor_name = get_string(m.sensor);
  const bool names_actuator = sensor_name.rfind("actuator_", 0) == 0;
  const auto actuator = actuator_from_string(sensor_name);
  if (names_actuator && !actuator)
    return Malformed{"fault.sensor: " + not_an_actuator(sensor_name)};
  if (flag(m.clear)) {
    if (actuator) return Command{ClearFault{std::nullopt, *actuator}};
    if (sensor_name == "all" || sensor_name.empty()) return Command{ClearFault{}};
    const auto sensor = sensor_from_string(sensor_name);
    if (!sensor) return Malformed{"fault.sensor: " + not_a_sensor(sensor_name, /*or_all=*/true)};
    return Command{ClearFault{*sensor, std::nullopt}};
  }
  if (actuator) return actuator_fault_command(m, *actuator);
  const auto sensor = sensor_from_string(sensor_name);
  if (!sensor) return Malformed{"fault.sensor: " + not_a_sensor(sensor_name)};
  const std::string_view kind_name = get_string(m.kind);
  const auto kind = fault_kind_from_string(kind_name);
  if (!kind) return Malformed{"fault.kind: " + not_a_fault_kind(kind_name)};
  InjectFault c;
  c.spec.sensor = *sensor;
  c.spec.kind = *kind;
  if (flag(m.has_value)) c.spec.value = m.value;
  c.spec.sigma = m.sigma;
  c.spec.amplitude = m.amplitude;
  c.spec.rate_hz = m.rate_hz;
  c.start_now = flag(m.start_now);
  c.spec.start_s = m.start_s;  // ignored when start_now
  if (flag(m.has_duration)) c.spec.duration_s = m.duration_s;
  if (flag(m.has_seed)) c.spec.seed = m.seed;
  return Command{c};
}

}  // namespace

void to_msg(const CommandHeader& h, const Command& c, suspftc_msg_FaultCommand& out) {
  out = {};
  put_header(h, out);
  if (const auto* clear = std::get_if<ClearFault>(&c)) {
    out.clear = true;
    put_string(out.sensor, clear->actuator ? to_string(*clear->actuator)
                           : clear->sensor ? to_string(*clear->sensor)
                                           : "all");
    return;
  }
  if (const auto* actuator = std::get_if<InjectActuatorFault>(&c)) {
    const ActuatorFaultSpec& f = actuator->spec;
    put_string(out.sensor, to_string(f.actuator));
    put_string(out.kind, to_string(f.kind));
    out.has_value = f.value.has_value();
    out.value = f.value.value_or(0.0);
    out.start_now = actuator->start_now;
    out.start_s = f.start_s;
    out.has_duration = f.duration_s.has_value();
    out.duration_s = f.duration_s.value_or(0.0);
    return;
  }
  const auto* inject = std::get_if<InjectFault>(&c);
  if (!inject) throw std::invalid_argument("to_msg: not a fault command");
  const FaultSpec& f = inject->spec;
  put_string(out.sensor, to_string(f.sensor));
  put_string(out.kind, to_string(f.kind));
  out.has_value = f.value.has_value();
  out.value = f.value.value_or(0.0);
  out.sigma = f.sigma;
  out.amplitude = f.amplitude;
  out.rate_hz = f.rate_hz;
  out.start_now = inject->start_now;
  out.start_s = f.start_s;
  out.has_duration = f.duration_s.has_value();
  out.duration_s = f.duration_s.value_or(0.0);
  out.has_seed = f.seed.has_value();
  out.seed = f.seed.value_or(0);
}

IncomingCommand from_msg(const suspftc_msg_FaultCommand& m) {
  return {header_of(m), fault_command(m)};
}

// --- suspftc/control_command --------------------------------------------------------------

namespace {

constexpr std::string_view kVerbs[] = {"pause", "resume", "step", "run_until",
                                       "reset", "mode",   "ftc",  "pace"};

// Optional numbers travel as sentinels: ftc delay < 0 and pace rtf == 0 keep the current
// value; anything else (NaN included) is the value, for the World to check.
Decoded<Command> control_command(const suspftc_msg_ControlCommand& m) {
  const std::string_view verb = get_string(m.verb);
  const std::string_view text = get_string(m.text);
  const double n = m.number;
  if (verb == "pause") return Command{Pause{}};
  if (verb == "resume") return Command{Resume{}};
  if (verb == "step") return Command{StepN{m.steps}};
  if (verb == "run_until") return Command{RunUntil{n}};
  if (verb == "reset") {
    return Command{Reset{flag(m.has_seed) ? std::optional<std::uint64_t>(m.seed) : std::nullopt}};
  }
  if (verb == "mode") {
    const auto mode = mode_from_string(text);
    if (!mode) return Malformed{"mode: " + not_a_mode(text)};
    return Command{SetMode{*mode}};
  }
  if (verb == "ftc") {
    if (text != "on" && text != "off")
      return Malformed{"ftc: " + not_one_of(text, "an ftc setting", {"on", "off"})};
    SetFtc c;
    c.enabled = text == "on";
    if (!(n < 0.0)) c.detection_delay_s = n;
    const std::string_view source = get_string(m.ftc_source);
    if (source == "truth") {
      c.source = FtcSource::kTruth;
    } else if (source == "detector") {
      c.source = FtcSource::kDetector;
    } else if (!source.empty()) {
      return Malformed{"ftc source: " + not_one_of(source, "an ftc source", {"truth", "detector"})};
    }
    return Command{c};
  }
  if (verb == "pace") {
    const auto pace = pace_from_string(text);
    if (!pace) return Malformed{"pace: " + not_a_pace(text)};
    SetPace c;
    c.pace = *pace;
    if (n != 0.0) c.rtf = n;
    return Command{c};
  }
  return Malformed{"verb: " + not_one_of(verb, "a verb", kVerbs)};
}

}  // namespace

void to_msg(const CommandHeader& h, const Command& c, suspftc_msg_ControlCommand& out) {
  out = {};
  put_header(h, out);
  auto verb = [&](std::string_view v) { put_string(out.verb, v); };
  std::visit(Overloaded{
                 [&](const InjectFault&) {
                   throw std::invalid_argument("to_msg: a fault command is not a control command");
                 },
                 [&](const ClearFault&) {
                   throw std::invalid_argument("to_msg: a fault command is not a control command");
                 },
                 [&](const InjectActuatorFault&) {
                   throw std::invalid_argument("to_msg: a fault command is not a control command");
                 },
                 [&](const Pause&) { verb("pause"); },
                 [&](const Resume&) { verb("resume"); },
                 [&](const StepN& s) {
                   verb("step");
                   out.steps = s.steps;
                 },
                 [&](const RunUntil& r) {
                   verb("run_until");
                   out.number = r.t_s;
                 },
                 [&](const Reset& r) {
                   verb("reset");
                   out.has_seed = r.seed.has_value();
                   out.seed = r.seed.value_or(0);
                 },
                 [&](const SetMode& s) {
                   verb("mode");
                   put_string(out.text, to_string(s.mode));
                 },
                 [&](const SetFtc& f) {
                   verb("ftc");
                   put_string(out.text, f.enabled ? "on" : "off");
                   out.number = f.detection_delay_s.value_or(-1.0);
                   put_string(out.ftc_source, f.source ? to_string(*f.source) : "");
                 },
                 [&](const SetPace& p) {
                   verb("pace");
                   put_string(out.text, to_string(p.pace));
                   out.number = p.rtf.value_or(0.0);
                 },
             },
             c);
}

IncomingCommand from_msg(const suspftc_msg_ControlCommand& m) {
  return {header_of(m), control_command(m)};
}

// --- suspftc/ack --------------------------------------------------------------------------

void to_msg(const CommandAck& a, suspftc_msg_CommandAck& out) {
  put_header(a.header, out);
  out.accepted = a.result.accepted;
  put_string(out.reason, a.result.reason);
  out.effect_step = a.result.effect_step;
  out.effect_time_s = a.result.effect_time_s;
}

CommandAck from_msg(const suspftc_msg_CommandAck& m) {
  CommandAck a;
  a.header = header_of(m);
  a.result.accepted = flag(m.accepted);
  a.result.reason = get_string(m.reason);
  a.result.effect_step = m.effect_step;
  a.result.effect_time_s = m.effect_time_s;
  return a;
}

}  // namespace suspftc::dds
