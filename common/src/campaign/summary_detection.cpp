// summary.md's fault detection section: per sensor x kind, the detector's alarms, isolations
// and delays in the fault runs, and the false alarms of the fault-free runs.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "internal.hpp"

namespace suspftc::campaign::detail {

namespace {

std::string ms(double s) {
  return std::isfinite(s) ? fmt::format("{:.1f}", 1e3 * s) : "-";
}

// Delays [s] as the table shows them [ms]: "median / p95" when they form one group; when they
// fall into groups apart (a gap of more than 20 ms that is also more than 4x the delay below
// it: a detector that either catches a fault in a sample or only once it has grown), each
// group's median and its number of runs, "0.4 x3; 200.0 x3", since one median across the
// groups (100.2) would be a delay no run had. More than three groups: the quantiles.
std::string delays_ms(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return "- / -";
  std::sort(v.begin(), v.end());
  std::vector<std::size_t> starts{0};
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i] - v[i - 1] > 0.020 && v[i] > 4.0 * v[i - 1]) starts.push_back(i);
  }
  if (starts.size() == 1 || starts.size() > 3)
    return fmt::format("{} / {}", ms(quantile(v, 0.5)), ms(quantile(v, 0.95)));
  std::string out;
  for (std::size_t g = 0; g < starts.size(); ++g) {
    const std::size_t end = g + 1 < starts.size() ? starts[g + 1] : v.size();
    const std::vector<double> group(v.begin() + static_cast<std::ptrdiff_t>(starts[g]),
                                    v.begin() + static_cast<std::ptrdiff_t>(end));
    out += fmt::format("{}{} x{}", g ? "; " : "", ms(quantile(group, 0.5)), group.size());
  }
  return out;
}

}  // namespace

// The fault detector's record (runs.csv fdi_* columns): per sensor x kind, how many fault runs
// raised an alarm after the onset, how many isolated the faulty sensor, what else they
// isolated, and the delays; then the false alarms of the fault-free runs per hour of driving.
std::string detection_section(const std::vector<const Row*>& faults,
                              const std::vector<const Row*>& baselines,
                              const std::vector<std::string>& sensors,
                              const std::vector<std::string>& kinds) {
  std::string md =
      "## Fault detection\n\n"
      "The fault detector (`fdi.*`) runs in every run, whichever source the supervisor acts on "
      "(`ftc.source`). A fault run counts as detected when an alarm came at or after the onset "
      "(an alarm before it is a false alarm), and as isolated when the detector isolated the "
      "faulty sensor itself; delays are from the onset: their median / p95, or, where they fall "
      "into groups far apart, each group's median x its runs.\n\n"
      "| sensor | kind | runs | detected | alarm before onset | isolated | also isolated | "
      "detection delay median / p95 [ms] | isolation delay median / p95 [ms] |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  bool any = false;
  for (const auto& sensor : sensors) {
    for (const auto& kind : kinds) {
      std::size_t runs = 0, detected = 0, early = 0, isolated = 0;
      std::vector<double> detection, isolation;
      std::set<std::string> others;
      for (const Row* r : faults) {
        if (r->sensor != sensor || r->kind != kind || !r->ok) continue;
        ++runs;
        const double onset = std::strtod(r->onset.c_str(), nullptr);
        const double eps = 1e-9;
        if (std::isfinite(r->fdi_first_alarm_s)) {
          if (r->fdi_first_alarm_s < onset - eps) {
            ++early;
          } else {
            ++detected;
            detection.push_back(r->fdi_first_alarm_s - onset);
          }
        }
        if (std::isfinite(r->fdi_isolation_s)) {
          ++isolated;
          isolation.push_back(r->fdi_isolation_s - onset);
        }
        std::size_t from = 0;
        while (from <= r->fdi_isolated.size() && !r->fdi_isolated.empty()) {
          const std::size_t to = std::min(r->fdi_isolated.find(';', from), r->fdi_isolated.size());
          const std::string name = r->fdi_isolated.substr(from, to - from);
          if (name != sensor) others.insert(name);
          from = to + 1;
        }
      }
      if (runs == 0) continue;
      any = true;
      std::vector<std::string> other(others.begin(), others.end());
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", sensor, kind, runs,
                        detected, early, isolated, other.empty() ? "-" : join(other, ", "),
                        delays_ms(detection), delays_ms(isolation));
    }
  }
  if (!any) return "";
  double hours = 0.0;
  std::int64_t alarms = 0;
  std::size_t runs = 0;
  for (const Row* r : baselines) {
    if (r->role != "fault_free" || !r->ok || !std::isfinite(r->sim_s)) continue;
    ++runs;
    hours += r->sim_s / 3600.0;
    alarms += r->fdi_alarms;
  }
  if (runs > 0) {
    md += fmt::format(
        "\nFault-free driving: {} alarms in {} runs, {:.3g} h simulated: {} per hour.\n", alarms,
        runs, hours,
        hours > 0.0 ? fmt::format("{:.3g}", static_cast<double>(alarms) / hours) : "-");
  }
  return md + "\n";
}

}  // namespace suspftc::campaign::detail
