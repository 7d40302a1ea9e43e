#include "suspftc/campaign/spec.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <tuple>

#include "suspftc/config/schema_reader.hpp"
#include "suspftc/sim/simulation.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"
#include "suspftc/util/splitmix64.hpp"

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

using Reader = SchemaReader;

// Magnitudes may be given per sensor group: the physical unit differs (m, rad, Pa).
constexpr std::array<const char*, 6> kGroups = {"heave", "pitch", "roll",
                                                "wheel", "spool", "force"};
std::string group_of(SensorId s) {
  const std::string name(to_string(s));
  return name.substr(0, name.find('_'));
}

std::string emit_flow(const YAML::Node& n) {
  YAML::Emitter e;
  e.SetMapFormat(YAML::Flow);
  e.SetSeqFormat(YAML::Flow);
  e << n;
  return e.c_str();
}

std::string json_list(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + json_string(items[i]);
  return out + "]";
}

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

// splitmix64: each draw has its own stream, seeded by (sampling seed, draw index), so a draw
// does not depend on how many numbers the draws before it used.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() { return next_u64(state); }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
};

// Sampled numbers keep four significant digits: runs.csv stays readable, and the value a run
// used is exactly the one its row shows.
double four_digits(double x) {
  return std::stod(fmt::format("{:.4g}", x));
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

class SpecReader {
 public:
  SpecReader(std::string origin, std::string base_dir, const PlanLimits& limits)
      : r_(std::move(origin), {}), base_dir_(std::move(base_dir)), limits_(limits) {}

  Plan read(const YAML::Node& root);

 private:
  Reader r_;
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

  void read_base(const YAML::Node& n);
  Values read_values(const YAML::Node& n, const std::string& path,
                     const std::function<Value(const YAML::Node&, const std::string&)>& item,
                     bool numeric_range);
  Value number_item(const YAML::Node& n, const std::string& path, double lo, bool lo_open,
                    const char* expected) const;
  Fields read_field(const YAML::Node& n, const std::string& path, const std::string& field,
                    FaultKind kind);
  std::vector<KindSpec> read_kinds(const YAML::Node& n);
};

Value SpecReader::number_item(const YAML::Node& n, const std::string& path, double lo, bool lo_open,
                              const char* expected) const {
  const double v = r_.number(n, path);
  if (lo_open ? !(v > lo) : !(v >= lo))
    r_.fail(path, n, fmt::format("{}: expected {}", v, expected));
  return {fmt::format("{}", v), v};
}

Values SpecReader::read_values(
    const YAML::Node& n, const std::string& path,
    const std::function<Value(const YAML::Node&, const std::string&)>& item, bool numeric_range) {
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

// Everything a run is made of besides its fault, before the scenario is loaded.
struct Point {
  std::vector<std::string> params;  // per parameter axis: YAML or "base"
  std::size_t road = 0;
  std::string speed = "base", seed = "base", mode = "base", ftc = "base";
};

}  // namespace

namespace detail {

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
  void prepare(const PlanLimits& limits) {
    if (sampling) {
      prepare_sampling(limits);
    } else {
      prepare_grid(limits);
    }
    check_up_front();
  }

  std::size_t size() const { return baselines + faults; }

  Run run(std::size_t i) const {
    if (i >= size())
      throw std::out_of_range(fmt::format("run {}: the plan has {} runs", i, size()));
    return i < baselines ? baseline_run(i) : fault_run(i);
  }

  // The rows fault run i compares with (reference, passive), without loading its scenario.
  std::pair<std::size_t, std::size_t> baselines_of(std::size_t i) const {
    if (i < baselines) return {i, passive_row(key_of_baseline(i))};
    const std::size_t p = i - baselines;
    std::size_t key = 0;
    bool smc = false;
    if (sampling) {
      key = draw_key_[p / ftcs.items.size()];
      smc = draw_smc_[p / ftcs.items.size()];
    } else {
      const std::size_t outer = p / inner_;
      key = outer / modes.items.size();
      smc = mode_smc_[outer % modes.items.size()];
    }
    return {smc ? active_row(key) : passive_row(key), passive_row(key)};
  }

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

  static std::size_t mul(std::size_t a, std::size_t b) {
    std::size_t r = 0;
    return __builtin_mul_overflow(a, b, &r) ? std::numeric_limits<std::size_t>::max() : r;
  }
  static std::size_t add(std::size_t a, std::size_t b) {
    std::size_t r = 0;
    return __builtin_add_overflow(a, b, &r) ? std::numeric_limits<std::size_t>::max() : r;
  }

  void refuse_too_many(const PlanLimits& limits, std::size_t runs, const std::string& how) const {
    if (runs <= limits.max_runs) return;
    const bool overflow = runs == std::numeric_limits<std::size_t>::max();
    throw ScenarioError(fmt::format(
        "{}: the plan expands to {} runs ({}): more than the limit of {} runs; expected fewer "
        "axis values, or a larger limit (suspsim campaign --max-runs N)",
        spec_origin, overflow ? std::string("more than 1.8e19") : fmt::format("{}", runs), how,
        limits.max_runs));
  }

  void prepare_grid(const PlanLimits& limits) {
    // Values listed twice on an axis that names a baseline would merge two points' baselines:
    // refused, as a sensor listed twice is.
    const auto no_twice = [&](const Values& v, const std::string& what) {
      std::set<std::string> seen;
      for (const Value& x : v.items) {
        if (!seen.insert(x.text).second)
          throw ScenarioError(fmt::format("{}: {}: {} is listed twice", v.where, what, x.text));
      }
    };
    no_twice(seeds, "grid.seeds");
    no_twice(speeds, "grid.speeds_m_s");
    for (const ParameterAxis& ax : params) no_twice(ax.values, "grid.parameters." + ax.key);
    if (one_at_a_time) {
      oat_points_.emplace_back(params.size(), "base");
      for (std::size_t a = 0; a < params.size(); ++a) {
        for (const Value& v : params[a].values.items) {
          std::vector<std::string> pt(params.size(), "base");
          pt[a] = v.text;
          oat_points_.push_back(std::move(pt));
        }
      }
      points_ = oat_points_.size();
    } else {
      points_ = 1;
      for (const ParameterAxis& ax : params) points_ = mul(points_, ax.values.items.size());
    }
    keys_ = mul(mul(mul(points_, roads.size()), speeds.items.size()), seeds.items.size());
    per_fault_ = onsets.items.size() * durations.items.size() * ftcs.items.size();
    inner_ = 0;
    for (std::size_t s = 0; s < sensors.size(); ++s) {
      for (std::size_t k = 0; k < kinds.size(); ++k) {
        Block b;
        b.sensor = s;
        b.kind = k;
        b.start = inner_;
        for (const auto& [field, f] : kinds[k].fields) {
          b.radix.push_back(f.for_sensor(sensors[s])->items.size());
          b.combos = mul(b.combos, b.radix.back());
        }
        inner_ = add(inner_, mul(b.combos, per_fault_));
        blocks_.push_back(std::move(b));
      }
    }
    for (const Value& m : modes.items) {
      const ControllerMode mode = run_mode(m.text);
      mode_smc_.push_back(mode == ControllerMode::kSmc);
      grid_active_ = grid_active_ || mode_smc_.back();
    }
    faults = mul(mul(keys_, modes.items.size()), inner_);
    baselines = mul(keys_, grid_active_ ? 2 : 1);
    refuse_too_many(limits, add(faults, baselines),
                    fmt::format("{} fault runs and {} baselines", faults, baselines));
    std::set<std::string> distinct_modes, distinct_ftcs;
    for (const Value& m : modes.items) distinct_modes.insert(m.text);
    for (const Value& f : ftcs.items) distinct_ftcs.insert(f.text);
    scenarios = add(mul(mul(keys_, distinct_modes.size()), distinct_ftcs.size()), baselines);
  }

  // A run's controller mode from a grid.modes value ("base": the base scenario's); an
  // external base is refused, a campaign runs in-process.
  ControllerMode run_mode(const std::string& text) const {
    const ControllerMode mode = text == "smc"       ? ControllerMode::kSmc
                                : text == "passive" ? ControllerMode::kPassive
                                                    : base_mode;
    if (mode == ControllerMode::kExternal) {
      throw ScenarioError(fmt::format(
          "{}: the base scenario's controller.mode is external: a campaign runs in-process, "
          "without the DDS service; expected grid.modes: [smc] or [passive]",
          grid_where));
    }
    return mode;
  }

  void prepare_sampling(const PlanLimits& limits) {
    faults = mul(draws, ftcs.items.size());
    refuse_too_many(
        limits, faults,
        fmt::format("{} draws x {} ftc values, and their baselines", draws, ftcs.items.size()));
    std::map<std::string, std::size_t> key_index;
    std::set<std::uint64_t> settings;  // hashes of the distinct scenarios, to count them
    draw_key_.reserve(draws);
    draw_smc_.reserve(draws);
    for (std::size_t d = 0; d < draws; ++d) {
      Drawn x = draw_at(d);  // its fault is checked here
      const auto [it, fresh] = key_index.emplace(key_text(x.point), key_points_.size());
      if (fresh) {
        key_points_.push_back(x.point);
        key_active_.push_back(false);
      }
      draw_key_.push_back(static_cast<std::uint32_t>(it->second));
      const ControllerMode mode = run_mode(x.point.mode);
      draw_smc_.push_back(mode == ControllerMode::kSmc);
      if (mode == ControllerMode::kSmc) key_active_[it->second] = true;
      for (const Value& ftc : ftcs.items) {
        std::string k = "run";
        for (const Override& o : overrides_of(x.point, x.point.mode, ftc.text))
          k += "\n" + o.key + "=" + o.value;
        settings.insert(std::hash<std::string>{}(k));
      }
    }
    keys_ = key_points_.size();
    for (std::size_t k = 0; k < keys_; ++k) {
      key_row_.push_back(baselines);
      baselines += key_active_[k] ? 2 : 1;
    }
    scenarios = settings.size() + baselines;
    refuse_too_many(limits, faults + baselines,
                    fmt::format("{} fault runs and {} baselines", faults, baselines));
  }

  // Up to this many runs, every run is made once before any runs (its scenario loaded, its
  // fault and onset checked): a bad point is an error before anything runs. A larger plan
  // has its distinct scenarios checked (up to kCheckedScenarios of them, in index order) and
  // each fault's fields; the rest is checked as each run starts.
  static constexpr std::size_t kCheckedRuns = 100000;
  static constexpr std::size_t kCheckedScenarios = 1024;

  void check_up_front() const {
    if (size() <= kCheckedRuns) {
      for (std::size_t i = 0; i < size(); ++i) (void)run(i);
      return;
    }
    if (sampling) {
      for (std::size_t i = 0; i < kCheckedRuns; ++i) (void)run(i);
      return;
    }
    // The fault's checks are per field: each value once, with the first of the others.
    for (const Block& b : blocks_) {
      for (std::size_t c = 0; c < b.combos && c < kCheckedRuns; ++c) {
        std::string label;
        make_fault(b, c, onsets.items[0], durations.items[0], label);
      }
    }
    for (const Value& onset : onsets.items) {
      for (const Value& duration : durations.items) {
        std::string label;
        make_fault(blocks_[0], 0, onset, duration, label);
      }
    }
    // The scenarios of the first points: every mode and ftc value, and the baselines.
    std::size_t checked = 0;
    for (std::size_t k = 0; k < keys_ && checked < kCheckedScenarios; ++k) {
      const Point pt = point_of_key(k);
      for (const Value& mode : modes.items) {
        for (const Value& ftc : ftcs.items) {
          const auto st = setting_for(pt, mode.text, ftc.text, false);
          for (const Value& onset : onsets.items) check_onset(onset, st->scenario);
          ++checked;
        }
      }
      (void)baseline_run(grid_active_ ? 2 * k : k);
      if (grid_active_) (void)baseline_run(2 * k + 1);
    }
  }

  void check_onset(const Value& onset, const Scenario& s) const {
    if (!(onset.number < s.duration_s)) {
      throw ScenarioError(
          fmt::format("{}: grid.onsets_s: {} s is not before the end of the run ({} s)",
                      onsets.where, onset.number, s.duration_s));
    }
  }

  static std::string key_text(const Point& p) {
    std::string key = fmt::format("{}\n{}\n{}\n{}", p.road, p.speed, p.seed, p.params.size());
    for (const auto& v : p.params) key += "\n" + v;
    return key;
  }

  // --- Baselines. ---
  std::size_t key_of_baseline(std::size_t i) const {
    if (!sampling) return grid_active_ ? i / 2 : i;
    return static_cast<std::size_t>(std::upper_bound(key_row_.begin(), key_row_.end(), i) -
                                    key_row_.begin()) -
           1;
  }
  bool has_active(std::size_t key) const { return sampling ? key_active_[key] : grid_active_; }
  std::size_t first_row(std::size_t key) const {
    return sampling ? key_row_[key] : (grid_active_ ? 2 * key : key);
  }
  std::size_t active_row(std::size_t key) const { return first_row(key); }
  std::size_t passive_row(std::size_t key) const {
    return first_row(key) + (has_active(key) ? 1 : 0);
  }

  Point point_of_key(std::size_t key) const {
    if (sampling) return key_points_[key];
    Point p;
    std::size_t k = key;
    p.seed = seeds.items[k % seeds.items.size()].text;
    k /= seeds.items.size();
    p.speed = speeds.items[k % speeds.items.size()].text;
    k /= speeds.items.size();
    p.road = k % roads.size();
    const std::size_t pt = k / roads.size();
    if (one_at_a_time) {
      p.params = oat_points_[pt];
    } else {
      // The product with the first axis outermost.
      p.params.assign(params.size(), "");
      std::size_t rest = pt;
      for (std::size_t a = params.size(); a-- > 0;) {
        const auto& items = params[a].values.items;
        p.params[a] = items[rest % items.size()].text;
        rest /= items.size();
      }
    }
    return p;
  }

  Run baseline_run(std::size_t i) const {
    const std::size_t key = key_of_baseline(i);
    const bool active = has_active(key) && i == first_row(key);
    const Point p = point_of_key(key);
    Run run;
    run.index = i;
    run.role = active ? Role::kFaultFree : Role::kPassive;
    run.setting = setting_for(p, active ? "smc" : "passive", "off", true);
    labels(run, p, run.setting->scenario);
    run.reference = i;
    run.passive = passive_row(key);
    return run;
  }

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

  static Value draw(const Values& v, Rng& rng) {
    if (!v.range) return v.items[rng.below(v.items.size())];
    const Range& rg = *v.range;
    double x = 0.0;
    switch (rg.kind) {
      case Range::Kind::kUniform:
        x = four_digits(rg.lo + (rg.hi - rg.lo) * rng.uniform());
        break;
      case Range::Kind::kLogUniform:
        x = four_digits(
            std::exp(std::log(rg.lo) + (std::log(rg.hi) - std::log(rg.lo)) * rng.uniform()));
        break;
      case Range::Kind::kIntegers:
        x = rg.lo + static_cast<double>(rng.below(static_cast<std::size_t>(rg.hi - rg.lo) + 1));
        break;
    }
    return {fmt::format("{}", x), x};
  }

  // Draw d of a sampled campaign, from its own stream (the sampling seed and d).
  Drawn draw_at(std::size_t d) const {
    Drawn x;
    Rng rng{sampling_seed * 0x9e3779b97f4a7c15ULL ^ (static_cast<std::uint64_t>(d) + 1)};
    rng.next();
    x.sensor = sensors[rng.below(sensors.size())];
    x.kind = &kinds[rng.below(kinds.size())];
    for (const auto& [field, f] : x.kind->fields)
      x.chosen.emplace_back(field, draw(*f.for_sensor(x.sensor), rng));
    x.onset = draw(onsets, rng);
    x.duration = draw(durations, rng);
    x.point.seed = draw(seeds, rng).text;
    x.point.road = rng.below(roads.size());
    x.point.speed = draw(speeds, rng).text;
    x.point.mode = draw(modes, rng).text;
    for (const ParameterAxis& ax : params) x.point.params.push_back(draw(ax.values, rng).text);
    std::string label;
    (void)make_fault(x.sensor, *x.kind, x.chosen, x.onset, x.duration, label);
    return x;
  }

  Drawn grid_at(std::size_t p) const {
    Drawn x;
    const std::size_t outer = p / inner_;
    std::size_t r = p % inner_;
    x.key = outer / modes.items.size();
    x.point = point_of_key(x.key);
    x.point.mode = modes.items[outer % modes.items.size()].text;
    const auto b = std::upper_bound(blocks_.begin(), blocks_.end(), r,
                                    [](std::size_t v, const Block& bl) { return v < bl.start; }) -
                   1;
    x.block = &*b;
    r -= b->start;
    x.combo = r / per_fault_;
    r %= per_fault_;
    const std::size_t nd = durations.items.size(), nt = ftcs.items.size();
    x.onset = onsets.items[r / (nd * nt)];
    x.duration = durations.items[(r / nt) % nd];
    x.point.ftc = ftcs.items[r % nt].text;
    x.sensor = sensors[b->sensor];
    x.kind = &kinds[b->kind];
    x.chosen = chosen_of(*b, x.combo);
    return x;
  }

  std::vector<std::pair<std::string, Value>> chosen_of(const Block& b, std::size_t combo) const {
    const KindSpec& k = kinds[b.kind];
    std::vector<std::pair<std::string, Value>> chosen(k.fields.size());
    for (std::size_t f = k.fields.size(); f-- > 0;) {  // the last field innermost
      const auto& items = k.fields[f].second.for_sensor(sensors[b.sensor])->items;
      chosen[f] = {k.fields[f].first, items[combo % b.radix[f]]};
      combo /= b.radix[f];
    }
    return chosen;
  }

  FaultSpec make_fault(const Block& b, std::size_t combo, const Value& onset, const Value& duration,
                       std::string& label) const {
    return make_fault(sensors[b.sensor], kinds[b.kind], chosen_of(b, combo), onset, duration,
                      label);
  }

  // A fault from a kind and its chosen field values (validated; the label is runs.csv's
  // magnitude).
  static FaultSpec make_fault(SensorId sensor, const KindSpec& k,
                              const std::vector<std::pair<std::string, Value>>& chosen,
                              const Value& onset, const Value& duration, std::string& label) {
    FaultSpec f;
    f.sensor = sensor;
    f.kind = k.kind;
    f.start_s = onset.number;
    if (duration.text != "permanent") f.duration_s = duration.number;
    label.clear();
    for (const auto& [field, v] : chosen) {
      if (field == "value" && v.text == "last") {
        label = "last";
        continue;
      }
      if (field == "value") f.value = v.number;
      if (field == "sigma") f.sigma = v.number;
      if (field == "amplitude") f.amplitude = v.number;
      if (field == "rate_hz") f.rate_hz = v.number;
      label += (label.empty() ? "" : " ") + field + "=" + v.text;
    }
    if (k.kind == FaultKind::kStuck && label.empty()) label = "last";
    try {
      validate(f);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError(fmt::format("{}: grid.kinds.{}: on {}: {}", k.where, to_string(k.kind),
                                      to_string(sensor), e.what()));
    }
    return f;
  }

  Run fault_run(std::size_t i) const {
    const std::size_t p = i - baselines;
    Drawn x;
    if (sampling) {
      const std::size_t nt = ftcs.items.size();
      x = draw_at(p / nt);
      x.point.ftc = ftcs.items[p % nt].text;
      x.key = draw_key_[p / nt];
    } else {
      x = grid_at(p);
    }
    Run run;
    run.index = i;
    run.role = Role::kFault;
    run.setting = setting_for(x.point, x.point.mode, x.point.ftc, false);
    const Scenario& s = run.setting->scenario;
    check_onset(x.onset, s);
    labels(run, x.point, s);
    run.fault = make_fault(x.sensor, *x.kind, x.chosen, x.onset, x.duration, run.magnitude);
    run.passive = passive_row(x.key);
    run.reference = s.initial_mode == ControllerMode::kSmc ? active_row(x.key) : run.passive;
    return run;
  }

  void labels(Run& run, const Point& p, const Scenario& s) const {
    run.parameters = p.params;
    run.road = roads[p.road].name;
    run.speed = p.speed;
    run.seed = fmt::format("{}", s.seed);
    run.mode = std::string(to_string(s.initial_mode));
    run.ftc = s.ftc.enabled ? "on" : "off";
  }

  // --- Scenarios. ---
  std::vector<Override> overrides_of(const Point& p, const std::string& mode,
                                     const std::string& ftc) const {
    std::vector<Override> o = base_overrides;
    for (std::size_t a = 0; a < params.size(); ++a) {
      if (p.params[a] != "base") o.push_back({params[a].key, p.params[a]});
    }
    if (roads[p.road].yaml) o.push_back({"road", *roads[p.road].yaml});
    if (p.speed != "base") o.push_back({"road.speed_m_s", p.speed});
    if (p.seed != "base") o.push_back({"seed", p.seed});
    if (mode != "base") o.push_back({"controller.mode", mode});
    if (ftc != "base") o.push_back({"ftc.enabled", ftc == "on" ? "true" : "false"});
    return o;
  }

  std::string describe_point(const Point& p) const {
    std::string s;
    for (std::size_t a = 0; a < params.size(); ++a)
      if (p.params[a] != "base") s += fmt::format("{}={}, ", params[a].key, p.params[a]);
    s += fmt::format("road {}, speed {}, seed {}", roads[p.road].name, p.speed, p.seed);
    return s;
  }

  std::shared_ptr<const Setting> setting_for(const Point& p, const std::string& mode,
                                             const std::string& ftc, bool baseline) const {
    const std::vector<Override> o = overrides_of(p, mode, ftc);
    std::string key = baseline ? "baseline" : "run";
    for (const Override& x : o) key += "\n" + x.key + "=" + x.value;
    {
      std::lock_guard lock(mu_);
      if (const auto it = cache_.find(key); it != cache_.end()) return it->second;
    }
    auto st = std::make_shared<Setting>();
    st->overrides = o;
    try {
      st->scenario = parse_scenario(base_text, base_origin, o, base_folder);
    } catch (const ScenarioError& e) {
      throw ScenarioError(
          fmt::format("{}: grid: the point ({}, mode {}, ftc {}) is refused by "
                      "the base scenario: {}",
                      grid_where, describe_point(p), mode, ftc, e.what()));
    }
    if (st->scenario.initial_mode == ControllerMode::kExternal) {
      throw ScenarioError(fmt::format(
          "{}: the base scenario's controller.mode is external: a campaign runs in-process, "
          "without the DDS service; expected grid.modes: [smc] or [passive]",
          grid_where));
    }
    if (baseline) {
      // The baselines are fault-free: the base's own faults are left out of them.
      std::vector<TimelineEvent> kept;
      for (TimelineEvent e : st->scenario.events) {
        e.fault.reset();
        if (e.mode || e.clear || e.ftc) kept.push_back(e);
      }
      st->scenario.events = std::move(kept);
    }
    const double duration = st->scenario.duration_s;
    if (window_end_s ? *window_end_s > duration + 1e-12 : window_start_s >= duration) {
      throw ScenarioError(fmt::format(
          "{}: window_s: [{}, {}] does not fit the runs of {} s (point {})", window_where,
          window_start_s, window_end_s ? fmt::format("{}", *window_end_s) : "end", duration,
          describe_point(p)));
    }
    std::lock_guard lock(mu_);
    if (cache_.size() >= kCacheSize) cache_.clear();  // bounded: the runs near in index share
    return cache_.emplace(key, std::move(st)).first->second;
  }
};

}  // namespace detail

