#include "suspftc/campaign/spec.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "expansion.hpp"
#include "spec_reader.hpp"
#include "suspftc/config/schema_reader.hpp"
#include "suspftc/sim/simulation.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::campaign {

std::string_view to_string(Role role) {
  return name_of(role, kRoleNames);
}

Scenario scenario_of(const Plan& /*plan*/, const Run& run) {
  if (!run.setting) throw std::invalid_argument(fmt::format("run {}: no scenario", run.index));
  Scenario s = run.setting->scenario;
  if (run.fault) {
    const TimelineEvent e = TimelineEvent::start_fault(run.fault->start_s, *run.fault);
    // After the base's own events at the same instant: the timeline stays in time order.
    const auto at =
        std::upper_bound(s.events.begin(), s.events.end(), e.at_s,
                         [](double t, const TimelineEvent& other) { return t < other.at_s; });
    s.events.insert(at, e);
  }
  validate(s);
  return s;
}
namespace {

std::string json_list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + json_string(items[i]);
  return out + "]";
}

}  // namespace

namespace detail {

std::string expanded_json(const Plan& plan, const Expansion& ex) {
  const auto values_json = [](const Values& v) {
    if (v.range) {
      const char* kind = v.range->kind == Range::Kind::kUniform      ? "uniform"
                         : v.range->kind == Range::Kind::kLogUniform ? "log_uniform"
                                                                     : "integers";
      return fmt::format("{{\"{}\": [{}, {}]}}", kind, v.range->lo, v.range->hi);
    }
    std::vector<std::string> items;
    for (const Value& x : v.items) items.push_back(x.text);
    return json_list(items);
  };
  std::vector<std::string> sensor_names;
  for (SensorId s : ex.sensors) sensor_names.emplace_back(to_string(s));
  std::string j = "{\n";
  j += fmt::format("    \"name\": {},\n", json_string(plan.name));
  j += fmt::format("    \"description\": {},\n", json_string(plan.description));
  j += fmt::format("    \"spec\": {},\n", json_string(plan.spec_path));
  j += fmt::format("    \"base_scenario\": {},\n", json_string(plan.base_path));
  std::vector<std::string> sets;
  for (const Override& o : plan.base_overrides) sets.push_back(o.key + "=" + o.value);
  j += fmt::format("    \"base_set\": {},\n", json_list(sets));
  j += fmt::format("    \"window_s\": [{}, {}],\n", plan.window_start_s,
                   plan.window_end_s ? fmt::format("{}", *plan.window_end_s) : "\"end\"");
  std::vector<std::string> deg;
  for (Metric m : plan.degradation) deg.emplace_back(kMetricNames[static_cast<int>(m)]);
  j += fmt::format("    \"degradation\": {},\n", json_list(deg));
  j += fmt::format(
      "    \"verdicts\": {{\"negligible_ratio\": {}, \"compensated_ratio\": {}, "
      "\"critical_passive_fraction\": {}, \"airborne_fraction\": {}}},\n",
      plan.verdicts.negligible_ratio, plan.verdicts.compensated_ratio,
      plan.verdicts.critical_passive_fraction, plan.verdicts.airborne_fraction);
  if (ex.sampling) {
    j += fmt::format("    \"sampling\": {{\"draws\": {}, \"seed\": {}}},\n", ex.draws,
                     ex.sampling_seed);
  }
  j += "    \"grid\": {\n";
  j += fmt::format("      \"sensors\": {},\n", json_list(sensor_names));
  j += "      \"kinds\": {";
  for (std::size_t i = 0; i < ex.kinds.size(); ++i) {
    j += fmt::format("{}\"{}\": {{", i ? ", " : "", to_string(ex.kinds[i].kind));
    for (std::size_t f = 0; f < ex.kinds[i].fields.size(); ++f) {
      const auto& [field, fv] = ex.kinds[i].fields[f];
      j += fmt::format("{}\"{}\": ", f ? ", " : "", field);
      if (fv.all) {
        j += values_json(*fv.all);
      } else {
        j += "{";
        std::size_t n = 0;
        for (const char* grp : kGroups) {
          if (const auto it = fv.per_group.find(grp); it != fv.per_group.end())
            j += fmt::format("{}\"{}\": {}", n++ ? ", " : "", grp, values_json(it->second));
        }
        j += "}";
      }
    }
    j += "}";
  }
  j += "},\n";
  j += fmt::format("      \"onsets_s\": {},\n", values_json(ex.onsets));
  j += fmt::format("      \"durations_s\": {},\n", values_json(ex.durations));
  j += fmt::format("      \"seeds\": {},\n", values_json(ex.seeds));
  std::vector<std::string> road_items;
  for (const RoadChoice& c : ex.roads)
    road_items.push_back(c.name + ": " + c.yaml.value_or("base"));
  j += fmt::format("      \"roads\": {},\n", json_list(road_items));
  j += fmt::format("      \"speeds_m_s\": {},\n", values_json(ex.speeds));
  j += fmt::format("      \"modes\": {},\n", values_json(ex.modes));
  j += fmt::format("      \"ftc\": {},\n", values_json(ex.ftcs));
  j += "      \"parameters\": {";
  for (std::size_t a = 0; a < ex.params.size(); ++a)
    j += fmt::format("{}{}: {}", a ? ", " : "", json_string(ex.params[a].key),
                     values_json(ex.params[a].values));
  j += "},\n";
  j += fmt::format("      \"parameter_combination\": \"{}\"\n", ex.sampling        ? "drawn"
                                                                : ex.one_at_a_time ? "one_at_a_time"
                                                                                   : "product");
  j += "    },\n";
  j += fmt::format("    \"settings\": {},\n", ex.scenarios);
  j += fmt::format("    \"baseline_runs\": {},\n", ex.baselines);
  j += fmt::format("    \"fault_runs\": {}\n", ex.faults);
  j += "  }";
  return j;
}

}  // namespace detail

std::size_t Plan::size() const {
  return expansion ? expansion->size() : 0;
}
std::size_t Plan::baseline_runs() const {
  return expansion ? expansion->baselines : 0;
}
std::size_t Plan::fault_runs() const {
  return expansion ? expansion->faults : 0;
}
Run Plan::run(std::size_t index) const {
  if (!expansion) throw std::out_of_range("an empty plan has no runs");
  return expansion->run(index);
}
std::pair<std::size_t, std::size_t> Plan::baselines_of(std::size_t index) const {
  if (!expansion) throw std::out_of_range("an empty plan has no runs");
  return expansion->baselines_of(index);
}

Plan parse_campaign(const std::string& yaml_text, const std::string& origin,
                    const std::string& base_dir, const PlanLimits& limits) {
  const YAML::Node root = load_document(yaml_text, origin);
  return read_guarded(origin,
                      [&] { return detail::SpecReader(origin, base_dir, limits).read(root); });
}

Plan load_campaign(const std::string& spec_path, const PlanLimits& limits) {
  std::ifstream in(spec_path);
  if (!in) throw ScenarioError(fmt::format("campaign {}: cannot open", spec_path));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string base = std::filesystem::path(spec_path).parent_path().string();
  return parse_campaign(ss.str(), spec_path, base.empty() ? "." : base, limits);
}

}  // namespace suspftc::campaign
