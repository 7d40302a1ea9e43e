#include "suspftc/config/scenario_loader.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <set>
#include <span>
#include <sstream>
#include <string_view>

#include "sections.hpp"
#include "suspftc/config/scenario.hpp"
#include "suspftc/config/schema_reader.hpp"

namespace suspftc {

using namespace sections;  // the readers of the document's sections

namespace {

// Applies "a.b.c=value" to the tree, creating maps on the way.
void apply_override(YAML::Node root, const Override& o) {
  std::vector<std::string> parts;
  std::stringstream ss(o.key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty())
      throw ScenarioError(fmt::format("--set {}={}: empty key segment", o.key, o.value));
    parts.push_back(part);
  }
  if (parts.empty()) throw ScenarioError(fmt::format("--set ={}: missing key", o.value));
  YAML::Node value;
  try {
    value = YAML::Load(o.value);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(
        fmt::format("--set {}={}: value is not valid YAML: {}", o.key, o.value, e.msg));
  }
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (next.IsDefined() && !next.IsMap() && !next.IsNull()) {
      throw ScenarioError(fmt::format("--set {}: '{}' is not a mapping", o.key, parts[i]));
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

}  // namespace

Override parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError(
        fmt::format("--set '{}': expected key=value, e.g. --set controller.mode=smc", text));
  }
  return Override{text.substr(0, eq), text.substr(eq + 1)};
}

Scenario parse_scenario_unguarded(const std::string& yaml_text, const std::string& origin,
                                  const std::vector<Override>& overrides,
                                  const std::string& base_dir, const std::string* fleet_id);

namespace {
// Every reader of a scenario goes through here: a shape the reader did not expect is a
// ScenarioError naming the origin and line (read_guarded).
Scenario parse_guarded(const std::string& yaml_text, const std::string& origin,
                       const std::vector<Override>& overrides, const std::string& base_dir,
                       const std::string* fleet_id) {
  return read_guarded(origin, [&] {
    return parse_scenario_unguarded(yaml_text, origin, overrides, base_dir, fleet_id);
  });
}
}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& origin,
                        const std::vector<Override>& overrides, const std::string& base_dir) {
  return parse_guarded(yaml_text, origin, overrides, base_dir, nullptr);
}

namespace {

// The keys of a scenario document (its `vehicles:` list is read and removed before them).
constexpr std::array<std::string_view, 18> kScenarioKeys = {
    "name",          "description", "duration_s", "sample_period_s",
    "record_every",  "seed",        "vehicle",    "hydraulics",
    "model",         "road",        "controller", "observer",
    "ftc",           "fdi",         "solver",     "sensors",
    "initial_state", "events"};

// The keys of a fleet entry: its id and any scenario key.
constexpr std::array<std::string_view, kScenarioKeys.size() + 1> kFleetEntryKeys = [] {
  std::array<std::string_view, kScenarioKeys.size() + 1> keys{"id"};
  std::copy(kScenarioKeys.begin(), kScenarioKeys.end(), keys.begin() + 1);
  return keys;
}();

// Merges `own` over `base`: a mapping key by key, any other value replaced; `skip` not.
void merge_over(YAML::Node base, const YAML::Node& own, std::string_view skip = {}) {
  for (const auto& kv : own) {
    const std::string key = kv.first.Scalar();
    if (key == skip) continue;
    YAML::Node b = base[key];
    if (b.is(kv.second)) continue;  // an alias of the file's own value: nothing to merge
    if (kv.second.IsMap() && b.IsMap()) {
      merge_over(b, kv.second);
    } else {
      // The entry's key node too, so that an error points at the entry's line.
      base.remove(key);
      base.force_insert(kv.first, kv.second);
    }
  }
}

// The `vehicles:` list: checked (a list of mappings, each with a distinct id and scenario
// keys), its ids returned; with `pick`, that entry's keys merged over the document. The list
// itself is then removed: the rest is one vehicle's scenario.
std::vector<std::string> read_fleet(Reader& r, YAML::Node root, const std::string* pick) {
  std::vector<std::string> ids;
  const YAML::Node list = root["vehicles"];
  if (!list) {
    if (pick) r.fail("vehicles", root, fmt::format("missing: no vehicle '{}' to pick", *pick));
    return ids;
  }
  if (!list.IsSequence() || list.size() == 0) {
    r.fail("vehicles", list,
           "expected a list of vehicles, each {id: NAME, and any scenario keys of its own}");
  }
  YAML::Node picked;
  bool found = false;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string p = fmt::format("vehicles[{}]", i);
    r.expect_keys(list[i], p, std::span(kFleetEntryKeys.data(), kFleetEntryKeys.size()));
    const YAML::Node id_node = list[i]["id"];
    if (!id_node) r.fail(p + ".id", list[i], "missing; expected the vehicle's id, e.g. id: car1");
    const std::string id = r.text(id_node, p + ".id");
    if (id.empty() || id.find_first_of(" \t,") != std::string::npos)
      r.fail(p + ".id", id_node, "expected a name without spaces or commas, e.g. car1");
    if (std::find(ids.begin(), ids.end(), id) != ids.end())
      r.fail(p + ".id", id_node,
             fmt::format("vehicle '{}' is listed twice; expected distinct ids", id));
    ids.push_back(id);
    if (pick && id == *pick) {
      picked = list[i];
      found = true;
    }
  }
  if (pick && !found) {
    r.fail("vehicles", list,
           fmt::format("no vehicle '{}'; the list has {}", *pick, fmt::join(ids, ", ")));
  }
  root.remove("vehicles");
  if (pick) merge_over(root, picked, "id");
  return ids;
}

}  // namespace

