#include "sections.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <sstream>
#include <string_view>

#include "suspftc/faults/sensor_noise.hpp"

namespace suspftc::sections {

#define SUSP_NUM(node, key, path, target) \
  if (node[key]) target = r.number(node[key], path "." key)

// A seed: a whole number >= 0 (a std::uint64_t).
std::uint64_t read_seed(Reader& r, const YAML::Node& n, const std::string& key) {
  const long v = r.integer(n, key);
  if (v < 0) r.fail(key, n, fmt::format("{}: expected an integer >= 0", v));
  return static_cast<std::uint64_t>(v);
}

// The car's parameters (vehicle:, hydraulics:) and the model's (model.vehicle:,
// model.hydraulics:) are the same keys, read by the same code; `path` is the section's key.
void read_vehicle(Reader& r, const YAML::Node& n, const std::string& path, VehicleParams& v) {
  r.expect_map(n, path,
               {"sprung_mass_kg", "pitch_inertia_kg_m2", "roll_inertia_kg_m2", "cg_to_front_axle_m",
                "cg_to_rear_axle_m", "cg_to_right_wheels_m", "cg_to_left_wheels_m",
                "suspension_stiffness_n_m", "suspension_damping_n_s_m", "unsprung_mass_kg",
                "tyre_stiffness_n_m", "tyre_contact", "gravity_m_s2", "suspension_stroke_m"});
  // The controller's model has no tyre: the cascade, the observer and the detector model the
  // body, the suspension and the actuators, never the wheel on the road. A tyre key there
  // would change nothing, so it is refused rather than silently ignored.
  const bool is_model = path != "vehicle";
  for (const char* key : {"tyre_contact", "gravity_m_s2"}) {
    if (is_model && n[key]) {
      r.fail(path + "." + key, n[key],
             fmt::format("the model has no tyre (the controller, observer and detector do not "
                         "model the wheel on the road); set vehicle.{} for the car",
                         key));
    }
  }
  if (n["tyre_contact"]) {
    v.tyre_contact = r.choice<TyreContact>(
        n["tyre_contact"], path + ".tyre_contact",
        {{"linear", TyreContact::kLinear}, {"unilateral", TyreContact::kUnilateral}});
  }
  for (auto [key, target] :
       {std::pair{"sprung_mass_kg", &v.sprung_mass_kg}, std::pair{"gravity_m_s2", &v.gravity_m_s2},
        std::pair{"suspension_stroke_m", &v.suspension_stroke_m},
        std::pair{"pitch_inertia_kg_m2", &v.pitch_inertia_kg_m2},
        std::pair{"roll_inertia_kg_m2", &v.roll_inertia_kg_m2},
        std::pair{"cg_to_front_axle_m", &v.cg_to_front_axle_m},
        std::pair{"cg_to_rear_axle_m", &v.cg_to_rear_axle_m},
        std::pair{"cg_to_right_wheels_m", &v.cg_to_right_wheels_m},
        std::pair{"cg_to_left_wheels_m", &v.cg_to_left_wheels_m}}) {
    if (n[key]) *target = r.number(n[key], path + "." + key);
  }
  for (auto [key, target] : {std::pair{"suspension_stiffness_n_m", &v.suspension_stiffness_n_m},
                             std::pair{"suspension_damping_n_s_m", &v.suspension_damping_n_s_m},
                             std::pair{"unsprung_mass_kg", &v.unsprung_mass_kg},
                             std::pair{"tyre_stiffness_n_m", &v.tyre_stiffness_n_m}}) {
    if (n[key]) *target = r.corners(n[key], path + "." + key, *target);
  }
}

void read_hydraulics(Reader& r, const YAML::Node& n, const std::string& path, HydraulicParams& h) {
  r.expect_map(n, path,
               {"alpha_n_m5", "leakage_beta_per_s", "flow_gamma", "piston_area_m2",
                "supply_pressure_pa", "spool_time_constant_s", "spool_travel_limit_m",
                "servo_input_limit_m", "spool_stroke_m", "spool_stop_time_constant_s",
                "relief_pressure_ratio", "relief_flow_gain_per_s", "bypass_time_constant_s"});
  for (auto [key, target] :
       {std::pair{"alpha_n_m5", &h.alpha_n_m5},
        std::pair{"leakage_beta_per_s", &h.leakage_beta_per_s},
        std::pair{"flow_gamma", &h.flow_gamma}, std::pair{"piston_area_m2", &h.piston_area_m2},
        std::pair{"supply_pressure_pa", &h.supply_pressure_pa},
        std::pair{"spool_time_constant_s", &h.spool_time_constant_s},
        std::pair{"spool_travel_limit_m", &h.spool_travel_limit_m},
        std::pair{"servo_input_limit_m", &h.servo_input_limit_m},
        std::pair{"spool_stroke_m", &h.spool_stroke_m},
        std::pair{"spool_stop_time_constant_s", &h.spool_stop_time_constant_s},
        std::pair{"relief_pressure_ratio", &h.relief_pressure_ratio},
        std::pair{"relief_flow_gain_per_s", &h.relief_flow_gain_per_s},
        std::pair{"bypass_time_constant_s", &h.bypass_time_constant_s}}) {
    if (n[key]) *target = r.number(n[key], path + "." + key);
  }
}

namespace {

// {masses: .., springs: .., dampers: .., tyres: .., hydraulics: ..}: one fraction per group,
// each optional (0). Their ranges are validate()'s.
GroupFractions read_groups(Reader& r, const YAML::Node& n, const std::string& path) {
  r.expect_keys(n, path, kParamGroupNames);
  GroupFractions f;
  for (int g = 0; g < kNumParamGroups; ++g) {
    const std::string key(kParamGroupNames[g]);
    if (n[key]) f.fraction[g] = r.number(n[key], path + "." + key);
  }
  return f;
}

}  // namespace

// model: {vehicle: {..}, hydraulics: {..}, error: {..}, uncertainty: {..}}. The model starts
// as the car (its keys and their --set overrides read), then the section's own keys; the error
// is applied by model_params(). Without vehicle or hydraulics keys the model stays unset: the
// car's own.
void read_model(Reader& r, const YAML::Node& n, Scenario& s) {
  r.expect_map(n, "model", {"vehicle", "hydraulics", "error", "uncertainty"});
  if (n["vehicle"] || n["hydraulics"]) {
    PlantParams model = s.plant;
    if (n["vehicle"]) read_vehicle(r, n["vehicle"], "model.vehicle", model.vehicle);
    if (n["hydraulics"]) read_hydraulics(r, n["hydraulics"], "model.hydraulics", model.hydraulic);
    s.model = model;
  }
  if (n["error"]) s.model_error = read_groups(r, n["error"], "model.error");
  if (n["uncertainty"]) s.model_uncertainty = read_groups(r, n["uncertainty"], "model.uncertainty");
}

RoadSpec read_road(Reader& r, const YAML::Node& n, const std::string& base_dir) {
  if (!n.IsMap()) r.fail("road", n, "expected a mapping with a 'kind'");
  // A key no road kind knows (a misspelt 'kind' among them) is named first, at its line;
  // a key of another kind is refused below, once the kind is known.
  r.expect_map(
      n, "road",
      {"kind", "amplitude_m", "frequency_rad_s", "speed_m_s", "rear_delay", "shape", "height_m",
       "start_s", "length_m", "path", "class", "seed", "left_right_correlation", "spacing_m",
       "min_wavenumber_cycle_m", "max_wavenumber_cycle_m"});
  if (!n["kind"]) r.fail("road.kind", n, "missing; expected one of: sine, bump, file, iso8608");
  enum class Kind { kSine, kBump, kFile, kIso8608 };
  const Kind kind = r.choice<Kind>(n["kind"], "road.kind",
                                   {{"sine", Kind::kSine},
                                    {"bump", Kind::kBump},
                                    {"file", Kind::kFile},
                                    {"iso8608", Kind::kIso8608}});
  if (kind == Kind::kIso8608) {
    r.expect_map(n, "road",
                 {"kind", "class", "speed_m_s", "seed", "left_right_correlation", "length_m",
                  "spacing_m", "min_wavenumber_cycle_m", "max_wavenumber_cycle_m"});
    RandomRoad g;
    if (n["class"]) {
      using C = IsoRoadClass;
      g.road_class = r.choice<C>(n["class"], "road.class",
                                 {{"A", C::kA},
                                  {"B", C::kB},
                                  {"C", C::kC},
                                  {"D", C::kD},
                                  {"E", C::kE},
                                  {"F", C::kF},
                                  {"G", C::kG},
                                  {"H", C::kH}});
    }
    SUSP_NUM(n, "speed_m_s", "road", g.speed_m_s);
    if (n["seed"]) g.seed = read_seed(r, n["seed"], "road.seed");
    SUSP_NUM(n, "left_right_correlation", "road", g.left_right_correlation);
    SUSP_NUM(n, "length_m", "road", g.length_m);
    SUSP_NUM(n, "spacing_m", "road", g.spacing_m);
    SUSP_NUM(n, "min_wavenumber_cycle_m", "road", g.min_wavenumber_cycle_m);
    SUSP_NUM(n, "max_wavenumber_cycle_m", "road", g.max_wavenumber_cycle_m);
    return g;
  }
  if (kind == Kind::kSine) {
    r.expect_map(n, "road", {"kind", "amplitude_m", "frequency_rad_s", "speed_m_s", "rear_delay"});
    SineRoad s;
    if (n["amplitude_m"])
      s.amplitude_m = r.corners(n["amplitude_m"], "road.amplitude_m", s.amplitude_m);
    SUSP_NUM(n, "frequency_rad_s", "road", s.frequency_rad_s);
    SUSP_NUM(n, "speed_m_s", "road", s.speed_m_s);
    if (n["rear_delay"]) {
      s.rear_delay =
          r.choice<RearDelay>(n["rear_delay"], "road.rear_delay",
                              {{"advance", RearDelay::kAdvance}, {"lag", RearDelay::kLag}});
    }
    return s;
  }
  if (kind == Kind::kBump) {
    r.expect_map(n, "road", {"kind", "shape", "height_m", "start_s", "length_m", "speed_m_s"});
    BumpRoad b;
    if (n["shape"]) {
      b.shape = r.choice<BumpRoad::Shape>(
          n["shape"], "road.shape",
          {{"cosine", BumpRoad::Shape::kCosine}, {"step", BumpRoad::Shape::kStep}});
    }
    if (n["height_m"]) b.height_m = r.corners(n["height_m"], "road.height_m", b.height_m);
    SUSP_NUM(n, "start_s", "road", b.start_s);
    SUSP_NUM(n, "length_m", "road", b.length_m);
    SUSP_NUM(n, "speed_m_s", "road", b.speed_m_s);
    return b;
  }
  r.expect_map(n, "road", {"kind", "path"});
  if (!n["path"]) r.fail("road.path", n, "missing; expected a CSV file of t,fr,fl,rr,rl");
  std::filesystem::path p = r.text(n["path"], "road.path");
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  try {
    return load_road_table(p.string());
  } catch (const std::runtime_error& e) {
    r.fail("road.path", n["path"], e.what());
  }
}

void read_smc(Reader& r, const YAML::Node& n, SmcGains& g) {
  const std::string p = "controller.smc";
  r.expect_map(n, p,
               {"layer1_law", "lambda_per_s", "k1", "sigma1", "pressure_limit_fraction", "k2_pa_s",
                "sigma2_pa", "pressure_filter_s", "sqrt_floor_pa", "k3_m_s", "sigma3_m",
                "spool_filter_s", "engage_delay_s", "engage_ramp_s", "allocation_weights"});
  if (n["layer1_law"]) {
    g.layer1_law = r.choice<SmcGains::Layer1Law>(
        n["layer1_law"], p + ".layer1_law",
        {{"paper", SmcGains::Layer1Law::kPaper}, {"full", SmcGains::Layer1Law::kFull}});
  }
  if (n["lambda_per_s"])
    g.lambda_per_s = r.axes(n["lambda_per_s"], p + ".lambda_per_s", g.lambda_per_s);
  if (n["k1"]) g.k1 = r.axes(n["k1"], p + ".k1", g.k1);
  if (n["sigma1"]) g.sigma1 = r.axes(n["sigma1"], p + ".sigma1", g.sigma1);
  if (n["allocation_weights"]) {
    g.allocation_weights =
        r.axes(n["allocation_weights"], p + ".allocation_weights", g.allocation_weights);
  }
  SUSP_NUM(n, "pressure_limit_fraction", "controller.smc", g.pressure_limit_fraction);
  SUSP_NUM(n, "k2_pa_s", "controller.smc", g.k2_pa_s);
  SUSP_NUM(n, "sigma2_pa", "controller.smc", g.sigma2_pa);
  SUSP_NUM(n, "pressure_filter_s", "controller.smc", g.pressure_filter_s);
  SUSP_NUM(n, "sqrt_floor_pa", "controller.smc", g.sqrt_floor_pa);
  SUSP_NUM(n, "k3_m_s", "controller.smc", g.k3_m_s);
  SUSP_NUM(n, "sigma3_m", "controller.smc", g.sigma3_m);
  SUSP_NUM(n, "spool_filter_s", "controller.smc", g.spool_filter_s);
  SUSP_NUM(n, "engage_delay_s", "controller.smc", g.engage_delay_s);
  SUSP_NUM(n, "engage_ramp_s", "controller.smc", g.engage_ramp_s);
}

ControllerMode read_mode(Reader& r, const YAML::Node& n, const std::string& path) {
  return r.choice<ControllerMode>(n, path,
                                  {{"passive", ControllerMode::kPassive},
                                   {"smc", ControllerMode::kSmc},
                                   {"external", ControllerMode::kExternal}});
}

void read_solver(Reader& r, const YAML::Node& n, SolverOptions& o) {
  r.expect_map(n, "solver",
               {"kind", "relative_tolerance", "position_scale_m", "velocity_scale_m_s",
                "pressure_scale_pa", "spool_scale_m", "angle_scale_rad", "rate_scale_rad_s",
                "max_steps_per_sample", "rk4_step_s", "initial_step_fraction"});
  if (n["kind"]) {
    o.kind = r.choice<IntegratorKind>(n["kind"], "solver.kind",
                                      {{"dopri5", IntegratorKind::kDopri5},
                                       {"bs32", IntegratorKind::kBs32},
                                       {"cvode", IntegratorKind::kCvode},
                                       {"rk4", IntegratorKind::kRk4}});
  }
  SUSP_NUM(n, "relative_tolerance", "solver", o.relative_tolerance);
  SUSP_NUM(n, "position_scale_m", "solver", o.position_scale_m);
  SUSP_NUM(n, "velocity_scale_m_s", "solver", o.velocity_scale_m_s);
  SUSP_NUM(n, "pressure_scale_pa", "solver", o.pressure_scale_pa);
  SUSP_NUM(n, "spool_scale_m", "solver", o.spool_scale_m);
  SUSP_NUM(n, "angle_scale_rad", "solver", o.angle_scale_rad);
  SUSP_NUM(n, "rate_scale_rad_s", "solver", o.rate_scale_rad_s);
  if (n["max_steps_per_sample"])
    o.max_steps_per_sample = r.integer(n["max_steps_per_sample"], "solver.max_steps_per_sample");
  SUSP_NUM(n, "rk4_step_s", "solver", o.rk4_step_s);
  SUSP_NUM(n, "initial_step_fraction", "solver", o.initial_step_fraction);
}

bool read_bool(Reader& r, const YAML::Node& n, const std::string& path) {
  const std::string v = r.text(n, path);
  if (v == "true" || v == "on") return true;
  if (v == "false" || v == "off") return false;
  r.fail(path, n, fmt::format("'{}' is not allowed; expected true or false", v));
}

void read_fdi(Reader& r, const YAML::Node& d, FdiConfig& c) {
  r.expect_map(d, "fdi",
               {"arm_after_s",
                "heave_threshold_m",
                "heave_rate_threshold_m_s",
                "pitch_threshold_rad",
                "pitch_rate_threshold_rad_s",
                "roll_threshold_rad",
                "roll_rate_threshold_rad_s",
                "spool_threshold_m",
                "force_threshold_pa",
                "threshold_scale",
                "pressure_correction_s",
                "body_correction_s",
                "spool_correction_s",
                "spool_from_pressure_s",
                "noise_sigmas",
                "saturation_recovery_s",
                "hold_samples",
                "isolation_samples",
                "clear_samples",
                "clear_fraction"});
  SUSP_NUM(d, "arm_after_s", "fdi", c.arm_after_s);
  SUSP_NUM(d, "heave_threshold_m", "fdi", c.heave_threshold_m);
  SUSP_NUM(d, "heave_rate_threshold_m_s", "fdi", c.heave_rate_threshold_m_s);
  SUSP_NUM(d, "pitch_threshold_rad", "fdi", c.pitch_threshold_rad);
  SUSP_NUM(d, "pitch_rate_threshold_rad_s", "fdi", c.pitch_rate_threshold_rad_s);
  SUSP_NUM(d, "roll_threshold_rad", "fdi", c.roll_threshold_rad);
  SUSP_NUM(d, "roll_rate_threshold_rad_s", "fdi", c.roll_rate_threshold_rad_s);
  SUSP_NUM(d, "spool_threshold_m", "fdi", c.spool_threshold_m);
  SUSP_NUM(d, "force_threshold_pa", "fdi", c.force_threshold_pa);
  SUSP_NUM(d, "threshold_scale", "fdi", c.threshold_scale);
  SUSP_NUM(d, "pressure_correction_s", "fdi", c.pressure_correction_s);
  SUSP_NUM(d, "body_correction_s", "fdi", c.body_correction_s);
  SUSP_NUM(d, "spool_correction_s", "fdi", c.spool_correction_s);
  SUSP_NUM(d, "spool_from_pressure_s", "fdi", c.spool_from_pressure_s);
  SUSP_NUM(d, "noise_sigmas", "fdi", c.noise_sigmas);
  SUSP_NUM(d, "saturation_recovery_s", "fdi", c.saturation_recovery_s);
  // Counts of samples: whole numbers up to 10^8 (10^4 s at 10 kHz), so that an int holds them.
  auto count = [&](const char* key, int& target) {
    if (!d[key]) return;
    const long v = r.integer(d[key], std::string("fdi.") + key);
    if (v < 0 || v > 100000000)
      r.fail(std::string("fdi.") + key, d[key], fmt::format("{}: expected 0 .. 10^8 samples", v));
    target = static_cast<int>(v);
  };
  count("hold_samples", c.hold_samples);
  count("isolation_samples", c.isolation_samples);
  count("clear_samples", c.clear_samples);
  SUSP_NUM(d, "clear_fraction", "fdi", c.clear_fraction);
}

void read_observer(Reader& r, const YAML::Node& n, ObserverConfig& o) {
  r.expect_map(
      n, "observer",
      {"poles_per_s", "h20_rad_s2", "sigma_rad_s", "initial_z_hat_m", "initial_zd_hat_m_s"});
  if (const YAML::Node poles = n["poles_per_s"]) {
    if (!poles.IsSequence() || poles.size() != 2) {
      r.fail("observer.poles_per_s", poles, "expected two real poles, e.g. [-20, -20]");
    }
    for (std::size_t i = 0; i < 2; ++i)
      o.poles_per_s[i] = r.number(poles[i], fmt::format("observer.poles_per_s[{}]", i));
  }
  SUSP_NUM(n, "h20_rad_s2", "observer", o.h20_rad_s2);
  SUSP_NUM(n, "sigma_rad_s", "observer", o.sigma_rad_s);
  SUSP_NUM(n, "initial_z_hat_m", "observer", o.initial_z_hat_m);
  SUSP_NUM(n, "initial_zd_hat_m_s", "observer", o.initial_zd_hat_m_s);
}

// sensors: {noise: none | realistic, <sensor name>: {range_m: .., noise_m: .., ...}, ...}:
// each sensor takes the range and noise keys of the states it provides (faults/sensors.hpp,
// faults/sensor_noise.hpp), nothing else. A sensor's own noise keys override the preset.
void read_sensors(Reader& r, const YAML::Node& n, SensorRanges& ranges, SensorNoise& noise) {
  // The sensors first, as the list an unknown name is told of reads.
  static constexpr std::array<std::string_view, kNumSensors + 1> kKeys = [] {
    std::array<std::string_view, kNumSensors + 1> keys{};
    std::copy(kSensorNames.begin(), kSensorNames.end(), keys.begin());
    keys[kNumSensors] = "noise";
    return keys;
  }();
  r.expect_keys(n, "sensors", kKeys);
  if (n["noise"]) {
    enum class Preset { kNone, kRealistic };
    const Preset p = r.choice<Preset>(n["noise"], "sensors.noise",
                                      {{"none", Preset::kNone}, {"realistic", Preset::kRealistic}});
    noise = p == Preset::kRealistic ? realistic_sensor_noise() : no_sensor_noise();
  }
  for (int s = 0; s < kNumSensors; ++s) {
    const auto sensor = static_cast<SensorId>(s);
    const std::string path = "sensors." + std::string(to_string(sensor));
    const YAML::Node sn = n[std::string(to_string(sensor))];
    if (!sn) continue;
    const int count = states_of(sensor).count;
    const std::array<std::string, 2> noise_keys = {noise_key(sensor, 0), noise_key(sensor, 1)};
    std::array<std::string_view, 4> keys{};
    for (int j = 0; j < count; ++j) {
      keys[j] = range_key(sensor, j);
      keys[count + j] = noise_keys[j];
    }
    r.expect_keys(sn, path, std::span(keys.data(), static_cast<std::size_t>(2 * count)));
    for (int j = 0; j < count; ++j) {
      const std::string key(keys[j]);
      if (sn[key]) ranges[s].limit[j] = r.number(sn[key], path + "." + key);
      if (sn[noise_keys[j]])
        noise[s].sigma[j] = r.number(sn[noise_keys[j]], path + "." + noise_keys[j]);
    }
  }
}

// controller: {mode, watchdog_periods, smc: {..}}
void read_controller(Reader& r, const YAML::Node& c, Scenario& s) {
  r.expect_map(c, "controller", {"mode", "watchdog_periods", "smc"});
  if (c["mode"]) s.initial_mode = read_mode(r, c["mode"], "controller.mode");
  if (const YAML::Node w = c["watchdog_periods"]) {
    const long v = r.integer(w, "controller.watchdog_periods");
    if (v < 1 || v > 1000)
      r.fail("controller.watchdog_periods", w,
             fmt::format("{}: expected an integer in [1, 1000] (publish periods)", v));
    s.watchdog_periods = static_cast<int>(v);
  }
  if (c["smc"]) read_smc(r, c["smc"], s.smc);
}

// ftc: {enabled, detection_delay_s, source, critical, rebuild_tolerance: {..},
//       actuator_response: {<actuator fault kind>: reallocate | leave}}
void read_ftc(Reader& r, const YAML::Node& f, FtcConfig& ftc) {
  r.expect_map(f, "ftc",
               {"enabled", "detection_delay_s", "source", "critical", "rebuild_tolerance",
                "actuator_response"});
  if (f["enabled"]) ftc.enabled = read_bool(r, f["enabled"], "ftc.enabled");
  if (f["detection_delay_s"])
    ftc.detection_delay_s = r.number(f["detection_delay_s"], "ftc.detection_delay_s");
  if (f["source"]) {
    ftc.source =
        r.choice<FtcSource>(f["source"], "ftc.source",
                            {{"truth", FtcSource::kTruth}, {"detector", FtcSource::kDetector}});
  }
  if (f["critical"]) {
    ftc.critical =
        r.choice<FtcCritical>(f["critical"], "ftc.critical",
                              {{"safe", FtcCritical::kSafe}, {"continue", FtcCritical::kContinue}});
  }
  if (const YAML::Node t = f["rebuild_tolerance"]) {
    r.expect_map(t, "ftc.rebuild_tolerance", {"observer", "body_model", "spool_model"});
    RebuildTolerance& tol = ftc.rebuild_tolerance;
    if (t["observer"]) tol.observer = r.number(t["observer"], "ftc.rebuild_tolerance.observer");
    if (t["body_model"])
      tol.body_model = r.number(t["body_model"], "ftc.rebuild_tolerance.body_model");
    if (t["spool_model"])
      tol.spool_model = r.number(t["spool_model"], "ftc.rebuild_tolerance.spool_model");
  }
  if (const YAML::Node p = f["actuator_response"]) {
    r.expect_keys(p, "ftc.actuator_response",
                  std::span(kActuatorFaultKindNames.begin(), kActuatorFaultKindNames.size()));
    for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
      const std::string kind(kActuatorFaultKindNames[k]);
      if (!p[kind]) continue;
      ftc.actuator_response[k] = r.choice<ActuatorResponse>(
          p[kind], "ftc.actuator_response." + kind,
          {{"reallocate", ActuatorResponse::kReallocate}, {"leave", ActuatorResponse::kLeave}});
    }
  }
}

