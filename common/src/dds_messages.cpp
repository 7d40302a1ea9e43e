#include <fmt/format.h>

#include <cmath>

#include "suspftc/dds/messages.hpp"

namespace suspftc::dds {

void to_msg(const Sample& s, std::string_view vehicle_id, double ts, suspftc_msg_VehicleState& m) {
  put_string(m.vehicle_id, vehicle_id);
  m.step = s.step;
  m.sim_time_s = s.t_s;
  m.sample_period_s = ts;
  for (int i = 0; i < kNumStates; ++i) {
    m.x[i] = s.x[i];
    m.y[i] = s.y[i];
  }
  m.z_hat_m = s.estimate.z_m;
  m.zd_hat_m_s = s.estimate.zd_m_s;
  m.body_accel[0] = s.accel.heave_m_s2;
  m.body_accel[1] = s.accel.pitch_rad_s2;
  m.body_accel[2] = s.accel.roll_rad_s2;
  for (int i = 0; i < kNumCorners; ++i) {
    m.actuator_force_n[i] = s.actuator_force_n[i];
    m.desired_force_n[i] = s.desired_force_n[i];
    m.servo_input_m[i] = s.servo_input_m[i];
    m.road_height_m[i] = s.road_height_m[i];
  }
  m.controller_mode = static_cast<std::uint8_t>(s.mode);
  for (int i = 0; i < kNumSensors; ++i) m.faults[i] = s.faults[i];
  m.ftc_action = static_cast<std::uint8_t>(s.ftc.action);
  m.ftc_critical = s.ftc.critical_sensors;
  m.heave_substituted = s.ftc.heave_substituted;
  m.saturated_sensors = s.saturated_sensors;
}

Sample from_msg(const suspftc_msg_VehicleState& m) {
  Sample s;
  s.step = m.step;
  s.t_s = m.sim_time_s;
  for (int i = 0; i < kNumStates; ++i) {
    s.x[i] = m.x[i];
    s.y[i] = m.y[i];
  }
  s.estimate = {m.z_hat_m, m.zd_hat_m_s};
  s.accel = {m.body_accel[0], m.body_accel[1], m.body_accel[2]};
  for (int i = 0; i < kNumCorners; ++i) {
    s.actuator_force_n[i] = m.actuator_force_n[i];
    s.desired_force_n[i] = m.desired_force_n[i];
    s.servo_input_m[i] = m.servo_input_m[i];
    s.road_height_m[i] = m.road_height_m[i];
  }
  s.mode = m.controller_mode <= 2 ? static_cast<ControllerMode>(m.controller_mode)
                                  : ControllerMode::kPassive;
  for (int i = 0; i < kNumSensors; ++i) s.faults[i] = m.faults[i];
  s.ftc.action = m.ftc_action <= 3 ? static_cast<FtcAction>(m.ftc_action) : FtcAction::kOff;
  s.ftc.critical_sensors = m.ftc_critical;
  s.ftc.heave_substituted = flag(m.heave_substituted);
  // Only the 15 sensor bits mean anything; the others of a malformed message are dropped.
  s.saturated_sensors =
      static_cast<SaturationMask>(m.saturated_sensors & ((1u << kNumSensors) - 1));
  return s;
}

namespace {

std::string list_of(auto names) {
  std::string out;
  for (auto n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

std::string non_finite(const char* field, double v) {
  return fmt::format("{} = {}: expected a finite number", field, v);
}

}  // namespace

Parsed from_msg(const suspftc_msg_FaultCommand& m) {
  const std::string_view sensor_name = get_string(m.sensor);
  if (flag(m.clear)) {
    if (sensor_name == "all" || sensor_name.empty()) return Command{ClearFault{}};
    const auto sensor = sensor_from_string(sensor_name);
    if (!sensor) {
      return fmt::format("sensor '{}': unknown; expected all or one of: {}", sensor_name,
                         list_of(kSensorNames));
    }
    return Command{ClearFault{*sensor}};
  }
  const auto sensor = sensor_from_string(sensor_name);
  if (!sensor)
    return fmt::format("sensor '{}': unknown; expected one of: {}", sensor_name,
                       list_of(kSensorNames));
  const std::string_view kind_name = get_string(m.kind);
  const auto kind = fault_kind_from_string(kind_name);
  if (!kind)
    return fmt::format("kind '{}': unknown; expected one of: {}", kind_name,
                       list_of(kFaultKindNames));
  InjectFault c;
  c.spec.sensor = *sensor;
  c.spec.kind = *kind;
  if (flag(m.has_value)) {
    if (!std::isfinite(m.value)) return non_finite("value", m.value);
    c.spec.value = m.value;
  }
  c.spec.sigma = m.sigma;
  c.spec.amplitude = m.amplitude;
  c.spec.rate_hz = m.rate_hz;
  c.start_now = flag(m.start_now);
  c.spec.start_s = flag(m.start_now) ? 0.0 : m.start_s;
  if (!flag(m.start_now) && !std::isfinite(m.start_s)) return non_finite("start_s", m.start_s);
  if (flag(m.has_duration)) c.spec.duration_s = m.duration_s;
  if (flag(m.has_seed)) c.spec.seed = m.seed;
  try {
    FaultSpec probe = c.spec;
    probe.start_s = 0.0;  // the start is checked against sim time by the server
    validate(probe);
  } catch (const std::invalid_argument& e) {
    return std::string(e.what());
  }
  return Command{c};
}

Parsed from_msg(const suspftc_msg_ControlCommand& m) {
  const std::string_view verb = get_string(m.verb);
  const std::string_view text = get_string(m.text);
  const double n = m.number;
  auto whole = [&](const char* what) -> std::optional<std::string> {
    if (!std::isfinite(n) || n < 0.0 || n != std::floor(n) || n > 1e15) {
      return fmt::format("{} {}: expected a whole number >= 0", what, n);
    }
    return std::nullopt;
  };
  if (verb == "pause") return Command{Pause{}};
  if (verb == "resume") return Command{Resume{}};
  if (verb == "step") {
    if (auto err = whole("step")) return *err;
    if (n < 1) return fmt::format("step {}: expected at least 1 step", n);
    return Command{StepN{static_cast<std::uint64_t>(n)}};
  }
  if (verb == "run_until") {
    if (!std::isfinite(n)) return non_finite("run_until", n);
    return Command{RunUntil{n}};
  }
  if (verb == "reset") {
    if (n < 0) return Command{Reset{}};  // negative: keep the scenario's seed
    if (auto err = whole("reset seed")) return *err;
    return Command{Reset{static_cast<std::uint64_t>(n)}};
  }
  if (verb == "mode") {
    if (text == "passive") return Command{SetMode{ControllerMode::kPassive}};
    if (text == "smc") return Command{SetMode{ControllerMode::kSmc}};
    if (text == "external") return Command{SetMode{ControllerMode::kExternal}};
    return fmt::format("mode '{}': unknown; expected passive, smc or external", text);
  }
  if (verb == "ftc") {
    SetFtc c;
    if (text == "on") {
      c.enabled = true;
    } else if (text == "off") {
      c.enabled = false;
    } else {
      return fmt::format("ftc '{}': expected on or off", text);
    }
    if (!std::isfinite(n)) return non_finite("ftc delay", n);
    if (n >= 0.0) c.detection_delay_s = n;  // negative: keep the current delay
    return Command{c};
  }
  if (verb == "pace") {
    const auto pace = pace_from_string(text);
    if (!pace) return fmt::format("pace '{}': unknown; expected realtime, fast or lockstep", text);
    SetPace c;
    c.pace = *pace;
    if (!std::isfinite(n) || n < 0.0)
      return fmt::format("rtf {}: expected a real-time factor > 0, or 0 to keep the current one",
                         n);
    if (n > 0.0) c.rtf = n;
    return Command{c};
  }
  return fmt::format(
      "verb '{}': unknown; expected one of: pause, resume, step, run_until, reset, mode, ftc, pace",
      verb);
}

void to_msg(const CommandResult& r, std::string_view vehicle_id, std::uint64_t command_id,
            std::string_view client_id, suspftc_msg_CommandAck& out) {
  put_string(out.vehicle_id, vehicle_id);
  out.command_id = command_id;
  put_string(out.client_id, client_id);
  out.accepted = r.accepted;
  put_string(out.reason, r.reason);
  out.effect_step = r.effect_step;
  out.effect_time_s = r.effect_time_s;
}

void to_msg(const SimEvent& e, std::string_view vehicle_id, suspftc_msg_SimEventMsg& out) {
  put_string(out.vehicle_id, vehicle_id);
  out.step = e.step;
  out.sim_time_s = e.t_s;
  put_string(out.text, describe(e));
}

}  // namespace suspftc::dds
