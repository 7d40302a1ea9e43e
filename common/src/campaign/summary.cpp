// summary.md and criticality.csv: the criticality matrix and its evidence, from the rows alone
// (and the spec's settings as campaign.json holds them), so that a merge of shards writes what
// the unsharded run writes.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

#include "internal.hpp"
#include "suspftc/campaign/campaign.hpp"

namespace suspftc::campaign::detail {

double quantile(std::vector<double> v, double q) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

SummaryConfig summary_config(const std::string& campaign_json_text,
                             const std::vector<std::string>& header) {
  SummaryConfig c;
  YAML::Node j;
  try {
    j = YAML::Load(campaign_json_text);
  } catch (const YAML::Exception& e) {
    throw CampaignError(fmt::format("campaign.json: not valid JSON: {}", e.msg));
  }
  const YAML::Node x = j["expanded"];
  const auto text = [](const YAML::Node& n) { return n ? n.as<std::string>() : std::string(); };
  c.name = text(x["name"]);
  c.description = text(x["description"]);
  c.spec = text(x["spec"]);
  c.base_scenario = text(x["base_scenario"]);
  c.code_version = text(j["code_version"]);
  for (const auto& s : x["base_set"]) c.base_set.push_back(s.as<std::string>());
  for (const auto& s : x["degradation"]) c.degradation.push_back(s.as<std::string>());
  c.window_start_s = x["window_s"][0].as<double>();
  c.window_end = x["window_s"][1].as<std::string>();
  c.verdicts.negligible_ratio = x["verdicts"]["negligible_ratio"].as<double>();
  c.verdicts.compensated_ratio = x["verdicts"]["compensated_ratio"].as<double>();
  c.verdicts.critical_passive_fraction = x["verdicts"]["critical_passive_fraction"].as<double>();
  // A plan written before the tyre contact was a choice has none: the default.
  if (x["verdicts"]["airborne_fraction"])
    c.verdicts.airborne_fraction = x["verdicts"]["airborne_fraction"].as<double>();
  if (x["sampling"]) {
    c.sampling = fmt::format("{} random draws (seed {}), each run with every ftc value",
                             x["sampling"]["draws"].as<std::string>(),
                             x["sampling"]["seed"].as<std::string>());
  }
  const auto seed = std::find(header.begin(), header.end(), "seed");
  const auto ref = std::find(header.begin(), header.end(), "reference_row");
  if (seed != header.end() && ref != header.end() && seed < ref)
    c.parameter_keys.assign(seed + 1, ref);
  return c;
}

namespace {

std::string fmt_ratio(double v) {
  if (!std::isfinite(v)) return "-";
  if (v >= 100.0) return fmt::format("{:.0f}", v);
  if (v >= 10.0) return fmt::format("{:.1f}", v);
  return fmt::format("{:.2f}", v);
}

std::string fmt_value(double v) {
  return std::isfinite(v) ? fmt::format("{:.4g}", v) : "-";
}

// A fraction of the window as a percentage ("-": a row from before the metric).
std::string fmt_percent(double v) {
  return std::isfinite(v) ? fmt::format("{:.3g} %", 100.0 * v) : "-";
}

double max_of(double a, double b) {
  if (!std::isfinite(a)) return b;
  if (!std::isfinite(b)) return a;
  return std::max(a, b);
}

// The worst of a group of fault runs, with fault tolerance off and on.
struct Cell {
  std::size_t runs = 0, failed_off = 0, failed_on = 0, off = 0, on = 0;
  double worst_off = kNaN, worst_on = kNaN;
  double passive_off = kNaN, passive_on = kNaN;
  double airborne_off = kNaN, airborne_on = kNaN;  // the largest airborne fraction of a run
  double holding_off = kNaN, holding_on = kNaN;    // the largest tyre load RMS / static load
  std::vector<double> deg_off, deg_on;
  std::size_t worst_row = 0;
  double worst_final = -1.0;
  int worst_metric = -1;
  void add(const Row& r, const std::vector<int>& degradation_metrics) {
    ++runs;
    const bool on_row = r.ftc == "on";
    (on_row ? on : off) += 1;
    if (!r.ok) {
      (on_row ? failed_on : failed_off) += 1;
      return;
    }
    (on_row ? deg_on : deg_off).push_back(r.degradation);
    double& w = on_row ? worst_on : worst_off;
    w = max_of(w, r.degradation);
    double& p = on_row ? passive_on : passive_off;
    p = max_of(p, r.passive_fraction);
    double& air = on_row ? airborne_on : airborne_off;
    air = max_of(air, r.metric[static_cast<int>(Metric::kAirborneFraction)]);
    double& hold = on_row ? holding_on : holding_off;
    hold = max_of(hold, r.tyre_load_rms_over_static);
    if (std::isfinite(r.degradation) && r.degradation > worst_final) {
      worst_final = r.degradation;
      worst_row = r.index;
      for (int m : degradation_metrics)
        if (r.vs_ref[m] == r.degradation) worst_metric = m;
    }
  }
  // The verdict with fault tolerance as the campaign ran it last: on when it ran it.
  std::string verdict(const VerdictThresholds& t) const {
    if (runs == 0) return "-";
    const bool has_on = on > 0;
    const double final_deg = has_on ? worst_on : worst_off;
    const double final_passive = has_on ? passive_on : passive_off;
    const std::size_t final_failed = has_on ? failed_on : failed_off;
    if (final_failed > 0) return "critical";
    if (std::isfinite(final_passive) && final_passive >= t.critical_passive_fraction)
      return "critical";
    const bool off_negligible = off == 0 || (failed_off == 0 && std::isfinite(worst_off) &&
                                             worst_off <= t.negligible_ratio);
    // A run whose wheel left the road for longer than the threshold is not negligible, however
    // its body accelerations compare (NaN: a row from before the metric, no wheel counted).
    const double final_airborne = has_on ? airborne_on : airborne_off;
    const bool on_road = !(final_airborne > t.airborne_fraction) &&
                         (off == 0 || !(airborne_off > t.airborne_fraction));
    if (off_negligible && on_road && std::isfinite(final_deg) && final_deg <= t.negligible_ratio)
      return "negligible";
    if (has_on && off > 0 && !off_negligible && std::isfinite(worst_on) &&
        worst_on <= t.compensated_ratio)
      return "compensated";
    return "degraded";
  }
};

// What every section of the summary reads: the rows split by role, the sensors and kinds the
// campaign has (in the canonical order) and the sensor x kind cells.
struct Facts {
  const SummaryConfig& cfg;
  const std::vector<Row>& rows;
  VerdictThresholds t;
  std::vector<int> deg_metrics;
  std::vector<const Row*> faults, baselines;
  std::vector<std::string> sensors, kinds;
  std::map<std::pair<std::string, std::string>, Cell> cells;
  bool has_on = false, has_off = false;
  std::size_t failed = 0;

