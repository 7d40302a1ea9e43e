#include "suspftc/estimation/ftc_supervisor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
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
// A corner's sensors (its wheel sensor, its load cell, its LVDT when the spool model does not
// stand): the corner, or -1.
int corner_of_sensor(int sensor) {
  const auto s = static_cast<SensorId>(sensor);
  if (s >= SensorId::kWheelFr && s <= SensorId::kWheelRl)
    return sensor - static_cast<int>(SensorId::kWheelFr);
  if (is_spool(sensor)) return sensor - static_cast<int>(SensorId::kSpoolFr);
  if (s >= SensorId::kForceFr) return sensor - static_cast<int>(SensorId::kForceFr);
  return -1;
}
// Whether the sensors held faulty span more than one unit the detector isolates: a body
// axis, a corner's pair (its wheel sensor and load cell), an LVDT.
bool spans_several_units(const std::array<bool, kNumSensors>& isolated) {
  unsigned units = 0;  // bits 0-2: the axes; 3-6: the corners' pairs; 7-10: the LVDTs
  for (int s = 0; s < kNumSensors; ++s) {
    if (!isolated[s]) continue;
    const int spool = s - static_cast<int>(SensorId::kSpoolFr);
    units |= s < 3 ? 1u << s : is_spool(s) ? 1u << (7 + spool) : 1u << (3 + corner_of_sensor(s));
  }
  return std::popcount(units) > 1;
}
// Layer 1's axes in the order of the body sensors (heave, pitch, roll: SensorId 0..2).
constexpr int kNumBodyAxes = 3;
constexpr std::array<std::string_view, kNumBodyAxes> kBodyAxisNames = {"heave", "pitch", "roll"};
// What each substitution is called in the status.
std::string_view estimate_name(int sensor) {
  const auto s = static_cast<SensorId>(sensor);
  return s == SensorId::kHeave ? "observer" : is_spool(sensor) ? "model" : "estimate";
}

}  // namespace

void validate(const FtcConfig& c) {
  require(std::isfinite(c.detection_delay_s) && c.detection_delay_s >= 0.0, "ftc.detection_delay_s",
          c.detection_delay_s, "a finite delay >= 0 s");
  const auto fraction = [](double f, const char* key) {
    require(std::isfinite(f) && f >= 0.0 && f <= 1.0, key, f,
            "a fraction in [0, 1] (the model uncertainty the rebuild is trusted to)");
  };
  fraction(c.rebuild_tolerance.observer, "ftc.rebuild_tolerance.observer");
  fraction(c.rebuild_tolerance.body_model, "ftc.rebuild_tolerance.body_model");
  fraction(c.rebuild_tolerance.spool_model, "ftc.rebuild_tolerance.spool_model");
}

std::string_view to_string(FtcCritical critical) {
  return critical == FtcCritical::kSafe ? "safe" : "continue";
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
      out += fmt::format("{}{}->{}{}", out.empty() ? "" : ";", kSensorNames[i], estimate_name(i),
                         s.saturated_substituted & (1u << i) ? "(saturated)" : "");
  }
  for (int i = 0; i < kNumSensors; ++i) {
    if (s.critical_sensors & (1u << i))
      out += fmt::format("{}critical:{}", out.empty() ? "" : ";", kSensorNames[i]);
  }
  if (s.car_passive) out += fmt::format("{}car->passive", out.empty() ? "" : ";");
  for (int c = 0; c < kNumCorners; ++c) {
    if (s.corners_passive & (1u << c))
      out += fmt::format("{}corner_{}->passive", out.empty() ? "" : ";", kCornerNames[c]);
  }
  for (int a = 0; a < kNumBodyAxes; ++a) {
    if (s.axes_dropped & (1u << a))
      out += fmt::format("{}{}->dropped", out.empty() ? "" : ";", kBodyAxisNames[a]);
  }
  for (int c = 0; c < kNumActuators; ++c) {
    if (s.actuators_reallocated & (1u << c))
      out += fmt::format("{}{}->reallocated", out.empty() ? "" : ";", kActuatorNames[c]);
    if (s.actuators_derated & (1u << c))
      out += fmt::format("{}{}->derated", out.empty() ? "" : ";", kActuatorNames[c]);
  }
  return out;
}

