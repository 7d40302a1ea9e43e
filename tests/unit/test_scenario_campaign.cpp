// The malformed-file campaign: every key line of every shipped scenario, and of fixtures that
// use every key the loader reads (checked against its own key lists), is broken in three
// ways. Each broken file must be refused with a ScenarioError that names the file, the key and
// the line (never another exception, never a silent load):
//   renamed key    (k: v -> k_typo: v)         names k_typo and the line, lists what is allowed;
//   wrong shape    (k: v -> k: [1, 2, 3, 4, 5]) names the key and the line (five numbers fit
//                  no field: corners take 4, axes 3, observer poles 2, the rest 1);
//   tab indentation (an indented line starting with a tab) names the line.
// The shipped campaign specs (scenarios/campaigns/) get the same three breakages, the wrong
// shape being a mapping of an unknown key there (a list fits many of a spec's keys).
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "suspftc/campaign/spec.hpp"
#include "suspftc/config/scenario_loader.hpp"

namespace suspftc {
namespace {

// Every section and key of the schema, with valid values.
const char* kEveryKey = R"(name: every-key
description: a fixture that sets every key the loader accepts
duration_s: 0.5
sample_period_s: 0.0001
record_every: 10
seed: 3
vehicle:
  sprung_mass_kg: 1500
  pitch_inertia_kg_m2: 2160
  roll_inertia_kg_m2: 460
  cg_to_front_axle_m: 1.4
  cg_to_rear_axle_m: 1.7
  cg_to_right_wheels_m: 0.75
  cg_to_left_wheels_m: 0.75
  suspension_stiffness_n_m: [35000, 35000, 38000, 38000]
  suspension_damping_n_s_m: {fr: 1000, fl: 1000, rr: 1100, rl: 1100}
  unsprung_mass_kg: 59
  tyre_stiffness_n_m: 190000
  tyre_contact: unilateral
  gravity_m_s2: 9.81
  suspension_stroke_m: 0.1
hydraulics:
  alpha_n_m5: 4.515e13
  leakage_beta_per_s: 1.0
  flow_gamma: 1.545e9
  piston_area_m2: 3.35e-4
  supply_pressure_pa: 10342500
  spool_time_constant_s: 0.0333
  spool_travel_limit_m: 0.01
  servo_input_limit_m: 0.5
  spool_stroke_m: 0.012
  spool_stop_time_constant_s: 2e-5
  relief_pressure_ratio: 1.5
  relief_flow_gain_per_s: 3e4
  bypass_time_constant_s: 0.001
model:
  vehicle:
    sprung_mass_kg: 1650
    suspension_stiffness_n_m: [36000, 36000, 39000, 39000]
  hydraulics:
    flow_gamma: 1.5e9
  error:
    masses: 0.1
    springs: -0.05
    dampers: 0.2
    tyres: -0.1
    hydraulics: 0.03
  uncertainty:
    masses: 0.1
    springs: 0.05
    dampers: 0.2
    tyres: 0.1
    hydraulics: 0.05
road:
  kind: sine
  amplitude_m: {fr: 0.1, fl: 0.05, rr: 0.1, rl: 0.05}
  frequency_rad_s: 9.0
  speed_m_s: 20.0
  rear_delay: lag
controller:
  mode: smc
  watchdog_periods: 3
  smc:
    layer1_law: paper
    lambda_per_s: 5
    k1: [7, 7, 7]
    sigma1: {heave: 0.1, pitch: 0.1, roll: 0.1}
    pressure_limit_fraction: 0.9
    k2_pa_s: 5e8
    sigma2_pa: 2e5
    pressure_filter_s: 0.002
    sqrt_floor_pa: 1000
    k3_m_s: 2.0
    sigma3_m: 0.0002
    spool_filter_s: 0.001
    engage_delay_s: 0.05
    engage_ramp_s: 0.2
    allocation_weights: [1.0, 1.0, 1.0]
observer:
  poles_per_s: [-20, -20]
  h20_rad_s2: 5.0
  sigma_rad_s: 0.001
  initial_z_hat_m: 0.0
  initial_zd_hat_m_s: 0.0
ftc:
  enabled: true
  detection_delay_s: 0.01
  source: truth
  critical: continue
  rebuild_tolerance:
    observer: 0.02
    body_model: 0.02
    spool_model: 0.5
  actuator_response:
    bypass: reallocate
    stuck_spool: leave
fdi:
  arm_after_s: 0.5
  heave_threshold_m: 1e-3
  heave_rate_threshold_m_s: 1e-2
  pitch_threshold_rad: 1e-3
  pitch_rate_threshold_rad_s: 1e-2
  roll_threshold_rad: 1e-3
  roll_rate_threshold_rad_s: 1e-2
  spool_threshold_m: 1e-4
  force_threshold_pa: 2e5
  threshold_scale: 1.0
  pressure_correction_s: 0.05
  body_correction_s: 0.02
  spool_correction_s: 0.005
  spool_from_pressure_s: 0.002
  noise_sigmas: 5.0
  saturation_recovery_s: 0.05
  hold_samples: 5
  isolation_samples: 5
  clear_samples: 5000
  clear_fraction: 0.5
solver:
  kind: cvode
  relative_tolerance: 1e-6
  position_scale_m: 0.01
  velocity_scale_m_s: 0.1
  pressure_scale_pa: 1e6
  spool_scale_m: 1e-4
  angle_scale_rad: 0.01
  rate_scale_rad_s: 0.1
  max_steps_per_sample: 100000
  rk4_step_s: 1e-5
  initial_step_fraction: 0.5
sensors:
  noise: realistic
  heave:
    range_m: 0.5
    range_m_s: 5.0
    noise_m: 0.0002
    noise_m_s: 0.002
  pitch:
    range_rad: 0.5
    range_rad_s: 5.24
    noise_rad: 0.0001
    noise_rad_s: 0.001
  roll:
    range_rad: 0.5
    range_rad_s: 5.24
  wheel_fr:
    range_m: 0.3
    range_m_s: 5.0
  wheel_fl:
    range_m: 0.3
    range_m_s: 5.0
  wheel_rr:
    range_m: 0.3
    range_m_s: 5.0
  wheel_rl:
    range_m: 0.3
    range_m_s: 5.0
  spool_fr:
    range_m: 0.015
    noise_m: 2e-6
  spool_fl:
    range_m: 0.015
  spool_rr:
    range_m: 0.015
  spool_rl:
    range_m: 0.015
  force_fr:
    range_pa: 2.07e7
    noise_pa: 20000
  force_fl:
    range_pa: 2.07e7
  force_rr:
    range_pa: 2.07e7
  force_rl:
    range_pa: 2.07e7
initial_state:
  wheels_on_road: false
  x1: 0.01
events:
  - at_s: 0.1
    fault:
      sensor: heave
      kind: noise
      value: 0.0
      sigma: 0.001
      amplitude: 0.0
      rate_hz: 0.0
      duration_s: 0.2
      seed: 9
  - at_s: 0.15
    fault:
      actuator: rr
      kind: leakage
      value: 100.0
      duration_s: 0.1
  - at_s: 0.2
    mode: passive
  - at_s: 0.25
    clear: actuator_rr
  - at_s: 0.3
    clear: all
  - at_s: 0.4
    ftc: off
)";

// The road keys of the other kinds (one kind per file).
const char* kEveryBumpKey = R"(name: every-bump-key
duration_s: 0.5
road:
  kind: bump
  shape: cosine
  height_m: {fr: 0.05, fl: 0.05, rr: 0.05, rl: 0.05}
  start_s: 0.1
  length_m: 2.0
  speed_m_s: 10.0
)";
const char* kEveryIsoKey = R"(name: every-iso8608-key
duration_s: 0.5
road:
  kind: iso8608
  class: B
  speed_m_s: 20.0
  seed: 4
  left_right_correlation: 0.5
  length_m: 200.0
  spacing_m: 0.02
  min_wavenumber_cycle_m: 0.01
  max_wavenumber_cycle_m: 10.0
)";