  Facts(const SummaryConfig& c, const std::vector<Row>& r) : cfg(c), rows(r), t(c.verdicts) {}

  // A run's parameter point, "base" for the base's.
  std::string param_label(const Row& r) const {
    std::vector<std::string> p;
    for (std::size_t a = 0; a < r.parameters.size() && a < cfg.parameter_keys.size(); ++a)
      if (r.parameters[a] != "base") p.push_back(cfg.parameter_keys[a] + "=" + r.parameters[a]);
    return p.empty() ? std::string("base") : join(p, ", ");
  }
};

Facts facts_of(const SummaryConfig& cfg, const std::vector<Row>& rows) {
  Facts f(cfg, rows);
  for (const auto& name : cfg.degradation) {
    for (int m = 0; m < kNumMetrics; ++m)
      if (kMetricNames[m] == name) f.deg_metrics.push_back(m);
  }
  for (const Row& r : rows) (r.role == "fault" ? f.faults : f.baselines).push_back(&r);

  // Sensors and kinds in the canonical order, those that the campaign has.
  for (auto s : kSensorNames) {
    if (std::any_of(f.faults.begin(), f.faults.end(), [&](const Row* r) { return r->sensor == s; }))
      f.sensors.emplace_back(s);
  }
  for (auto k : kFaultKindNames) {
    if (std::any_of(f.faults.begin(), f.faults.end(), [&](const Row* r) { return r->kind == k; }))
      f.kinds.emplace_back(k);
  }
  for (const Row* r : f.faults) f.cells[{r->sensor, r->kind}].add(*r, f.deg_metrics);
  f.has_on =
      std::any_of(f.faults.begin(), f.faults.end(), [](const Row* r) { return r->ftc == "on"; });
  f.has_off =
      std::any_of(f.faults.begin(), f.faults.end(), [](const Row* r) { return r->ftc != "on"; });

  for (const Row& r : rows) f.failed += r.ok ? 0 : 1;
  return f;
}

// The campaign, its runs and how the verdicts are made.
std::string header_section(const Facts& f) {
  const SummaryConfig& cfg = f.cfg;
  const VerdictThresholds& t = f.t;
  std::string md;
  md += fmt::format("# Campaign `{}`\n\n", cfg.name);
  if (!cfg.description.empty()) md += cfg.description + "\n\n";
  md += fmt::format("- spec: `{}`; base scenario `{}`{}\n", cfg.spec, cfg.base_scenario,
                    cfg.base_set.empty() ? "" : " with `" + join(cfg.base_set, "`, `") + "`");
  md += fmt::format("- runs: {} ({} fault runs, {} baselines){}; {} failed\n", f.rows.size(),
                    f.faults.size(), f.baselines.size(),
                    cfg.sampling.empty() ? "" : "; " + cfg.sampling, f.failed);
  md += fmt::format("- metrics over t in [{}, {}] s\n", cfg.window_start_s,
                    cfg.window_end == "end" ? "end of run" : cfg.window_end);
  md += fmt::format(
      "- degradation of a run: the largest of {} as a ratio to the fault-free run in the same "
      "controller mode (same parameters, road, speed and seed); passive fraction: the same "
      "metrics as a ratio to the passive run\n",
      join(cfg.degradation, ", "));
  md += fmt::format(
      "- verdict of a cell, from its worst run (with FTC on where the campaign runs it): "
      "**critical** if a run failed or the passive fraction reached {}; **negligible** if the "
      "degradation stayed <= {} (FTC off and on) and no wheel was in the air for more than {} "
      "of the window; **compensated** if it exceeded that with FTC "
      "off and stayed <= {} with FTC on; **degraded** otherwise\n",
      t.critical_passive_fraction, t.negligible_ratio, t.airborne_fraction, t.compensated_ratio);
  md += fmt::format("- code: `{}`\n\n", cfg.code_version);
  return md;
}

// The criticality matrix, and criticality.csv (`csv`) beside it.
std::string matrix_section(const Facts& f, std::string& csv) {
  const VerdictThresholds& t = f.t;
  std::string md;
  // The matrix.
  std::map<std::string, int> verdict_count;
  md += "## Criticality matrix\n\n";
  md +=
      fmt::format("Worst degradation in each cell, {}, and its verdict (a blank cell: no run).\n\n",
                  f.has_off && f.has_on ? "FTC off / FTC on"
                  : f.has_on            ? "FTC on"
                                        : "FTC off");
  md += "| sensor |";
  for (const auto& k : f.kinds) md += " " + k + " |";
  md += "\n|---|";
  for (std::size_t i = 0; i < f.kinds.size(); ++i) md += "---|";
  md += "\n";
  csv = "sensor,kind,runs,failed,degradation_ftc_off,degradation_ftc_on,passive_fraction,verdict\n";
  for (const auto& s : f.sensors) {
    md += "| " + s + " |";
    for (const auto& k : f.kinds) {
      const auto it = f.cells.find({s, k});
      if (it == f.cells.end()) {
        md += " |";
        csv += fmt::format("{},{},0,0,,,,\n", s, k);
        continue;
      }
      const Cell& c = it->second;
      const std::string v = c.verdict(t);
      ++verdict_count[v];
      const auto side = [](std::size_t n, std::size_t failed_n, double worst) {
        if (n == 0) return std::string();
        return failed_n > 0 ? std::string("fail") : fmt_ratio(worst);
      };
      std::string nums;
      if (f.has_off) nums = side(c.off, c.failed_off, c.worst_off);
      if (f.has_on) nums += (f.has_off ? " / " : "") + side(c.on, c.failed_on, c.worst_on);
      md += fmt::format(" {} {} |", nums, v == "critical" ? "**critical**" : v);
      const double pf = c.on > 0 ? c.passive_on : c.passive_off;
      const auto num = [](double x) { return std::isfinite(x) ? fmt::format("{}", x) : ""; };
      csv += fmt::format("{},{},{},{},{},{},{},{}\n", s, k, c.runs, c.failed_off + c.failed_on,
                         c.off ? num(c.worst_off) : "", c.on ? num(c.worst_on) : "", num(pf), v);
    }
    md += "\n";
  }
  md += "\n";
  std::vector<std::string> counts;
  for (const char* v : {"negligible", "compensated", "degraded", "critical"})
    counts.push_back(fmt::format("{} {}", v, verdict_count[v]));
  md += "Cells: " + join(counts, ", ") + ".\n\n";
  return md;
}

std::string baselines_section(const Facts& f) {
  std::string md;
  // Baselines.

  md += "## Baselines\n\n";
  md += "Fault-free runs (RMS over the window; the passive run's ratio to itself is 1).\n\n";
  md +=
      "| row | parameters | road | speed | seed | mode | zdd RMS [m/s^2] | thetadd RMS [rad/s^2] "
      "| phidd RMS [rad/s^2] | travel RMS [m] | tyre load RMS [N] | tyre load RMS / static | "
      "airborne | vs passive: zdd, thetadd, phidd |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  const auto m = [](Metric x) { return static_cast<int>(x); };
  for (const Row* r : f.baselines) {
    if (!r->ok) {
      md += fmt::format("| {} | {} | {} | {} | {} | {} | failed: {} | | | | | | | |\n", r->index,
                        f.param_label(*r), r->road, r->speed, r->seed, r->mode, r->error);
      continue;
    }
    md += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {}, {}, {} |\n",
        r->index, f.param_label(*r), r->road, r->speed, r->seed, r->mode,
        fmt_value(r->metric[m(Metric::kZddRms)]), fmt_value(r->metric[m(Metric::kThetaddRms)]),
        fmt_value(r->metric[m(Metric::kPhiddRms)]), fmt_value(r->metric[m(Metric::kTravelRms)]),
        fmt_value(r->metric[m(Metric::kTyreLoadRms)]), fmt_ratio(r->tyre_load_rms_over_static),
        fmt_percent(r->metric[m(Metric::kAirborneFraction)]),
        fmt_ratio(r->vs_passive[m(Metric::kZddRms)]),
        fmt_ratio(r->vs_passive[m(Metric::kThetaddRms)]),
        fmt_ratio(r->vs_passive[m(Metric::kPhiddRms)]));
  }
  md += "\n";
  return md;
}

std::string cells_section(const Facts& f) {
  const VerdictThresholds& t = f.t;
  std::string md;
  // Every cell's spread.
  md += "## Cells\n\n";
  md +=
      "Degradation over each cell's runs (median and maximum); the worst passive fraction; the "
      "metric and the row of the worst run; road holding beside it: the largest tyre load RMS "
      "over its corner's static load (1 or more: the grip comes and goes) and the longest a "
      "wheel was in the air, of the runs with FTC on where the campaign runs it.\n\n";
  md +=
      "| sensor | kind | runs | failed | FTC off: median, max | FTC on: median, max | passive "
      "fraction | worst on | worst row | tyre load RMS / static | airborne | verdict |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : f.sensors) {
    for (const auto& k : f.kinds) {
      const auto it = f.cells.find({s, k});
      if (it == f.cells.end()) continue;
      const Cell& c = it->second;
      const auto spread = [](const std::vector<double>& v, std::size_t n) {
        if (n == 0) return std::string("-");
        return fmt::format("{}, {}", fmt_ratio(quantile(v, 0.5)), fmt_ratio(quantile(v, 1.0)));
      };
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", s, k,
                        c.runs, c.failed_off + c.failed_on, spread(c.deg_off, c.off),
                        spread(c.deg_on, c.on), fmt_ratio(c.on > 0 ? c.passive_on : c.passive_off),
                        c.worst_metric >= 0 ? std::string(kMetricNames[c.worst_metric]) : "-",
                        c.worst_final >= 0 ? fmt::format("{}", c.worst_row) : "-",
                        fmt_ratio(c.on > 0 ? c.holding_on : c.holding_off),
                        fmt_percent(c.on > 0 ? c.airborne_on : c.airborne_off), c.verdict(t));
    }
  }
  md += "\n";
  return md;
}

