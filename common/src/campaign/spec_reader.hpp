#pragma once
// Between a campaign spec's document and its plan: the reader of the spec's top-level keys
// (spec_reader.cpp) and of its grid's axes (grid_reader.cpp), and the expanded spec
// campaign.json holds (spec.cpp). Private to the library.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "expansion.hpp"
#include "suspftc/campaign/spec.hpp"
#include "suspftc/config/schema_reader.hpp"

namespace suspftc::campaign::detail {

// Reads a spec document into a plan, its expansion prepared. Throws ScenarioError naming the
// spec's key and line.
class SpecReader {
 public:
  SpecReader(std::string origin, std::string base_dir, const PlanLimits& limits)
      : r_(std::move(origin), {}), base_dir_(std::move(base_dir)), limits_(limits) {}

  Plan read(const YAML::Node& root);

 private:
  SchemaReader r_;
  std::string base_dir_;
  std::string base_text_;
  std::string base_origin_;
  std::vector<Override> base_overrides_;
  ControllerMode base_mode_ = ControllerMode::kSmc;  // the base's, after base.set
  PlanLimits limits_;
  bool sampling_ = false;

  // Loads the base with extra overrides; a refusal is reported at `node` of the spec.
  Scenario check(const std::vector<Override>& extra, const std::string& path,
                 const YAML::Node& node) const {
    std::vector<Override> all = base_overrides_;
    all.insert(all.end(), extra.begin(), extra.end());
    try {
      return parse_scenario(base_text_, base_origin_, all,
                            std::filesystem::path(base_origin_).parent_path().string());
    } catch (const ScenarioError& e) {
      r_.fail(path, node, fmt::format("refused by the base scenario: {}", e.what()));
    }
  }

  using Item = std::function<Value(const YAML::Node&, const std::string&)>;

  // The top-level keys (spec_reader.cpp).
  void read_base(const YAML::Node& n);
  void read_window(const YAML::Node& w, Plan& plan) const;
  void read_degradation(const YAML::Node& d, Plan& plan) const;
  void read_verdicts(const YAML::Node& v, VerdictThresholds& t);
  void read_sampling(const YAML::Node& s, Expansion& ex);
  void read_grid(const YAML::Node& g, Expansion& ex, Plan& plan);

  // The grid's axes (grid_reader.cpp).
  std::vector<SensorId> read_sensors(const YAML::Node& s) const;
  std::vector<KindSpec> read_kinds(const YAML::Node& n);
  Fields read_field(const YAML::Node& n, const std::string& path, const std::string& field,
                    FaultKind kind);
  void check_groups(const std::vector<KindSpec>& kinds, const std::vector<SensorId>& sensors) const;
  Values read_values(const YAML::Node& n, const std::string& path, const Item& item,
                     bool numeric_range);
  Value number_item(const YAML::Node& n, const std::string& path, double lo, bool lo_open,
                    const char* expected) const;
  Values optional_axis(const YAML::Node& g, const std::string& key, const Item& item,
                       bool numeric_range, const char* absent);
  Item override_item(const std::string& key) const;
  std::vector<RoadChoice> read_roads(const YAML::Node& rs);
  std::vector<ParameterAxis> read_parameters(const YAML::Node& ps, Plan& plan);
  bool read_combination(const YAML::Node& c) const;
};

// The expanded spec, as campaign.json holds it (a JSON object): every axis as the runs take it
// and the counts.
std::string expanded_json(const Plan& plan, const Expansion& ex);

}  // namespace suspftc::campaign::detail
