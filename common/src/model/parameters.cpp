#include "suspftc/model/parameters.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string_view>

#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

// Checks each corner's value as "<field>.fr" .. "<field>.rl".
void require_corners(std::string_view field, const CornerArray& values,
                     void (*check)(std::string_view, double)) {
  static constexpr std::array<std::string_view, 4> kCorners = {"fr", "fl", "rr", "rl"};
  for (std::size_t i = 0; i < values.size(); ++i) {
    check(fmt::format("{}.{}", field, kCorners[i]), values[i]);
  }
}

}  // namespace

std::string_view to_string(TyreContact contact) {
  return contact == TyreContact::kUnilateral ? "unilateral" : "linear";
}

CornerArray static_wheel_load_n(const VehicleParams& v) {
  const double a = v.cg_to_front_axle_m, b = v.cg_to_rear_axle_m;
  const double c = v.cg_to_right_wheels_m, d = v.cg_to_left_wheels_m;
  const double weight = v.sprung_mass_kg * v.gravity_m_s2;
  const double front = b / v.wheelbase_m(), rear = a / v.wheelbase_m();
  const double track = c + d;
  const double right = track > 0.0 ? d / track : 0.5, left = track > 0.0 ? c / track : 0.5;
  const std::array<double, 4> share = {front * right, front * left, rear * right, rear * left};
  CornerArray load{};
  for (std::size_t i = 0; i < load.size(); ++i) {
    load[i] = weight * share[i] + v.unsprung_mass_kg[i] * v.gravity_m_s2;
  }
  return load;
}

void validate(const PlantParams& p) {
  const VehicleParams& v = p.vehicle;
  require_positive("vehicle.sprung_mass_kg", v.sprung_mass_kg);
  require_positive("vehicle.pitch_inertia_kg_m2", v.pitch_inertia_kg_m2);
  require_positive("vehicle.roll_inertia_kg_m2", v.roll_inertia_kg_m2);
  require_non_negative("vehicle.cg_to_front_axle_m", v.cg_to_front_axle_m);
  require_non_negative("vehicle.cg_to_rear_axle_m", v.cg_to_rear_axle_m);
  require_non_negative("vehicle.cg_to_right_wheels_m", v.cg_to_right_wheels_m);
  require_non_negative("vehicle.cg_to_left_wheels_m", v.cg_to_left_wheels_m);
  require(v.wheelbase_m() > 0.0, "vehicle.cg_to_front_axle_m + vehicle.cg_to_rear_axle_m",
          v.wheelbase_m(), "a wheelbase > 0");
  require_corners("vehicle.suspension_stiffness_n_m", v.suspension_stiffness_n_m, require_positive);
  require_corners("vehicle.suspension_damping_n_s_m", v.suspension_damping_n_s_m,
                  require_non_negative);
  require_corners("vehicle.unsprung_mass_kg", v.unsprung_mass_kg, require_positive);
  require_corners("vehicle.tyre_stiffness_n_m", v.tyre_stiffness_n_m, require_positive);
  require_positive("vehicle.gravity_m_s2", v.gravity_m_s2);
  require_positive("vehicle.suspension_stroke_m", v.suspension_stroke_m);

  const HydraulicParams& h = p.hydraulic;
  require_positive("hydraulics.alpha_n_m5", h.alpha_n_m5);
  require_non_negative("hydraulics.leakage_beta_per_s", h.leakage_beta_per_s);
  require_positive("hydraulics.flow_gamma", h.flow_gamma);
  require_positive("hydraulics.piston_area_m2", h.piston_area_m2);
  require_positive("hydraulics.supply_pressure_pa", h.supply_pressure_pa);
  require_positive("hydraulics.spool_time_constant_s", h.spool_time_constant_s);
  require_positive("hydraulics.spool_travel_limit_m", h.spool_travel_limit_m);
  require_positive("hydraulics.servo_input_limit_m", h.servo_input_limit_m);
  require(std::isfinite(h.spool_stroke_m) && h.spool_stroke_m >= h.spool_travel_limit_m,
          "hydraulics.spool_stroke_m", h.spool_stroke_m,
          fmt::format("a stroke >= hydraulics.spool_travel_limit_m ({} m): the demand limit lies "
                      "inside the end stops",
                      h.spool_travel_limit_m));
  require_positive("hydraulics.spool_stop_time_constant_s", h.spool_stop_time_constant_s);
  require(std::isfinite(h.relief_pressure_ratio) && h.relief_pressure_ratio >= 1.0,
          "hydraulics.relief_pressure_ratio", h.relief_pressure_ratio,
          "a ratio to the supply pressure >= 1 (a relief valve below it would open in normal "
          "operation)");
  require_non_negative("hydraulics.relief_flow_gain_per_s", h.relief_flow_gain_per_s);
  require_positive("hydraulics.bypass_time_constant_s", h.bypass_time_constant_s);
}

PlantParams scaled(const PlantParams& params, ParamGroup group, double fraction) {
  PlantParams p = params;
  if (fraction == 0.0) return p;
  const double f = 1.0 + fraction;
  VehicleParams& v = p.vehicle;
  HydraulicParams& h = p.hydraulic;
  auto corners = [f](CornerArray& a) {
    for (double& x : a) x *= f;
  };
  switch (group) {
    case ParamGroup::kMasses:
      v.sprung_mass_kg *= f;
      v.pitch_inertia_kg_m2 *= f;
      v.roll_inertia_kg_m2 *= f;
      corners(v.unsprung_mass_kg);
      break;
    case ParamGroup::kSprings:
      corners(v.suspension_stiffness_n_m);
      break;
    case ParamGroup::kDampers:
      corners(v.suspension_damping_n_s_m);
      break;
    case ParamGroup::kTyres:
      corners(v.tyre_stiffness_n_m);
      break;
    case ParamGroup::kHydraulics:
      h.alpha_n_m5 *= f;
      h.leakage_beta_per_s *= f;
      h.flow_gamma *= f;
      h.spool_time_constant_s *= f;
      break;
  }
  return p;
}

PlantParams scaled(const PlantParams& params, const GroupFractions& fractions) {
  PlantParams p = params;
  for (int g = 0; g < kNumParamGroups; ++g)
    p = scaled(p, static_cast<ParamGroup>(g), fractions.fraction[g]);
  return p;
}

}  // namespace suspftc