std::string axes_section(const Facts& f) {
  const SummaryConfig& cfg = f.cfg;
  const VerdictThresholds& t = f.t;
  std::string md;
  // Axes other than sensor and kind that take more than one value among the fault runs.
  struct Axis {
    std::string name;
    std::function<std::string(const Row&)> value;
  };
  std::vector<Axis> axes = {{"magnitude", [](const Row& r) { return r.kind + " " + r.magnitude; }},
                            {"onset_s", [](const Row& r) { return r.onset; }},
                            {"duration_s", [](const Row& r) { return r.duration; }},
                            {"seed", [](const Row& r) { return r.seed; }},
                            {"road", [](const Row& r) { return r.road; }},
                            {"speed_m_s", [](const Row& r) { return r.speed; }},
                            {"mode", [](const Row& r) { return r.mode; }}};
  // Parameters: the points themselves; and each key's marginal when points combine keys (one
  // at a time, a key's "base" would lump together the variations of every other key).
  bool combined = false;
  for (const Row* r : f.faults) {
    combined = combined || std::count_if(r->parameters.begin(), r->parameters.end(),
                                         [](const std::string& v) { return v != "base"; }) > 1;
  }
  if (!cfg.parameter_keys.empty())
    axes.push_back({"parameter point", [&](const Row& r) { return f.param_label(r); }});
  for (std::size_t a = 0; combined && a < cfg.parameter_keys.size(); ++a) {
    axes.push_back({cfg.parameter_keys[a], [a](const Row& r) {
                      return a < r.parameters.size() ? r.parameters[a] : std::string();
                    }});
  }
  constexpr std::size_t kMaxAxisValues = 40;  // a drawn axis has a value per run: no table
  std::string by_axis;
  for (const Axis& ax : axes) {
    std::vector<std::string> order;
    std::map<std::string, Cell> by;
    std::map<std::string, std::set<std::string>> critical_cells;
    for (const Row* r : f.faults) {
      const std::string v = ax.value(*r);
      if (!by.count(v)) order.push_back(v);
      by[v].add(*r, f.deg_metrics);
    }
    if (by.size() < 2 || by.size() > kMaxAxisValues) continue;
    // The magnitude labels differ per sensor group: only a table when some cell has several.
    if (ax.name == "magnitude") {
      std::map<std::pair<std::string, std::string>, std::set<std::string>> mags;
      bool several = false;
      for (const Row* r : f.faults) {
        auto& s = mags[{r->sensor, r->kind}];
        s.insert(r->magnitude);
        several = several || s.size() > 1;
      }
      if (!several) continue;
    }
    // Verdicts per value: of the sensor x kind cells restricted to that value.
    std::map<std::string, std::map<std::pair<std::string, std::string>, Cell>> sub;
    for (const Row* r : f.faults) sub[ax.value(*r)][{r->sensor, r->kind}].add(*r, f.deg_metrics);
    by_axis += fmt::format("### {}\n\n", ax.name);
    by_axis +=
        "| value | runs | failed | worst degradation FTC off | FTC on | worst passive "
        "fraction | cells negligible / compensated / degraded / critical |\n"
        "|---|---|---|---|---|---|---|\n";
    for (const auto& v : order) {
      const Cell& c = by[v];
      std::map<std::string, int> vc;
      for (const auto& [key, cell] : sub[v]) ++vc[cell.verdict(t)];
      by_axis += fmt::format("| {} | {} | {} | {} | {} | {} | {} / {} / {} / {} |\n", v, c.runs,
                             c.failed_off + c.failed_on, c.off ? fmt_ratio(c.worst_off) : "-",
                             c.on ? fmt_ratio(c.worst_on) : "-",
                             fmt_ratio(max_of(c.passive_off, c.passive_on)), vc["negligible"],
                             vc["compensated"], vc["degraded"], vc["critical"]);
    }
    by_axis += "\n";
  }
  if (!by_axis.empty()) md += "## By axis\n\n" + by_axis;
  return md;
}

