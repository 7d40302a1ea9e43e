#include "expansion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <stdexcept>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/util/splitmix64.hpp"

namespace suspftc::campaign::detail {

// splitmix64: each draw has its own stream, seeded by (sampling seed, draw index), so a draw
// does not depend on how many numbers the draws before it used.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() { return next_u64(state); }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
};

namespace {

// Sampled numbers keep four significant digits: runs.csv stays readable, and the value a run
// used is exactly the one its row shows.
double four_digits(double x) {
  return std::stod(fmt::format("{:.4g}", x));
}

}  // namespace

void Expansion::prepare(const PlanLimits& limits) {
  if (sampling) {
    prepare_sampling(limits);
  } else {
    prepare_grid(limits);
  }
  check_up_front();
}

Run Expansion::run(std::size_t i) const {
  if (i >= size()) throw std::out_of_range(fmt::format("run {}: the plan has {} runs", i, size()));
  return i < baselines ? baseline_run(i) : fault_run(i);
}

std::pair<std::size_t, std::size_t> Expansion::baselines_of(std::size_t i) const {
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

std::size_t Expansion::mul(std::size_t a, std::size_t b) {
  std::size_t r = 0;
  return __builtin_mul_overflow(a, b, &r) ? std::numeric_limits<std::size_t>::max() : r;
}

std::size_t Expansion::add(std::size_t a, std::size_t b) {
  std::size_t r = 0;
  return __builtin_add_overflow(a, b, &r) ? std::numeric_limits<std::size_t>::max() : r;
}

void Expansion::refuse_too_many(const PlanLimits& limits, std::size_t runs,
                                const std::string& how) const {
  if (runs <= limits.max_runs) return;
  const bool overflow = runs == std::numeric_limits<std::size_t>::max();
  throw ScenarioError(fmt::format(
      "{}: the plan expands to {} runs ({}): more than the limit of {} runs; expected fewer "
      "axis values, or a larger limit (suspsim campaign --max-runs N)",
      spec_origin, overflow ? std::string("more than 1.8e19") : fmt::format("{}", runs), how,
      limits.max_runs));
}

void Expansion::prepare_grid(const PlanLimits& limits) {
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

ControllerMode Expansion::run_mode(const std::string& text) const {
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

void Expansion::prepare_sampling(const PlanLimits& limits) {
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

void Expansion::check_up_front() const {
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

void Expansion::check_onset(const Value& onset, const Scenario& s) const {
  if (!(onset.number < s.duration_s)) {
    throw ScenarioError(
        fmt::format("{}: grid.onsets_s: {} s is not before the end of the run ({} s)", onsets.where,
                    onset.number, s.duration_s));
  }
}

std::string Expansion::key_text(const Point& p) {
  std::string key = fmt::format("{}\n{}\n{}\n{}", p.road, p.speed, p.seed, p.params.size());
  for (const auto& v : p.params) key += "\n" + v;
  return key;
}

std::size_t Expansion::key_of_baseline(std::size_t i) const {
  if (!sampling) return grid_active_ ? i / 2 : i;
  return static_cast<std::size_t>(std::upper_bound(key_row_.begin(), key_row_.end(), i) -
                                  key_row_.begin()) -
         1;
}

std::size_t Expansion::first_row(std::size_t key) const {
  return sampling ? key_row_[key] : (grid_active_ ? 2 * key : key);
}

std::size_t Expansion::passive_row(std::size_t key) const {
  return first_row(key) + (has_active(key) ? 1 : 0);
}

Point Expansion::point_of_key(std::size_t key) const {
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

Run Expansion::baseline_run(std::size_t i) const {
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

Value Expansion::draw(const Values& v, Rng& rng) {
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

Expansion::Drawn Expansion::draw_at(std::size_t d) const {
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

Expansion::Drawn Expansion::grid_at(std::size_t p) const {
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

std::vector<std::pair<std::string, Value>> Expansion::chosen_of(const Block& b,
                                                                std::size_t combo) const {
  const KindSpec& k = kinds[b.kind];
  std::vector<std::pair<std::string, Value>> chosen(k.fields.size());
  for (std::size_t f = k.fields.size(); f-- > 0;) {  // the last field innermost
    const auto& items = k.fields[f].second.for_sensor(sensors[b.sensor])->items;
    chosen[f] = {k.fields[f].first, items[combo % b.radix[f]]};
    combo /= b.radix[f];
  }
  return chosen;
}

FaultSpec Expansion::make_fault(const Block& b, std::size_t combo, const Value& onset,
                                const Value& duration, std::string& label) const {
  return make_fault(sensors[b.sensor], kinds[b.kind], chosen_of(b, combo), onset, duration, label);
}

FaultSpec Expansion::make_fault(SensorId sensor, const KindSpec& k,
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

Run Expansion::fault_run(std::size_t i) const {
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

void Expansion::labels(Run& run, const Point& p, const Scenario& s) const {
  run.parameters = p.params;
  run.road = roads[p.road].name;
  run.speed = p.speed;
  run.seed = fmt::format("{}", s.seed);
  run.mode = std::string(to_string(s.initial_mode));
  run.ftc = s.ftc.enabled ? "on" : "off";
}

std::vector<Override> Expansion::overrides_of(const Point& p, const std::string& mode,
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

std::string Expansion::describe_point(const Point& p) const {
  std::string s;
  for (std::size_t a = 0; a < params.size(); ++a)
    if (p.params[a] != "base") s += fmt::format("{}={}, ", params[a].key, p.params[a]);
  s += fmt::format("road {}, speed {}, seed {}", roads[p.road].name, p.speed, p.seed);
  return s;
}

std::shared_ptr<const Setting> Expansion::setting_for(const Point& p, const std::string& mode,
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
    throw ScenarioError(
        fmt::format("{}: window_s: [{}, {}] does not fit the runs of {} s (point {})", window_where,
                    window_start_s, window_end_s ? fmt::format("{}", *window_end_s) : "end",
                    duration, describe_point(p)));
  }
  std::lock_guard lock(mu_);
  if (cache_.size() >= kCacheSize) cache_.clear();  // bounded: the runs near in index share
  return cache_.emplace(key, std::move(st)).first->second;
}

}  // namespace suspftc::campaign::detail
