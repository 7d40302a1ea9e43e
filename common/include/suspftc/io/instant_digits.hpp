#pragma once
// The sample instant k * Ts as a recording writes it ("10.0964", util/sample_time.hpp) without
// printing and parsing a double per row: its digits as one integer, N = k * Ts * 10^decimals
// rounded as std::to_chars(fixed, decimals) rounds the exact binary value. The CSV prints N
// with its decimal point; a MAT file's t is N / 10^decimals, the double nearest to the text
// (both operands exact, the division correctly rounded), as from_chars of the text gives it.
// Nothing where the fast arithmetic could round otherwise (within 1e-6 of a tie, a huge N):
// the caller prints then.
#include <cmath>
#include <cstdint>
#include <optional>

namespace suspftc {

inline constexpr double kPow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                    1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

inline std::optional<std::uint64_t> instant_digits(std::uint64_t step, double sample_period_s,
                                                   int decimals) {
  if (decimals < 0 || decimals > 15) return std::nullopt;
  const double t = static_cast<double>(step) * sample_period_s;  // as the printed value is
  const double p = kPow10[decimals];
  const double scaled = t * p;
  // Below 2^40 the product's rounding error (< 2^-13) can move it across a half only within
  // the tie band checked below.
  if (!(scaled >= 0.0 && scaled < 0x1p40)) return std::nullopt;
  const double n = std::nearbyint(scaled);
  // t * p - n with one rounding: the exact distance to n, to ~1e-16.
  const double rest = std::fma(t, p, -n);
  if (std::abs(std::abs(rest) - 0.5) < 1e-6) return std::nullopt;
  return static_cast<std::uint64_t>(n);
}

}  // namespace suspftc