namespace {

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

  if (const YAML::Node w = root["window_s"]) {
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
  plan.degradation = {Metric::kZddRms, Metric::kThetaddRms, Metric::kPhiddRms};
  if (const YAML::Node d = root["degradation"]) {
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
      if (!found)
        r_.fail(p, d[i], fmt::format("'{}' is not a metric; expected one of: {}", m, list));
    }
  }
  if (const YAML::Node v = root["verdicts"]) {
    r_.expect_map(v, "verdicts",
                  {"negligible_ratio", "compensated_ratio", "critical_passive_fraction",
                   "airborne_fraction"});
    auto& t = plan.verdicts;
    for (auto [key, target, lo] :
         {std::tuple{"negligible_ratio", &t.negligible_ratio, 1.0},
          std::tuple{"compensated_ratio", &t.compensated_ratio, 1.0},
          std::tuple{"critical_passive_fraction", &t.critical_passive_fraction, 0.0}}) {
      if (!v[key]) continue;
      const std::string p = std::string("verdicts.") + key;
      *target = r_.number(v[key], p);
      if (!(*target > lo))
        r_.fail(p, v[key], fmt::format("{}: expected a number > {}", *target, lo));
    }
    if (v["airborne_fraction"]) {
      t.airborne_fraction = r_.number(v["airborne_fraction"], "verdicts.airborne_fraction");
      if (!(t.airborne_fraction >= 0.0 && t.airborne_fraction <= 1.0))
        r_.fail(
            "verdicts.airborne_fraction", v["airborne_fraction"],
            fmt::format("{}: expected a fraction of the window in [0, 1]", t.airborne_fraction));
    }
  }

