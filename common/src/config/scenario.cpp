#include "suspftc/config/scenario.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "suspftc/faults/sensor_noise.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

// Every parameter as its scenario key and value, in the file's order (describe_model).
std::vector<std::pair<std::string, double>> flatten(const PlantParams& p) {
  const VehicleParams& v = p.vehicle;
  const HydraulicParams& h = p.hydraulic;
  std::vector<std::pair<std::string, double>> out = {
      {"vehicle.sprung_mass_kg", v.sprung_mass_kg},
      {"vehicle.pitch_inertia_kg_m2", v.pitch_inertia_kg_m2},
      {"vehicle.roll_inertia_kg_m2", v.roll_inertia_kg_m2},
      {"vehicle.cg_to_front_axle_m", v.cg_to_front_axle_m},
      {"vehicle.cg_to_rear_axle_m", v.cg_to_rear_axle_m},
      {"vehicle.cg_to_right_wheels_m", v.cg_to_right_wheels_m},
      {"vehicle.cg_to_left_wheels_m", v.cg_to_left_wheels_m}};
  for (const auto& [key, a] : {std::pair{"suspension_stiffness_n_m", &v.suspension_stiffness_n_m},
                               std::pair{"suspension_damping_n_s_m", &v.suspension_damping_n_s_m},
                               std::pair{"unsprung_mass_kg", &v.unsprung_mass_kg},
                               std::pair{"tyre_stiffness_n_m", &v.tyre_stiffness_n_m}}) {
    for (std::size_t c = 0; c < kCornerNames.size(); ++c)
      out.emplace_back(fmt::format("vehicle.{}.{}", key, kCornerNames[c]), (*a)[c]);
  }
  for (const auto& [key, x] :
       {std::pair{"alpha_n_m5", h.alpha_n_m5},
        std::pair{"leakage_beta_per_s", h.leakage_beta_per_s},
        std::pair{"flow_gamma", h.flow_gamma}, std::pair{"piston_area_m2", h.piston_area_m2},
        std::pair{"supply_pressure_pa", h.supply_pressure_pa},
        std::pair{"spool_time_constant_s", h.spool_time_constant_s},
        std::pair{"spool_travel_limit_m", h.spool_travel_limit_m},
        std::pair{"servo_input_limit_m", h.servo_input_limit_m},
        std::pair{"spool_stroke_m", h.spool_stroke_m},
        std::pair{"spool_stop_time_constant_s", h.spool_stop_time_constant_s},
        std::pair{"relief_pressure_ratio", h.relief_pressure_ratio},
        std::pair{"relief_flow_gain_per_s", h.relief_flow_gain_per_s},
        std::pair{"bypass_time_constant_s", h.bypass_time_constant_s}}) {
    out.emplace_back(fmt::format("hydraulics.{}", key), x);
  }
  return out;
}

// "masses +0.1, springs -0.05": the groups whose fraction is not 0.
std::string describe_groups(const GroupFractions& f, bool sign) {
  std::string out;
  for (int g = 0; g < kNumParamGroups; ++g) {
    if (f.fraction[g] == 0.0) continue;
    out +=
        fmt::format("{}{} {}", out.empty() ? "" : ", ", kParamGroupNames[g],
                    sign ? fmt::format("{:+}", f.fraction[g]) : fmt::format("{}", f.fraction[g]));
  }
  return out;
}

}  // namespace

PlantParams model_params(const Scenario& s) {
  return scaled(s.model ? *s.model : s.plant, s.model_error);
}

bool model_differs(const Scenario& s) {
  return s.model_error.any() || (s.model && !(*s.model == s.plant));
}