std::string worst_section(const Facts& f) {
  const auto m = [](Metric x) { return static_cast<int>(x); };
  std::string md;
  // The worst runs.
  std::vector<const Row*> worst;
  for (const Row* r : f.faults)
    if (r->ok && std::isfinite(r->degradation)) worst.push_back(r);
  std::stable_sort(worst.begin(), worst.end(),
                   [](const Row* a, const Row* b) { return a->degradation > b->degradation; });
  if (worst.size() > 15) worst.resize(15);
  if (!worst.empty()) {
    md +=
        "## Worst runs\n\n| row | sensor | kind | magnitude | onset [s] | duration [s] | ftc | "
        "degradation | passive fraction | zdd, thetadd, phidd RMS vs fault-free | tyre load RMS "
        "/ static | airborne |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row* r : worst) {
      md += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {}, {}, {} | {} | {} |\n", r->index,
          r->sensor, r->kind, r->magnitude.empty() ? "-" : r->magnitude, r->onset, r->duration,
          r->ftc, fmt_ratio(r->degradation), fmt_ratio(r->passive_fraction),
          fmt_ratio(r->vs_ref[m(Metric::kZddRms)]), fmt_ratio(r->vs_ref[m(Metric::kThetaddRms)]),
          fmt_ratio(r->vs_ref[m(Metric::kPhiddRms)]), fmt_ratio(r->tyre_load_rms_over_static),
          fmt_percent(r->metric[m(Metric::kAirborneFraction)]));
    }
    md += "\n";
  }
  return md;
}

