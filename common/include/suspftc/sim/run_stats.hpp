#pragma once
// What each sample adds to a run's statistics (RunStats, sim/sample.hpp): peaks, the samples
// that clipped or saturated, the detector's margins, the body's accelerations and the road
// holding. The loop (sim/simulation.hpp) counts every sample here, once it is built.
#include <array>
#include <cstdint>

#include "suspftc/control/controller.hpp"
#include "suspftc/model/plant.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

class RunStatsCounter {
 public:
  // `plant`: the car (kept by reference); the detector's residuals count once t >= arm_after_s.
  RunStatsCounter(const Plant& plant, double sample_period_s, double fdi_arm_after_s);

  // Sample s, built: its wheels off the road (Plant::off_road_mask, whatever the tyre) and the
  // controller's output that set its input (a default one while an external answer is
  // awaited: count_late counts the answer's clips).
  void count(const Sample& s, std::uint8_t off_road, const ControlOutput& out);
  // A late answer's clips (Simulation::apply_external, a hold or a fallback), with the input
  // it left held.
  void count_late(const ControlOutput& out, const Vector4& servo_input_m);
  void count_servo_clip(bool clipped) { stats_.servo_input_clip_samples += clipped ? 1 : 0; }
  void count_external_clip() { ++stats_.external_clip_samples; }
  void count_held_input() { ++stats_.held_input_samples; }

  const RunStats& stats() const { return stats_; }

 private:
  const Plant& plant_;
  double sample_period_s_;
  double fdi_arm_after_s_;
  std::array<double, kNumCorners> hop_crossing_gap_s_{};  // HopDecay's, per corner
  RunStats stats_;
};

}  // namespace suspftc
