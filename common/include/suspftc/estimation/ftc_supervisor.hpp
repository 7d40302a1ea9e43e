#pragma once
// The fault-tolerance supervisor (paper §V). The paper assumes an FDI module that has isolated
// the fault after "a sufficient delay"; here the supervisor is told which sensors are faulty
// (the fault model's ground truth) and acts detection_delay_s after each fault began:
//   - a heave-sensor fault is compensated: z, dz in the controller's input are replaced by the
//     sliding-mode observer's estimate, as long as every sensor the observer reads is healthy;
//   - any other sensor fault has no observer and is declared critical (the paper's front-right
//     load cell): the controller keeps the faulty reading and the status says so.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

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
  FtcSource source = FtcSource::kTruth;
};

void validate(const FtcConfig& config);

enum class FtcAction : std::uint8_t {
  kOff = 0,        // supervisor disabled
  kNominal,        // no isolated fault
  kHeaveObserver,  // z, dz replaced by the estimate
  kCritical,       // an isolated fault that no observer covers
};
inline constexpr int kNumFtcActions = 4;
inline constexpr std::array<std::string_view, kNumFtcActions> kFtcActionNames = {
    "off", "nominal", "heave->observer", "critical"};
std::string_view to_string(FtcAction action);

struct FtcStatus {
  FtcAction action = FtcAction::kOff;
  bool heave_substituted = false;
  std::uint16_t critical_sensors = 0;  // bit s = SensorId s is isolated and uncompensated
  bool operator==(const FtcStatus&) const = default;
};
std::string describe(
    const FtcStatus& status);  // "off", "nominal", "heave->observer", "critical:force_fr"

class FtcSupervisor {
 public:
  explicit FtcSupervisor(const FtcConfig& config);

  void set_enabled(bool enabled) { config_.enabled = enabled; }
  void set_detection_delay(double delay_s) { config_.detection_delay_s = delay_s; }
  bool enabled() const { return config_.enabled; }
  double detection_delay_s() const { return config_.detection_delay_s; }
  void reset();

  // One sample: `faulty` are the sensors held faulty now (non-zero entries): the faults
  // acting (source truth) or the detector's isolations (source detector). Returns what to do.
  FtcStatus update(double t_s, const FaultMask& faulty);

 private:
  FtcConfig config_;
  std::array<double, kNumSensors> faulty_since_s_{};  // < 0: healthy
};

}  // namespace suspftc
