#pragma once
// The schema reader behind every YAML file suspftc reads (scenarios, campaign specs): it
// checks one document against the keys a section allows and remembers where each key stood,
// so that every error names the file, the line, the dotted key, the value and what is allowed
// (thrown as ScenarioError). Public for the readers of other files (campaign/spec.cpp reads a
// campaign spec with it), and the one header of the library that includes yaml-cpp: config
// links yaml-cpp privately, so only a module that links yaml-cpp itself (config, campaign)
// may include this (cmake/layering.cmake refuses any other).
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <map>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

// Reads one YAML document against the schema, remembering where each key stood so that a
// later range check can point at its line.
class SchemaReader {
 public:
  SchemaReader(std::string origin, std::set<std::string> overridden)
      : origin_(std::move(origin)), overridden_(std::move(overridden)) {}

  const std::string& origin() const { return origin_; }

  [[noreturn]] void fail(const std::string& path, const YAML::Node& node,
                         const std::string& what) const {
    throw ScenarioError(
        fmt::format("{}: {}: {}", where(path, node), path.empty() ? "document" : path, what));
  }

  std::string where(const std::string& path, const YAML::Node& node) const {
    for (const auto& o : overridden_) {
      if (path == o || path.rfind(o + ".", 0) == 0 || path.rfind(o + "[", 0) == 0)
        return fmt::format("{} (--set {})", origin_, o);
    }
    if (node.IsDefined() && node.Mark().line >= 0)
      return fmt::format("{} line {}", origin_, node.Mark().line + 1);
    return origin_;
  }

  // Checks that `node` is a map whose keys are all in `allowed`; records their lines.
  void expect_map(const YAML::Node& node, const std::string& path,
                  std::initializer_list<std::string_view> allowed) {
    expect_keys(node, path, std::span(allowed.begin(), allowed.size()));
  }
  void expect_keys(const YAML::Node& node, const std::string& path,
                   std::span<const std::string_view> allowed) {
    if (!node.IsMap()) fail(path, node, "expected a mapping of keys");
    for (const auto& kv : node) {
      if (!kv.first.IsScalar())
        fail(path, kv.first, "expected a plain key (a word), not a list or mapping");
      const std::string key = kv.first.Scalar();
      bool known = false;
      for (std::string_view a : allowed) known = known || key == a;
      const std::string child = path.empty() ? key : path + "." + key;
      if (!known) {
        std::string list;
        for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(child, kv.first, fmt::format("unknown key; expected one of: {}", list));
      }
      lines_[child] = where(child, kv.first);
    }
  }

  double number(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(path, n, "expected a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(path, n, fmt::format("'{}' is not a number", n.Scalar()));
    }
    // Every spelling yaml-cpp accepts for NaN or infinity is refused here, once for all keys.
    if (!std::isfinite(v)) {
      fail(path, n,
           fmt::format("'{}' is {}; expected a finite number", n.Scalar(),
                       std::isnan(v) ? "NaN" : "infinite"));
    }
    return v;
  }

  long integer(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(path, n, "expected an integer");
    try {
      return n.as<long>();
    } catch (const YAML::Exception&) {
      fail(path, n, fmt::format("'{}' is not an integer", n.Scalar()));
    }
  }

  std::string text(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(path, n, "expected a string");
    return n.Scalar();
  }

  template <typename Enum>
  Enum choice(const YAML::Node& n, const std::string& path,
              std::initializer_list<std::pair<const char*, Enum>> options) const {
    const std::string s = text(n, path);
    std::string list;
    for (const auto& [name, value] : options) {
      if (s == name) return value;
      list += (list.empty() ? "" : ", ") + std::string(name);
    }
    fail(path, n, fmt::format("'{}' is not allowed; expected one of: {}", s, list));
  }

  // Per-corner values: a scalar (all four), a list [fr, fl, rr, rl] or a map {fr:, fl:, rr:, rl:}.
  CornerArray corners(const YAML::Node& n, const std::string& path, const CornerArray& defaults) {
    return per_name(n, path, defaults, kCornerNames);
  }

  // Per-axis values: a scalar, a list [heave, pitch, roll] or a map.
  Vector3 axes(const YAML::Node& n, const std::string& path, const Vector3& defaults) {
    static constexpr std::array<std::string_view, 3> kAxes = {"heave", "pitch", "roll"};
    return per_name(n, path, defaults, kAxes);
  }

  // Where a dotted key stood, for range errors found after reading.
  std::string locate(const std::string& key) const {
    std::string best;
    std::string best_where = origin_;
    for (const auto& [path, w] : lines_) {
      if ((key == path || key.rfind(path + ".", 0) == 0 || key.rfind(path + "[", 0) == 0) &&
          path.size() > best.size()) {
        best = path;
        best_where = w;
      }
    }
    return best_where;
  }

 private:
  // One value per name: a scalar (all of them), a list in the names' order or a map by name.
  template <typename Values, std::size_t N>
  Values per_name(const YAML::Node& n, const std::string& path, const Values& defaults,
                  const std::array<std::string_view, N>& names) {
    Values out = defaults;
    if (n.IsScalar()) {
      const double v = number(n, path);
      for (std::size_t i = 0; i < N; ++i) out[static_cast<int>(i)] = v;
    } else if (n.IsSequence()) {
      if (n.size() != N) {
        fail(path, n,
             fmt::format("expected {} values [{}], got {}", N, fmt::join(names, ", "), n.size()));
      }
      for (std::size_t i = 0; i < N; ++i)
        out[static_cast<int>(i)] = number(n[i], fmt::format("{}[{}]", path, i));
    } else {
      expect_keys(n, path, names);
      for (std::size_t i = 0; i < N; ++i) {
        const std::string name(names[i]);
        if (n[name]) out[static_cast<int>(i)] = number(n[name], path + "." + name);
      }
    }
    return out;
  }

  std::string origin_;
  std::set<std::string> overridden_;
  std::map<std::string, std::string> lines_;
};

// One YAML document; an empty one is an empty mapping. Text that is not YAML is a
// ScenarioError naming its line.
inline YAML::Node load_document(const std::string& yaml_text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(
        fmt::format("{} line {}: not valid YAML: {}", origin, e.mark.line + 1, e.msg));
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  return root;
}

// Runs a reader of a document: a shape the reader did not expect (yaml-cpp throws; found by
// fuzz_scenario) is still a ScenarioError naming the line.
template <typename Read>
auto read_guarded(const std::string& origin, Read&& read) {
  try {
    return read();
  } catch (const YAML::Exception& e) {
    throw ScenarioError(fmt::format("{} line {}: {}", origin, e.mark.line + 1, e.msg));
  }
}

}  // namespace suspftc
