#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "spec_reader.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::campaign::detail {

// The axes in the order the spec's errors are reported: sensors, kinds, onsets, durations,
// seeds, roads, speeds, modes, ftc, parameters and their combination.
void SpecReader::read_grid(const YAML::Node& g, Expansion& ex, Plan& plan) {
  r_.expect_map(g, "grid",
                {"sensors", "kinds", "onsets_s", "durations_s", "seeds", "roads", "speeds_m_s",
                 "modes", "ftc", "parameters", "parameter_combination"});
  ex.sensors = read_sensors(g["sensors"]);
  if (!g["kinds"]) r_.fail("grid.kinds", g, "missing; expected the fault kinds and magnitudes");
  ex.kinds = read_kinds(g["kinds"]);
  check_groups(ex.kinds, ex.sensors);

  const auto time_item = [&](double lo, bool open, const char* what) {
    return [this, lo, open, what](const YAML::Node& n, const std::string& p) {
      return number_item(n, p, lo, open, what);
    };
  };
  if (!g["onsets_s"]) r_.fail("grid.onsets_s", g, "missing; expected the fault onset times [s]");
  ex.onsets =
      read_values(g["onsets_s"], "grid.onsets_s", time_item(0.0, false, "a time >= 0"), true);
  ex.durations = optional_axis(
      g, "durations_s",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        if (n.IsScalar() && n.Scalar() == "permanent") return {"permanent"};
        return number_item(n, p, 0.0, true, "a duration > 0 or permanent");
      },
      true, "permanent");
  ex.seeds = optional_axis(
      g, "seeds",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const long v = r_.integer(n, p);
        if (v < 0) r_.fail(p, n, fmt::format("{}: expected an integer >= 0", v));
        return {fmt::format("{}", v), static_cast<double>(v)};
      },
      true, "base");
  if (ex.seeds.range && ex.seeds.range->kind != Range::Kind::kIntegers)
    r_.fail("grid.seeds", g["seeds"], "expected a list of seeds or {integers: [lo, hi]}");
  ex.roads = read_roads(g["roads"]);
  ex.speeds = optional_axis(
      g, "speeds_m_s",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const Value v = number_item(n, p, 0.0, true, "a speed > 0 [m/s]");
        return v;
      },
      true, "base");
  ex.modes = optional_axis(
      g, "modes",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const std::string s = r_.text(n, p);
        if (s != "smc" && s != "passive")
          r_.fail(p, n,
                  fmt::format("'{}' is not allowed; expected smc or passive (an external "
                              "controller needs the DDS service)",
                              s));
        return {s};
      },
      false, "base");
  ex.ftcs = optional_axis(
      g, "ftc",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const std::string s = r_.text(n, p);
        if (s == "on" || s == "true") return {"on"};
        if (s == "off" || s == "false") return {"off"};
        r_.fail(p, n, fmt::format("'{}' is not allowed; expected off or on", s));
      },
      false, "base");
  if (const YAML::Node ps = g["parameters"]) ex.params = read_parameters(ps, plan);
  if (const YAML::Node c = g["parameter_combination"]) ex.one_at_a_time = read_combination(c);
}

// Sensors: all (also when the key is left out), or a list of names.
std::vector<SensorId> SpecReader::read_sensors(const YAML::Node& s) const {
  std::vector<SensorId> sensors;
  const auto all_sensors = [&] {
    for (int i = 0; i < kNumSensors; ++i) sensors.push_back(static_cast<SensorId>(i));
  };
  if (!s || (s.IsScalar() && s.Scalar() == "all")) {
    all_sensors();
    return sensors;
  }
  if (!s.IsSequence() || s.size() == 0)
    r_.fail("grid.sensors", s, "expected 'all' or a list of sensor names");
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::string p = fmt::format("grid.sensors[{}]", i);
    const std::string name = r_.text(s[i], p);
    const auto id = sensor_from_string(name);
    if (!id) {
      std::string list;
      for (auto k : kSensorNames) list += (list.empty() ? "" : ", ") + std::string(k);
      r_.fail(p, s[i],
              fmt::format("'{}' is not a sensor; expected all or some of: {}", name, list));
    }
    if (std::find(sensors.begin(), sensors.end(), *id) != sensors.end())
      r_.fail(p, s[i], fmt::format("'{}' is listed twice", name));
    sensors.push_back(*id);
  }
  return sensors;
}

