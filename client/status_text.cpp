// The server's status as susp prints it: one vehicle's, and the fleet's table.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "susp.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::cli {
namespace {
bool by_vehicle_id(const ServerStatus& a, const ServerStatus& b) {
  return a.vehicle_id < b.vehicle_id;
}

// The detector's residuals against their thresholds (|r| / threshold, 1 at it), a residual in
// alarm marked '*': "heave 0.0001, pitch 0.0002, ..., spool_rr 1.7e+02*, ...".
std::string residuals_text(const FdiStatus& f) {
  std::string out;
  for (int r = 0; r < kNumResiduals; ++r) {
    if (r) out += ", ";
    out += describe_residual(f, r);
  }
  return out;
}

// {"heave": 0.0001, ...}; a residual that is no number is null.
std::string residuals_json(const FdiStatus& f) {
  std::string out = "{";
  for (int r = 0; r < kNumResiduals; ++r) {
    const double v = f.residual[r];
    out += fmt::format("{}\"{}\": {}", r ? ", " : "", kResidualNames[r],
                       std::isfinite(v) ? fmt::format("{}", v) : "null");
  }
  return out + "}";
}
}  // namespace

std::string tyres_text(const ServerStatus& s) {
  std::string out;
  if (s.tyre_contact == TyreContact::kLinear) {
    out = "tyres linear (the paper's: no wheel leaves)";
  } else {
    out = "tyres unilateral; airborne ";
    for (int c = 0; c < kNumCorners; ++c)
      out += fmt::format("{}{} {:.3g} %", c ? ", " : "", kCornerNames[c],
                         100.0 * s.airborne_fraction[c]);
  }
  // Road holding beside comfort: the figures suspd's summary ends with, so far.
  out += "; load RMS / static";
  for (int c = 0; c < kNumCorners; ++c)
    out += fmt::format(" {} {:.2f}", kCornerNames[c], s.tyre_load_rms_over_static[c]);
  out += "; travel peak / stroke";
  for (int c = 0; c < kNumCorners; ++c)
    out += fmt::format(" {} {:.2f}", kCornerNames[c], s.travel_peak_over_stroke[c]);
  return out;
}

namespace {

// {"fr": x, "fl": x, "rr": x, "rl": x}
std::string corners_json(const std::array<double, kNumCorners>& v) {
  std::string out = "{";
  for (int c = 0; c < kNumCorners; ++c)
    out += fmt::format("{}\"{}\": {}", c ? ", " : "", kCornerNames[c], v[c]);
  return out + "}";
}
// "; pending: heave:breakdown (starting later)", or "" when none is pending.
std::string pending_text(const ServerStatus& s) {
  const std::string p = describe_faults(s.pending_faults, s.pending_actuator_faults);
  return p == "none" ? "" : fmt::format("; pending: {} (starting later)", p);
}
}  // namespace

