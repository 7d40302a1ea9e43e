#pragma once
// What a campaign spec's axes are once read: the values an axis takes, a fault kind's fields,
// the roads and the parameter axes. The spec reader (spec_reader.cpp) fills them, the plan's
// expansion (expansion.cpp) makes runs from them. Private to the library.
#include <yaml-cpp/yaml.h>

#include <array>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "suspftc/campaign/spec.hpp"

namespace suspftc::campaign::detail {

// Magnitudes may be given per sensor group: the physical unit differs (m, rad, Pa).
inline constexpr std::array<const char*, 6> kGroups = {"heave", "pitch", "roll",
                                                       "wheel", "spool", "force"};
inline std::string group_of(SensorId s) {
  const std::string name(to_string(s));
  return name.substr(0, name.find('_'));
}

// A node as one line of flow YAML: the text of an override, or of a road.
inline std::string emit_flow(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetMapFormat(YAML::Flow);
  e.SetSeqFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

// The values an axis takes: a list (a grid takes every one; sampling draws one), or, when
// sampling, a range.
struct Range {
  enum class Kind { kUniform, kLogUniform, kIntegers } kind = Kind::kUniform;
  double lo = 0.0, hi = 0.0;
};
struct Value {
  std::string text;  // the YAML of the value (an override) or its word
  double number = std::numeric_limits<double>::quiet_NaN();
};
struct Values {
  std::vector<Value> items;
  std::optional<Range> range;
  std::string where;  // the spec's line, for errors found when expanding
};

struct Fields {  // one field of a fault kind: its values for every sensor, or per group
  std::optional<Values> all;
  std::map<std::string, Values> per_group;
  const Values* for_sensor(SensorId s) const {
    if (all) return &*all;
    const auto it = per_group.find(group_of(s));
    return it == per_group.end() ? nullptr : &it->second;
  }
};
struct KindSpec {
  FaultKind kind;
  std::vector<std::pair<std::string, Fields>> fields;  // in the order value, sigma, ...
  std::string where;
};

struct RoadChoice {
  std::string name;
  std::optional<std::string> yaml;  // none: the base scenario's road
};

struct ParameterAxis {
  std::string key;
  Values values;
};

// Everything a run is made of besides its fault, before the scenario is loaded.
struct Point {
  std::vector<std::string> params;  // per parameter axis: YAML or "base"
  std::size_t road = 0;
  std::string speed = "base", seed = "base", mode = "base", ftc = "base";
};

}  // namespace suspftc::campaign::detail
