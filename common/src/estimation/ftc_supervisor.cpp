#include "suspftc/estimation/ftc_supervisor.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "suspftc/util/masks.hpp"
#include "suspftc/util/names.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

bool is_wheel_or_load_cell(int sensor) {
  const auto s = static_cast<SensorId>(sensor);
  return (s >= SensorId::kWheelFr && s <= SensorId::kWheelRl) || s >= SensorId::kForceFr;
}
bool is_spool(int sensor) {
  const auto s = static_cast<SensorId>(sensor);
  return s >= SensorId::kSpoolFr && s <= SensorId::kSpoolRl;
}
// The sensors whose readings the heave observer uses: pitch, roll, wheels, load cells (the
// spools do not enter the heave and pitch equations).
bool observer_input(int sensor) {
  return sensor != static_cast<int>(SensorId::kHeave) && !is_spool(sensor);
}
// What each substitution is called in the status.
std::string_view estimate_name(int sensor) {
  const auto s = static_cast<SensorId>(sensor);
  return s == SensorId::kHeave ? "observer" : is_spool(sensor) ? "model" : "estimate";
}

}  // namespace

void validate(const FtcConfig& c) {
  require(std::isfinite(c.detection_delay_s) && c.detection_delay_s >= 0.0, "ftc.detection_delay_s",
          c.detection_delay_s, "a finite delay >= 0 s");
}

std::string_view to_string(FtcAction action) {
  return name_of(action, kFtcActionNames);
}

std::string describe(const FtcStatus& s) {
  if (s.action == FtcAction::kOff || s.action == FtcAction::kNominal)
    return std::string(to_string(s.action));
  std::string out;
  for (int i = 0; i < kNumSensors; ++i) {
    if (s.substituted & (1u << i))
      out += fmt::format("{}{}->{}", out.empty() ? "" : ";", kSensorNames[i], estimate_name(i));
  }
  for (int i = 0; i < kNumSensors; ++i) {
    if (s.critical_sensors & (1u << i))
      out += fmt::format("{}critical:{}", out.empty() ? "" : ";", kSensorNames[i]);
  }
  for (int c = 0; c < kNumActuators; ++c) {
    if (s.actuators_reallocated & (1u << c))
      out += fmt::format("{}{}->reallocated", out.empty() ? "" : ";", kActuatorNames[c]);
    if (s.actuators_derated & (1u << c))
      out += fmt::format("{}{}->derated", out.empty() ? "" : ";", kActuatorNames[c]);
  }
  return out;
}

FtcSupervisor::FtcSupervisor(const FtcConfig& config) : config_(config) {
  validate(config_);
  reset();
}

void FtcSupervisor::reset() {
  faulty_since_s_.fill(-1.0);
  actuator_since_s_.fill(-1.0);
  actuator_kinds_.fill(0);
}

std::string_view to_string(FtcSource source) {
  return source == FtcSource::kDetector ? "detector" : "truth";
}

FtcStatus FtcSupervisor::update(double t_s, const FaultMask& active,
                                const ActuatorFaultMask& actuators) {
  // Nothing faulty (most samples of most runs): what the loops below would find, without them.
  if (all_clear(active) && all_clear(actuators)) {
    reset();
    FtcStatus st;
    if (config_.enabled) st.action = FtcAction::kNominal;
    return st;
  }
  const double delay_s = config_.source == FtcSource::kTruth ? config_.detection_delay_s : 0.0;
  std::array<bool, kNumSensors> isolated{};
  for (int s = 0; s < kNumSensors; ++s) {
    if (active[s] == 0) {
      faulty_since_s_[s] = -1.0;
    } else if (faulty_since_s_[s] < 0.0) {
      faulty_since_s_[s] = t_s;
    }
    isolated[s] = faulty_since_s_[s] >= 0.0 && t_s - faulty_since_s_[s] >= delay_s - 1e-12;
  }
  // Actuators: ground truth whatever the source (no residual watches them yet), known
  // detection_delay_s after the fault began; a change of kinds on a faulty actuator counts
  // from the change.
  std::uint8_t lost = 0, derated = 0;
  for (int c = 0; c < kNumActuators; ++c) {
    if (actuators[c] == 0) {
      actuator_since_s_[c] = -1.0;
    } else if (actuator_since_s_[c] < 0.0 || actuators[c] != actuator_kinds_[c]) {
      actuator_since_s_[c] = t_s;
    }
    actuator_kinds_[c] = actuators[c];
    if (actuator_since_s_[c] < 0.0 ||
        t_s - actuator_since_s_[c] < config_.detection_delay_s - 1e-12)
      continue;
    bool loses = false;
    for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
      if (actuators[c] & (1u << k))
        loses = loses || loses_actuator(static_cast<ActuatorFaultKind>(k));
    }
    if (loses) {
      lost = static_cast<std::uint8_t>(lost | (1u << c));
    } else {
      derated = static_cast<std::uint8_t>(derated | (1u << c));
    }
  }
  FtcStatus st;
  if (!config_.enabled) return st;
  st.actuators_reallocated = lost;
  st.actuators_derated = derated;
  // Which rebuilds stand: the heave observer reads pitch, roll, the wheels and the load
  // cells; the body model the wheels and the load cells; the spool model no sensor.
  bool observer_healthy = true, body_model_healthy = true;
  for (int s = 0; s < kNumSensors; ++s) {
    observer_healthy = observer_healthy && !(observer_input(s) && active[s]);
    body_model_healthy = body_model_healthy && !(is_wheel_or_load_cell(s) && active[s]);
  }
  for (int s = 0; s < kNumSensors; ++s) {
    if (!isolated[s]) continue;
    const auto id = static_cast<SensorId>(s);
    const bool rebuilt = id == SensorId::kHeave                              ? observer_healthy
                         : (id == SensorId::kPitch || id == SensorId::kRoll) ? body_model_healthy
                                                                             : is_spool(s);
    if (rebuilt) {
      st.substituted = static_cast<std::uint16_t>(st.substituted | (1u << s));
    } else {
      st.critical_sensors = static_cast<std::uint16_t>(st.critical_sensors | (1u << s));
    }
  }
  constexpr auto kHeaveBit = static_cast<std::uint16_t>(1u << static_cast<int>(SensorId::kHeave));
  st.heave_substituted = (st.substituted & kHeaveBit) != 0;
  st.action = st.critical_sensors           ? FtcAction::kCritical
              : st.substituted == kHeaveBit ? FtcAction::kHeaveObserver
              : st.substituted              ? FtcAction::kCompensated
              : (lost | derated)            ? FtcAction::kReallocated
                                            : FtcAction::kNominal;
  return st;
}

}  // namespace suspftc
