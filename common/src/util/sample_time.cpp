#include "suspftc/util/sample_time.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace suspftc {
namespace {

int decimals_of(double period_s) {
  int decimals = 0;
  for (double scaled = period_s;
       decimals < 12 && std::abs(scaled - std::round(scaled)) > 1e-9 * std::max(1.0, scaled);
       scaled *= 10.0)
    ++decimals;
  return decimals;
}

bool usable(double period_s) {
  return std::isfinite(period_s) && period_s > 0.0;
}

}  // namespace

std::string sample_instant(std::uint64_t step, double sample_period_s) {
  const double t = static_cast<double>(step) * sample_period_s;
  if (!usable(sample_period_s)) return fmt::format("{}", t);
  return fmt::format("{:.{}f}", t, decimals_of(sample_period_s));
}

std::string sim_time_text(double t_s, double sample_period_s) {
  if (!usable(sample_period_s) || !std::isfinite(t_s) || t_s < 0.0) return fmt::format("{}", t_s);
  const double k = std::round(t_s / sample_period_s);
  if (k > 9e15 || std::abs(t_s - k * sample_period_s) > 1e-9 * sample_period_s)
    return fmt::format("{}", t_s);
  return sample_instant(static_cast<std::uint64_t>(k), sample_period_s);
}

}  // namespace suspftc
