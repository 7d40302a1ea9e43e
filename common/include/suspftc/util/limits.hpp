#pragma once
// The numeric limits of a served run, in one place so that the daemon's command line, the
// scenario loader, the World's commands and the client refuse the same values with the same
// words (docs/limits.md). Each one keeps an arithmetic inside its type:
//   - the real-time factor: a sample's wall period is Ts / rtf. Below kMinRtf a sample takes
//     so long (at Ts = 1e-4 s, 0.1 s at 1e-3) that "pacing" means a vehicle that does not move,
//     and at ~1e-14 the deadline's nanoseconds overflow; above kMaxRtf the loop cannot keep up
//     on any machine, and the pacing is then only overruns.
//   - the sample period: the model's fastest actuator dynamics (the spool's stop, 2e-5 s) are
//     integrated inside each sample, so the sample period is a control period, not a step
//     size: kMinSamplePeriod_s is 1/100 of the paper's 1e-4 s (a second of simulation is then a
//     million samples); kMaxSamplePeriod_s is a control loop at 1 Hz.
//   - the horizon: sim times (fault starts, run_until, --until, durations) are turned into
//     sample counts; beyond kMaxSimTime_s (~31.7 years) they are refused, so that a count stays
//     below 2^53 (exact in a double) at the smallest sample period, far from the overflow of
//     the 64-bit step number.
#include <cmath>
#include <cstdint>

namespace suspftc::limits {

inline constexpr double kMinRtf = 1e-3;
inline constexpr double kMaxRtf = 1000.0;
inline constexpr double kMinSamplePeriod_s = 1e-6;
inline constexpr double kMaxSamplePeriod_s = 1.0;
inline constexpr double kMaxSimTime_s = 1e9;
// Samples per published sample: at most this many (the publish rate's lower end).
inline constexpr std::uint64_t kMaxPublishStride = 1'000'000'000;

// A real-time factor that paces: finite and in [kMinRtf, kMaxRtf] (NaN is not).
inline bool rtf_ok(double rtf) {
  return std::isfinite(rtf) && rtf >= kMinRtf && rtf <= kMaxRtf;
}
// A sim time that converts to a sample count: finite and in [0, kMaxSimTime_s].
inline bool sim_time_ok(double t_s) {
  return std::isfinite(t_s) && t_s >= 0.0 && t_s <= kMaxSimTime_s;
}

}  // namespace suspftc::limits
