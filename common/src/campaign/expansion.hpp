#pragma once
// The plan of a campaign, computed from a run's index: the counts, the index arithmetic and
// the loaded scenarios. The spec reader fills its axes; Plan asks it for runs. Private to the
// library.
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "spec_axes.hpp"

namespace suspftc::campaign::detail {

struct Rng;  // a draw's random stream (expansion.cpp)

// A plan computed from its run index: the axes, the counts and the index arithmetic, never
// the list of runs. Memory is the axes' and a bounded cache of loaded scenarios (plus, for a
// sampled campaign, 4 bytes and a bit per draw); a run's parameters are made when it starts.
//
// Index order (the same as the eager expansion it replaced): the baselines first, per
// (parameter point, road, speed, seed) in order of first appearance, the fault-free run (when
// some run of that point is active) then the passive run; then the fault runs, for a grid in
// the nesting point, road, speed, seed, mode, sensor, kind, the kind's field values (the first
// field outermost), onset, duration, ftc (innermost); for sampling, draw by draw, each with
// every ftc value.
class Expansion {
 public:
  // --- What the spec said (filled by the reader). ---
  std::string spec_origin;
  std::string base_text, base_origin, base_folder;
  std::vector<Override> base_overrides;
  ControllerMode base_mode = ControllerMode::kSmc;
  double window_start_s = 0.0;
  std::optional<double> window_end_s;
  std::string grid_where, window_where;
  std::vector<SensorId> sensors;
  std::vector<KindSpec> kinds;
  Values onsets, durations, seeds, speeds, modes, ftcs;
  std::vector<RoadChoice> roads;
  std::vector<ParameterAxis> params;
  bool sampling = false, one_at_a_time = false;
  std::size_t draws = 0;
  std::uint64_t sampling_seed = 1;

  // --- Counts. ---
  std::size_t baselines = 0, faults = 0, scenarios = 0;

  // Counts, limits and the up-front checks. Throws ScenarioError.
  void prepare(const PlanLimits& limits);

  std::size_t size() const { return baselines + faults; }

  Run run(std::size_t i) const;

  // The rows fault run i compares with (reference, passive), without loading its scenario.
  std::pair<std::size_t, std::size_t> baselines_of(std::size_t i) const;

 private:
  // --- Grid tables. ---
  std::vector<std::vector<std::string>> oat_points_;  // one_at_a_time: the points in order
  std::size_t points_ = 1, keys_ = 0, inner_ = 0, per_fault_ = 0;
  struct Block {  // one sensor x kind: its field values' product, then onset x duration x ftc
    std::size_t sensor = 0, kind = 0, start = 0, combos = 1;
    std::vector<std::size_t> radix;  // values per field, in field order
  };
  std::vector<Block> blocks_;
  std::vector<bool> mode_smc_;
  bool grid_active_ = false;  // some mode of the grid is active: each point has two baselines

  // --- Sampling tables. ---
  std::vector<std::uint32_t> draw_key_;
  std::vector<bool> draw_smc_;
  std::vector<Point> key_points_;
  std::vector<bool> key_active_;
  std::vector<std::size_t> key_row_;  // the first baseline row of each key

  // --- Loaded scenarios, by their overrides. ---
  mutable std::mutex mu_;
  mutable std::map<std::string, std::shared_ptr<const Setting>> cache_;
  static constexpr std::size_t kCacheSize = 1024;

  static std::size_t mul(std::size_t a, std::size_t b);
  static std::size_t add(std::size_t a, std::size_t b);

  void refuse_too_many(const PlanLimits& limits, std::size_t runs, const std::string& how) const;

  void prepare_grid(const PlanLimits& limits);

  // A run's controller mode from a grid.modes value ("base": the base scenario's); an
  // external base is refused, a campaign runs in-process.
  ControllerMode run_mode(const std::string& text) const;

  void prepare_sampling(const PlanLimits& limits);

  // Up to this many runs, every run is made once before any runs (its scenario loaded, its
  // fault and onset checked): a bad point is an error before anything runs. A larger plan
  // has its distinct scenarios checked (up to kCheckedScenarios of them, in index order) and
  // each fault's fields; the rest is checked as each run starts.
  static constexpr std::size_t kCheckedRuns = 100000;
  static constexpr std::size_t kCheckedScenarios = 1024;

  void check_up_front() const;

  void check_onset(const Value& onset, const Scenario& s) const;

  static std::string key_text(const Point& p);

  // --- Baselines. ---
  std::size_t key_of_baseline(std::size_t i) const;
  bool has_active(std::size_t key) const { return sampling ? key_active_[key] : grid_active_; }
  std::size_t first_row(std::size_t key) const;
  std::size_t active_row(std::size_t key) const { return first_row(key); }
  std::size_t passive_row(std::size_t key) const;

  Point point_of_key(std::size_t key) const;

  Run baseline_run(std::size_t i) const;

  // --- Fault runs. ---
  struct Drawn {  // a fault run's axis values
    Point point;
    const Block* block = nullptr;  // grid
    std::size_t combo = 0;         // grid
    SensorId sensor{};
    const KindSpec* kind = nullptr;
    std::vector<std::pair<std::string, Value>> chosen;
    Value onset, duration;
    std::size_t key = 0;
  };

  static Value draw(const Values& v, Rng& rng);

  // Draw d of a sampled campaign, from its own stream (the sampling seed and d).
  Drawn draw_at(std::size_t d) const;

  Drawn grid_at(std::size_t p) const;

  std::vector<std::pair<std::string, Value>> chosen_of(const Block& b, std::size_t combo) const;

  FaultSpec make_fault(const Block& b, std::size_t combo, const Value& onset, const Value& duration,
                       std::string& label) const;

  // A fault from a kind and its chosen field values (validated; the label is runs.csv's
  // magnitude).
  static FaultSpec make_fault(SensorId sensor, const KindSpec& k,
                              const std::vector<std::pair<std::string, Value>>& chosen,
                              const Value& onset, const Value& duration, std::string& label);

  Run fault_run(std::size_t i) const;

  void labels(Run& run, const Point& p, const Scenario& s) const;

  // --- Scenarios. ---
  std::vector<Override> overrides_of(const Point& p, const std::string& mode,
                                     const std::string& ftc) const;

  std::string describe_point(const Point& p) const;

  std::shared_ptr<const Setting> setting_for(const Point& p, const std::string& mode,
                                             const std::string& ftc, bool baseline) const;
};

}  // namespace suspftc::campaign::detail
