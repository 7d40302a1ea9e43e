#include "spec_reader.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <tuple>

#include "suspftc/util/names.hpp"

namespace suspftc::campaign::detail {

namespace {

// The base document with base.set applied, as the scenario loader applies --set (a.b.c=value
// creates the maps on its way), flattened to "dotted.key: value" lines.
std::vector<std::string> resolved_lines(const std::string& text,
                                        const std::vector<Override>& overrides) {
  YAML::Node root = YAML::Load(text);
  for (const Override& o : overrides) {
    std::vector<std::string> parts;
    std::stringstream ss(o.key);
    for (std::string part; std::getline(ss, part, '.');) parts.push_back(part);
    if (parts.empty()) continue;
    // A chain of handles: assigning one yaml-cpp node to another would copy into it.
    std::vector<YAML::Node> chain{root};
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) chain.push_back(chain.back()[parts[i]]);
    chain.back()[parts.back()] = YAML::Load(o.value);
  }
  std::vector<std::string> out;
  const std::function<void(const YAML::Node&, const std::string&)> walk =
      [&](const YAML::Node& n, const std::string& prefix) {
        if (n.IsMap() && n.size() > 0) {
          for (const auto& kv : n)
            walk(kv.second, prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar());
        } else {
          out.push_back(prefix + ": " + emit_flow(n));
        }
      };
  walk(root, "");
  return out;
}

}  // namespace

Plan SpecReader::read(const YAML::Node& root) {
  r_.expect_map(
      root, "",
      {"name", "description", "base", "window_s", "degradation", "verdicts", "grid", "sampling"});
  Plan plan;
  plan.spec_path = r_.origin();
  plan.name = root["name"] ? r_.text(root["name"], "name") : "campaign";
  if (root["description"]) plan.description = r_.text(root["description"], "description");
  if (!root["base"]) r_.fail("base", root, "missing; expected {scenario: PATH, set: {...}}");
  read_base(root["base"]);
  plan.base_path = base_origin_;
  plan.base_overrides = base_overrides_;
  plan.resolved_base = resolved_lines(base_text_, base_overrides_);
  if (const YAML::Node w = root["window_s"]) read_window(w, plan);
  read_degradation(root["degradation"], plan);
  if (const YAML::Node v = root["verdicts"]) read_verdicts(v, plan.verdicts);

  // --- The plan: computed from a run's index (Expansion), never listed. ---
  auto ex = std::make_shared<Expansion>();
  if (const YAML::Node s = root["sampling"]) read_sampling(s, *ex);
  const YAML::Node g = root["grid"];
  if (!g) r_.fail("grid", root, "missing; expected the campaign's axes (sensors, kinds, ...)");
  read_grid(g, *ex, plan);
  ex->spec_origin = r_.origin();
  ex->base_text = base_text_;
  ex->base_origin = base_origin_;
  ex->base_folder = std::filesystem::path(base_origin_).parent_path().string();
  ex->base_overrides = base_overrides_;
  ex->base_mode = base_mode_;
  ex->window_start_s = plan.window_start_s;
  ex->window_end_s = plan.window_end_s;
  ex->grid_where = r_.where("grid", g);
  ex->window_where = r_.where("window_s", root["window_s"]);
  ex->sampling = sampling_;
  ex->prepare(limits_);
  plan.expansion = ex;
  plan.expanded_json = expanded_json(plan, *ex);
  return plan;
}

void SpecReader::read_base(const YAML::Node& n) {
  r_.expect_map(n, "base", {"scenario", "set"});
  if (!n["scenario"])
    r_.fail("base.scenario", n,
            "missing; expected the base scenario's path (relative to the spec)");
  std::filesystem::path p = r_.text(n["scenario"], "base.scenario");
  if (p.is_relative()) p = std::filesystem::path(base_dir_) / p;
  base_origin_ = p.lexically_normal().string();
  std::ifstream in(base_origin_);
  if (!in) r_.fail("base.scenario", n["scenario"], fmt::format("cannot open {}", base_origin_));
  std::stringstream ss;
  ss << in.rdbuf();
  base_text_ = ss.str();
  const Scenario base = check({}, "base.scenario", n["scenario"]);
  if (!base.fleet_ids.empty()) {
    r_.fail("base.scenario", n["scenario"],
            fmt::format("{} lists vehicles ({}): a fleet file for suspd; a campaign's runs are "
                        "of one vehicle, expected a scenario without a vehicles: list",
                        base_origin_, fmt::join(base.fleet_ids, ", ")));
  }
  if (const YAML::Node set = n["set"]) {
    if (!set.IsMap()) r_.fail("base.set", set, "expected a mapping of scenario keys to values");
    for (const auto& kv : set) {
      if (!kv.first.IsScalar()) r_.fail("base.set", kv.first, "expected a dotted scenario key");
      const std::string key = kv.first.Scalar();
      // Checked one at a time, so that a refusal points at the override's own line.
      const Override o{key, emit_flow(kv.second)};
      check({o}, "base.set." + key, kv.first);
      base_overrides_.push_back(o);
    }
  }
  base_mode_ = check({}, "base.scenario", n["scenario"]).initial_mode;
}

