#pragma once
// splitmix64 (Steele, Lea, Flood 2014): tiny, fast, and the same sequence on every platform
// and standard library, which std::uniform_*_distribution are not. Every seeded stream of the
// project draws from it (random faults, campaign draws, random roads), so a seed reproduces a
// run bit for bit anywhere.
#include <cstdint>

namespace suspftc {

inline std::uint64_t next_u64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// In (0, 1]: never 0, so log(u) is finite.
inline double uniform01(std::uint64_t& state) {
  return (static_cast<double>(next_u64(state) >> 11) + 1.0) * 0x1.0p-53;
}

}  // namespace suspftc
