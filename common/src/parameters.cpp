#include "suspftc/model/parameters.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string_view>

namespace suspftc {
namespace {

enum class Bound { kPositive, kNonNegative };

void check(std::string_view field, double value, Bound bound) {
  if (!std::isfinite(value)) {
    throw std::invalid_argument(fmt::format("{} = {}: expected a finite number", field, value));
  }
  if (bound == Bound::kPositive && !(value > 0.0)) {
    throw std::invalid_argument(fmt::format("{} = {}: expected a value > 0", field, value));
  }
  if (bound == Bound::kNonNegative && value < 0.0) {
    throw std::invalid_argument(fmt::format("{} = {}: expected a value >= 0", field, value));
  }
}

void check(std::string_view field, const CornerArray& values, Bound bound) {
  static constexpr std::array<std::string_view, 4> kCorners = {"fr", "fl", "rr", "rl"};
  for (std::size_t i = 0; i < values.size(); ++i) {
    check(fmt::format("{}.{}", field, kCorners[i]), values[i], bound);
  }
}

}  // namespace

void validate(const PlantParams& p) {
  const VehicleParams& v = p.vehicle;
  check("vehicle.sprung_mass_kg", v.sprung_mass_kg, Bound::kPositive);
  check("vehicle.pitch_inertia_kg_m2", v.pitch_inertia_kg_m2, Bound::kPositive);
  check("vehicle.roll_inertia_kg_m2", v.roll_inertia_kg_m2, Bound::kPositive);
  check("vehicle.cg_to_front_axle_m", v.cg_to_front_axle_m, Bound::kNonNegative);
  check("vehicle.cg_to_rear_axle_m", v.cg_to_rear_axle_m, Bound::kNonNegative);
  check("vehicle.cg_to_right_wheels_m", v.cg_to_right_wheels_m, Bound::kNonNegative);
  check("vehicle.cg_to_left_wheels_m", v.cg_to_left_wheels_m, Bound::kNonNegative);
  if (!(v.wheelbase_m() > 0.0)) {
    throw std::invalid_argument(
        fmt::format("vehicle.cg_to_front_axle_m + vehicle.cg_to_rear_axle_m = {}: expected a "
                    "wheelbase > 0",
                    v.wheelbase_m()));
  }
  check("vehicle.suspension_stiffness_n_m", v.suspension_stiffness_n_m, Bound::kPositive);
  check("vehicle.suspension_damping_n_s_m", v.suspension_damping_n_s_m, Bound::kNonNegative);
  check("vehicle.unsprung_mass_kg", v.unsprung_mass_kg, Bound::kPositive);
  check("vehicle.tyre_stiffness_n_m", v.tyre_stiffness_n_m, Bound::kPositive);

  const HydraulicParams& h = p.hydraulic;
  check("hydraulics.alpha_n_m5", h.alpha_n_m5, Bound::kPositive);
  check("hydraulics.leakage_beta_per_s", h.leakage_beta_per_s, Bound::kNonNegative);
  check("hydraulics.flow_gamma", h.flow_gamma, Bound::kPositive);
  check("hydraulics.piston_area_m2", h.piston_area_m2, Bound::kPositive);
  check("hydraulics.supply_pressure_pa", h.supply_pressure_pa, Bound::kPositive);
  check("hydraulics.spool_time_constant_s", h.spool_time_constant_s, Bound::kPositive);
  check("hydraulics.spool_travel_limit_m", h.spool_travel_limit_m, Bound::kPositive);
  check("hydraulics.bypass_time_constant_s", h.bypass_time_constant_s, Bound::kPositive);
}

}  // namespace suspftc
