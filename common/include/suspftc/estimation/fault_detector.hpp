#pragma once
// Fault detection from the measurements alone: the first members of a bank of residuals, so
// that the supervisor can act on what the car's own sensors say instead of the fault model's
// ground truth (`ftc.source: detector`; `truth` reproduces the paper's assumed FDI).
//
// Residuals, each normalised by its threshold (|r| / threshold, 1 at the threshold):
//   - heave: the heave sensor's z, dz against the sliding-mode observer's estimate, which the
//     observer builds from the other sensors (never y17, y18). A heave fault moves it, and so
//     does a fault of a sensor the observer reads (wheels, load cells, pitch, roll): alone it
//     detects those but cannot tell them from a heave fault.
//   - spool_fr .. spool_rl: each LVDT's z_v against the spool model driven by the input that
//     the loop applied, z_v' = (u - z_v) / tau, discretised exactly over the sample and held
//     within the stroke. It reads no other sensor, so it isolates its own LVDT. A fault that
//     makes the reading equal to what the model predicts (a stuck LVDT on a spool at rest) is
//     not seen until the spool moves.
// Evaluation: a residual alarms after hold_samples samples in a row above 1, and clears after
// clear_samples in a row below clear_fraction (hysteresis). Nothing alarms before arm_after_s:
// the observer converges from its initial estimate and the cascade engages in that time.
//
// Isolation: an alarming spool residual isolates its LVDT, an alarming load-cell residual its
// load cell; an alarming heave residual isolates the heave sensor once it has lasted
// heave_isolation_samples with no load-cell alarm (a load-cell fault also moves it). Knows nothing
// of DDS or SUNDIALS; allocates nothing per sample.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "suspftc/estimation/heave_observer.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/model/plant.hpp"

namespace suspftc {

struct FdiConfig {
  double arm_after_s = 0.5;         // [suggested]: observer settling + engagement
  double heave_threshold_m = 1e-3;  // README, "Fault detection": margins measured
  double heave_rate_threshold_m_s = 1e-2;
  double spool_threshold_m = 1e-4;  // 1 % of the spool travel
  double force_threshold_pa = 2e5;  // 2 % of Ps
  int hold_samples = 5;             // 0.5 ms at 10 kHz
  // The heave residual also moves under a load-cell fault, and sooner than the load cell's
  // own residual (1.6 ms for the paper's breakdown): the heave sensor is isolated only after
  // its alarm has lasted this long with no load-cell alarm.
  int heave_isolation_samples = 20;  // 2 ms
  // A load cell's residual only sees its fault while the valve moves oil: 0.5 s below
  // clear_fraction before an alarm clears keeps an isolated fault isolated between strokes.
  int clear_samples = 5000;
  double clear_fraction = 0.5;
};

void validate(const FdiConfig& config);  // throws std::invalid_argument naming the field

inline constexpr int kNumResiduals = 9;
// The sensor each residual watches (and isolates); a residual is named after its sensor and
// indexed by its place here (heave first, then the LVDTs, then the load cells).
inline constexpr std::array<SensorId, kNumResiduals> kResidualSensor = {
    SensorId::kHeave,   SensorId::kSpoolFr, SensorId::kSpoolFl,
    SensorId::kSpoolRr, SensorId::kSpoolRl, SensorId::kForceFr,
    SensorId::kForceFl, SensorId::kForceRr, SensorId::kForceRl};
inline constexpr std::array<std::string_view, kNumResiduals> kResidualNames = [] {
  std::array<std::string_view, kNumResiduals> names{};
  for (int r = 0; r < kNumResiduals; ++r)
    names[r] = kSensorNames[static_cast<int>(kResidualSensor[r])];
  return names;
}();
// The residual that watches `sensor`, or -1 when none does.
constexpr int residual_index(SensorId sensor) {
  for (int r = 0; r < kNumResiduals; ++r)
    if (kResidualSensor[r] == sensor) return r;
  return -1;
}

struct FdiStatus {
  std::array<double, kNumResiduals> residual{};  // |r| / threshold
  std::uint16_t alarms = 0;                      // bit r: residual r in alarm
  FaultMask isolated{};  // the sensors held faulty (non-zero entry), for the supervisor
  bool operator==(const FdiStatus&) const = default;
};
// "none", or the alarming residuals joined by ';' ("heave;spool_rr").
std::string describe_alarms(std::uint16_t alarms);

class FaultDetector {
 public:
  FaultDetector(const Plant& plant, const FdiConfig& config);  // keeps a reference to plant

  // The spool model starts at y's spool readings (the start is taken as healthy).
  void reset(const State& y);
  // Sample k at t_k: y the readings (faulted, clipped), est the observer's estimate at t_k,
  // held the input that acted over [t_{k-1}, t_k) (ignored at the first sample).
  const FdiStatus& update(double t_s, const State& y, const HeaveEstimate& est,
                          const PlantInput& held, double dt_s);
  const FdiStatus& status() const { return status_; }
  const FdiConfig& config() const { return config_; }

 private:
  const Plant& plant_;
  FdiConfig config_;
  FdiStatus status_;
  Vector4 spool_model_m_ = Vector4::Zero();
  // The previous sample's load-cell readings, spool model and relative velocities: the start
  // of the one-step prediction of each load pressure.
  Vector4 last_pressure_pa_ = Vector4::Zero();
  Vector4 last_spool_m_ = Vector4::Zero();
  Vector4 last_relative_velocity_m_s_ = Vector4::Zero();
  bool started_ = false;
  std::array<int, kNumResiduals> above_{};  // consecutive samples above 1
  std::array<int, kNumResiduals> below_{};  // consecutive samples below clear_fraction
  int heave_unexplained_ = 0;
  double decay_dt_s_ = 0.0, spool_decay_ = 1.0,
         bypass_decay_ =
             1.0;  // exp(-dt / tau)  // consecutive samples of a heave alarm and no load-cell alarm
};

}  // namespace suspftc
