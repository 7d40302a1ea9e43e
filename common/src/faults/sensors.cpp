#include "suspftc/faults/sensors.hpp"

#include <fmt/format.h>

#include <cmath>

#include "suspftc/util/names.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

enum class SensorType { kHeave, kAngle, kWheel, kSpool, kForce };

SensorType type_of(SensorId sensor) {
  const int s = static_cast<int>(sensor);
  if (sensor == SensorId::kHeave) return SensorType::kHeave;
  if (sensor == SensorId::kPitch || sensor == SensorId::kRoll) return SensorType::kAngle;
  if (s <= static_cast<int>(SensorId::kWheelRl)) return SensorType::kWheel;
  if (s <= static_cast<int>(SensorId::kSpoolRl)) return SensorType::kSpool;
  return SensorType::kForce;
}

}  // namespace

std::optional<SensorId> sensor_from_string(std::string_view name) {
  return from_name<SensorId>(name, kSensorNames);
}

std::string not_a_sensor(std::string_view name, bool or_all) {
  if (!or_all) return not_one_of(name, "a sensor", kSensorNames);
  std::array<std::string_view, kNumSensors + 1> with_all{};
  with_all[0] = "all";
  for (int i = 0; i < kNumSensors; ++i) with_all[i + 1] = kSensorNames[i];
  return not_one_of(name, "a sensor", with_all);
}

namespace {
constexpr SensorStates states_of_sensor(SensorId sensor) {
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

// Every sensor's, once: the fault model and the range clip ask at every sample.
constexpr std::array<SensorStates, kNumSensors> kStatesOfSensor = [] {
  std::array<SensorStates, kNumSensors> t{};
  for (int s = 0; s < kNumSensors; ++s) t[s] = states_of_sensor(static_cast<SensorId>(s));
  return t;
}();
}  // namespace

SensorStates states_of(SensorId sensor) {
  return kStatesOfSensor[static_cast<std::size_t>(sensor)];
}

SensorRanges default_sensor_ranges() {
  // Each at least twice the largest value of its state in the paper's six experiments
  // (passive heave 0.25 m and 2.25 m/s, pitch 0.12 rad and 1.04 rad/s, wheels 0.14 m and
  // 1.72 m/s), except the LVDTs and the load cells, which cover what the hardware can do with
  // margin: the spool's 1.2 cm stroke (+3 mm) and the relief valves' 1.5 Ps setting (+0.5 Ps),
  // so that a healthy sensor never reads at a limit (docs/concepts.md, "Sensors").
  constexpr double kDefaultSupplyPa = 10342500.0;
  SensorRanges r{};
  for (int s = 0; s < kNumSensors; ++s) {
    switch (type_of(static_cast<SensorId>(s))) {
      case SensorType::kHeave:
        r[s].limit = {0.5, 5.0};
        break;
      case SensorType::kAngle:
        r[s].limit = {0.5, 5.24};  // a 300 deg/s automotive gyrometer
        break;
      case SensorType::kWheel:
        r[s].limit = {0.3, 5.0};
        break;
      case SensorType::kSpool:
        r[s].limit = {0.015, 0.0};
        break;
      case SensorType::kForce:
        r[s].limit = {2.0 * kDefaultSupplyPa, 0.0};
        break;
    }
  }
  return r;
}

std::string_view range_key(SensorId sensor, int j) {
  switch (type_of(sensor)) {
    case SensorType::kHeave:
    case SensorType::kWheel:
      return j == 0 ? "range_m" : "range_m_s";
    case SensorType::kAngle:
      return j == 0 ? "range_rad" : "range_rad_s";
    case SensorType::kSpool:
      return "range_m";
    case SensorType::kForce:
      return "range_pa";
  }
  return "range";
}

void validate(const SensorRanges& ranges) {
  for (int s = 0; s < kNumSensors; ++s) {
    const auto sensor = static_cast<SensorId>(s);
    for (int j = 0; j < states_of(sensor).count; ++j) {
      require_positive(fmt::format("sensors.{}.{}", to_string(sensor), range_key(sensor, j)),
                       ranges[s].limit[j]);
    }
  }
}

std::string describe_saturation(SaturationMask mask) {
  std::string out;
  for (int s = 0; s < kNumSensors; ++s) {
    if (mask & (1u << s)) {
      if (!out.empty()) out += ';';
      out += kSensorNames[s];
    }
  }
  return out.empty() ? "none" : out;
}

SaturationMask clip_to_ranges(const SensorRanges& ranges, const State& last, State& y) {
  SaturationMask mask = 0;
  for (int s = 0; s < kNumSensors; ++s) {
    const SensorStates& st = kStatesOfSensor[s];
    bool at_limit = false;
    for (int j = 0; j < st.count; ++j) {
      const int i = st.index[j];
      const double lim = ranges[s].limit[j];
      if (std::isnan(y[i])) {
        y[i] = last[i];
        at_limit = true;
      } else if (y[i] >= lim) {
        y[i] = lim;
        at_limit = true;
      } else if (y[i] <= -lim) {
        y[i] = -lim;
        at_limit = true;
      }
    }
    if (at_limit) mask = static_cast<SaturationMask>(mask | (1u << s));
  }
  return mask;
}

RangeClip::RangeClip(const SensorRanges& ranges) : ranges_(ranges), limit_(State::Zero()) {
  for (int s = 0; s < kNumSensors; ++s) {
    const SensorStates& st = kStatesOfSensor[s];
    for (int j = 0; j < st.count; ++j) limit_[st.index[j]] = ranges[s].limit[j];
  }
}

SaturationMask RangeClip::operator()(const State& last, State& y) const {
  // |y| < limit fails for a NaN too: anything but a plain in-range reading takes the full clip.
  // |y| - limit < 0 exactly when |y| < limit; a NaN reading makes the maximum NaN.
  if ((y.cwiseAbs() - limit_).maxCoeff<Eigen::PropagateNaN>() < 0.0) return 0;
  return clip_to_ranges(ranges_, last, y);
}

SensorNoise realistic_sensor_noise() {
  SensorNoise n{};
  auto set = [&n](SensorId s, double a, double b) { n[static_cast<int>(s)].sigma = {a, b}; };
  set(SensorId::kHeave, 2e-4, 2e-3);
  set(SensorId::kPitch, 1e-4, 1e-3);
  set(SensorId::kRoll, 1e-4, 1e-3);
  for (int i = 0; i < 4; ++i) {
    set(static_cast<SensorId>(static_cast<int>(SensorId::kWheelFr) + i), 2e-4, 1e-3);
    set(static_cast<SensorId>(static_cast<int>(SensorId::kSpoolFr) + i), 2e-6, 0.0);
    set(static_cast<SensorId>(static_cast<int>(SensorId::kForceFr) + i), 2e4, 0.0);
  }
  return n;
}

bool any_noise(const SensorNoise& noise) {
  for (const SensorNoiseSpec& s : noise)
    if (s.sigma[0] != 0.0 || s.sigma[1] != 0.0) return true;
  return false;
}

}  // namespace suspftc