// A file road reads a CSV: one of this process's own, made once (its path is absolute, so
// the fixture loads from any working directory).
std::string every_file_road_key() {
  static const std::string text = [] {
    std::string dir =
        (std::filesystem::temp_directory_path() / "suspftc_every_key.XXXXXX").string();
    if (::mkdtemp(dir.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + dir);
    const std::string csv = dir + "/road.csv";
    std::ofstream(csv) << "t,fr,fl,rr,rl\n0.0,0,0,0,0\n1.0,0.01,0.01,0.01,0.01\n";
    static const struct Remove {
      std::string dir;
      ~Remove() {
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
      }
    } remove{dir};
    return "name: every-file-road-key\nduration_s: 0.5\nroad:\n  kind: file\n  path: " + csv + "\n";
  }();
  return text;
}

struct Source {
  std::string origin;
  std::string text;
};

std::vector<Source> sources() {
  std::vector<Source> out{{"every-key fixture", kEveryKey},
                          {"every-bump-key fixture", kEveryBumpKey},
                          {"every-iso8608-key fixture", kEveryIsoKey},
                          {"every-file-road-key fixture", every_file_road_key()}};
  for (const char* dir : {"/scenarios/paper", "/scenarios/examples", "/scenarios/faults"}) {
    for (const auto& f :
         std::filesystem::directory_iterator(std::string(SUSPFTC_SOURCE_DIR) + dir)) {
      if (f.path().extension() != ".yaml") continue;
      std::ifstream in(f.path());
      std::stringstream ss;
      ss << in.rdbuf();
      out.push_back({f.path().string(), ss.str()});
    }
  }
  return out;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  return lines;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// The outcome of loading a broken text: the ScenarioError's message, or why there was none.
struct Outcome {
  bool scenario_error = false;
  std::string message;
};

Outcome load(const std::string& text, const std::string& origin) {
  try {
    parse_scenario(text, origin);
    return {false, "it loaded"};
  } catch (const ScenarioError& e) {
    return {true, e.what()};
  } catch (const std::exception& e) {
    return {false, std::string("another exception: ") + e.what()};
  }
}

bool names_line(const std::string& message, std::size_t line) {
  return std::regex_search(message, std::regex("\\bline " + std::to_string(line) + "\\b"));
}

// Every mapping key of the document at the start of its own line ("  key: value"), found by
// parsing (so lines of a multi-line text that look like keys are not mistaken for keys).
// A key after a list dash ("- at_s: 0.1", an event's first key) counts, its indent taking the
// dash; keys inside flow mappings ({fr: 0.1, ...}) are left alone.
struct KeyLine {
  std::size_t index;  // 0-based line
  std::string indent, key, spacing, value;
};

// A campaign spec's keys may be dotted scenario keys (grid.parameters, base.set).
void collect(const YAML::Node& n, const std::vector<std::string>& lines, std::vector<KeyLine>& out,
             bool dotted = false) {
  static const std::regex kKeyLine(R"(^(\s*(?:-\s+)?)([A-Za-z_][A-Za-z0-9_]*):(\s*)(.*)$)");
  static const std::regex kDottedKeyLine(R"(^(\s*)([A-Za-z_][A-Za-z0-9_.]*):(\s*)(.*)$)");
  if (n.IsSequence()) {
    for (const auto& item : n) collect(item, lines, out, dotted);
  } else if (n.IsMap()) {
    for (const auto& kv : n) {
      const auto i = static_cast<std::size_t>(kv.first.Mark().line);
      std::smatch m;
      if (i < lines.size() && std::regex_match(lines[i], m, dotted ? kDottedKeyLine : kKeyLine) &&
          m[2] == kv.first.Scalar())
        out.push_back({i, m[1], m[2], m[3], m[4]});
      collect(kv.second, lines, out, dotted);
    }
  }
}

// Calls f(source, its lines, key line) for every key line of every source.
template <typename F>
void for_each_key_line(F f) {
  for (const auto& src : sources()) {
    const auto lines = split_lines(src.text);
    std::vector<KeyLine> keys;
    collect(YAML::Load(src.text), lines, keys);
    for (const KeyLine& k : keys) f(src, lines, k);
  }
}

// Every map key of a document, at any depth, flow mappings included.
void all_keys(const YAML::Node& n, std::set<std::string>& out) {
  if (n.IsSequence()) {
    for (const auto& item : n) all_keys(item, out);
  } else if (n.IsMap()) {
    for (const auto& kv : n) {
      out.insert(kv.first.Scalar());
      all_keys(kv.second, out);
    }
  }
}

// The loader's own key lists, read from its sources (the loader, the readers of the sections
// and of the timeline): every quoted name in their expect_map(..., {...}) calls and in
// kScenarioKeys. The loader has no one table of keys; these lists are what it checks a file
// against, so they are what the fixtures must cover.
std::set<std::string> loader_keys() {
  std::stringstream ss;
  for (const char* file : {"scenario_loader.cpp", "sections.cpp", "timeline.cpp"}) {
    std::ifstream in(std::string(SUSPFTC_SOURCE_DIR) + "/common/src/config/" + file);
    EXPECT_TRUE(in) << file << ": cannot open";
    ss << in.rdbuf();
  }
  const std::string src = ss.str();
  static const std::regex kList(R"((?:expect_map\([^{;]*\{|kScenarioKeys = \{)([^}]*)\})");
  static const std::regex kName(R"re("([A-Za-z_][A-Za-z0-9_]*)")re");
  std::set<std::string> keys;
  for (auto it = std::sregex_iterator(src.begin(), src.end(), kList); it != std::sregex_iterator();
       ++it) {
    const std::string list = (*it)[1];
    for (auto n = std::sregex_iterator(list.begin(), list.end(), kName);
         n != std::sregex_iterator(); ++n)
      keys.insert((*n)[1]);
  }
  return keys;
}

TEST(ScenarioCampaign, TheFixturesUseEveryKeyTheLoaderReads) {
  const std::set<std::string> wanted = loader_keys();
  // The reading of the loader's source found its lists (18 of them at the time of writing).
  ASSERT_GT(wanted.size(), 100u);
  for (const char* k : {"watchdog_periods", "source", "clear_fraction", "path", "shape", "class"})
    ASSERT_TRUE(wanted.count(k)) << k << ": the loader's lists were not read right";
  std::set<std::string> used;
  for (const Source& s : sources()) {
    if (s.origin.find("fixture") != std::string::npos) all_keys(YAML::Load(s.text), used);
  }
  for (const std::string& k : wanted) {
    EXPECT_TRUE(used.count(k)) << "the loader reads '" << k << "'; no every-key fixture uses it";
  }
}

TEST(ScenarioCampaign, TheSourcesLoadUnbroken) {
  for (const auto& s : sources()) {
    EXPECT_NO_THROW(parse_scenario(s.text, s.origin)) << s.origin;
  }
}

TEST(ScenarioCampaign, EveryBrokenKeyLineIsRefusedNamingKeyAndLine) {
  int broken = 0;
  std::set<std::string> renamed_keys;
  for_each_key_line([&](const Source& src, const std::vector<std::string>& lines,
                        const KeyLine& k) {
    const std::size_t line = k.index + 1;
    const std::string where = src.origin + " line " + std::to_string(line) + ": " + lines[k.index];

    auto renamed = lines;
    renamed[k.index] = k.indent + k.key + "_typo:" + k.spacing + k.value;
    Outcome o = load(join(renamed), src.origin);
    ++broken;
    renamed_keys.insert(k.key);
    EXPECT_TRUE(o.scenario_error) << where << " (renamed): " << o.message;
    EXPECT_NE(o.message.find(k.key + "_typo"), std::string::npos) << where << ": " << o.message;
    EXPECT_NE(o.message.find("expected"), std::string::npos) << where << ": " << o.message;
    EXPECT_TRUE(names_line(o.message, line)) << where << ": " << o.message;
    EXPECT_NE(o.message.find(src.origin), std::string::npos) << where << ": " << o.message;

    // Sections and multi-line texts have no value on the key's line to reshape.
    if (k.value.empty() || k.value[0] == '#' || k.value[0] == '>' || k.value[0] == '|') return;
    auto reshaped = lines;
    reshaped[k.index] = k.indent + k.key + ": [1, 2, 3, 4, 5]";
    o = load(join(reshaped), src.origin);
    ++broken;
    EXPECT_TRUE(o.scenario_error) << where << " (reshaped): " << o.message;
    EXPECT_NE(o.message.find(k.key), std::string::npos) << where << ": " << o.message;
    EXPECT_TRUE(names_line(o.message, line)) << where << ": " << o.message;
  });
  std::printf("%d broken files, each refused naming its key and line\n", broken);
  // Not a count but coverage: every key the loader reads was broken on a line of its own
  // (716 files at the time of writing).
  for (const std::string& key : loader_keys()) EXPECT_TRUE(renamed_keys.count(key)) << key;
}

TEST(ScenarioCampaign, TabIndentationIsRefusedNamingTheLine) {
  int broken = 0;
  std::set<std::string> tabbed_keys;
  for_each_key_line(
      [&](const Source& src, const std::vector<std::string>& lines, const KeyLine& k) {
        // The line's leading spaces become a tab (a dash, if any, stays).
        const std::size_t spaces = lines[k.index].find_first_not_of(' ');
        if (spaces == 0 || spaces == std::string::npos) return;
        auto tabbed = lines;
        tabbed[k.index] = "\t";
        tabbed[k.index].append(lines[k.index], spaces);
        const Outcome o = load(join(tabbed), src.origin);
        ++broken;
        tabbed_keys.insert(k.key);
        const std::string where = src.origin + " line " + std::to_string(k.index + 1);
        EXPECT_TRUE(o.scenario_error) << where << ": " << o.message;
        EXPECT_TRUE(names_line(o.message, k.index + 1)) << where << ": " << o.message;
      });
  std::printf("%d tab-indented files, each refused naming the line\n", broken);
  // Every key the loader reads is indented somewhere but the top-level ones (at most the 17 of
  // kScenarioKeys): all those were tab-broken (296 files at the time of writing).
  EXPECT_GE(tabbed_keys.size() + 17, loader_keys().size());
}

std::vector<Source> campaign_sources() {
  std::vector<Source> out;
  // The top folder only: the robustness campaigns (robustness/) expand to thousands of runs
  // each, and breaking each of their lines here took minutes under the sanitizers (they are
  // read by the same spec reader, and scripts/fdi_robustness.sh runs them).
  for (const auto& f : std::filesystem::directory_iterator(std::string(SUSPFTC_SOURCE_DIR) +
                                                           "/scenarios/campaigns")) {
    if (f.path().extension() != ".yaml") continue;
    std::ifstream in(f.path());
    std::stringstream ss;
    ss << in.rdbuf();
    out.push_back({f.path().string(), ss.str()});
  }
  std::sort(out.begin(), out.end(),
            [](const Source& a, const Source& b) { return a.origin < b.origin; });
  return out;
}

Outcome load_spec(const std::string& text, const std::string& origin) {
  try {
    campaign::parse_campaign(text, origin, std::filesystem::path(origin).parent_path().string());
    return {false, "it loaded"};
  } catch (const ScenarioError& e) {
    return {true, e.what()};
  } catch (const std::exception& e) {
    return {false, std::string("another exception: ") + e.what()};
  }
}

TEST(CampaignSpecCampaign, TheShippedSpecsLoadUnbroken) {
  const auto specs = campaign_sources();
  EXPECT_GE(specs.size(), 3u);
  for (const auto& s : specs) {
    const Outcome o = load_spec(s.text, s.origin);
    EXPECT_EQ(o.message, "it loaded") << s.origin;
  }
}

TEST(CampaignSpecCampaign, EveryBrokenKeyLineIsRefusedNamingFileKeyAndLine) {
  int broken = 0;
  for (const auto& src : campaign_sources()) {
    const auto lines = split_lines(src.text);
    std::vector<KeyLine> keys;
    collect(YAML::Load(src.text), lines, keys, /*dotted=*/true);
    for (const KeyLine& k : keys) {
      const std::size_t line = k.index + 1;
      const std::string where =
          src.origin + " line " + std::to_string(line) + ": " + lines[k.index];

      auto renamed = lines;
      renamed[k.index] = k.indent + k.key + "_typo:" + k.spacing + k.value;
      Outcome o = load_spec(join(renamed), src.origin);
      ++broken;
      EXPECT_TRUE(o.scenario_error) << where << " (renamed): " << o.message;
      EXPECT_NE(o.message.find(k.key + "_typo"), std::string::npos) << where << ": " << o.message;
      EXPECT_NE(o.message.find("expected"), std::string::npos) << where << ": " << o.message;
      EXPECT_TRUE(names_line(o.message, line)) << where << ": " << o.message;
      EXPECT_EQ(o.message.rfind(src.origin, 0), 0u) << where << ": " << o.message;

      if (k.value.empty() || k.value[0] == '#' || k.value[0] == '>' || k.value[0] == '|') {
        // A section: its value starts on the next line.
      } else {
        auto reshaped = lines;
        reshaped[k.index] = k.indent + k.key + ": {no_such_key: [1, 2, 3, 4, 5]}";
        o = load_spec(join(reshaped), src.origin);
        ++broken;
        EXPECT_TRUE(o.scenario_error) << where << " (bad value): " << o.message;
        EXPECT_NE(o.message.find(k.key), std::string::npos) << where << ": " << o.message;
        EXPECT_TRUE(names_line(o.message, line)) << where << ": " << o.message;
        EXPECT_EQ(o.message.rfind(src.origin, 0), 0u) << where << ": " << o.message;
      }

      if (!k.indent.empty()) {
        auto tabbed = lines;
        tabbed[k.index] = "\t";
        tabbed[k.index].append(lines[k.index], k.indent.size());
        o = load_spec(join(tabbed), src.origin);
        ++broken;
        EXPECT_TRUE(o.scenario_error) << where << " (tab): " << o.message;
        EXPECT_TRUE(names_line(o.message, line)) << where << " (tab): " << o.message;
      }
    }
  }
  std::printf("%d broken campaign specs, each refused naming its file and line\n", broken);
  // Against a campaign that silently lost its specs: 561 broken files from the shipped specs at
  // the time of writing over 8 specs (~70 each); the floor is 20 per spec.
  EXPECT_GT(broken, 20 * static_cast<int>(campaign_sources().size()));
}

}  // namespace
}  // namespace suspftc
