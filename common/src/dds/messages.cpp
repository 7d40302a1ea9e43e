#include "suspftc/dds/messages.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "suspftc/util/names.hpp"
#include "suspftc/util/overloaded.hpp"

namespace suspftc::dds {
namespace {

// The enumerations that travel as octets: an unknown value is a reason, never a default.
std::optional<std::string> check_mode(std::uint8_t v) {
  if (v < kModeNames.size()) return std::nullopt;
  return fmt::format("controller_mode = {}: expected 0 (passive), 1 (smc) or 2 (external)", v);
}
std::optional<std::string> check_ftc_action(std::uint8_t v) {
  if (v < kNumFtcActions) return std::nullopt;
  return fmt::format(
      "ftc_action = {}: expected 0 (off), 1 (nominal), 2 (heave->observer), 3 (critical), 4 "
      "(reallocated), 5 (compensated) or 6 (degraded)",
      v);
}
// An actuator fault mask: per corner, bit k = actuator fault kind k.
std::optional<std::string> read_actuator_faults(const std::uint8_t (&in)[kNumCorners],
                                                ActuatorFaultMask& out) {
  for (int i = 0; i < kNumCorners; ++i) {
    if (in[i] >> kNumActuatorFaultKinds) {
      return fmt::format("actuator_faults[{}] = {:#04x}: expected actuator fault-kind bits 0..{}",
                         kActuatorNames[i], in[i], kNumActuatorFaultKinds - 1);
    }
    out[i] = in[i];
  }
  return std::nullopt;
}

std::optional<std::string> check_corner_bits(std::string_view field, std::uint8_t v) {
  if (v >> kNumCorners)
    return fmt::format("{} = {:#04x}: expected corner bits 0..{}", field, v, kNumCorners - 1);
  return std::nullopt;
}

// A fault mask: per sensor, bit k = fault kind k.
std::optional<std::string> read_faults(const std::uint8_t (&in)[kNumSensors], FaultMask& out) {
  constexpr unsigned kKnown = (1u << kNumFaultKinds) - 1u;
  for (int i = 0; i < kNumSensors; ++i) {
    if ((in[i] & ~kKnown) != 0)
      return fmt::format("faults[{}] = {:#04x}: expected fault-kind bits 0..{}", kSensorNames[i],
                         in[i], kNumFaultKinds - 1);
    out[i] = in[i];
  }
  return std::nullopt;
}

static_assert(suspftc_msg_kNumResiduals == kNumResiduals, "idl/suspftc.idl's residuals");
static_assert(suspftc_msg_kNumSensors == kNumSensors, "idl/suspftc.idl's sensors");

// The detector's part of a state or status message: the residuals as they are (a NaN says
// a reading gave no number), alarm bits of the 11 residuals, per sensor 0, 1 or 2.
std::optional<std::string> read_fdi(const double (&residual)[kNumResiduals], std::uint16_t alarms,
                                    const std::uint8_t (&isolated)[kNumSensors], FdiStatus& out) {
  constexpr unsigned kKnown = (1u << kNumResiduals) - 1u;
  if ((alarms & ~kKnown) != 0)
    return fmt::format("fdi_alarms = {:#06x}: expected residual bits 0..{}", alarms,
                       kNumResiduals - 1);
  for (int i = 0; i < kNumSensors; ++i) {
    if (isolated[i] > kCandidate)
      return fmt::format("fdi_isolated[{}] = {}: expected 0 (no), 1 (isolated) or 2 (candidate)",
                         kSensorNames[i], isolated[i]);
    out.isolated[i] = isolated[i];
  }
  for (int r = 0; r < kNumResiduals; ++r) out.residual[r] = residual[r];
  out.alarms = alarms;
  return std::nullopt;
}

}  // namespace

// --- suspftc/state -------------------------------------------------------------------------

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
  for (int i = 0; i < kNumCorners; ++i) m.actuator_faults[i] = s.actuator_faults[i];
  m.ftc_reallocated = s.ftc.actuators_reallocated;
  m.ftc_derated = s.ftc.actuators_derated;
  for (int r = 0; r < kNumResiduals; ++r) m.fdi_residual[r] = s.fdi.residual[r];
  m.fdi_alarms = s.fdi.alarms;
  for (int i = 0; i < kNumSensors; ++i) m.fdi_isolated[i] = s.fdi.isolated[i];
  m.ftc_substituted = s.ftc.substituted;
  for (int i = 0; i < kNumStates; ++i) m.y_ctrl[i] = s.y_ctrl[i];
  m.ftc_saturated = s.ftc.saturated_substituted;
  m.ftc_degraded = s.ftc.degraded_sensors;
  m.ftc_corners_passive = s.ftc.corners_passive;
  m.ftc_axes_dropped = s.ftc.axes_dropped;
  m.ftc_car_passive = s.ftc.car_passive;
  m.airborne = s.airborne;
}