std::vector<KindSpec> SpecReader::read_kinds(const YAML::Node& n) {
  const std::string path = "grid.kinds";
  if (!n.IsMap() || n.size() == 0) {
    r_.fail(path, n,
            "expected a mapping of fault kinds to their magnitudes, e.g. {breakdown: {}, "
            "offset: {value: [0.01]}}");
  }
  std::vector<KindSpec> out;
  for (const auto& kv : n) {
    if (!kv.first.IsScalar()) r_.fail(path, kv.first, "expected a fault kind");
    const std::string name = kv.first.Scalar();
    const auto kind = fault_kind_from_string(name);
    const std::string kp = path + "." + name;
    if (!kind) {
      std::string list;
      for (auto k : kFaultKindNames) list += (list.empty() ? "" : ", ") + std::string(k);
      r_.fail(kp, kv.first,
              fmt::format("'{}' is not a fault kind; expected one of: {}", name, list));
    }
    KindSpec ks{*kind, {}, r_.where(kp, kv.first)};
    const YAML::Node& body = kv.second;
    if (body.IsNull()) {
      if (*kind != FaultKind::kBreakdown && *kind != FaultKind::kStuck)
        r_.fail(kp, kv.first, "expected its magnitudes, e.g. {value: [0.01]}");
      out.push_back(ks);
      continue;
    }
    std::vector<const char*> required;
    switch (*kind) {
      case FaultKind::kBreakdown:
        if (!body.IsMap() || body.size() > 0)
          r_.fail(kp, body, "a breakdown reads 0: it takes no magnitude; expected {}");
        break;
      case FaultKind::kStuck:
        r_.expect_map(body, kp, {"value"});
        break;
      case FaultKind::kOffset:
      case FaultKind::kGain:
      case FaultKind::kDrift:
        r_.expect_map(body, kp, {"value"});
        required = {"value"};
        break;
      case FaultKind::kNoise:
        r_.expect_map(body, kp, {"sigma"});
        required = {"sigma"};
        break;
      case FaultKind::kOutliers:
        r_.expect_map(body, kp, {"amplitude", "rate_hz"});
        required = {"amplitude", "rate_hz"};
        break;
    }
    for (const char* req : required) {
      if (!body[req]) {
        r_.fail(kp + "." + req, body,
                fmt::format("missing; a {} fault needs its {} (a number, a list, or one per "
                            "sensor group heave, pitch, roll, wheel, spool, force)",
                            name, req));
      }
    }
    for (const char* field : {"value", "sigma", "amplitude", "rate_hz"}) {
      if (body[field])
        ks.fields.emplace_back(field, read_field(body[field], kp + "." + field, field, *kind));
    }
    out.push_back(std::move(ks));
  }
  return out;
}

Fields SpecReader::read_field(const YAML::Node& n, const std::string& path,
                              const std::string& field, FaultKind kind) {
  const auto item = [&](const YAML::Node& v, const std::string& p) -> Value {
    if (kind == FaultKind::kStuck && v.IsScalar() && v.Scalar() == "last") return {"last"};
    const double x = r_.number(v, p);
    if ((field == "sigma" || field == "amplitude" || field == "rate_hz") && !(x > 0.0)) {
      r_.fail(p, v, fmt::format("{}: expected a number > 0", x));
    }
    return {fmt::format("{}", x), x};
  };
  Fields f;
  const bool is_range = n.IsMap() && (n["uniform"] || n["log_uniform"] || n["integers"]);
  if (n.IsMap() && !is_range) {
    std::initializer_list<std::string_view> groups = {"heave", "pitch", "roll",
                                                      "wheel", "spool", "force"};
    r_.expect_map(n, path, groups);
    for (const char* g : kGroups) {
      if (n[g]) f.per_group[g] = read_values(n[g], path + "." + g, item, true);
    }
  } else {
    f.all = read_values(n, path, item, true);
  }
  return f;
}

