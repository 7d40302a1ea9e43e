#pragma once
// Pieces the campaign engine's sources share: runs.csv's columns, a run's outcome, the parsed
// rows the summary is made from, and the summary's configuration. Private to the library.
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "suspftc/campaign/spec.hpp"

namespace suspftc::campaign::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What one simulation gave.
struct Outcome {
  enum class Status { kOk, kError, kStopped } status = Status::kOk;
  std::string error;
  std::int64_t samples = 0;  // samples inside the window
  double max_abs_pressure_pa = 0.0;
  std::array<double, kNumMetrics> metric{};
  double sim_s = 0.0;  // simulated time
  // The fault detector over the whole run (it arms itself at fdi.arm_after_s): how often an
  // alarm was raised (from none), the samples in alarm, when the first alarm came, when the
  // run's own faulty sensor was first isolated, and every sensor it isolated.
  std::int64_t fdi_alarms = 0;
  std::int64_t fdi_alarm_samples = 0;
  double fdi_first_alarm_s = kNaN;
  double fdi_isolation_s = kNaN;
  std::string fdi_isolated;  // "heave;spool_rr", "" for none
  // Road holding: the largest over the corners of the tyre load's RMS deviation (over the
  // window) divided by that corner's static load (1 or more: the wheel's grip comes and goes).
  // Not a metric: the static load differs per corner and with the vehicle's parameters, so
  // only the run can divide by it.
  double tyre_load_rms_over_static = kNaN;
};

// Runs one run's scenario to the end of the window (or of the run), measuring in the window.
Outcome simulate(const Plan& plan, const Run& run, const std::atomic<bool>* stop);

// --- runs.csv ---
std::string csv_field(const std::string& s);                  // quoted when it must be
std::vector<std::string> csv_split(const std::string& line);  // the inverse
std::string csv_header(const Plan& plan);
std::size_t parameter_columns(const Plan& plan);           // the columns that only the plan decides
std::string csv_prefix(const Plan& plan, const Run& run);  // those columns of a run's row
// A whole row; ref and passive are the baselines' outcomes (null: not available).
std::string csv_row(const Plan& plan, const Run& run, const Outcome& out, const Outcome* ref,
                    const Outcome* passive);
// The outcome a finished row records (for the baselines of a resumed campaign).
Outcome outcome_of_row(const std::vector<std::string>& header,
                       const std::vector<std::string>& fields);

// A row as the summary reads it, by column name.
struct Row {
  std::size_t index = 0;
  std::string role, sensor, kind, magnitude, onset, duration, ftc, mode, road, speed, seed;
  std::vector<std::string> parameters;
  std::size_t reference = 0, passive = 0;
  bool ok = false;
  std::string error;
  std::array<double, kNumMetrics> metric{}, vs_ref{}, vs_passive{};
  double degradation = kNaN, passive_fraction = kNaN;
  double sim_s = kNaN;  // simulated time of the run (samples x period)
  std::int64_t fdi_alarms = 0;
  double fdi_first_alarm_s = kNaN, fdi_isolation_s = kNaN;
  std::string fdi_isolated;
  double tyre_load_rms_over_static = kNaN;  // NaN: a row from before the column
};
std::vector<Row> parse_rows(const std::vector<std::string>& header,
                            const std::vector<std::vector<std::string>>& rows);

// What the summary needs besides the rows, read back from campaign.json (so that a merge of
// shards and an unsharded run write the same summary).
struct SummaryConfig {
  std::string name, description, spec, base_scenario, code_version;
  std::vector<std::string> base_set, parameter_keys, degradation;
  double window_start_s = 0.0;
  std::string window_end;  // a number, or "end"
  VerdictThresholds verdicts;
  std::string sampling;  // "" for a grid, else "N draws, seed S"
};
SummaryConfig summary_config(const std::string& campaign_json_text,
                             const std::vector<std::string>& header);

// summary.md and criticality.csv, from the rows in index order.
void write_summary(const SummaryConfig& cfg, const std::vector<Row>& rows,
                   const std::string& out_dir);

// summary.md's fault detection section (summary_detection.cpp), of the fault runs and the
// fault-free runs, over the sensors and kinds the campaign has.
std::string detection_section(const std::vector<const Row*>& faults,
                              const std::vector<const Row*>& baselines,
                              const std::vector<std::string>& sensors,
                              const std::vector<std::string>& kinds);

// The summaries' helpers (summary.cpp): the q-quantile of v, and v's items joined by sep.
double quantile(std::vector<double> v, double q);
std::string join(const std::vector<std::string>& v, const std::string& sep);

// The comparison of two campaign.json texts (compare.cpp), each difference as "what: this in
// here_name, that in there_name"; empty when they are the same campaign. joined: the first 8
// of them, for one error message.
std::vector<std::string> differences(const std::string& here_text, const std::string& there_text,
                                     const std::string& here_name, const std::string& there_name);
std::string joined(const std::vector<std::string>& items);

}  // namespace suspftc::campaign::detail
