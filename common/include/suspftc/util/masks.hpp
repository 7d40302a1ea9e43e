#pragma once
// Comparisons of the per-sensor and per-actuator bit masks (std::array<std::uint8_t, N>) that
// the sampled loop makes at every sample. std::array's == goes through std::equal, which calls
// memcmp for these sizes; these loops compile to a few inline instructions instead.
#include <array>
#include <cstddef>
#include <cstdint>

namespace suspftc {

template <std::size_t N>
bool same_masks(const std::array<std::uint8_t, N>& a, const std::array<std::uint8_t, N>& b) {
  unsigned diff = 0;
  for (std::size_t i = 0; i < N; ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

template <std::size_t N>
bool all_clear(const std::array<std::uint8_t, N>& m) {
  unsigned any = 0;
  for (std::size_t i = 0; i < N; ++i) any |= m[i];
  return any == 0;
}

}  // namespace suspftc
