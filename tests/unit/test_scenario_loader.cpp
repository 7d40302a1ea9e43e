// Scenario loader: the paper files, defaults, per-corner/per-axis forms, overrides, and
// errors that name the key and the exact line (or "--set" for an override).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <variant>
#include <vector>

#include "scenario_errors.hpp"
#include "suspftc/config/scenario_loader.hpp"

namespace suspftc {
namespace {

const std::string kOrigin = "test.yaml";

std::string paper(const std::string& file) {
  return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + file;
}

using suspftc::testing::Contains;
using suspftc::testing::reported_line;

std::string error_of(const std::string& yaml, const std::vector<Override>& overrides = {}) {
  return suspftc::testing::scenario_error_of(yaml, kOrigin, overrides);
}

// A unique scratch folder per test (ctest may run tests in parallel).
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("suspftc_loader_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
             std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = path_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  std::filesystem::path path_;
};

void expect_corners(const CornerArray& actual, const CornerArray& expected) {
  for (std::size_t i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(actual[i], expected[i]) << "corner " << i;
}

void expect_axes(const Vector3& actual, const Vector3& expected) {
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(actual[i], expected[i]) << "axis " << i;
}

void expect_vehicle_eq(const VehicleParams& a, const VehicleParams& e) {
  EXPECT_EQ(a.sprung_mass_kg, e.sprung_mass_kg);
  EXPECT_EQ(a.pitch_inertia_kg_m2, e.pitch_inertia_kg_m2);
  EXPECT_EQ(a.roll_inertia_kg_m2, e.roll_inertia_kg_m2);
  EXPECT_EQ(a.cg_to_front_axle_m, e.cg_to_front_axle_m);
  EXPECT_EQ(a.cg_to_rear_axle_m, e.cg_to_rear_axle_m);
  EXPECT_EQ(a.cg_to_right_wheels_m, e.cg_to_right_wheels_m);
  EXPECT_EQ(a.cg_to_left_wheels_m, e.cg_to_left_wheels_m);
  EXPECT_EQ(a.suspension_stiffness_n_m, e.suspension_stiffness_n_m);
  EXPECT_EQ(a.suspension_damping_n_s_m, e.suspension_damping_n_s_m);
  EXPECT_EQ(a.unsprung_mass_kg, e.unsprung_mass_kg);
  EXPECT_EQ(a.tyre_stiffness_n_m, e.tyre_stiffness_n_m);
}

void expect_hydraulics_eq(const HydraulicParams& a, const HydraulicParams& e) {
  EXPECT_EQ(a.alpha_n_m5, e.alpha_n_m5);
  EXPECT_EQ(a.leakage_beta_per_s, e.leakage_beta_per_s);
  EXPECT_EQ(a.flow_gamma, e.flow_gamma);
  EXPECT_EQ(a.piston_area_m2, e.piston_area_m2);
  EXPECT_EQ(a.supply_pressure_pa, e.supply_pressure_pa);
  EXPECT_EQ(a.spool_time_constant_s, e.spool_time_constant_s);
  EXPECT_EQ(a.spool_travel_limit_m, e.spool_travel_limit_m);
  EXPECT_EQ(a.bypass_time_constant_s, e.bypass_time_constant_s);
}

void expect_smc_eq(const SmcGains& a, const SmcGains& e) {
  EXPECT_EQ(a.layer1_law, e.layer1_law);
  EXPECT_EQ(a.lambda_per_s, e.lambda_per_s);
  EXPECT_EQ(a.k1, e.k1);
  EXPECT_EQ(a.sigma1, e.sigma1);
  EXPECT_EQ(a.pressure_limit_fraction, e.pressure_limit_fraction);
  EXPECT_EQ(a.k2_pa_s, e.k2_pa_s);
  EXPECT_EQ(a.sigma2_pa, e.sigma2_pa);
  EXPECT_EQ(a.pressure_filter_s, e.pressure_filter_s);
  EXPECT_EQ(a.sqrt_floor_pa, e.sqrt_floor_pa);
  EXPECT_EQ(a.k3_m_s, e.k3_m_s);
  EXPECT_EQ(a.sigma3_m, e.sigma3_m);
  EXPECT_EQ(a.spool_filter_s, e.spool_filter_s);
}

void expect_solver_eq(const SolverOptions& a, const SolverOptions& e) {
  EXPECT_EQ(a.kind, e.kind);
  EXPECT_EQ(a.relative_tolerance, e.relative_tolerance);
  EXPECT_EQ(a.position_scale_m, e.position_scale_m);
  EXPECT_EQ(a.velocity_scale_m_s, e.velocity_scale_m_s);
  EXPECT_EQ(a.pressure_scale_pa, e.pressure_scale_pa);
  EXPECT_EQ(a.spool_scale_m, e.spool_scale_m);
  EXPECT_EQ(a.angle_scale_rad, e.angle_scale_rad);
  EXPECT_EQ(a.rate_scale_rad_s, e.rate_scale_rad_s);
  EXPECT_EQ(a.max_steps_per_sample, e.max_steps_per_sample);
  EXPECT_EQ(a.initial_step_fraction, e.initial_step_fraction);
  EXPECT_EQ(a.rk4_step_s, e.rk4_step_s);
}

void expect_sine_eq(const SineRoad& a, const SineRoad& e) {
  EXPECT_EQ(a.amplitude_m, e.amplitude_m);
  EXPECT_EQ(a.frequency_rad_s, e.frequency_rad_s);
  EXPECT_EQ(a.speed_m_s, e.speed_m_s);
  EXPECT_EQ(a.rear_delay, e.rear_delay);
}

void expect_paper_road(const Scenario& s) {
  ASSERT_TRUE(std::holds_alternative<SineRoad>(s.road));
  const auto& road = std::get<SineRoad>(s.road);
  expect_corners(road.amplitude_m, {0.1, 0.05, 0.1, 0.05});
  EXPECT_DOUBLE_EQ(road.frequency_rad_s, 9.0);
  EXPECT_DOUBLE_EQ(road.speed_m_s, 20.0);
  EXPECT_EQ(road.rear_delay, RearDelay::kAdvance);
  EXPECT_TRUE(s.wheels_on_road);
  EXPECT_DOUBLE_EQ(s.duration_s, 4.0);
  EXPECT_DOUBLE_EQ(s.sample_period_s, 1e-4);
}

// ---------------------------------------------------------------------------------------
// The paper scenarios

TEST(PaperScenarios, PassiveLoads) {
  const Scenario s = load_scenario(paper("passive.yaml"));
  EXPECT_EQ(s.name, "paper-passive");
  EXPECT_EQ(s.initial_mode, ControllerMode::kPassive);
  expect_paper_road(s);
  EXPECT_TRUE(s.events.empty());
  expect_vehicle_eq(s.plant.vehicle, VehicleParams{});
  EXPECT_EQ(s.initial_state, State::Zero());
}

TEST(PaperScenarios, ActiveLoads) {
  const Scenario s = load_scenario(paper("active.yaml"));
  EXPECT_EQ(s.name, "paper-active");
  EXPECT_EQ(s.initial_mode, ControllerMode::kSmc);
  expect_paper_road(s);
  EXPECT_TRUE(s.events.empty());
}

TEST(PaperScenarios, MissingFileIsAScenarioErrorNamingThePath) {
  const std::string path = paper("does-not-exist.yaml");
  try {
    load_scenario(path);
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(Contains(e.what(), path));
  }
}

// ---------------------------------------------------------------------------------------
// Defaults

TEST(ScenarioDefaults, AbsentKeysKeepTheStructDefaults) {
  const Scenario s = parse_scenario("name: only-a-name\n", kOrigin);
  const Scenario d;
  EXPECT_EQ(s.name, "only-a-name");
  EXPECT_EQ(s.description, d.description);
  EXPECT_EQ(s.duration_s, d.duration_s);
  EXPECT_EQ(s.sample_period_s, d.sample_period_s);
  EXPECT_EQ(s.record_every, d.record_every);
  EXPECT_EQ(s.seed, d.seed);
  EXPECT_EQ(s.initial_mode, d.initial_mode);
  EXPECT_EQ(s.wheels_on_road, d.wheels_on_road);
  EXPECT_EQ(s.initial_state, d.initial_state);
  EXPECT_TRUE(s.events.empty());
  expect_vehicle_eq(s.plant.vehicle, d.plant.vehicle);
  expect_hydraulics_eq(s.plant.hydraulic, d.plant.hydraulic);
  expect_smc_eq(s.smc, d.smc);
  expect_solver_eq(s.solver, d.solver);
  ASSERT_TRUE(std::holds_alternative<SineRoad>(s.road));
  expect_sine_eq(std::get<SineRoad>(s.road), SineRoad{});
}

TEST(ScenarioDefaults, EmptyDocumentIsTheDefaultScenario) {
  const Scenario s = parse_scenario("", kOrigin);
  EXPECT_EQ(s.name, Scenario{}.name);
  EXPECT_EQ(s.duration_s, Scenario{}.duration_s);
  expect_vehicle_eq(s.plant.vehicle, VehicleParams{});
}

TEST(ScenarioDefaults, PartialSectionsKeepTheOtherDefaults) {
  const Scenario s = parse_scenario(R"(vehicle:
  sprung_mass_kg: 1234
hydraulics:
  piston_area_m2: 4e-4
road:
  kind: sine
  speed_m_s: 30
controller:
  smc:
    k2_pa_s: 1e9
solver:
  kind: rk4
)",
                                    kOrigin);
  VehicleParams v;
  v.sprung_mass_kg = 1234;
  expect_vehicle_eq(s.plant.vehicle, v);
  HydraulicParams h;
  h.piston_area_m2 = 4e-4;
  expect_hydraulics_eq(s.plant.hydraulic, h);
  SineRoad r;
  r.speed_m_s = 30;
  ASSERT_TRUE(std::holds_alternative<SineRoad>(s.road));
  expect_sine_eq(std::get<SineRoad>(s.road), r);
  EXPECT_EQ(s.initial_mode, ControllerMode::kPassive);  // controller present, mode absent
  SmcGains g;
  g.k2_pa_s = 1e9;
  expect_smc_eq(s.smc, g);
  SolverOptions o;
  o.kind = IntegratorKind::kRk4;
  expect_solver_eq(s.solver, o);
}

TEST(ScenarioDefaults, BumpRoadDefaults) {
  const Scenario s = parse_scenario("road:\n  kind: bump\n", kOrigin);
  ASSERT_TRUE(std::holds_alternative<BumpRoad>(s.road));
  const auto& b = std::get<BumpRoad>(s.road);
  const BumpRoad d;
  EXPECT_EQ(b.shape, d.shape);
  EXPECT_EQ(b.height_m, d.height_m);
  EXPECT_EQ(b.start_s, d.start_s);
  EXPECT_EQ(b.length_m, d.length_m);
  EXPECT_EQ(b.speed_m_s, d.speed_m_s);
}

TEST(ScenarioValues, AnIso8608Road) {
  const Scenario s = parse_scenario(R"(road:
  kind: iso8608
  class: D
  speed_m_s: 15
  seed: 7
  left_right_correlation: 0.25
  length_m: 4096
  spacing_m: 0.05
  min_wavenumber_cycle_m: 0.02
  max_wavenumber_cycle_m: 2
)",
                                    kOrigin);
  ASSERT_TRUE(std::holds_alternative<RandomRoad>(s.road));
  const auto& r = std::get<RandomRoad>(s.road);
  EXPECT_EQ(r.road_class, IsoRoadClass::kD);
  EXPECT_EQ(r.speed_m_s, 15.0);
  EXPECT_EQ(r.seed, 7u);
  EXPECT_EQ(r.left_right_correlation, 0.25);
  EXPECT_EQ(r.length_m, 4096.0);
  EXPECT_EQ(r.spacing_m, 0.05);
  EXPECT_EQ(r.min_wavenumber_cycle_m, 0.02);
  EXPECT_EQ(r.max_wavenumber_cycle_m, 2.0);
  const Scenario d = parse_scenario("road: {kind: iso8608}\n", kOrigin);
  const RandomRoad defaults;
  EXPECT_EQ(std::get<RandomRoad>(d.road).road_class, defaults.road_class);
  EXPECT_EQ(std::get<RandomRoad>(d.road).seed, defaults.seed);
}

TEST(ScenarioErrors, AnIso8608RoadWithABadClassNamesTheClasses) {
  try {
    parse_scenario("road: {kind: iso8608, class: Z}\n", kOrigin);
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("road.class: 'Z' is not allowed; expected one of: A, B, "
                                         "C, D, E, F, G, H"),
              std::string::npos)
        << e.what();
  }
  // A key of another road kind is refused on a random road.
  EXPECT_THROW(parse_scenario("road: {kind: iso8608, amplitude_m: 0.1}\n", kOrigin), ScenarioError);
}