  std::size_t draws = 0;
  std::uint64_t sampling_seed = 1;
  if (const YAML::Node s = root["sampling"]) {
    r_.expect_map(s, "sampling", {"draws", "seed"});
    if (!s["draws"]) r_.fail("sampling.draws", s, "missing; expected the number of random draws");
    const long d = r_.integer(s["draws"], "sampling.draws");
    if (d < 1 || d > 1000000)
      r_.fail("sampling.draws", s["draws"],
              fmt::format("{}: expected an integer in [1, 1000000]", d));
    draws = static_cast<std::size_t>(d);
    if (s["seed"]) {
      const long v = r_.integer(s["seed"], "sampling.seed");
      if (v < 0)
        r_.fail("sampling.seed", s["seed"], fmt::format("{}: expected an integer >= 0", v));
      sampling_seed = static_cast<std::uint64_t>(v);
    }
    sampling_ = true;
  }

  const YAML::Node g = root["grid"];
  if (!g) r_.fail("grid", root, "missing; expected the campaign's axes (sensors, kinds, ...)");
  r_.expect_map(g, "grid",
                {"sensors", "kinds", "onsets_s", "durations_s", "seeds", "roads", "speeds_m_s",
                 "modes", "ftc", "parameters", "parameter_combination"});

  // Sensors: all, or a list of names.
  std::vector<SensorId> sensors;
  std::vector<std::string> sensor_names;
  const auto all_sensors = [&] {
    for (int i = 0; i < kNumSensors; ++i) sensors.push_back(static_cast<SensorId>(i));
  };
  if (const YAML::Node s = g["sensors"]) {
    if (s.IsScalar() && s.Scalar() == "all") {
      all_sensors();
    } else {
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
    }
  } else {
    all_sensors();
  }
  for (SensorId s : sensors) sensor_names.emplace_back(to_string(s));