std::string status_text(const ServerStatus& s, bool json) {
  const std::string t = sample_instant(s.step, s.sample_period_s);
  if (json) {
    return fmt::format(
        R"({{"vehicle": "{}", "pace": "{}", "rtf_target": {}, "rtf_measured": {}, "paused": {}, "halted": {}, "step": {}, "sim_time_s": {}, "sample_period_s": {}, "mode": "{}", "ftc_enabled": {}, "ftc_source": "{}", "detection_delay_s": {}, "ftc": "{}", "faults": "{}", "pending_faults": "{}", "overruns": {}, "late_samples": {}, "solver_steps": {}, "solver_failures": {}, "commands_accepted": {}, "commands_rejected": {}, "controller_fallbacks": {}, "watchdog_trips": {}, "external_controller": "{}", "state_readers": {}, "server_host": "{}", "server_pid": {}, "server_claimed_unix_ns": {}, "fdi": "{}", "fdi_alarms": "{}", "residuals": {}, "tyre_contact": "{}", "airborne_fraction": {}, "tyre_load_rms_over_static": {}, "travel_peak_over_stroke": {}}})",
        json_escape(s.vehicle_id), to_string(s.pace), s.rtf_target, s.rtf_measured,
        s.paused ? "true" : "false", s.halted ? "true" : "false", s.step, t, s.sample_period_s,
        to_string(s.mode), s.ftc_enabled ? "true" : "false", to_string(s.ftc_source),
        s.detection_delay_s, to_string(s.ftc_action), describe_faults(s.faults, s.actuator_faults),
        describe_faults(s.pending_faults, s.pending_actuator_faults), s.overruns, s.late_samples,
        s.solver_steps, s.solver_failures, s.commands_accepted, s.commands_rejected,
        s.controller_fallbacks, s.watchdog_trips, json_escape(s.external_controller),
        s.state_readers, json_escape(s.server.host), s.server.pid, s.server.claimed_unix_ns,
        describe(s.fdi), describe_alarms(s.fdi.alarms), residuals_json(s.fdi),
        to_string(s.tyre_contact), corners_json(s.airborne_fraction),
        corners_json(s.tyre_load_rms_over_static), corners_json(s.travel_peak_over_stroke));
  }
  return fmt::format(
      "vehicle {}: {} at t = {} s (step {}, Ts = {} s)\n"
      "  pace {}{}, measured RTF {:.2f}; overruns {}, late samples {}\n"
      "  mode {}{}; ftc {} (source {}, delay {} s): {}\n"
      "  faults: {}{}\n"
      "  fault detector: {}; |r| / threshold: {}\n"
      "  solver: {} steps, {} failures; commands: {} accepted, {} rejected; controller "
      "fallbacks {} (watchdog {})\n"
      "  {}\n"
      "  server: {}\n",
      s.vehicle_id, s.halted ? "HALTED (reset to continue)" : (s.paused ? "paused" : "running"), t,
      s.step, s.sample_period_s, to_string(s.pace),
      s.rtf_target > 0 ? fmt::format(" x{}", s.rtf_target) : "", s.rtf_measured, s.overruns,
      s.late_samples, to_string(s.mode),
      s.external_controller.empty() ? "" : fmt::format(" (driven by '{}')", s.external_controller),
      s.ftc_enabled ? "on" : "off", to_string(s.ftc_source), s.detection_delay_s,
      to_string(s.ftc_action), describe_faults(s.faults, s.actuator_faults), pending_text(s),
      describe(s.fdi), residuals_text(s.fdi), s.solver_steps, s.solver_failures,
      s.commands_accepted, s.commands_rejected, s.controller_fallbacks, s.watchdog_trips,
      tyres_text(s), describe(s.server));
}

std::vector<std::string> fleet_lines(std::vector<ServerStatus> all) {
  std::sort(all.begin(), all.end(), by_vehicle_id);
  std::vector<std::vector<std::string>> rows{
      {"vehicle", "host", "pid", "state", "t [s]", "pace", "RTF", "mode", "ftc", "faults"}};
  for (const ServerStatus& s : all) {
    const std::string state = s.halted ? "HALTED" : (s.paused ? "paused" : "running");
    rows.push_back({s.vehicle_id, s.server.host, std::to_string(s.server.pid), state,
                    sample_instant(s.step, s.sample_period_s), std::string(to_string(s.pace)),
                    fmt::format("{:.2f}", s.rtf_measured), std::string(to_string(s.mode)),
                    s.ftc_enabled ? std::string(to_string(s.ftc_action)) : "off",
                    describe_faults(s.faults, s.actuator_faults)});
  }
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  std::vector<std::string> out;
  for (const auto& r : rows) {
    std::string line;
    for (std::size_t c = 0; c < r.size(); ++c)
      line += c + 1 < r.size() ? fmt::format("{:<{}}  ", r[c], width[c]) : r[c];
    out.push_back(line);
  }
  return out;
}

std::string status_table(std::vector<ServerStatus> all, bool json) {
  if (json) {
    std::sort(all.begin(), all.end(), by_vehicle_id);
    std::string out = "[";
    for (std::size_t i = 0; i < all.size(); ++i)
      out += (i ? ",\n " : "") + status_text(all[i], true);
    return out + "]\n";
  }
  std::string out;
  for (const std::string& line : fleet_lines(std::move(all))) out += line + "\n";
  return out;
}

}  // namespace suspftc::cli