// Every sensor needs a magnitude for every kind that has per-group magnitudes.
void SpecReader::check_groups(const std::vector<KindSpec>& kinds,
                              const std::vector<SensorId>& sensors) const {
  for (const KindSpec& k : kinds) {
    for (const auto& [field, f] : k.fields) {
      for (SensorId s : sensors) {
        if (!f.for_sensor(s)) {
          throw ScenarioError(fmt::format(
              "{}: grid.kinds.{}.{}: no value for the {} sensors ({}); expected one for each "
              "group of the campaign's sensors",
              k.where, to_string(k.kind), field, group_of(s), to_string(s)));
        }
      }
    }
  }
}

Values SpecReader::read_values(const YAML::Node& n, const std::string& path, const Item& item,
                               bool numeric_range) {
  Values out;
  out.where = r_.where(path, n);
  if (n.IsMap()) {
    if (!sampling_) {
      r_.fail(path, n,
              "expected a value or a list of values (a range {uniform: [lo, hi]} needs "
              "'sampling:')");
    }
    if (!numeric_range) r_.fail(path, n, "expected a value or a list of values to draw from");
    r_.expect_map(n, path, {"uniform", "log_uniform", "integers"});
    if (n.size() != 1)
      r_.fail(path, n, "expected one range: uniform, log_uniform or integers: [lo, hi]");
    const auto kv = *n.begin();
    const std::string kind = kv.first.Scalar();
    const std::string rp = path + "." + kind;
    const YAML::Node& b = kv.second;
    if (!b.IsSequence() || b.size() != 2) r_.fail(rp, b, "expected [lo, hi]");
    Range range;
    range.kind = kind == "uniform"    ? Range::Kind::kUniform
                 : kind == "integers" ? Range::Kind::kIntegers
                                      : Range::Kind::kLogUniform;
    range.lo = item(b[0], rp + "[0]").number;
    range.hi = item(b[1], rp + "[1]").number;
    if (!(range.hi >= range.lo))
      r_.fail(rp, b, fmt::format("[{}, {}]: expected lo <= hi", range.lo, range.hi));
    if (range.kind == Range::Kind::kLogUniform && !(range.lo > 0.0))
      r_.fail(rp, b, fmt::format("[{}, {}]: expected 0 < lo <= hi", range.lo, range.hi));
    if (range.kind == Range::Kind::kIntegers &&
        (range.lo != std::floor(range.lo) || range.hi != std::floor(range.hi)))
      r_.fail(rp, b, fmt::format("[{}, {}]: expected integers", range.lo, range.hi));
    out.range = range;
    return out;
  }
  if (n.IsSequence()) {
    if (n.size() == 0) r_.fail(path, n, "expected at least one value");
    for (std::size_t i = 0; i < n.size(); ++i)
      out.items.push_back(item(n[i], fmt::format("{}[{}]", path, i)));
    return out;
  }
  out.items.push_back(item(n, path));
  return out;
}

Value SpecReader::number_item(const YAML::Node& n, const std::string& path, double lo, bool lo_open,
                              const char* expected) const {
  const double v = r_.number(n, path);
  if (lo_open ? !(v > lo) : !(v >= lo))
    r_.fail(path, n, fmt::format("{}: expected {}", v, expected));
  return {fmt::format("{}", v), v};
}

// An axis the grid may leave out: its values, or the one value `absent` when it does.
Values SpecReader::optional_axis(const YAML::Node& g, const std::string& key, const Item& item,
                                 bool numeric_range, const char* absent) {
  if (const YAML::Node n = g[key]) return read_values(n, "grid." + key, item, numeric_range);
  Values one;
  one.items.push_back({absent});
  return one;
}