void to_msg(const StateSample& s, suspftc_msg_VehicleState& out) {
  to_msg(s.sample, s.vehicle_id, s.sample_period_s, out);
}

Decoded<StateSample> from_msg(const suspftc_msg_VehicleState& m) {
  if (auto why = check_mode(m.controller_mode)) return Malformed{*why};
  if (auto why = check_ftc_action(m.ftc_action)) return Malformed{*why};
  constexpr unsigned kKnownSensors = (1u << kNumSensors) - 1u;
  if ((m.ftc_critical & ~kKnownSensors) != 0)
    return Malformed{fmt::format("ftc_critical = {:#06x}: expected sensor bits 0..{}",
                                 m.ftc_critical, kNumSensors - 1)};
  if ((m.ftc_substituted & ~kKnownSensors) != 0)
    return Malformed{fmt::format("ftc_substituted = {:#06x}: expected sensor bits 0..{}",
                                 m.ftc_substituted, kNumSensors - 1)};
  if ((m.ftc_saturated & ~m.ftc_substituted) != 0)
    return Malformed{
        fmt::format("ftc_saturated = {:#06x}: expected bits of ftc_substituted ({:#06x})",
                    m.ftc_saturated, m.ftc_substituted)};
  if ((m.ftc_degraded & ~kKnownSensors) != 0)
    return Malformed{fmt::format("ftc_degraded = {:#06x}: expected sensor bits 0..{}",
                                 m.ftc_degraded, kNumSensors - 1)};
  if (m.ftc_axes_dropped > 0b111)
    return Malformed{
        fmt::format("ftc_axes_dropped = {:#04x}: expected axis bits 0..2 (heave, "
                    "pitch, roll)",
                    m.ftc_axes_dropped)};
  StateSample out;
  Sample& s = out.sample;
  if (auto why = read_faults(m.faults, s.faults)) return Malformed{*why};
  if (auto why = read_actuator_faults(m.actuator_faults, s.actuator_faults)) return Malformed{*why};
  if (auto why = check_corner_bits("ftc_reallocated", m.ftc_reallocated)) return Malformed{*why};
  if (auto why = check_corner_bits("ftc_derated", m.ftc_derated)) return Malformed{*why};
  if (auto why = check_corner_bits("ftc_corners_passive", m.ftc_corners_passive))
    return Malformed{*why};
  out.vehicle_id = get_string(m.vehicle_id);
  out.sample_period_s = m.sample_period_s;
  s.step = m.step;
  s.t_s = m.sim_time_s;
  for (int i = 0; i < kNumStates; ++i) {
    s.x[i] = m.x[i];
    s.y[i] = m.y[i];
    s.y_ctrl[i] = m.y_ctrl[i];
  }
  s.estimate = {m.z_hat_m, m.zd_hat_m_s};
  s.accel = {m.body_accel[0], m.body_accel[1], m.body_accel[2]};
  for (int i = 0; i < kNumCorners; ++i) {
    s.actuator_force_n[i] = m.actuator_force_n[i];
    s.desired_force_n[i] = m.desired_force_n[i];
    s.servo_input_m[i] = m.servo_input_m[i];
    s.road_height_m[i] = m.road_height_m[i];
  }
  s.mode = static_cast<ControllerMode>(m.controller_mode);
  s.ftc.action = static_cast<FtcAction>(m.ftc_action);
  s.ftc.critical_sensors = m.ftc_critical;
  s.ftc.heave_substituted = flag(m.heave_substituted);
  s.ftc.actuators_reallocated = m.ftc_reallocated;
  s.ftc.actuators_derated = m.ftc_derated;
  s.ftc.substituted = m.ftc_substituted;
  s.ftc.saturated_substituted = m.ftc_saturated;
  s.ftc.degraded_sensors = m.ftc_degraded;
  s.ftc.corners_passive = m.ftc_corners_passive;
  s.ftc.axes_dropped = m.ftc_axes_dropped;
  s.ftc.car_passive = flag(m.ftc_car_passive);
  // Only the four wheels' bits mean anything; the others of a malformed message are dropped.
  s.airborne = static_cast<std::uint8_t>(m.airborne & ((1u << kNumCorners) - 1));
  if (auto why = read_fdi(m.fdi_residual, m.fdi_alarms, m.fdi_isolated, s.fdi))
    return Malformed{*why};
  // Only the 15 sensor bits mean anything; the others of a malformed message are dropped.
  s.saturated_sensors =
      static_cast<SaturationMask>(m.saturated_sensors & ((1u << kNumSensors) - 1));
  return out;
}