TEST(ScenarioValues, TopLevelKeysAndABumpRoad) {
  const Scenario s = parse_scenario(R"(name: full
description: some words
duration_s: 2.5
sample_period_s: 2e-4
record_every: 10
seed: 42
road:
  kind: bump
  shape: step
  height_m: [0.01, 0.02, 0.03, 0.04]
  start_s: 0.25
  length_m: 1.5
  speed_m_s: 10
)",
                                    kOrigin);
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.description, "some words");
  EXPECT_DOUBLE_EQ(s.duration_s, 2.5);
  EXPECT_DOUBLE_EQ(s.sample_period_s, 2e-4);
  EXPECT_EQ(s.record_every, 10);
  EXPECT_EQ(s.seed, 42u);
  ASSERT_TRUE(std::holds_alternative<BumpRoad>(s.road));
  const auto& b = std::get<BumpRoad>(s.road);
  EXPECT_EQ(b.shape, BumpRoad::Shape::kStep);
  expect_corners(b.height_m, {0.01, 0.02, 0.03, 0.04});
  EXPECT_DOUBLE_EQ(b.start_s, 0.25);
  EXPECT_DOUBLE_EQ(b.length_m, 1.5);
  EXPECT_DOUBLE_EQ(b.speed_m_s, 10.0);
}

// ---------------------------------------------------------------------------------------
// Per-corner and per-axis values

