#pragma once
// The sensors' nominal noise in the loop (SensorNoise, faults/sensors.hpp, says what it is):
// its scenario keys, its check and the generator that draws it at every sample.
#include <array>
#include <cstdint>
#include <string>

#include "suspftc/faults/sensors.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

// The scenario key of sigma j of a sensor, named like its range key by the unit: "noise_m",
// "noise_m_s", "noise_rad", "noise_rad_s" or "noise_pa" (scenario: sensors.<name>.<key>).
std::string noise_key(SensorId sensor, int j);

// Throws std::invalid_argument naming the first bad sigma ("sensors.heave.noise_m = -1:
// expected a finite value >= 0"); a sigma on a state the sensor does not provide is refused.
void validate(const SensorNoise& noise);

// One N(0, 1) number from a splitmix64 stream (the ziggurat method; the noise's generator).
double standard_normal(std::uint64_t& state);

// Draws the noise and adds it to the readings: y_i += sigma_i * n_i, with n_i independent
// N(0, 1) per sample and state (standard_normal), for every state with sigma > 0, in the
// order of the states.
// Its stream is the scenario seed's, hashed with a tag of its own, so that no fault's stream
// (fault_model.cpp) repeats it and a seed gives the same noise bit for bit. Without noise,
// apply() draws nothing and leaves y as it was, to the bit. Allocates nothing, never throws.
class SensorNoiseSource {
 public:
  SensorNoiseSource(const SensorNoise& noise, std::uint64_t scenario_seed);
  bool any() const { return count_ > 0; }
  void apply(State& y);

 private:
  std::array<int, kNumStates> index_{};     // the noisy states, in order
  std::array<double, kNumStates> sigma_{};  // theirs
  int count_ = 0;
  std::uint64_t rng_state_ = 0;  // splitmix64
};

}  // namespace suspftc
