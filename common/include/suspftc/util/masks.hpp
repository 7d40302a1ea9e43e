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
  // Byte by byte, on purpose: the masks were just written a byte at a time, and one wide load
  // of them would wait for those stores to retire (no store-to-load forwarding).
  for (std::size_t i = 0; i < N; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

template <std::size_t N>
bool all_clear(const std::array<std::uint8_t, N>& m) {
  for (std::size_t i = 0; i < N; ++i) {
    if (m[i] != 0) return false;
  }
  return true;
}

}  // namespace suspftc