TEST(CornerValues, ScalarFillsAllFour) {
  const Scenario s = parse_scenario("vehicle:\n  unsprung_mass_kg: 60\n", kOrigin);
  expect_corners(s.plant.vehicle.unsprung_mass_kg, {60, 60, 60, 60});
}

TEST(CornerValues, ListIsFrFlRrRl) {
  const Scenario s = parse_scenario(
      "vehicle:\n  suspension_stiffness_n_m: [30000, 31000, 32000, 33000]\n", kOrigin);
  expect_corners(s.plant.vehicle.suspension_stiffness_n_m, {30000, 31000, 32000, 33000});
}

TEST(CornerValues, MapSetsNamedCornersAndKeepsTheOthers) {
  const Scenario s = parse_scenario(R"(vehicle:
  suspension_damping_n_s_m: {fl: 900, rl: 1200}
road:
  kind: sine
  amplitude_m:
    fr: 0.02
    fl: 0.03
    rr: 0.04
    rl: 0.05
)",
                                    kOrigin);
  const CornerArray d = VehicleParams{}.suspension_damping_n_s_m;
  expect_corners(s.plant.vehicle.suspension_damping_n_s_m, {d[0], 900, d[2], 1200});
  expect_corners(std::get<SineRoad>(s.road).amplitude_m, {0.02, 0.03, 0.04, 0.05});
}