std::string failed_section(const Facts& f) {
  std::string md;
  if (f.failed > 0) {
    md +=
        "## Failed runs\n\n| row | role | sensor | kind | magnitude | ftc | error |\n"
        "|---|---|---|---|---|---|---|\n";
    for (const Row& r : f.rows) {
      if (r.ok) continue;
      std::string error = r.error;  // a '|' would end the table's cell
      std::replace(error.begin(), error.end(), '|', '/');
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", r.index, r.role, r.sensor, r.kind,
                        r.magnitude.empty() ? "-" : r.magnitude, r.ftc, error);
    }
    md += "\n";
  }
  return md;
}

}  // namespace

void write_summary(const SummaryConfig& cfg, const std::vector<Row>& rows,
                   const std::string& out_dir) {
  const Facts f = facts_of(cfg, rows);
  std::string csv;
  std::string md = header_section(f);
  md += matrix_section(f, csv);
  md += baselines_section(f);
  md += cells_section(f);
  md += axes_section(f);
  md += detection_section(f.faults, f.baselines, f.sensors, f.kinds);
  md += worst_section(f);
  md += failed_section(f);
  namespace fs = std::filesystem;
  for (const auto& [name, text] :
       {std::pair{"summary.md", &md}, std::pair{"criticality.csv", &csv}}) {
    const fs::path p = fs::path(out_dir) / name;
    std::ofstream out(p.string() + ".tmp", std::ios::trunc);
    out << *text;
    out.close();
    if (!out) throw CampaignError(fmt::format("{}: cannot write", p.string()));
    fs::rename(p.string() + ".tmp", p);
  }
}

}  // namespace suspftc::campaign::detail