// An axis value that is a scenario key's: checked as a --set override of the base.
SpecReader::Item SpecReader::override_item(const std::string& key) const {
  return [this, key](const YAML::Node& n, const std::string& p) -> Value {
    Value v{emit_flow(n)};
    if (n.IsScalar()) {
      try {
        v.number = n.as<double>();
      } catch (const YAML::Exception&) {
      }
    }
    check({{key, v.text}}, p, n);
    return v;
  };
}

std::vector<RoadChoice> SpecReader::read_roads(const YAML::Node& rs) {
  std::vector<RoadChoice> roads;
  if (!rs) {
    roads.push_back({"base", std::nullopt});
    return roads;
  }
  if (!rs.IsSequence() || rs.size() == 0)
    r_.fail("grid.roads", rs, "expected a list of {name: NAME, road: base | {kind: ...}}");
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const std::string p = fmt::format("grid.roads[{}]", i);
    r_.expect_map(rs[i], p, {"name", "road"});
    if (!rs[i]["name"]) r_.fail(p + ".name", rs[i], "missing; expected a name for the road");
    if (!rs[i]["road"])
      r_.fail(p + ".road", rs[i], "missing; expected base or a road mapping {kind: ...}");
    RoadChoice c{r_.text(rs[i]["name"], p + ".name"), std::nullopt};
    for (const RoadChoice& other : roads) {
      if (other.name == c.name)
        r_.fail(p + ".name", rs[i]["name"], fmt::format("'{}' is used twice", c.name));
    }
    const YAML::Node road = rs[i]["road"];
    if (!(road.IsScalar() && road.Scalar() == "base")) {
      if (!road.IsMap()) r_.fail(p + ".road", road, "expected base or a road mapping {kind: ...}");
      c.yaml = emit_flow(road);
      check({{"road", *c.yaml}}, p + ".road", road);
    }
    roads.push_back(std::move(c));
  }
  return roads;
}

std::vector<ParameterAxis> SpecReader::read_parameters(const YAML::Node& ps, Plan& plan) {
  std::vector<ParameterAxis> params;
  if (!ps.IsMap())
    r_.fail("grid.parameters", ps, "expected a mapping of scenario keys to lists of values");
  for (const auto& kv : ps) {
    if (!kv.first.IsScalar())
      r_.fail("grid.parameters", kv.first, "expected a dotted scenario key");
    const std::string key = kv.first.Scalar();
    const std::string p = "grid.parameters." + key;
    // A run's baselines depend on its mode, which the index arithmetic takes from the modes
    // axis: the mode is not a parameter.
    if (key == "controller" || key == "controller.mode")
      r_.fail(p, kv.first,
              "the controller mode is an axis of its own: expected grid.modes: [smc, passive]");
    // A parameter's value may itself be a list (per-corner values): the axis is always a
    // list of values, so that [1200, 1800] is two masses, not one.
    if (!kv.second.IsSequence() && !(sampling_ && kv.second.IsMap()))
      r_.fail(p, kv.second, "expected a list of values (each checked as --set " + key + "=...)");
    params.push_back({key, read_values(kv.second, p, override_item(key), true)});
    if (params.back().values.range) {  // both ends must be values the scenario takes
      const Range& rg = *params.back().values.range;
      check({{key, fmt::format("{}", rg.lo)}}, p, kv.second);
      check({{key, fmt::format("{}", rg.hi)}}, p, kv.second);
    }
    plan.parameter_keys.push_back(key);
  }
  return params;
}

// grid.parameter_combination: true for one_at_a_time, false for product.
bool SpecReader::read_combination(const YAML::Node& c) const {
  if (sampling_)
    r_.fail("grid.parameter_combination", c,
            "only for a grid: with 'sampling:' every parameter is drawn on its own");
  const std::string s = r_.text(c, "grid.parameter_combination");
  if (s == "one_at_a_time") return true;
  if (s != "product") {
    r_.fail("grid.parameter_combination", c,
            fmt::format("'{}' is not allowed; expected product or one_at_a_time", s));
  }
  return false;
}

}  // namespace suspftc::campaign::detail
