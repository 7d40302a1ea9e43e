#pragma once
// Sensor faults: what a broken sensor does to the measurement y = C x (C = I) that the
// controller sees. The true state is never touched.
//
// Each fault acts on every state its sensor provides; `value` applies to each of them in
// that state's own unit (for the heave sensor an offset of 0.01 adds 0.01 m to z and
// 0.01 m/s to dz). Faults on one sensor compose in the order they were added:
//   breakdown  y = 0                                   (the paper's case)
//   stuck      y = value if given, else the last good reading before the fault started
//   offset     y += value
//   gain       y *= value
//   drift      y += value * (t - start)                 (value is a rate, unit per second)
//   noise      y += N(0, sigma^2)                       (independent each sample and state)
//   outliers   y += +/- amplitude with probability rate_hz * Ts each sample
// A fault is active on [start_s, start_s + duration_s); no duration means until cleared.
// Random kinds draw from their own generator seeded by (scenario seed, fault seed), so a
// scenario plus a seed reproduces a run bit for bit, whatever other faults do.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/faults/fault_spec.hpp"
#include "suspftc/faults/sensors.hpp"

namespace suspftc {

class FaultModel {
 public:
  explicit FaultModel(std::uint64_t scenario_seed, std::size_t capacity = 64);

  // Adds a fault (validated; throws std::invalid_argument). At most `capacity` faults are
  // active or pending at once; one more is refused (the caller clears first).
  void add(const FaultSpec& spec);
  // Ends faults at t_s: on one sensor, or all of them when sensor is empty. Pending faults
  // (starting after t_s) are dropped too; every cleared fault frees its slot at once.
  void clear(std::optional<SensorId> sensor, double t_s);
  void reset();  // forget every fault

  // Applies the faults active at t_s to y (which holds the fault-free measurement).
  // dt_s is the sample period (for outlier rates). Allocates nothing, never throws.
  void apply(double t_s, double dt_s, State& y);

  const FaultMask& active() const { return active_; }  // as of the last apply()
  // The faults that apply(t_s, dt_s) would find active, without applying them: what a status
  // reports between samples (every fault added or cleared since the last sample included).
  FaultMask in_force(double t_s, double dt_s) const;
  // The faults added that start after t_s: with in_force(t_s), every fault that holds one of
  // the `capacity` slots.
  FaultMask pending(double t_s, double dt_s) const;
  std::size_t held() const { return faults_.size(); }  // slots held (active, pending or over)

 private:
  struct Entry {
    FaultSpec spec;
    double end_s;                       // +inf when open-ended
    std::array<double, 2> last_good{};  // stuck without a value: captured at the start
    bool started = false;
    std::uint64_t rng_state;  // splitmix64 state of this fault's generator
  };
  std::uint64_t scenario_seed_;
  std::uint64_t added_ = 0;
  std::vector<Entry> faults_;
  FaultMask active_{};
  double applied_s_ = -std::numeric_limits<double>::infinity();  // the last apply()'s t (+eps)
};

}  // namespace suspftc
