#include "suspftc/faults/sensor_noise.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <string_view>

#include "suspftc/util/require.hpp"
#include "suspftc/util/splitmix64.hpp"

namespace suspftc {
namespace {
// Hashed into the scenario seed for the noise's stream; the faults' streams use 0x5EED and
// 0x0BD1 (fault_model.cpp).
constexpr std::uint64_t kNoiseStreamTag = 0x401535ull;
}  // namespace

std::string noise_key(SensorId sensor, int j) {
  constexpr std::string_view kRange = "range_";
  return "noise_" + std::string(range_key(sensor, j).substr(kRange.size()));
}

void validate(const SensorNoise& noise) {
  for (int s = 0; s < kNumSensors; ++s) {
    const auto sensor = static_cast<SensorId>(s);
    const int count = states_of(sensor).count;
    for (int j = 0; j < count; ++j) {
      require_non_negative(fmt::format("sensors.{}.{}", to_string(sensor), noise_key(sensor, j)),
                           noise[s].sigma[j]);
    }
    for (int j = count; j < 2; ++j) {
      require(noise[s].sigma[j] == 0.0, fmt::format("sensors.{}.noise[{}]", to_string(sensor), j),
              noise[s].sigma[j], "0: the sensor provides one state");
    }
  }
}

SensorNoiseSource::SensorNoiseSource(const SensorNoise& noise, std::uint64_t scenario_seed) {
  // Ordered by state index, whatever the sensors' order: the stream's use is fixed by the
  // states alone.
  std::array<double, kNumStates> per_state{};
  for (int s = 0; s < kNumSensors; ++s) {
    const SensorStates st = states_of(static_cast<SensorId>(s));
    for (int j = 0; j < st.count; ++j) per_state[st.index[j]] = noise[s].sigma[j];
  }
  for (int i = 0; i < kNumStates; ++i) {
    if (per_state[i] > 0.0) {
      index_[count_] = i;
      sigma_[count_] = per_state[i];
      ++count_;
    }
  }
  std::uint64_t s = scenario_seed;
  s ^= next_u64(s) ^ kNoiseStreamTag;
  rng_state_ = next_u64(s);
}

void SensorNoiseSource::apply(State& y) {
  // Box-Muller, both of its numbers used: one pair of uniforms per two noisy states.
  for (int k = 0; k < count_; k += 2) {
    const double r = std::sqrt(-2.0 * std::log(uniform01(rng_state_)));
    const double a = 2.0 * std::numbers::pi * uniform01(rng_state_);
    y[index_[k]] += sigma_[k] * r * std::cos(a);
    if (k + 1 < count_) y[index_[k + 1]] += sigma_[k + 1] * r * std::sin(a);
  }
}

}  // namespace suspftc
