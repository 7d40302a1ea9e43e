#pragma once
// Fault campaigns: a YAML spec (scenarios/campaigns/) expanded into a plan of independent runs.
//
// A spec names a base scenario (plus --set-style overrides) and a grid of axes: sensors, fault
// kinds with their magnitudes, onsets, durations, seeds, roads, speeds, controller modes,
// fault tolerance off/on, and any scenario key as a parameter axis; or N random draws from the
// same axes (`sampling`). Each run is one scenario, built from the base and its own parameters
// only, so that it is bit-reproducible whatever the order, the thread or the shard it runs on.
//
// Every run is compared with two baselines that the plan adds once per (parameter point, road,
// speed, seed): the fault-free run in the run's controller mode (the "reference": the
// fault-free active car for smc) and the passive run. The baselines come first in the run
// index order, then the fault runs in the order of the axes.
//
// The spec is read by the scenario loader's schema reader, and every axis value is checked as
// a --set override of the base scenario is: an unknown key or a bad value is a ScenarioError
// naming the spec file, its line, the dotted key and what is allowed.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "suspftc/config/scenario.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/faults/fault_spec.hpp"

namespace suspftc::campaign {

// What a run measures over the spec's window. Travel is z_s - z_u at each corner (the
// largest corner's RMS and peak); tyre load is the variation k_u (z_u - z_r), RMS over the
// samples of all four corners and the largest corner peak.
enum class Metric : int {
  kZddRms = 0,
  kZddPeak,
  kThetaddRms,
  kThetaddPeak,
  kPhiddRms,
  kPhiddPeak,
  kTravelRms,
  kTravelPeak,
  kTyreLoadRms,
  kTyreLoadPeak,
  kAirborneFraction,  // the largest of the four wheels' fractions of the window in the air
};
inline constexpr int kNumMetrics = 11;
inline constexpr std::array<std::string_view, kNumMetrics> kMetricNames = {
    "zdd_rms_m_s2",     "zdd_peak_m_s2",     "thetadd_rms_rad_s2", "thetadd_peak_rad_s2",
    "phidd_rms_rad_s2", "phidd_peak_rad_s2", "travel_rms_m",       "travel_peak_m",
    "tyre_load_rms_n",  "tyre_load_peak_n",  "airborne_fraction"};

// The verdict of a sensor x kind cell, from its worst runs (docs/campaigns.md):
//   critical     some run failed, or some degradation metric reached
//                critical_passive_fraction x the passive run's (the active suspension's benefit
//                is mostly lost), with fault tolerance on when the campaign runs it;
//   negligible   degradation (the worst ratio to the fault-free run) <= negligible_ratio
//                without fault tolerance (or with it, when the campaign runs only that), and
//                no wheel of those runs in the air for more than airborne_fraction of the
//                window (a unilateral tyre's: the figures of a car that leaves the road are
//                not those of one that holds it);
//   compensated  worse than that without fault tolerance, <= compensated_ratio with it;
//   degraded     anything else.
struct VerdictThresholds {
  double negligible_ratio = 1.1;
  double compensated_ratio = 1.1;
  double critical_passive_fraction = 0.5;
  double airborne_fraction = 0.01;  // in [0, 1]
};

enum class Role : std::uint8_t { kFaultFree, kPassive, kFault };
inline constexpr std::array<std::string_view, 3> kRoleNames = {"fault_free", "passive", "fault"};
std::string_view to_string(Role role);

// One scenario without the run's fault: the base, its overrides and the run's axis values.
struct Setting {
  std::vector<Override> overrides;
  Scenario scenario;  // loaded and validated when the plan was made
};

struct Run {
  std::size_t index = 0;
  Role role = Role::kFault;
  std::shared_ptr<const Setting> setting;  // loaded when the run was made (shared, cached)
  std::size_t reference = 0;               // the row of the fault-free run in this run's mode
  std::size_t passive = 0;  // the row of the passive run (same parameters, road, speed, seed)
  std::optional<FaultSpec> fault;  // its start_s is the onset
  // Labels for runs.csv: what the axes said for this run ("base" where the base decides).
  std::string magnitude;  // "value=0.02", "sigma=0.01", "last", "" (breakdown, baselines)
  std::string ftc, mode, road, speed, seed;
  std::vector<std::string> parameters;  // per Plan::parameter_keys: the YAML value, or "base"
};

// How large a plan may be. The default refuses a spec whose axes multiply past ten million
// runs before anything is computed (a typo in a grid), naming the count.
struct PlanLimits {
  std::size_t max_runs = 10'000'000;
};

namespace detail {
class Expansion;
}

// A plan states its counts up front and makes each run from its index when it is asked for
// (memory flat in the number of runs): the index order is the baselines first, then the fault
// runs in the order of the axes (detail::Expansion in expansion.hpp says it exactly).
struct Plan {
  std::string spec_path;
  std::string name, description;
  std::string base_path;  // the base scenario, resolved against the spec's folder
  std::vector<Override> base_overrides;
  // The base scenario as its runs start from it: every key of the file after base.set, one
  // "dotted.key: value" line each (a sequence is one value), in the file's order. What a
  // campaign's fingerprint covers of its base (a changed file or override changes a line).
  std::vector<std::string> resolved_base;
  std::vector<std::string> parameter_keys;
  double window_start_s = 0.0;
  std::optional<double> window_end_s;  // none: the end of each run
  std::vector<Metric> degradation;     // the metrics whose ratios make the degradation
  VerdictThresholds verdicts;
  std::string expanded_json;  // the expanded spec, as campaign.json holds it (a JSON object)
  std::shared_ptr<const detail::Expansion> expansion;

  std::size_t size() const;  // every run: the baselines and the fault runs
  std::size_t baseline_runs() const;
  std::size_t fault_runs() const;
  // Run `index` (< size()), its scenario loaded. Thread-safe. Throws ScenarioError for a point
  // the base refuses that was not checked when the plan was made (a plan of more than 100 000
  // runs checks its first scenarios and every fault field, the rest as their runs are made).
  Run run(std::size_t index) const;
  // The rows run `index` compares with: (reference, passive); cheap, no scenario loaded.
  std::pair<std::size_t, std::size_t> baselines_of(std::size_t index) const;
};

// Loads and expands a spec. Throws ScenarioError naming the file, the line, the key, the value
// and what is allowed.
Plan load_campaign(const std::string& spec_path, const PlanLimits& limits = {});
// The same from text: `origin` names it in messages, `base_dir` resolves the base scenario.
Plan parse_campaign(const std::string& yaml_text, const std::string& origin,
                    const std::string& base_dir, const PlanLimits& limits = {});

// The scenario of one run: its setting plus its fault (validated; throws
// std::invalid_argument).
Scenario scenario_of(const Plan& plan, const Run& run);

}  // namespace suspftc::campaign
