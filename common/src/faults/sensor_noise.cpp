#include "suspftc/faults/sensor_noise.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string_view>

#include "suspftc/util/require.hpp"
#include "suspftc/util/splitmix64.hpp"

namespace suspftc {
namespace {
// Hashed into the scenario seed for the noise's stream; the faults' streams use 0x5EED and
// 0x0BD1 (fault_model.cpp).
constexpr std::uint64_t kNoiseStreamTag = 0x401535ull;

// N(0, 1) by the ziggurat method, in Doornik's ZIGNOR form (J. A. Doornik, "An improved
// ziggurat method to generate normal random samples", 2005): 128 layers, the layer and the
// uniform taken from different bits of one draw. Nearly every number costs one splitmix64
// draw, a compare and a multiply: Box-Muller's log, sqrt, cos and sin cost 0.8 us a sample
// for the 22 states, a fifth of a passive car's sample.
class Ziggurat {
 public:
  static constexpr int kLayers = 128;
  static constexpr double kR = 3.442619855899;       // the start of the tail
  static constexpr double kV = 9.91256303526217e-3;  // the area of each layer
  Ziggurat() {
    double f = std::exp(-0.5 * kR * kR);
    x_[0] = kV / f;
    x_[1] = kR;
    x_[kLayers] = 0.0;
    for (int i = 2; i < kLayers; ++i) {
      x_[i] = std::sqrt(-2.0 * std::log(kV / x_[i - 1] + f));
      f = std::exp(-0.5 * x_[i] * x_[i]);
    }
    for (int i = 0; i < kLayers; ++i) ratio_[i] = x_[i + 1] / x_[i];
  }
  double operator()(std::uint64_t& state) const {
    for (;;) {
      const std::uint64_t bits = next_u64(state);
      // The uniform in (-1, 1] from the top 53 bits, the layer from the low 7.
      const double u = 2.0 * ((static_cast<double>(bits >> 11) + 1.0) * 0x1.0p-53) - 1.0;
      const int i = static_cast<int>(bits & 0x7F);
      if (std::abs(u) < ratio_[i]) return u * x_[i];  // inside the layer's rectangle
      if (i == 0) return tail(state, u < 0.0);
      const double x = u * x_[i];
      const double f0 = std::exp(-0.5 * (x_[i] * x_[i] - x * x));
      const double f1 = std::exp(-0.5 * (x_[i + 1] * x_[i + 1] - x * x));
      if (f1 + uniform01(state) * (f0 - f1) < 1.0) return x;
    }
  }

 private:
  // Beyond kR: Marsaglia's tail method.
  static double tail(std::uint64_t& state, bool negative) {
    double x = 0.0, y = 0.0;
    do {
      x = std::log(uniform01(state)) / kR;
      y = std::log(uniform01(state));
    } while (-2.0 * y < x * x);
    return negative ? x - kR : kR - x;
  }
  std::array<double, kLayers + 1> x_{};
  std::array<double, kLayers> ratio_{};
};

const Ziggurat& ziggurat() {
  static const Ziggurat z;
  return z;
}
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
  const Ziggurat& normal = ziggurat();
  for (int k = 0; k < count_; ++k) y[index_[k]] += sigma_[k] * normal(rng_state_);
}

double standard_normal(std::uint64_t& state) {
  return ziggurat()(state);
}

}  // namespace suspftc
