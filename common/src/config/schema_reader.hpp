#pragma once
// The schema reader behind every YAML file suspftc reads (scenarios, campaign specs): it
// checks one document against the keys a section allows and remembers where each key stood,
// so that every error names the file, the line, the dotted key, the value and what is allowed
// (thrown as ScenarioError). Private to the domain library: yaml-cpp does not leak out of it.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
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
    CornerArray out = defaults;
    if (n.IsScalar()) {
      out.fill(number(n, path));
    } else if (n.IsSequence()) {
      if (n.size() != 4)
        fail(path, n, fmt::format("expected 4 values [fr, fl, rr, rl], got {}", n.size()));
      for (std::size_t i = 0; i < 4; ++i) out[i] = number(n[i], fmt::format("{}[{}]", path, i));
    } else {
      expect_map(n, path, {"fr", "fl", "rr", "rl"});
      for (int i = 0; i < 4; ++i) {
        const std::string c(kCornerNames[i]);
        if (n[c]) out[i] = number(n[c], path + "." + c);
      }
    }
    return out;
  }

  // Per-axis values: a scalar, a list [heave, pitch, roll] or a map.
  Vector3 axes(const YAML::Node& n, const std::string& path, const Vector3& defaults) {
    static constexpr const char* kAxes[3] = {"heave", "pitch", "roll"};
    Vector3 out = defaults;
    if (n.IsScalar()) {
      out.setConstant(number(n, path));
    } else if (n.IsSequence()) {
      if (n.size() != 3)
        fail(path, n, fmt::format("expected 3 values [heave, pitch, roll], got {}", n.size()));
      for (std::size_t i = 0; i < 3; ++i)
        out[static_cast<int>(i)] = number(n[i], fmt::format("{}[{}]", path, i));
    } else {
      expect_map(n, path, {"heave", "pitch", "roll"});
      for (int i = 0; i < 3; ++i) {
        if (n[kAxes[i]]) out[i] = number(n[kAxes[i]], path + "." + kAxes[i]);
      }
    }
    return out;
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
  std::string origin_;
  std::set<std::string> overridden_;
  std::map<std::string, std::string> lines_;
};

}  // namespace suspftc
