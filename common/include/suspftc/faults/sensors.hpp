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

// What a sensor can report, as its data sheet would say: a symmetric range +-limit[j] for
// each state it provides (j as in states_of: position, angle or pressure first, then the
// velocity or rate), in that state's unit. A reading beyond it reads the limit, as a real
// sensor's output saturates, whatever the fault that drove it there. Defaults (README,
// "Sensors"): heave +-0.5 m, +-5 m/s; pitch and roll +-0.5 rad, +-5.24 rad/s (300 deg/s);
// wheels +-0.3 m, +-5 m/s; spool LVDTs +-0.015 m (1.5x the 1 cm travel limit); load cells
// +-2 Ps of the default supply = +-20.69 MPa (a +-6.9 kN cell on the 3.35 cm^2 piston).
// They are absolute, like a data sheet's: a scenario that changes the supply pressure or the
// spool travel sets the ranges that go with it.
struct SensorRange {
  std::array<double, 2> limit{};
};
using SensorRanges = std::array<SensorRange, kNumSensors>;
SensorRanges default_sensor_ranges();

// The scenario key of limit j of a sensor, named by its unit: "range_m", "range_m_s",
// "range_rad", "range_rad_s" or "range_pa" (scenario: sensors.<name>.<key>).
std::string_view range_key(SensorId sensor, int j);

// Throws std::invalid_argument naming the first bad limit ("sensors.heave.range_m = -1:
// expected a finite value > 0").
void validate(const SensorRanges& ranges);

// A sensor's nominal noise as its data sheet states it, not a fault: always there, white,
// zero-mean, standard deviation sigma[j] for each state it provides (j as in states_of), in
// that state's unit, independent per sample and state. The detector is told it: its
// thresholds sit above what it can make of it (estimation/fault_detector.hpp).
struct SensorNoiseSpec {
  std::array<double, 2> sigma{};
  bool operator==(const SensorNoiseSpec&) const = default;
};
using SensorNoise = std::array<SensorNoiseSpec, kNumSensors>;
// The paper's sensors: noise-free (the default, which every shipped result uses).
inline SensorNoise no_sensor_noise() {
  return {};
}
// A realistic set [suggested], as automotive data sheets give them: heave (ride-height and
// integrated accelerometer) 0.2 mm, 2 mm/s; pitch and roll (IMU) 1e-4 rad, 1e-3 rad/s;
// wheels 0.2 mm, 1 mm/s; LVDTs 2 um (0.02 % of the travel); load cells 20 kPa (0.1 % of
// their +-2 Ps range).
SensorNoise realistic_sensor_noise();
bool any_noise(const SensorNoise& noise);

// Bit s set: sensor s reads at a limit of its range (or gave no number, see below).
using SaturationMask = std::uint16_t;
std::string describe_saturation(SaturationMask mask);  // "spool_rr;force_fr" or "none"

// Clips every reading of y to its sensor's range and returns the sensors that read at a
// limit. A reading that is not a number at all (faults can compose to one: a gain of 0 on
// an offset that overflowed to infinity) holds the sensor's previous reading from `last`,
// as a sampling converter keeps its last conversion, and counts as saturated too.
// Allocates nothing, never throws.
SaturationMask clip_to_ranges(const SensorRanges& ranges, const State& last, State& y);

// clip_to_ranges for the sampled loop, with the ranges laid out per state once: a reading
// inside every range, the common case, costs one vector compare. Always the same result.
class RangeClip {
 public:
  explicit RangeClip(const SensorRanges& ranges);
  SaturationMask operator()(const State& last, State& y) const;

 private:
  SensorRanges ranges_;
  State limit_;  // the limit of each state's sensor for that state
};

}  // namespace suspftc