// --- suspftc/actuator_command -------------------------------------------------------------

void to_msg(const AnswerHeader& h, const ExternalCommand& c, suspftc_msg_ActuatorCommand& out) {
  put_string(out.vehicle_id, h.vehicle_id);
  put_string(out.controller_id, h.controller_id);
  out.step = h.step;
  out.level = static_cast<std::uint8_t>(c.level);
  for (int i = 0; i < kNumCorners; ++i) out.value[i] = c.value[i];
}

IncomingAnswer from_msg(const suspftc_msg_ActuatorCommand& m) {
  AnswerHeader h{std::string(get_string(m.vehicle_id)), std::string(get_string(m.controller_id)),
                 m.step};
  if (m.level > 1)
    return {std::move(h), Malformed{fmt::format("level {}: expected 0 (valve) or 1 (force)",
                                                static_cast<int>(m.level))}};
  ExternalCommand c;
  c.level = m.level == 0 ? CommandLevel::kValve : CommandLevel::kForce;
  for (int i = 0; i < kNumCorners; ++i) c.value[i] = m.value[i];
  return {std::move(h), c};
}

// --- suspftc/event ------------------------------------------------------------------------

void to_msg(const EventReport& e, suspftc_msg_SimEventMsg& out) {
  put_string(out.vehicle_id, e.vehicle_id);
  out.step = e.step;
  out.sim_time_s = e.t_s;
  put_string(out.text, e.text);
}

EventReport from_msg(const suspftc_msg_SimEventMsg& m) {
  return {std::string(get_string(m.vehicle_id)), m.step, m.sim_time_s,
          std::string(get_string(m.text))};
}

// --- suspftc/status -----------------------------------------------------------------------

namespace {
// The status fields that travel as they are, named alike on both sides: one list for both
// directions, so a field cannot be sent and not read.
template <class From, class To>
void copy_plain_fields(const From& from, To& to) {
  to.rtf_target = from.rtf_target;
  to.rtf_measured = from.rtf_measured;
  to.step = from.step;
  to.sim_time_s = from.sim_time_s;
  to.sample_period_s = from.sample_period_s;
  to.detection_delay_s = from.detection_delay_s;
  to.overruns = from.overruns;
  to.late_samples = from.late_samples;
  to.solver_steps = from.solver_steps;
  to.solver_failures = from.solver_failures;
  to.commands_accepted = from.commands_accepted;
  to.commands_rejected = from.commands_rejected;
  to.controller_fallbacks = from.controller_fallbacks;
  to.watchdog_trips = from.watchdog_trips;
  to.state_readers = from.state_readers;
}
}  // namespace

void to_msg(const ServerStatus& s, suspftc_msg_ServerStatus& out) {
  put_string(out.vehicle_id, s.vehicle_id);
  put_string(out.pace, to_string(s.pace));
  out.paused = s.paused;
  out.halted = s.halted;
  out.controller_mode = static_cast<std::uint8_t>(s.mode);
  out.ftc_enabled = s.ftc_enabled;
  for (int i = 0; i < kNumSensors; ++i) out.faults[i] = s.faults[i];
  for (int i = 0; i < kNumCorners; ++i) out.actuator_faults[i] = s.actuator_faults[i];
  for (int i = 0; i < kNumSensors; ++i) out.pending_faults[i] = s.pending_faults[i];
  for (int i = 0; i < kNumCorners; ++i)
    out.pending_actuator_faults[i] = s.pending_actuator_faults[i];
  out.ftc_action = static_cast<std::uint8_t>(s.ftc_action);
  out.ftc_source = static_cast<std::uint8_t>(s.ftc_source);
  put_string(out.external_controller, s.external_controller);
  put_string(out.server_host, s.server.host);
  out.server_pid = s.server.pid;
  out.server_claimed_unix_ns = s.server.claimed_unix_ns;
  for (int r = 0; r < kNumResiduals; ++r) out.fdi_residual[r] = s.fdi.residual[r];
  out.fdi_alarms = s.fdi.alarms;
  for (int i = 0; i < kNumSensors; ++i) out.fdi_isolated[i] = s.fdi.isolated[i];
  put_string(out.scenario, s.scenario);
  put_string(out.scenario_file, s.scenario_file);
  out.scenario_seed = s.scenario_seed;
  out.tyre_contact = static_cast<std::uint8_t>(s.tyre_contact);
  for (int i = 0; i < kNumCorners; ++i) {
    out.airborne_fraction[i] = s.airborne_fraction[i];
    out.tyre_load_rms_over_static[i] = s.tyre_load_rms_over_static[i];
    out.travel_peak_over_stroke[i] = s.travel_peak_over_stroke[i];
  }
  copy_plain_fields(s, out);
}