void SpecReader::read_window(const YAML::Node& w, Plan& plan) const {
  if (!w.IsSequence() || w.size() != 2)
    r_.fail("window_s", w, "expected [start, end] in seconds (end may be 'end': the run's end)");
  plan.window_start_s = r_.number(w[0], "window_s[0]");
  if (plan.window_start_s < 0.0)
    r_.fail("window_s[0]", w[0], fmt::format("{}: expected a time >= 0", plan.window_start_s));
  if (!(w[1].IsScalar() && w[1].Scalar() == "end")) {
    plan.window_end_s = r_.number(w[1], "window_s[1]");
    if (!(*plan.window_end_s > plan.window_start_s))
      r_.fail("window_s[1]", w[1],
              fmt::format("{}: expected an end after the start ({})", *plan.window_end_s,
                          plan.window_start_s));
  }
}

void SpecReader::read_degradation(const YAML::Node& d, Plan& plan) const {
  plan.degradation = {Metric::kZddRms, Metric::kThetaddRms, Metric::kPhiddRms};
  if (!d) return;
  if (!d.IsSequence() || d.size() == 0) r_.fail("degradation", d, "expected a list of metrics");
  plan.degradation.clear();
  for (std::size_t i = 0; i < d.size(); ++i) {
    std::string list;
    const std::string p = fmt::format("degradation[{}]", i);
    const std::string m = r_.text(d[i], p);
    bool found = false;
    for (int k = 0; k < kNumMetrics; ++k) {
      list += (list.empty() ? "" : ", ") + std::string(kMetricNames[k]);
      if (m == kMetricNames[k]) {
        plan.degradation.push_back(static_cast<Metric>(k));
        found = true;
      }
    }
    if (!found) r_.fail(p, d[i], fmt::format("'{}' is not a metric; expected one of: {}", m, list));
  }
}

void SpecReader::read_verdicts(const YAML::Node& v, VerdictThresholds& t) {
  r_.expect_map(
      v, "verdicts",
      {"negligible_ratio", "compensated_ratio", "critical_passive_fraction", "airborne_fraction"});
  for (auto [key, target, lo] :
       {std::tuple{"negligible_ratio", &t.negligible_ratio, 1.0},
        std::tuple{"compensated_ratio", &t.compensated_ratio, 1.0},
        std::tuple{"critical_passive_fraction", &t.critical_passive_fraction, 0.0}}) {
    if (!v[key]) continue;
    const std::string p = std::string("verdicts.") + key;
    *target = r_.number(v[key], p);
    if (!(*target > lo)) r_.fail(p, v[key], fmt::format("{}: expected a number > {}", *target, lo));
  }
  if (v["airborne_fraction"]) {
    t.airborne_fraction = r_.number(v["airborne_fraction"], "verdicts.airborne_fraction");
    if (!(t.airborne_fraction >= 0.0 && t.airborne_fraction <= 1.0))
      r_.fail("verdicts.airborne_fraction", v["airborne_fraction"],
              fmt::format("{}: expected a fraction of the window in [0, 1]", t.airborne_fraction));
  }
}

void SpecReader::read_sampling(const YAML::Node& s, Expansion& ex) {
  r_.expect_map(s, "sampling", {"draws", "seed"});
  if (!s["draws"]) r_.fail("sampling.draws", s, "missing; expected the number of random draws");
  const long d = r_.integer(s["draws"], "sampling.draws");
  if (d < 1 || d > 1000000)
    r_.fail("sampling.draws", s["draws"],
            fmt::format("{}: expected an integer in [1, 1000000]", d));
  ex.draws = static_cast<std::size_t>(d);
  if (s["seed"]) {
    const long v = r_.integer(s["seed"], "sampling.seed");
    if (v < 0) r_.fail("sampling.seed", s["seed"], fmt::format("{}: expected an integer >= 0", v));
    ex.sampling_seed = static_cast<std::uint64_t>(v);
  }
  sampling_ = true;
}

}  // namespace suspftc::campaign::detail