// initial_state: {x1 .. x22: value, wheels_on_road: true | false}
void read_initial_state(Reader& r, const YAML::Node& init, Scenario& s) {
  if (!init.IsMap()) r.fail("initial_state", init, "expected a mapping x1..x22 -> value");
  for (const auto& kv : init) {
    if (!kv.first.IsScalar()) r.fail("initial_state", kv.first, "expected a plain key x1 .. x22");
    const std::string key = kv.first.Scalar();
    if (key == "wheels_on_road") {
      const YAML::Node& v = kv.second;
      if (!v.IsScalar() || (v.Scalar() != "true" && v.Scalar() != "false")) {
        r.fail("initial_state.wheels_on_road", v, "expected true or false");
      }
      s.wheels_on_road = v.Scalar() == "true";
      continue;
    }
    int i = 0;
    if (key.size() < 2 || key[0] != 'x' || (i = std::atoi(key.c_str() + 1)) < 1 || i > kNumStates ||
        fmt::format("x{}", i) != key) {
      r.fail("initial_state." + key, kv.first,
             "unknown state; expected x1 .. x22 (the paper's order) or wheels_on_road");
    }
    s.initial_state[i - 1] = r.number(kv.second, "initial_state." + key);
  }
}

#undef SUSP_NUM

}  // namespace suspftc::sections