FtcSupervisor::FtcSupervisor(const FtcConfig& config, const ModelUncertainty& uncertainty)
    : config_(config) {
  validate(config_);
  // The groups each rebuild's model reads (RebuildTolerance): the body's equations need the
  // masses, springs and dampers (the load cells give the actuator forces); the spool model
  // the hydraulics.
  const double body = std::max({uncertainty[ParamGroup::kMasses], uncertainty[ParamGroup::kSprings],
                                uncertainty[ParamGroup::kDampers]});
  observer_stands_ = body <= config_.rebuild_tolerance.observer;
  body_model_stands_ = body <= config_.rebuild_tolerance.body_model;
  spool_model_stands_ =
      uncertainty[ParamGroup::kHydraulics] <= config_.rebuild_tolerance.spool_model;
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
                                const ActuatorFaultMask& actuators, SaturationMask saturated,
                                bool ambiguous) {
  // Nothing faulty or saturated (most samples of most runs): what the loops below would find,
  // without them.
  if (all_clear(active) && all_clear(actuators) && saturated == 0 && !ambiguous) {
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
    // Only the kinds whose plan is to reallocate (ftc.actuator_response): a corner whose every
    // fault is left to the others is commanded as a healthy one.
    bool loses = false, reallocates = false;
    for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
      if (!(actuators[c] & (1u << k)) || config_.actuator_response[k] == ActuatorResponse::kLeave)
        continue;
      reallocates = true;
      loses = loses || loses_actuator(static_cast<ActuatorFaultKind>(k));
    }
    if (!reallocates) continue;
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
  // cells; the body model the wheels and the load cells; the spool model no sensor. Only a
  // fault stops one, not a saturated input (see the header).
  bool observer_healthy = observer_stands_, body_model_healthy = body_model_stands_;
  for (int s = 0; s < kNumSensors; ++s) {
    observer_healthy = observer_healthy && !(observer_input(s) && active[s]);
    body_model_healthy = body_model_healthy && !(is_wheel_or_load_cell(s) && active[s]);
  }
  auto rebuilt = [&](int s) {
    const auto id = static_cast<SensorId>(s);
    return id == SensorId::kHeave                              ? observer_healthy
           : (id == SensorId::kPitch || id == SensorId::kRoll) ? body_model_healthy
                                                               : is_spool(s) && spool_model_stands_;
  };
  std::uint16_t unrebuilt = 0;
  for (int s = 0; s < kNumSensors; ++s) {
    const auto bit = static_cast<std::uint16_t>(1u << s);
    if (isolated[s]) {
      if (rebuilt(s)) {
        st.substituted = static_cast<std::uint16_t>(st.substituted | bit);
      } else {
        unrebuilt = static_cast<std::uint16_t>(unrebuilt | bit);
      }
    } else if ((saturated & bit) && active[s] == 0 && rebuilt(s)) {
      // Saturated, not faulty: the rebuild while it lasts (a sensor held faulty but not yet
      // isolated keeps its reading, as it would unsaturated).
      st.substituted = static_cast<std::uint16_t>(st.substituted | bit);
      st.saturated_substituted = static_cast<std::uint16_t>(st.saturated_substituted | bit);
    }
  }
  // The detector isolates one fault at a time (a body axis, a corner's pair, an LVDT). An
  // isolation that spans more than one of those is its hypothesis broken, not two faults it
  // has found: measured on the closed-loop matrix with the model 10 % off, such sets named a
  // wrong corner or a wrong axis beside the right one (a front-right wheel gain isolated as
  // roll with the rear-left corner), and acting on them ran the car up to 3x passive. The
  // detector's source treats them as ambiguous: the floor. Ground truth names real faults.
  if (config_.source == FtcSource::kDetector && spans_several_units(isolated)) ambiguous = true;
  if (config_.critical == FtcCritical::kContinue) {
    st.critical_sensors = unrebuilt;
  } else {
    choose_degraded_law(unrebuilt, ambiguous && config_.source == FtcSource::kDetector, st);
  }
  constexpr auto kHeaveBit = static_cast<std::uint16_t>(1u << static_cast<int>(SensorId::kHeave));
  st.heave_substituted = (st.substituted & kHeaveBit) != 0;
  const bool degraded = st.car_passive || st.corners_passive || st.axes_dropped;
  st.action = st.critical_sensors           ? FtcAction::kCritical
              : degraded                    ? FtcAction::kDegraded
              : st.substituted == kHeaveBit ? FtcAction::kHeaveObserver
              : st.substituted              ? FtcAction::kCompensated
              : (lost | derated)            ? FtcAction::kReallocated
                                            : FtcAction::kNominal;
  return st;
}

void FtcSupervisor::choose_degraded_law(std::uint16_t unrebuilt, bool ambiguous,
                                        FtcStatus& st) const {
  st.degraded_sensors = unrebuilt;
  std::uint8_t corners = 0, axes = 0;
  for (int s = 0; s < kNumSensors; ++s) {
    if (!(unrebuilt & (1u << s))) continue;
    if (const int c = corner_of_sensor(s); c >= 0) {
      corners = static_cast<std::uint8_t>(corners | (1u << c));
    } else if (s < kNumBodyAxes) {
      axes = static_cast<std::uint8_t>(axes | (1u << s));
    }
  }
  // The floor: nothing the detector can name, two corners (two actuators cannot hold three
  // body motions), or no body axis left to control.
  const int num_corners = std::popcount(static_cast<unsigned>(corners));
  if (ambiguous || num_corners > 1 || axes == (1u << kNumBodyAxes) - 1u) {
    st.car_passive = true;
    return;
  }
  st.corners_passive = corners;
  st.axes_dropped = axes;
}

}  // namespace suspftc