Scenario parse_scenario_unguarded(const std::string& yaml_text, const std::string& origin,
                                  const std::vector<Override>& overrides,
                                  const std::string& base_dir, const std::string* fleet_id) {
  YAML::Node root = load_document(yaml_text, origin);
  std::vector<std::string> fleet_ids;
  if (root.IsMap()) {
    Reader fleet_reader(origin, {});
    fleet_ids = read_fleet(fleet_reader, root, fleet_id);
  }
  std::set<std::string> overridden;
  for (const auto& o : overrides) {
    apply_override(root, o);
    overridden.insert(o.key);
  }

  Reader r(origin, overridden);
  r.expect_keys(root, "", std::span(kScenarioKeys.data(), kScenarioKeys.size()));
  Scenario s;
  s.fleet_ids = std::move(fleet_ids);
  if (root["name"]) s.name = r.text(root["name"], "name");
  if (root["description"]) s.description = r.text(root["description"], "description");
  if (root["duration_s"]) {
    s.duration_s = r.number(root["duration_s"], "duration_s");
    s.duration_given = true;
  }
  if (root["sample_period_s"])
    s.sample_period_s = r.number(root["sample_period_s"], "sample_period_s");
  if (root["record_every"]) {
    const long v = r.integer(root["record_every"], "record_every");
    if (v < 1 || v > 1000000)
      r.fail("record_every", root["record_every"],
             fmt::format("{}: expected an integer in [1, 1000000]", v));
    s.record_every = static_cast<int>(v);
  }
  if (root["seed"]) {
    s.seed = read_seed(r, root["seed"], "seed");
  }
  if (root["vehicle"]) read_vehicle(r, root["vehicle"], "vehicle", s.plant.vehicle);
  if (root["hydraulics"]) read_hydraulics(r, root["hydraulics"], "hydraulics", s.plant.hydraulic);
  // After the car's keys: the model starts as the car.
  if (root["model"]) read_model(r, root["model"], s);
  if (root["road"]) s.road = read_road(r, root["road"], base_dir);
  if (const YAML::Node c = root["controller"]) read_controller(r, c, s);
  if (root["observer"]) read_observer(r, root["observer"], s.observer);
  if (const YAML::Node f = root["ftc"]) read_ftc(r, f, s.ftc);
  if (root["fdi"]) read_fdi(r, root["fdi"], s.fdi);
  if (root["solver"]) read_solver(r, root["solver"], s.solver);
  if (root["sensors"]) read_sensors(r, root["sensors"], s.sensor_ranges, s.sensor_noise);
  if (const YAML::Node init = root["initial_state"]) read_initial_state(r, init, s);
  if (const YAML::Node ev = root["events"]) read_events(r, ev, s.events);

  // Range checks of the assembled values, reported at the key's line.
  try {
    validate(s);
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    const std::string key = msg.substr(0, msg.find(' '));
    throw ScenarioError(fmt::format("{}: {}", r.locate(key), msg));
  }
  return s;
}

namespace {
Scenario load_file(const std::string& path, const std::vector<Override>& overrides,
                   const std::string* fleet_id) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(fmt::format("scenario {}: cannot open", path));
  std::stringstream ss;
  ss << in.rdbuf();
  // A file with no scenario in it (empty, or only comments) once ran as scenario 'unnamed'
  // with every default and no word said: a wrong path or a truncated file looked like a run.
  const std::string text = ss.str();
  bool blank = true;
  std::istringstream lines(text);
  for (std::string line; blank && std::getline(lines, line);) {
    const auto at = line.find_first_not_of(" \t\r");
    blank = at == std::string::npos || line[at] == '#' || line.compare(at, 3, "---") == 0;
  }
  if (blank) {
    throw ScenarioError(fmt::format(
        "scenario {}: the file holds no scenario (it is empty or only comments); expected its "
        "keys (docs/scenarios.md), e.g. `name: mine`, or `{{}}` for every default",
        path));
  }
  const std::string base = std::filesystem::path(path).parent_path().string();
  return parse_guarded(text, path, overrides, base.empty() ? "." : base, fleet_id);
}
}  // namespace

Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides) {
  return load_file(path, overrides, nullptr);
}

Scenario load_fleet_vehicle(const std::string& path, const std::string& id,
                            const std::vector<Override>& overrides) {
  return load_file(path, overrides, &id);
}

Scenario parse_fleet_vehicle(const std::string& yaml_text, const std::string& origin,
                             const std::string& id, const std::vector<Override>& overrides,
                             const std::string& base_dir) {
  return parse_guarded(yaml_text, origin, overrides, base_dir, &id);
}

}  // namespace suspftc