TEST(CornerValues, UnknownCornerNameIsAnError) {
  const std::string msg = error_of(R"(vehicle:
  sprung_mass_kg: 1500
  unsprung_mass_kg: {fr: 60, fx: 61}
)");
  EXPECT_TRUE(Contains(msg, "vehicle.unsprung_mass_kg.fx"));
  EXPECT_TRUE(Contains(msg, "fr, fl, rr, rl"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(AxisValues, ScalarListAndMap) {
  const Scenario s = parse_scenario(R"(controller:
  mode: smc
  smc:
    layer1_law: full
    k1: 7
    lambda_per_s: [1, 2, 3]
    sigma1: {pitch: 0.5}
)",
                                    kOrigin);
  EXPECT_EQ(s.initial_mode, ControllerMode::kSmc);
  EXPECT_EQ(s.smc.layer1_law, SmcGains::Layer1Law::kFull);
  expect_axes(s.smc.k1, Vector3(7, 7, 7));
  expect_axes(s.smc.lambda_per_s, Vector3(1, 2, 3));
  const Vector3 d = SmcGains{}.sigma1;
  expect_axes(s.smc.sigma1, Vector3(d[0], 0.5, d[2]));
}

// ---------------------------------------------------------------------------------------
// Overrides

TEST(ParseOverride, SplitsAtTheFirstEquals) {
  const Override o = parse_override("controller.mode=smc");
  EXPECT_EQ(o.key, "controller.mode");
  EXPECT_EQ(o.value, "smc");
  const Override p = parse_override("name=a=b");
  EXPECT_EQ(p.key, "name");
  EXPECT_EQ(p.value, "a=b");
  const Override q = parse_override("description=");
  EXPECT_EQ(q.key, "description");
  EXPECT_EQ(q.value, "");
}

TEST(ParseOverride, MissingEqualsOrKeyIsAnErrorNamingSet) {
  for (const char* bad : {"controller.mode", "=smc", ""}) {
    try {
      parse_override(bad);
      ADD_FAILURE() << "expected a ScenarioError for '" << bad << "'";
    } catch (const ScenarioError& e) {
      EXPECT_TRUE(Contains(e.what(), "--set")) << "for '" << bad << "'";
    }
  }
}

TEST(Overrides, ApplyToThePaperFile) {
  const Scenario s =
      load_scenario(paper("passive.yaml"), {parse_override("controller.mode=smc"),
                                            parse_override("vehicle.sprung_mass_kg=1600"),
                                            parse_override("controller.smc.k1=[1,2,3]")});
  EXPECT_EQ(s.initial_mode, ControllerMode::kSmc);
  EXPECT_DOUBLE_EQ(s.plant.vehicle.sprung_mass_kg, 1600.0);
  expect_axes(s.smc.k1, Vector3(1, 2, 3));
  // Everything else is still the file's.
  EXPECT_EQ(s.name, "paper-passive");
  expect_paper_road(s);
  EXPECT_DOUBLE_EQ(s.plant.vehicle.pitch_inertia_kg_m2, VehicleParams{}.pitch_inertia_kg_m2);
  EXPECT_EQ(s.smc.lambda_per_s, SmcGains{}.lambda_per_s);
}

TEST(Overrides, ReplaceValuesGivenInTheText) {
  const std::string text = R"(name: t
vehicle:
  sprung_mass_kg: 1500
controller:
  mode: passive
  smc:
    k1: {heave: 9}
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
)";
  const Scenario s = parse_scenario(
      text, kOrigin,
      {parse_override("controller.mode=smc"), parse_override("vehicle.sprung_mass_kg=1600"),
       parse_override("controller.smc.k1=[1,2,3]"), parse_override("road.amplitude_m=0.2")});
  EXPECT_EQ(s.initial_mode, ControllerMode::kSmc);
  EXPECT_DOUBLE_EQ(s.plant.vehicle.sprung_mass_kg, 1600.0);
  expect_axes(s.smc.k1, Vector3(1, 2, 3));
  expect_corners(std::get<SineRoad>(s.road).amplitude_m, {0.2, 0.2, 0.2, 0.2});
}

TEST(Overrides, LaterOverrideOfTheSameKeyWins) {
  const Scenario s = parse_scenario("name: t\n", kOrigin,
                                    {parse_override("vehicle.sprung_mass_kg=1600"),
                                     parse_override("vehicle.sprung_mass_kg=1700")});
  EXPECT_DOUBLE_EQ(s.plant.vehicle.sprung_mass_kg, 1700.0);
}

TEST(Overrides, ThroughANonMappingIsAnErrorNamingSet) {
  const std::string msg = error_of("name: t\nduration_s: 1\n", {parse_override("duration_s.x=1")});
  EXPECT_TRUE(Contains(msg, "--set"));
  EXPECT_TRUE(Contains(msg, "duration_s"));
}

TEST(Overrides, InvalidYamlValueIsAnErrorNamingSet) {
  const std::string msg = error_of("name: t\n", {parse_override("controller.smc.k1=[1, 2")});
  EXPECT_TRUE(Contains(msg, "--set"));
  EXPECT_TRUE(Contains(msg, "controller.smc.k1"));
}

TEST(Overrides, RangeErrorNamesSetAndTheKey) {
  const std::string msg = error_of("name: t\nvehicle:\n  sprung_mass_kg: 1500\n",
                                   {parse_override("vehicle.sprung_mass_kg=-1")});
  EXPECT_TRUE(Contains(msg, "vehicle.sprung_mass_kg"));
  EXPECT_TRUE(Contains(msg, "--set"));
  EXPECT_EQ(reported_line(msg), std::nullopt) << "an override has no line in the file: " << msg;
}

TEST(Overrides, SchemaErrorsNameSetAndTheKey) {
  struct Case {
    const char* set;
    const char* key;
  };
  for (const Case& c :
       {Case{"controller.mode=active", "controller.mode"},
        Case{"controller.smc.k9=1", "controller.smc.k9"}, Case{"road.kind=sinus", "road.kind"},
        Case{"vehicle.sprung_mass_kg=abc", "vehicle.sprung_mass_kg"},
        Case{"vehicle.unsprung_mass_kg=[1, 2, 3]", "vehicle.unsprung_mass_kg"},
        Case{"bogus=1", "bogus"}}) {
    const std::string msg =
        error_of("name: t\ncontroller:\n  mode: passive\n", {parse_override(c.set)});
    EXPECT_TRUE(Contains(msg, "--set")) << "for --set " << c.set;
    EXPECT_TRUE(Contains(msg, c.key)) << "for --set " << c.set;
    EXPECT_EQ(reported_line(msg), std::nullopt) << "for --set " << c.set << ": " << msg;
  }
}

// A bad element inside an overridden list came from --set too, not from line 1 of the file.
TEST(Overrides, BadListElementErrorNamesSet) {
  for (const char* set :
       {"vehicle.unsprung_mass_kg=[59, abc, 59, 59]", "controller.smc.k1=[1, abc, 3]"}) {
    const std::string msg = error_of("name: t\nduration_s: 1\n", {parse_override(set)});
    EXPECT_TRUE(Contains(msg, "--set")) << "for --set " << set;
    EXPECT_TRUE(Contains(msg, "abc")) << "for --set " << set;
    EXPECT_EQ(reported_line(msg), std::nullopt) << "for --set " << set << ": " << msg;
  }
}

// ---------------------------------------------------------------------------------------
// Errors name the key and the exact line

TEST(ScenarioErrors, UnknownTopLevelKey) {
  const std::string msg = error_of(R"(name: t
duration_s: 1.0
bogus: 3
)");
  EXPECT_TRUE(Contains(msg, kOrigin));
  EXPECT_TRUE(Contains(msg, "bogus"));
  EXPECT_TRUE(Contains(msg, "duration_s"));  // the allowed keys are listed
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, UnknownNestedKey) {
  const std::string msg = error_of(R"(name: t
controller:
  mode: smc
  smc:
    k1: 3
    k9: 1
)");
  EXPECT_TRUE(Contains(msg, "controller.smc.k9"));
  EXPECT_TRUE(Contains(msg, "k1"));
  EXPECT_EQ(reported_line(msg), 6) << msg;
}

TEST(ScenarioErrors, UnknownKeyInARoadOfTheOtherKind) {
  const std::string msg = error_of(R"(road:
  kind: bump
  start_s: 0.25
  rear_delay: lag
)");
  EXPECT_TRUE(Contains(msg, "road.rear_delay"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, WrongRoadKindListsTheAllowedValues) {
  const std::string msg = error_of(R"(name: t
road:
  kind: sinus
  amplitude_m: 0.1
)");
  EXPECT_TRUE(Contains(msg, "road.kind"));
  EXPECT_TRUE(Contains(msg, "sinus"));
  EXPECT_TRUE(Contains(msg, "sine"));
  EXPECT_TRUE(Contains(msg, "bump"));
  EXPECT_TRUE(Contains(msg, "file"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, WrongControllerModeListsTheAllowedValues) {
  const std::string msg = error_of(R"(name: t
duration_s: 1
controller:
  mode: active
)");
  EXPECT_TRUE(Contains(msg, "controller.mode"));
  EXPECT_TRUE(Contains(msg, "'active'"));
  EXPECT_TRUE(Contains(msg, "passive"));
  EXPECT_TRUE(Contains(msg, "smc"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, WrongRearDelay) {
  const std::string msg = error_of(R"(road:
  kind: sine
  rear_delay: behind
)");
  EXPECT_TRUE(Contains(msg, "road.rear_delay"));
  EXPECT_TRUE(Contains(msg, "advance"));
  EXPECT_TRUE(Contains(msg, "lag"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, MissingRoadKind) {
  const std::string msg = error_of(R"(name: t
road:
  amplitude_m: 0.1
)");
  EXPECT_TRUE(Contains(msg, "road.kind"));
  EXPECT_TRUE(reported_line(msg).has_value()) << msg;
}

TEST(ScenarioErrors, NotANumber) {
  const std::string msg = error_of(R"(name: t
duration_s: 2.0
vehicle:
  sprung_mass_kg: abc
)");
  EXPECT_TRUE(Contains(msg, "vehicle.sprung_mass_kg"));
  EXPECT_TRUE(Contains(msg, "'abc'"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, NotANumberInACornerList) {
  const std::string msg = error_of(R"(name: t
vehicle:
  unsprung_mass_kg: [59, 59, abc, 59]
)");
  EXPECT_TRUE(Contains(msg, "vehicle.unsprung_mass_kg"));
  EXPECT_TRUE(Contains(msg, "'abc'"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, NotAnInteger) {
  const std::string msg = error_of(R"(name: t
record_every: 2.5
)");
  EXPECT_TRUE(Contains(msg, "record_every"));
  EXPECT_EQ(reported_line(msg), 2) << msg;
}

TEST(ScenarioErrors, TheWatchdogCountsWholePublishPeriodsFromOneOn) {
  EXPECT_EQ(parse_scenario("controller: {watchdog_periods: 7}\n", "t").watchdog_periods, 7);
  EXPECT_EQ(parse_scenario("name: t\n", "t").watchdog_periods, Scenario{}.watchdog_periods);
  std::string msg = error_of("name: t\ncontroller:\n  watchdog_periods: 0\n");
  EXPECT_TRUE(Contains(msg, "controller.watchdog_periods")) << msg;
  EXPECT_TRUE(Contains(msg, "0: expected an integer in [1, 1000] (publish periods)")) << msg;
  EXPECT_EQ(reported_line(msg), 3) << msg;
  msg = error_of("name: t\ncontroller:\n  watchdog_periods: 2.5\n");
  EXPECT_TRUE(Contains(msg, "controller.watchdog_periods")) << msg;
  // Built in code, the same check.
  Scenario bad;
  bad.watchdog_periods = 0;
  EXPECT_THROW(validate(bad), std::invalid_argument);
}

TEST(ScenarioErrors, NegativeMassNamesKeyAndLine) {
  const std::string msg = error_of(R"(name: t
vehicle:
  pitch_inertia_kg_m2: 2000
  sprung_mass_kg: -5
  roll_inertia_kg_m2: 400
)");
  EXPECT_TRUE(Contains(msg, "vehicle.sprung_mass_kg"));
  EXPECT_TRUE(Contains(msg, "-5"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, RangeErrorOfACornerMapEntry) {
  const std::string msg = error_of(R"(name: t
vehicle:
  tyre_stiffness_n_m:
    fr: 190000
    fl: 190000
    rr: 0
    rl: 190000
)");
  EXPECT_TRUE(Contains(msg, "vehicle.tyre_stiffness_n_m.rr"));
  EXPECT_EQ(reported_line(msg), 6) << msg;
}

TEST(ScenarioErrors, RangeErrorOfTheRoad) {
  const std::string msg = error_of(R"(name: t
road:
  kind: sine
  frequency_rad_s: 9
  speed_m_s: 0
)");
  EXPECT_TRUE(Contains(msg, "road.speed_m_s"));
  EXPECT_EQ(reported_line(msg), 5) << msg;
}

TEST(ScenarioErrors, RangeErrorOfAGain) {
  const std::string msg = error_of(R"(controller:
  smc:
    sigma2_pa: 0
)");
  EXPECT_TRUE(Contains(msg, "controller.smc.sigma2_pa"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, NanIsRejected) {
  const std::string msg = error_of(R"(name: t
road:
  kind: sine
  frequency_rad_s: .nan
)");
  EXPECT_TRUE(Contains(msg, "road.frequency_rad_s"));
  EXPECT_TRUE(Contains(msg, "NaN"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, NanInAValidatedField) {
  const std::string msg = error_of(R"(name: t
vehicle:
  sprung_mass_kg: .nan
)");
  EXPECT_TRUE(Contains(msg, "vehicle.sprung_mass_kg"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

// YAML spells NaN .nan, .NaN and .NAN; every spelling must be refused, also where no later
// range check would catch it (the road's frequency and amplitudes are not range-checked).
TEST(ScenarioErrors, EveryYamlNanSpellingIsRejected) {
  for (const char* nan : {".nan", ".NaN", ".NAN"}) {
    const std::string msg =
        error_of(std::string("name: t\nroad:\n  kind: sine\n  frequency_rad_s: ") + nan + "\n");
    EXPECT_TRUE(Contains(msg, "road.frequency_rad_s")) << "for " << nan;
    EXPECT_EQ(reported_line(msg), 4) << "for " << nan;
  }
}

// "nothing runs on a bad file": an infinite road amplitude or frequency cannot be run.
TEST(ScenarioErrors, InfiniteRoadValuesAreRejected) {
  const std::string a =
      error_of("name: t\nroad:\n  kind: sine\n  amplitude_m: [0.1, .inf, 0.1, 0.05]\n");
  EXPECT_TRUE(Contains(a, "road.amplitude_m"));
  EXPECT_EQ(reported_line(a), 4) << a;
  const std::string f = error_of("name: t\nroad:\n  kind: sine\n  frequency_rad_s: .inf\n");
  EXPECT_TRUE(Contains(f, "road.frequency_rad_s"));
  EXPECT_EQ(reported_line(f), 4) << f;
}

// A non-finite initial state is refused by the range check; its error must point at the line.
TEST(ScenarioErrors, InfiniteInitialStateNamesKeyAndLine) {
  const std::string msg = error_of("name: t\nduration_s: 1\ninitial_state: {x17: .inf}\n");
  EXPECT_TRUE(Contains(msg, "initial_state"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, WrongCornerListLength) {
  const std::string msg = error_of(R"(name: t
vehicle:
  sprung_mass_kg: 1500
  tyre_stiffness_n_m: [1, 2, 3]
)");
  EXPECT_TRUE(Contains(msg, "vehicle.tyre_stiffness_n_m"));
  EXPECT_TRUE(Contains(msg, "4 values"));
  EXPECT_TRUE(Contains(msg, "got 3"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, WrongAxisListLength) {
  const std::string msg = error_of(R"(controller:
  smc:
    k1: [1, 2]
)");
  EXPECT_TRUE(Contains(msg, "controller.smc.k1"));
  EXPECT_TRUE(Contains(msg, "3 values"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, EventsOutOfOrder) {
  const std::string msg = error_of(R"(name: t
events:
  - at_s: 1.0
    mode: smc
  - at_s: 0.5
    mode: passive
)");
  EXPECT_TRUE(Contains(msg, "events[1].at_s"));
  EXPECT_TRUE(Contains(msg, "order"));
  EXPECT_EQ(reported_line(msg), 5) << msg;
}

TEST(ScenarioErrors, EventsInFlowStyleOutOfOrder) {
  const std::string msg = error_of(R"(name: t
duration_s: 3
events:
  - {at_s: 0.5, mode: smc}
  - {at_s: 2.0, mode: passive}
  - {at_s: 1.0, mode: smc}
)");
  EXPECT_TRUE(Contains(msg, "events[2].at_s"));
  EXPECT_EQ(reported_line(msg), 6) << msg;
}

TEST(ScenarioErrors, EventWithoutTimeOrWithBadMode) {
  const std::string a = error_of("events:\n  - mode: smc\n");
  EXPECT_TRUE(Contains(a, "events[0].at_s"));
  EXPECT_EQ(reported_line(a), 2) << a;
  const std::string b = error_of("events:\n  - at_s: 1\n    mode: active\n");
  EXPECT_TRUE(Contains(b, "events[0].mode"));
  EXPECT_EQ(reported_line(b), 3) << b;
}

TEST(ScenarioErrors, EventsAreReadInOrder) {
  const Scenario s = parse_scenario(
      "events:\n  - {at_s: 0.5, mode: smc}\n  - {at_s: 0.5}\n  - {at_s: 1.5, mode: passive}\n",
      kOrigin);
  ASSERT_EQ(s.events.size(), 3u);
  EXPECT_DOUBLE_EQ(s.events[0].at_s, 0.5);
  EXPECT_EQ(s.events[0].mode, ControllerMode::kSmc);
  EXPECT_FALSE(s.events[1].mode.has_value());
  EXPECT_DOUBLE_EQ(s.events[2].at_s, 1.5);
  EXPECT_EQ(s.events[2].mode, ControllerMode::kPassive);
}

TEST(ScenarioErrors, BadInitialStateKey) {
  const std::string msg = error_of(R"(name: t
initial_state:
  x1: 0.01
  x23: 0.5
)");
  EXPECT_TRUE(Contains(msg, "initial_state.x23"));
  EXPECT_TRUE(Contains(msg, "x22"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

TEST(ScenarioErrors, OtherBadInitialStateKeys) {
  for (const char* key : {"x0", "x01", "x1a", "y1", "x"}) {
    const std::string msg =
        error_of(std::string("initial_state:\n  x2: 0.1\n  ") + key + ": 0.5\n");
    EXPECT_TRUE(Contains(msg, std::string("initial_state.") + key)) << "for " << key;
    EXPECT_EQ(reported_line(msg), 3) << "for " << key;
  }
}

TEST(ScenarioValues, InitialStateIsInThePapersOrder) {
  const Scenario s =
      parse_scenario("initial_state:\n  x1: 0.01\n  x22: -0.5\n  wheels_on_road: false\n", kOrigin);
  State expected = State::Zero();
  expected[0] = 0.01;
  expected[21] = -0.5;
  EXPECT_EQ(s.initial_state, expected);
  EXPECT_FALSE(s.wheels_on_road);
}

TEST(ScenarioErrors, WheelsOnRoadMustBeABoolean) {
  const std::string msg = error_of("name: t\ninitial_state:\n  wheels_on_road: 3\n");
  EXPECT_TRUE(Contains(msg, "initial_state.wheels_on_road"));
  EXPECT_EQ(reported_line(msg), 3) << msg;
}

TEST(ScenarioErrors, NotValidYaml) {
  const std::string msg = error_of("name: t\nroad: [1, 2\n");
  EXPECT_TRUE(Contains(msg, kOrigin));
  EXPECT_TRUE(reported_line(msg).has_value()) << msg;
}

TEST(ScenarioErrors, OriginOfALoadedFileIsItsPath) {
  TempDir dir;
  const std::string path = dir.write("bad.yaml", "name: t\nduration_s: 1\nbogus: 2\n");
  try {
    load_scenario(path);
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(Contains(e.what(), path));
    EXPECT_TRUE(Contains(e.what(), "bogus"));
    EXPECT_EQ(reported_line(e.what()), 3) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// Road tables referenced from a scenario

TEST(RoadFile, RelativePathResolvesAgainstTheScenarioFolder) {
  TempDir dir;
  dir.write("road.csv", "t,fr,fl,rr,rl\n0,0,0,0,0\n1,0.1,0.2,0.3,0.4\n");
  const std::string text = "road:\n  kind: file\n  path: road.csv\n";
  const Scenario s = parse_scenario(text, kOrigin, {}, dir.path().string());
  ASSERT_TRUE(std::holds_alternative<TableRoad>(s.road));
  const auto& t = std::get<TableRoad>(s.road);
  ASSERT_EQ(t.time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(t.time_s[1], 1.0);
  EXPECT_DOUBLE_EQ(t.height_m[1][3], 0.4);

  const std::string scenario_path = dir.write("s.yaml", text);
  const Scenario loaded = load_scenario(scenario_path);
  ASSERT_TRUE(std::holds_alternative<TableRoad>(loaded.road));
  EXPECT_EQ(std::get<TableRoad>(loaded.road).time_s.size(), 2u);
}

TEST(RoadFile, MissingFileNamesRoadPathAndLine) {
  TempDir dir;
  const std::string msg = [&] {
    try {
      parse_scenario("name: t\nroad:\n  kind: file\n  path: nowhere.csv\n", kOrigin, {},
                     dir.path().string());
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "expected a ScenarioError";
    return std::string();
  }();
  EXPECT_TRUE(Contains(msg, "road.path"));
  EXPECT_TRUE(Contains(msg, "nowhere.csv"));
  EXPECT_EQ(reported_line(msg), 4) << msg;
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

// A fleet file (suspd serves its vehicles in one process): each vehicle's scenario is the
// file with the entry's keys merged over it, checked as the file is.
const char* kFleet = R"(name: fleet
duration_s: 2.0
road:
  kind: sine
  amplitude_m: 0.05
  frequency_rad_s: 9.0
  speed_m_s: 20.0
controller:
  mode: smc
  smc:
    k1: [7, 7, 7]
vehicles:
  - id: car1
  - id: car2
    road: {amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}}
  - id: car3
    controller: {mode: passive}
    events:
      - {at_s: 0.5, fault: {sensor: heave, kind: breakdown}}
)";

TEST(FleetFile, ListsItsVehiclesAndMergesEachOnesKeysOverTheFile) {
  const TempDir dir;
  const std::string path = dir.write("fleet.yaml", kFleet);
  const Scenario base = load_scenario(path);
  EXPECT_EQ(base.fleet_ids, (std::vector<std::string>{"car1", "car2", "car3"}));
  const Scenario car1 = load_fleet_vehicle(path, "car1");
  const Scenario car2 = load_fleet_vehicle(path, "car2");
  const Scenario car3 = load_fleet_vehicle(path, "car3", {parse_override("duration_s=3")});
  // car1 is the file as it stands.
  EXPECT_EQ(car1.initial_mode, ControllerMode::kSmc);
  expect_corners(std::get<SineRoad>(car1.road).amplitude_m, {0.05, 0.05, 0.05, 0.05});
  EXPECT_TRUE(car1.events.empty());
  // car2: the road's amplitude its own, the rest of the road and everything else the file's.
  const auto& r2 = std::get<SineRoad>(car2.road);
  expect_corners(r2.amplitude_m, {0.1, 0.05, 0.1, 0.05});
  EXPECT_DOUBLE_EQ(r2.frequency_rad_s, 9.0);
  EXPECT_DOUBLE_EQ(r2.speed_m_s, 20.0);
  EXPECT_EQ(car2.initial_mode, ControllerMode::kSmc);
  expect_axes(car2.smc.k1, Vector3(7, 7, 7));
  // car3: its own mode and fault, the file's gains kept (controller merged key by key); an
  // override applies after its keys.
  EXPECT_EQ(car3.initial_mode, ControllerMode::kPassive);
  expect_axes(car3.smc.k1, Vector3(7, 7, 7));
  ASSERT_EQ(car3.events.size(), 1u);
  ASSERT_TRUE(car3.events[0].fault);
  EXPECT_EQ(car3.events[0].fault->sensor, SensorId::kHeave);
  EXPECT_DOUBLE_EQ(car3.duration_s, 3.0);
  EXPECT_DOUBLE_EQ(car2.duration_s, 2.0);
  // A scenario without a list is one vehicle's.
  EXPECT_TRUE(load_scenario(paper("active.yaml")).fleet_ids.empty());
}

TEST(FleetFile, ABadEntryIsRefusedWithItsLineAndWhatIsAllowed) {
  const TempDir dir;
  const std::string good = kFleet;
  struct Case {
    std::string text;
    const char* id;  // the vehicle loaded ("" : the file's list alone)
    int line;
    const char* says;
  };
  const std::string head = good.substr(0, good.find("vehicles:"));
  const std::vector<Case> cases = {
      // The entry's own value, checked at its line (the list starts on line 12).
      {head + "vehicles:\n  - id: car1\n  - id: car2\n    vehicle: {sprung_mass_kg: -5}\n", "car2",
       15, "vehicle.sprung_mass_kg"},
      {head + "vehicles:\n  - id: car1\n    roads: {seed: 2}\n", "", 14,
       "unknown key; expected one of: id, name"},
      {head + "vehicles:\n  - id: car1\n  - id: car1\n", "", 14, "listed twice"},
      {head + "vehicles:\n  - road: {seed: 2}\n", "", 13, "vehicles[0].id: missing"},
      {head + "vehicles:\n  - id: car 1\n", "", 13, "without spaces or commas"},
      {head + "vehicles: []\n", "", 12, "expected a list of vehicles"},
      {head + "vehicles:\n  - id: car1\n    vehicles: []\n", "", 14, "unknown key"},
  };
  for (const auto& c : cases) {
    const std::string path = dir.write("bad.yaml", c.text);
    std::string message;
    try {
      if (*c.id) {
        load_fleet_vehicle(path, c.id);
      } else {
        load_scenario(path);
      }
    } catch (const ScenarioError& e) {
      message = e.what();
    }
    EXPECT_TRUE(Contains(message, c.says)) << c.text;
    EXPECT_EQ(reported_line(message), c.line) << message;
  }
  // A vehicle the list does not have.
  const std::string path = dir.write("fleet.yaml", kFleet);
  try {
    load_fleet_vehicle(path, "truck");
    ADD_FAILURE() << "truck was loaded";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(Contains(e.what(), "no vehicle 'truck'; the list has car1, car2, car3"));
  }
}

TEST(FleetFile, AnEntryThatAliasesTheFilesOwnValueMergesNothing) {
  const TempDir dir;
  const std::string path =
      dir.write("alias.yaml",
                "road: &r {kind: sine, amplitude_m: 0.05, frequency_rad_s: 9.0, speed_m_s: 20.0}\n"
                "vehicles:\n  - id: car1\n    road: *r\n  - id: car2\n    road: {<<: *r}\n");
  const Scenario car1 = load_fleet_vehicle(path, "car1");
  expect_corners(std::get<SineRoad>(car1.road).amplitude_m, {0.05, 0.05, 0.05, 0.05});
  // yaml-cpp knows no merge key: car2's `<<` is an unknown key, refused with its line.
  try {
    load_fleet_vehicle(path, "car2");
    ADD_FAILURE() << "car2 was loaded";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(Contains(e.what(), "line 6: road.<<: unknown key")) << e.what();
  }
}

TEST(FleetFile, TheShippedFleetFileLoadsEveryVehicle) {
  const std::string path = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/fleets/iso-fleet.yaml";
  const Scenario base = load_scenario(path);
  ASSERT_EQ(base.fleet_ids.size(), 4u);
  for (const auto& id : base.fleet_ids) EXPECT_NO_THROW(load_fleet_vehicle(path, id)) << id;
  EXPECT_EQ(load_fleet_vehicle(path, "car4").initial_mode, ControllerMode::kPassive);
}

// --- The model apart from the car, and the sensors' noise. ---

TEST(ModelSection, WithoutOneTheModelIsTheCarWhateverTheCarIsSetTo) {
  const Scenario s =
      load_scenario(paper("active.yaml"), {parse_override("vehicle.sprung_mass_kg=1800")});
  EXPECT_FALSE(s.model);
  EXPECT_FALSE(model_differs(s));
  EXPECT_EQ(describe_model(s), "");
  EXPECT_EQ(s.plant.vehicle.sprung_mass_kg, 1800.0);
  EXPECT_TRUE(model_params(s) == s.plant);  // vehicle.* moves the car and its model
  // model: {} states nothing: still the car's own.
  const Scenario empty = load_scenario(paper("active.yaml"), {parse_override("model={}")});
  EXPECT_FALSE(empty.model);
  EXPECT_FALSE(empty.model_error.any());
}

TEST(ModelSection, ASetOfAModelKeyMovesTheModelOnly) {
  const Scenario s =
      load_scenario(paper("active.yaml"), {parse_override("model.vehicle.sprung_mass_kg=1650")});
  ASSERT_TRUE(s.model);
  EXPECT_EQ(s.model->vehicle.sprung_mass_kg, 1650.0);
  EXPECT_EQ(s.plant.vehicle.sprung_mass_kg, VehicleParams{}.sprung_mass_kg);
  EXPECT_TRUE(model_differs(s));
  // Every other value of the model is the car's.
  PlantParams expected = s.plant;
  expected.vehicle.sprung_mass_kg = 1650.0;
  EXPECT_TRUE(model_params(s) == expected);
  EXPECT_TRUE(Contains(describe_model(s), "model: vehicle.sprung_mass_kg 1650 (car 1500)"))
      << describe_model(s);
}

TEST(ModelSection, TheModelStartsAsTheCarAfterItsKeysAndTheirSets) {
  const std::string text = R"(name: t
vehicle:
  unsprung_mass_kg: 60
hydraulics:
  flow_gamma: 1.6e9
model:
  vehicle:
    sprung_mass_kg: 1650
    tyre_stiffness_n_m: [200000, 200000, 210000, 210000]
  hydraulics:
    spool_time_constant_s: 0.03
)";
  const Scenario s = parse_scenario(text, kOrigin,
                                    {parse_override("vehicle.pitch_inertia_kg_m2=2300"),
                                     parse_override("model.vehicle.roll_inertia_kg_m2=500")});
  ASSERT_TRUE(s.model);
  const PlantParams& m = *s.model;
  EXPECT_EQ(m.vehicle.sprung_mass_kg, 1650.0);
  expect_corners(m.vehicle.tyre_stiffness_n_m, {200000, 200000, 210000, 210000});
  EXPECT_EQ(m.vehicle.roll_inertia_kg_m2, 500.0);
  EXPECT_EQ(m.hydraulic.spool_time_constant_s, 0.03);
  // The car's keys, in the file or set, are the model's too.
  expect_corners(m.vehicle.unsprung_mass_kg, {60, 60, 60, 60});
  EXPECT_EQ(m.hydraulic.flow_gamma, 1.6e9);
  EXPECT_EQ(m.vehicle.pitch_inertia_kg_m2, 2300.0);
  // And the car is the car.
  EXPECT_EQ(s.plant.vehicle.sprung_mass_kg, VehicleParams{}.sprung_mass_kg);
  EXPECT_EQ(s.plant.vehicle.roll_inertia_kg_m2, VehicleParams{}.roll_inertia_kg_m2);
  EXPECT_EQ(s.plant.hydraulic.spool_time_constant_s, HydraulicParams{}.spool_time_constant_s);
  expect_corners(s.plant.vehicle.unsprung_mass_kg, {60, 60, 60, 60});
}

TEST(ModelSection, AnErrorScalesItsGroupExactly) {
  const Scenario s =
      load_scenario(paper("active.yaml"), {parse_override("model.error.masses=0.1")});
  EXPECT_FALSE(s.model);
  EXPECT_EQ(s.model_error[ParamGroup::kMasses], 0.1);
  EXPECT_TRUE(model_params(s) == scaled(s.plant, ParamGroup::kMasses, 0.1));
  EXPECT_TRUE(s.plant == PlantParams{});
  EXPECT_TRUE(model_differs(s));
  EXPECT_TRUE(Contains(describe_model(s), "error masses +0.1")) << describe_model(s);

  // Every group, on a model set apart: the error applies to the model's own values.
  const std::string text = R"(name: t
model:
  vehicle: {sprung_mass_kg: 1650}
  error: {masses: 0.1, springs: -0.05, dampers: 0.2, tyres: -0.1, hydraulics: 0.03}
  uncertainty: {masses: 0.1, springs: 0.05, dampers: 0.2, tyres: 0.1, hydraulics: 0.05}
)";
  const Scenario all = parse_scenario(text, kOrigin);
  GroupFractions error;
  error.fraction = {0.1, -0.05, 0.2, -0.1, 0.03};
  EXPECT_TRUE(all.model_error == error);
  ModelUncertainty allowed;
  allowed.fraction = {0.1, 0.05, 0.2, 0.1, 0.05};
  EXPECT_TRUE(all.model_uncertainty == allowed);
  ASSERT_TRUE(all.model);
  EXPECT_TRUE(model_params(all) == scaled(*all.model, error));
  EXPECT_EQ(model_params(all).vehicle.sprung_mass_kg, 1650.0 * 1.1);
}

TEST(SensorNoiseKeys, APresetAndPerSensorKeysOverIt) {
  EXPECT_TRUE(load_scenario(paper("active.yaml")).sensor_noise == no_sensor_noise());
  const Scenario r =
      load_scenario(paper("active.yaml"), {parse_override("sensors.noise=realistic")});
  EXPECT_TRUE(r.sensor_noise == realistic_sensor_noise());
  EXPECT_TRUE(Contains(describe_model(r), "sensor noise realistic")) << describe_model(r);
  EXPECT_TRUE(parse_scenario("sensors: {noise: none}\n", kOrigin).sensor_noise ==
              no_sensor_noise());

  // A sensor's own key overrides the preset wherever it stands in the file.
  const std::string text = R"(name: t
sensors:
  heave: {noise_m: 0.001, range_m: 0.4}
  pitch: {noise_rad_s: 0.002}
  spool_rr: {noise_m: 0}
  force_fl: {noise_pa: 50000}
  noise: realistic
)";
  const Scenario s = parse_scenario(text, kOrigin);
  SensorNoise expected = realistic_sensor_noise();
  expected[static_cast<int>(SensorId::kHeave)].sigma[0] = 0.001;
  expected[static_cast<int>(SensorId::kPitch)].sigma[1] = 0.002;
  expected[static_cast<int>(SensorId::kSpoolRr)].sigma[0] = 0.0;
  expected[static_cast<int>(SensorId::kForceFl)].sigma[0] = 50000.0;
  EXPECT_TRUE(s.sensor_noise == expected);
  EXPECT_EQ(s.sensor_ranges[static_cast<int>(SensorId::kHeave)].limit[0], 0.4);
  // Without a preset, the keys set noise on those sensors alone.
  const Scenario one = parse_scenario("sensors: {wheel_rl: {noise_m_s: 0.01}}\n", kOrigin);
  SensorNoise only{};
  only[static_cast<int>(SensorId::kWheelRl)].sigma[1] = 0.01;
  EXPECT_TRUE(one.sensor_noise == only);
  EXPECT_TRUE(Contains(describe_model(one), "sensor noise set per sensor"));
}

TEST(ModelSection, BadKeysAndValuesAreErrorsNamingTheKey) {
  struct Case {
    const char* yaml;
    const char* expected;
    int line;
  };
  for (const Case& c : {
           Case{"name: t\nmodel:\n  error:\n    masses: -2\n",
                "test.yaml line 4: model.error.masses = -2: expected a fraction > -1", 4},
           Case{"name: t\nmodel:\n  error: {tyres: -1}\n",
                "model.error.tyres = -1: expected a fraction > -1", 3},
           Case{"name: t\nmodel:\n  uncertainty:\n    springs: -0.1\n",
                "test.yaml line 4: model.uncertainty.springs = -0.1: expected a finite value >= 0",
                4},
           Case{"name: t\nmodel:\n  vehicle:\n    sprung_mass_kg: -1\n",
                "test.yaml line 4: model.vehicle.sprung_mass_kg = -1: expected", 4},
           Case{"name: t\nmodel:\n  hydraulics:\n    spool_time_constant_s: 0\n",
                "model.hydraulics.spool_time_constant_s = 0: expected", 4},
           Case{"name: t\nmodel:\n  vehicle:\n    sprung_mass: 1650\n",
                "test.yaml line 4: model.vehicle.sprung_mass: unknown key; expected one of: "
                "sprung_mass_kg",
                4},
           Case{"name: t\nmodel:\n  error:\n    mass: 0.1\n",
                "test.yaml line 4: model.error.mass: unknown key; expected one of: masses, "
                "springs, dampers, tyres, hydraulics",
                4},
           Case{"name: t\nmodel:\n  plant: {}\n",
                "test.yaml line 3: model.plant: unknown key; expected one of: vehicle, "
                "hydraulics, error, uncertainty",
                3},
           Case{"name: t\nmodel:\n  error: {masses: lots}\n",
                "model.error.masses: 'lots' is not a number", 3},
           Case{"name: t\nmodel: 0.1\n", "model: expected a mapping of keys", 2},
           Case{"name: t\nsensors:\n  noise: loud\n",
                "test.yaml line 3: sensors.noise: 'loud' is not allowed; expected one of: none, "
                "realistic",
                3},
           Case{"name: t\nsensors:\n  heave:\n    noise_m: -1\n",
                "test.yaml line 4: sensors.heave.noise_m = -1: expected a finite value >= 0", 4},
           Case{"name: t\nsensors:\n  spool_fr:\n    noise_m_s: 1\n",
                "test.yaml line 4: sensors.spool_fr.noise_m_s: unknown key; expected one of: "
                "range_m, noise_m",
                4},
           Case{"name: t\nsensors:\n  force_rr:\n    noise_m: 1\n",
                "sensors.force_rr.noise_m: unknown key; expected one of: range_pa, noise_pa", 4},
       }) {
    const std::string msg = error_of(c.yaml);
    EXPECT_TRUE(Contains(msg, c.expected)) << c.yaml;
    EXPECT_EQ(reported_line(msg), c.line) << msg;
  }
  // Through --set: the override is named.
  const std::string msg = error_of("name: t\n", {parse_override("model.error.masses=-2")});
  EXPECT_TRUE(Contains(msg, "test.yaml (--set model.error.masses): model.error.masses = -2"))
      << msg;
  const std::string noise = error_of("name: t\n", {parse_override("sensors.noise=much")});
  EXPECT_TRUE(Contains(noise, "(--set sensors.noise): sensors.noise: 'much' is not allowed"))
      << noise;
}

TEST(ModelSection, AFleetEntryMayHaveAModelOfItsOwn) {
  const std::string text = R"(model: {error: {springs: 0.05}}
vehicles:
  - id: car1
  - id: car2
    model: {vehicle: {sprung_mass_kg: 1700}}
    sensors: {noise: realistic}
)";
  const Scenario car1 = parse_fleet_vehicle(text, kOrigin, "car1");
  EXPECT_FALSE(car1.model);
  EXPECT_TRUE(model_params(car1) == scaled(car1.plant, ParamGroup::kSprings, 0.05));
  EXPECT_TRUE(car1.sensor_noise == no_sensor_noise());
  const Scenario car2 = parse_fleet_vehicle(text, kOrigin, "car2");
  ASSERT_TRUE(car2.model);
  EXPECT_EQ(car2.model->vehicle.sprung_mass_kg, 1700.0);
  EXPECT_EQ(car2.model_error[ParamGroup::kSprings], 0.05);  // the file's, merged key by key
  EXPECT_TRUE(car2.sensor_noise == realistic_sensor_noise());
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

// A file with no scenario in it is refused, naming the file: it once ran as 'unnamed' with
// every default and no word said. An explicit `{}` still asks for every default.
TEST(ScenarioFile, AnEmptyFileIsRefusedAndAnExplicitEmptyMappingIsNot) {
  TempDir dir;
  for (const std::string text : {"", "\n\n", "# only a comment\n  # another\n", "---\n"}) {
    const std::string path = dir.write("empty.yaml", text);
    try {
      (void)load_scenario(path);
      ADD_FAILURE() << "accepted a file holding only '" << text << "'";
    } catch (const ScenarioError& e) {
      EXPECT_TRUE(Contains(e.what(), path + ": the file holds no scenario")) << e.what();
      EXPECT_TRUE(Contains(e.what(), "`{}` for every default")) << e.what();
    }
  }
  const Scenario s = load_scenario(dir.write("defaults.yaml", "{}\n"));
  EXPECT_EQ(s.name, "unnamed");
}

}  // namespace
}  // namespace suspftc