  if (!g["kinds"]) r_.fail("grid.kinds", g, "missing; expected the fault kinds and magnitudes");
  const std::vector<KindSpec> kinds = read_kinds(g["kinds"]);
  // Every sensor needs a magnitude for every kind that has per-group magnitudes.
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

  const auto time_item = [&](double lo, bool open, const char* what) {
    return [this, lo, open, what](const YAML::Node& n, const std::string& p) {
      return number_item(n, p, lo, open, what);
    };
  };
  if (!g["onsets_s"]) r_.fail("grid.onsets_s", g, "missing; expected the fault onset times [s]");
  const Values onsets =
      read_values(g["onsets_s"], "grid.onsets_s", time_item(0.0, false, "a time >= 0"), true);
  // An axis the grid may leave out: its values, or the one value `absent` when it does.
  const auto optional_axis = [&](const std::string& key, const auto& item, bool numeric_range,
                                 const char* absent) {
    if (const YAML::Node n = g[key]) return read_values(n, "grid." + key, item, numeric_range);
    Values one;
    one.items.push_back({absent});
    return one;
  };
  const Values durations = optional_axis(
      "durations_s",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        if (n.IsScalar() && n.Scalar() == "permanent") return {"permanent"};
        return number_item(n, p, 0.0, true, "a duration > 0 or permanent");
      },
      true, "permanent");

  // Axes that are scenario keys: each value is checked as a --set override of the base.
  const auto override_item = [&](const std::string& key) {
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
  };
  const Values seeds = optional_axis(
      "seeds",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const long v = r_.integer(n, p);
        if (v < 0) r_.fail(p, n, fmt::format("{}: expected an integer >= 0", v));
        return {fmt::format("{}", v), static_cast<double>(v)};
      },
      true, "base");
  if (seeds.range && seeds.range->kind != Range::Kind::kIntegers)
    r_.fail("grid.seeds", g["seeds"], "expected a list of seeds or {integers: [lo, hi]}");

  std::vector<RoadChoice> roads;
  std::string roads_where = r_.where("grid", g);
  if (const YAML::Node rs = g["roads"]) {
    roads_where = r_.where("grid.roads", rs);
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
        if (!road.IsMap())
          r_.fail(p + ".road", road, "expected base or a road mapping {kind: ...}");
        c.yaml = emit_flow(road);
        check({{"road", *c.yaml}}, p + ".road", road);
      }
      roads.push_back(std::move(c));
    }
  } else {
    roads.push_back({"base", std::nullopt});
  }
  const Values speeds = optional_axis(
      "speeds_m_s",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const Value v = number_item(n, p, 0.0, true, "a speed > 0 [m/s]");
        return v;
      },
      true, "base");
  const Values modes = optional_axis(
      "modes",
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
  const Values ftcs = optional_axis(
      "ftc",
      [&](const YAML::Node& n, const std::string& p) -> Value {
        const std::string s = r_.text(n, p);
        if (s == "on" || s == "true") return {"on"};
        if (s == "off" || s == "false") return {"off"};
        r_.fail(p, n, fmt::format("'{}' is not allowed; expected off or on", s));
      },
      false, "base");

  std::vector<ParameterAxis> params;
  if (const YAML::Node ps = g["parameters"]) {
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
  }
  bool one_at_a_time = false;
  if (const YAML::Node c = g["parameter_combination"]) {
    if (sampling_)
      r_.fail("grid.parameter_combination", c,
              "only for a grid: with 'sampling:' every parameter is drawn on its own");
    const std::string s = r_.text(c, "grid.parameter_combination");
    if (s == "one_at_a_time") {
      one_at_a_time = true;
    } else if (s != "product") {
      r_.fail("grid.parameter_combination", c,
              fmt::format("'{}' is not allowed; expected product or one_at_a_time", s));
    }
  }

  // --- The plan: computed from a run's index (detail::Expansion), never listed. ---
  auto ex = std::make_shared<detail::Expansion>();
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
  ex->sensors = sensors;
  ex->kinds = kinds;
  ex->onsets = onsets;
  ex->durations = durations;
  ex->seeds = seeds;
  ex->speeds = speeds;
  ex->modes = modes;
  ex->ftcs = ftcs;
  ex->roads = roads;
  ex->params = params;
  ex->sampling = sampling_;
  ex->one_at_a_time = one_at_a_time;
  ex->draws = draws;
  ex->sampling_seed = sampling_seed;
  ex->prepare(limits_);
  plan.expansion = ex;

  // --- The expanded spec, for campaign.json (a JSON object). ---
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
  if (sampling_) {
    j += fmt::format("    \"sampling\": {{\"draws\": {}, \"seed\": {}}},\n", draws, sampling_seed);
  }
  j += "    \"grid\": {\n";
  j += fmt::format("      \"sensors\": {},\n", json_list(sensor_names));
  j += "      \"kinds\": {";
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    j += fmt::format("{}\"{}\": {{", i ? ", " : "", to_string(kinds[i].kind));
    for (std::size_t f = 0; f < kinds[i].fields.size(); ++f) {
      const auto& [field, fv] = kinds[i].fields[f];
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
  j += fmt::format("      \"onsets_s\": {},\n", values_json(onsets));
  j += fmt::format("      \"durations_s\": {},\n", values_json(durations));
  j += fmt::format("      \"seeds\": {},\n", values_json(seeds));
  std::vector<std::string> road_items;
  for (const RoadChoice& c : roads) road_items.push_back(c.name + ": " + c.yaml.value_or("base"));
  j += fmt::format("      \"roads\": {},\n", json_list(road_items));
  j += fmt::format("      \"speeds_m_s\": {},\n", values_json(speeds));
  j += fmt::format("      \"modes\": {},\n", values_json(modes));
  j += fmt::format("      \"ftc\": {},\n", values_json(ftcs));
  j += "      \"parameters\": {";
  for (std::size_t a = 0; a < params.size(); ++a)
    j += fmt::format("{}{}: {}", a ? ", " : "", json_string(params[a].key),
                     values_json(params[a].values));
  j += "},\n";
  j += fmt::format("      \"parameter_combination\": \"{}\"\n", sampling_       ? "drawn"
                                                                : one_at_a_time ? "one_at_a_time"
                                                                                : "product");
  j += "    },\n";
  j += fmt::format("    \"settings\": {},\n", ex->scenarios);
  j += fmt::format("    \"baseline_runs\": {},\n", ex->baselines);
  j += fmt::format("    \"fault_runs\": {}\n", ex->faults);
  j += "  }";
  plan.expanded_json = std::move(j);
  return plan;
}

}  // namespace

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
  return read_guarded(origin, [&] { return SpecReader(origin, base_dir, limits).read(root); });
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
