#pragma once
// The fault-tolerance supervisor (paper §V). The paper assumes an FDI module that has isolated
// the fault after "a sufficient delay"; here the supervisor is told which sensors are faulty,
// by the fault detector (estimation/fault_detector.hpp) or by the fault model's ground truth
// detection_delay_s after each fault began, and compensates every sensor whose states the
// others can rebuild:
//   - heave: z, dz in the controller's input are replaced by the sliding-mode observer's
//     estimate (the paper's), as long as every sensor the observer reads is healthy;
//   - pitch, roll: the angle and its rate are replaced by the detector's body model, which
//     integrates the body from the wheel sensors and load cells, as long as those are healthy;
//   - spool LVDTs: z_v is replaced by the spool model driven by the applied input;
//   - a wheel sensor or a load cell cannot be rebuilt (the wheel's equation needs the unknown
//     road; the detector cannot tell a corner's two apart) and is declared critical (the
//     paper's front-right load cell): the controller keeps the faulty reading, the status
//     says so;
//   - an actuator fault (faults/actuator_faults.hpp), ground truth with either source (no
//     residual isolates an actuator yet), acted on detection_delay_s after it began: a stuck
//     spool or a bypass takes the actuator out of layer 1's allocation and the others carry
//     its share ("reallocated"); a leakage, supply or gain loss keeps it in, with its known
//     condition in layer 2's valve model and its pressure limit ("derated").
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "suspftc/faults/actuator_faults.hpp"
#include "suspftc/faults/fault_model.hpp"

namespace suspftc {

// Where the supervisor learns which sensors are faulty: the fault model's ground truth
// (the paper's assumed FDI, acting detection_delay_s after a fault begins), or the
// FaultDetector's isolations from the measurements (estimation/fault_detector.hpp), acted on
// at once: the detector's own hold time is its delay.
enum class FtcSource : std::uint8_t { kTruth, kDetector };
std::string_view to_string(FtcSource source);  // "truth", "detector"

struct FtcConfig {
  bool enabled = false;
  double detection_delay_s = 0.0;  // truth only [suggested]: the paper leaves it unspecified
  FtcSource source = FtcSource::kDetector;  // truth: the paper's assumption, the upper bound
};

void validate(const FtcConfig& config);

enum class FtcAction : std::uint8_t {
  kOff = 0,        // supervisor disabled
  kNominal,        // no isolated fault
  kHeaveObserver,  // z, dz replaced by the estimate
  kCritical,       // an isolated fault that no observer covers
  kReallocated,    // no sensor action; an actuator fault is handled by the allocation
  kCompensated,    // sensors other than (or besides) heave replaced by their estimates
};
inline constexpr int kNumFtcActions = 6;
inline constexpr std::array<std::string_view, kNumFtcActions> kFtcActionNames = {
    "off", "nominal", "heave->observer", "critical", "reallocated", "compensated"};
std::string_view to_string(FtcAction action);

struct FtcStatus {
  FtcAction action = FtcAction::kOff;
  bool heave_substituted = false;      // bit heave of `substituted`, kept for the wire
  std::uint16_t substituted = 0;       // bit s = SensorId s replaced by its estimate
  std::uint16_t critical_sensors = 0;  // bit s = SensorId s is isolated and uncompensated
  // Bit c = corner c (fr, fl, rr, rl): its actuator is lost (stuck, bypassed) and its share
  // reallocated over the others; its actuator is derated (kept, with its known fault).
  std::uint8_t actuators_reallocated = 0;
  std::uint8_t actuators_derated = 0;
  bool operator==(const FtcStatus&) const = default;
};
// "off", "nominal", "heave->observer", "pitch->estimate", "spool_rr->model",
// "critical:force_fr", "actuator_rr->reallocated", "actuator_fl->derated", joined by ';' when
// several act.
std::string describe(const FtcStatus& status);

class FtcSupervisor {
 public:
  explicit FtcSupervisor(const FtcConfig& config);

  void set_enabled(bool enabled) { config_.enabled = enabled; }
  void set_detection_delay(double delay_s) { config_.detection_delay_s = delay_s; }
  void set_source(FtcSource source) { config_.source = source; }
  bool enabled() const { return config_.enabled; }
  FtcSource source() const { return config_.source; }
  double detection_delay_s() const { return config_.detection_delay_s; }
  void reset();

  // One sample: `faulty` are the sensors held faulty now (non-zero entries): the faults
  // acting (source truth) or the detector's isolations (source detector); `actuators` the
  // actuator faults acting (ground truth). Returns what to do.
  FtcStatus update(double t_s, const FaultMask& faulty, const ActuatorFaultMask& actuators = {});

 private:
  FtcConfig config_;
  std::array<double, kNumSensors> faulty_since_s_{};          // < 0: healthy
  std::array<double, kNumActuators> actuator_since_s_{};      // < 0: healthy
  std::array<std::uint8_t, kNumActuators> actuator_kinds_{};  // the kinds when it began
};

}  // namespace suspftc