Decoded<ServerStatus> from_msg(const suspftc_msg_ServerStatus& m) {
  ServerStatus s;
  const std::string_view pace = get_string(m.pace);
  const auto p = pace_from_string(pace);
  if (!p) return Malformed{"pace: " + not_a_pace(pace)};
  if (auto why = check_mode(m.controller_mode)) return Malformed{*why};
  if (auto why = check_ftc_action(m.ftc_action)) return Malformed{*why};
  if (m.ftc_source > static_cast<std::uint8_t>(FtcSource::kDetector))
    return Malformed{
        fmt::format("ftc_source: {} is not an ftc source (expected 0 truth or 1 "
                    "detector)",
                    m.ftc_source)};
  if (auto why = read_faults(m.faults, s.faults)) return Malformed{*why};
  if (auto why = read_actuator_faults(m.actuator_faults, s.actuator_faults)) return Malformed{*why};
  if (auto why = read_faults(m.pending_faults, s.pending_faults))
    return Malformed{"pending_" + *why};
  if (auto why = read_actuator_faults(m.pending_actuator_faults, s.pending_actuator_faults))
    return Malformed{"pending_" + *why};
  if (auto why = read_fdi(m.fdi_residual, m.fdi_alarms, m.fdi_isolated, s.fdi))
    return Malformed{*why};
  if (m.tyre_contact > static_cast<std::uint8_t>(TyreContact::kUnilateral))
    return Malformed{
        fmt::format("tyre_contact: {} is not a tyre contact (expected 0 linear or 1 unilateral)",
                    m.tyre_contact)};
  s.tyre_contact = static_cast<TyreContact>(m.tyre_contact);
  for (int i = 0; i < kNumCorners; ++i) {
    const double f = m.airborne_fraction[i];
    if (!(f >= 0.0 && f <= 1.0))
      return Malformed{
          fmt::format("airborne_fraction[{}]: {} is not a fraction in [0, 1]", kCornerNames[i], f)};
    s.airborne_fraction[i] = f;
    // Ratios of magnitudes: finite and not negative.
    for (const auto& [name, value] :
         {std::pair{"tyre_load_rms_over_static", m.tyre_load_rms_over_static[i]},
          std::pair{"travel_peak_over_stroke", m.travel_peak_over_stroke[i]}}) {
      if (!(std::isfinite(value) && value >= 0.0))
        return Malformed{
            fmt::format("{}[{}]: {} is not a finite ratio >= 0", name, kCornerNames[i], value)};
    }
    s.tyre_load_rms_over_static[i] = m.tyre_load_rms_over_static[i];
    s.travel_peak_over_stroke[i] = m.travel_peak_over_stroke[i];
  }
  s.vehicle_id = get_string(m.vehicle_id);
  s.pace = *p;
  s.paused = flag(m.paused);
  s.halted = flag(m.halted);
  s.mode = static_cast<ControllerMode>(m.controller_mode);
  s.ftc_enabled = flag(m.ftc_enabled);
  s.ftc_action = static_cast<FtcAction>(m.ftc_action);
  s.ftc_source = static_cast<FtcSource>(m.ftc_source);
  s.external_controller = get_string(m.external_controller);
  s.server = ServerIdentity{std::string(get_string(m.server_host)), m.server_pid,
                            m.server_claimed_unix_ns};
  s.scenario = get_string(m.scenario);
  s.scenario_file = get_string(m.scenario_file);
  s.scenario_seed = m.scenario_seed;
  copy_plain_fields(m, s);
  return s;
}

}  // namespace suspftc::dds