std::string describe_model(const Scenario& s) {
  std::vector<std::string> parts;
  if (s.model && !(*s.model == s.plant)) {
    const auto model = flatten(*s.model), car = flatten(s.plant);
    std::string fields;
    for (std::size_t i = 0; i < model.size(); ++i) {
      if (model[i].second == car[i].second) continue;
      fields += fmt::format("{}{} {} (car {})", fields.empty() ? "" : ", ", model[i].first,
                            model[i].second, car[i].second);
    }
    parts.push_back(fields);
  }
  if (s.model_error.any()) parts.push_back("error " + describe_groups(s.model_error, true));
  if (s.model_uncertainty.any())
    parts.push_back("uncertainty " + describe_groups(s.model_uncertainty, false));
  if (any_noise(s.sensor_noise)) {
    parts.push_back(s.sensor_noise == realistic_sensor_noise() ? "sensor noise realistic"
                                                               : "sensor noise set per sensor");
  }
  if (parts.empty()) return "";
  return fmt::format("model: {}", fmt::join(parts, "; "));
}

namespace {
// The model section: its own parameters as the car's are checked (keys under "model."), the
// error and the uncertainty per group, and the model the error makes.
void validate_model(const Scenario& s) {
  if (s.model) {
    try {
      validate(*s.model);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("model.{}", e.what()));
    }
  }
  for (int g = 0; g < kNumParamGroups; ++g) {
    const double f = s.model_error.fraction[g];
    require(std::isfinite(f) && f > -1.0, fmt::format("model.error.{}", kParamGroupNames[g]), f,
            "a fraction > -1 (-0.1: the model's parameters of the group 10 % below the car's)");
  }
  for (int g = 0; g < kNumParamGroups; ++g) {
    require_non_negative(fmt::format("model.uncertainty.{}", kParamGroupNames[g]),
                         s.model_uncertainty.fraction[g]);
  }
  if (s.model_error.any()) {
    try {
      validate(model_params(s));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("model.error: with it, model.{}", e.what()));
    }
  }
}
}  // namespace

void validate(const Scenario& s) {
  // Bounded, not only positive: 1e-300 was accepted, and a run never ended (limits.hpp).
  require(std::isfinite(s.sample_period_s) && s.sample_period_s >= limits::kMinSamplePeriod_s &&
              s.sample_period_s <= limits::kMaxSamplePeriod_s,
          "sample_period_s", s.sample_period_s,
          fmt::format("a sample period in [{}, {}] s", limits::kMinSamplePeriod_s,
                      limits::kMaxSamplePeriod_s));
  require(limits::sim_time_ok(s.duration_s), "duration_s", s.duration_s,
          fmt::format("a finite time in [0, {}] s (the horizon)", limits::kMaxSimTime_s));
  require_at_least("record_every", s.record_every, 1);
  require(s.watchdog_periods >= 1 && s.watchdog_periods <= 1000, "controller.watchdog_periods",
          s.watchdog_periods, "an integer in [1, 1000] (publish periods)");
  if (!s.initial_state.allFinite())
    throw std::invalid_argument("initial_state: expected finite values");

  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const TimelineEvent& e = s.events[i];
    require(limits::sim_time_ok(e.at_s), fmt::format("events[{}].at_s", i), e.at_s,
            fmt::format("a finite time in [0, {}] s (the horizon)", limits::kMaxSimTime_s));
    if (i > 0 && e.at_s < s.events[i - 1].at_s) {
      throw std::invalid_argument(
          fmt::format("events[{}].at_s = {}: events must be in time order", i, e.at_s));
    }
    if (e.fault && e.actuator_fault) {
      throw std::invalid_argument(fmt::format(
          "events[{}].fault: one fault per event; expected a sensor or an actuator", i));
    }
    try {
      // The fault's own message starts with "fault.<field>": prefix the event's key.
      if (e.fault) validate(*e.fault);
      if (e.actuator_fault) validate(*e.actuator_fault, s.plant.hydraulic);
    } catch (const std::invalid_argument& err) {
      throw std::invalid_argument(fmt::format("events[{}].{}", i, err.what()));
    }
  }
  validate(s.observer);
  validate(s.ftc);
  validate(s.fdi);
  validate(s.solver);
  validate(s.plant);
  validate_model(s);
  validate(s.smc);
  validate(s.sensor_ranges);
  validate(s.sensor_noise);
  Road(s.road, s.plant.vehicle.wheelbase_m());  // checks the road's own values
}

}  // namespace suspftc
