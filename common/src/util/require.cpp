#include "suspftc/util/require.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace suspftc {

void require(bool ok, std::string_view field, double value, std::string_view expected) {
  if (!ok) {
    throw std::invalid_argument(fmt::format("{} = {}: expected {}", field, value, expected));
  }
}

void require_finite(std::string_view field, double value) {
  require(std::isfinite(value), field, value, "a finite value");
}

void require_positive(std::string_view field, double value) {
  require(std::isfinite(value) && value > 0.0, field, value, "a finite value > 0");
}

void require_non_negative(std::string_view field, double value) {
  require(std::isfinite(value) && value >= 0.0, field, value, "a finite value >= 0");
}

void require_negative(std::string_view field, double value) {
  require(std::isfinite(value) && value < 0.0, field, value, "a finite value < 0");
}

void require_in_range(std::string_view field, double value, double lo, double hi) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    require(false, field, value, fmt::format("a finite value in [{}, {}]", lo, hi));
  }
}

void require_at_least(std::string_view field, long long value, long long min) {
  if (value < min) {
    throw std::invalid_argument(
        fmt::format("{} = {}: expected an integer >= {}", field, value, min));
  }
}

}  // namespace suspftc
