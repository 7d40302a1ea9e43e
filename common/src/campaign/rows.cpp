// One run of a campaign and its row of runs.csv.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <stdexcept>

#include "internal.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc::campaign::detail {

Outcome simulate(const Plan& plan, const Run& run, const std::atomic<bool>* stop) {
  Outcome out;
  std::optional<Simulation> sim;
  try {
    sim.emplace(scenario_of(plan, run));
  } catch (const std::exception& e) {
    out.status = Outcome::Status::kError;
    out.error = e.what();
    return out;
  }
  const Scenario& s = sim->scenario();
  const double ts = s.sample_period_s;
  const double end_s = std::min(s.duration_s, plan.window_end_s.value_or(s.duration_s));
  const std::uint64_t n = sim->steps_for(end_s);
  const double t0 = plan.window_start_s - 1e-9 * ts;
  const double t1 = end_s + 1e-9 * ts;
  const Plant& plant = sim->plant();

  // Sums of squares and peaks in the window: the three body accelerations, each corner's
  // travel z_s - z_u and tyre load variation (Sample::tyre_load_n: k_u (z_r - z_u) with the
  // linear tyre, the same squared and in magnitude as k_u (z_u - z_r) to the bit), and the
  // samples each wheel spent in the air.
  Vector3 acc_sq = Vector3::Zero(), acc_peak = Vector3::Zero();
  Vector4 travel_sq = Vector4::Zero(), travel_peak = Vector4::Zero();
  Vector4 tyre_sq = Vector4::Zero(), tyre_peak = Vector4::Zero();
  std::array<std::int64_t, kNumCorners> airborne{};
  std::int64_t count = 0;
  std::uint16_t last_alarms = 0;
  FaultMask isolated{};
  const int faulty = run.fault ? static_cast<int>(run.fault->sensor) : -1;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& x = sim->begin_step();
    if (x.fdi.alarms != 0) {
      ++out.fdi_alarm_samples;
      if (last_alarms == 0) ++out.fdi_alarms;
      if (std::isnan(out.fdi_first_alarm_s)) out.fdi_first_alarm_s = x.t_s;
    }
    last_alarms = x.fdi.alarms;
    for (int i = 0; i < kNumSensors; ++i) isolated[i] |= x.fdi.isolated[i];
    if (faulty >= 0 && x.fdi.isolated[faulty] && std::isnan(out.fdi_isolation_s))
      out.fdi_isolation_s = x.t_s;
    if (x.t_s >= t0 && x.t_s <= t1) {
      const Vector3 a(x.accel.heave_m_s2, x.accel.pitch_rad_s2, x.accel.roll_rad_s2);
      acc_sq += a.cwiseAbs2();
      acc_peak = acc_peak.cwiseMax(a.cwiseAbs());
      const CornerKinematics kin = plant.corner_kinematics(BodyPose::from_state(x.x));
      for (int i = 0; i < kNumCorners; ++i) {
        const double zu = x.x[idx::unsprung_height(i)];
        const double travel = kin.body_height_m[i] - zu;
        const double tyre = x.tyre_load_n[i];
        if (x.airborne & (1u << i)) ++airborne[static_cast<std::size_t>(i)];
        travel_sq[i] += travel * travel;
        travel_peak[i] = std::max(travel_peak[i], std::abs(travel));
        tyre_sq[i] += tyre * tyre;
        tyre_peak[i] = std::max(tyre_peak[i], std::abs(tyre));
      }
      ++count;
    }
    if (k == n) break;
    const AdvanceResult r = sim->finish_step();
    if (!r.ok) {
      out.status = Outcome::Status::kError;
      out.error = fmt::format("solver failure at t = {} s (step {}): {}", sim->time_s(),
                              sim->step_index(), r.message.data());
      out.sim_s = sim->time_s();
      return out;
    }
    // A stop request drops the run within ~0.1 s of simulated time.
    if (stop && (k & 1023) == 1023 && stop->load(std::memory_order_relaxed)) {
      out.status = Outcome::Status::kStopped;
      return out;
    }
  }
  out.sim_s = sim->time_s();
  out.samples = count;
  for (int i = 0; i < kNumSensors; ++i) {
    if (!isolated[i]) continue;
    if (!out.fdi_isolated.empty()) out.fdi_isolated += ';';
    out.fdi_isolated += kSensorNames[i];
  }
  out.max_abs_pressure_pa = sim->run_stats().max_abs_pressure_pa;
  if (count == 0) {
    out.status = Outcome::Status::kError;
    out.error = "no sample inside the metrics window";
    return out;
  }
  const double inv = 1.0 / static_cast<double>(count);
  auto& m = out.metric;
  m[static_cast<int>(Metric::kZddRms)] = std::sqrt(acc_sq[0] * inv);
  m[static_cast<int>(Metric::kZddPeak)] = acc_peak[0];
  m[static_cast<int>(Metric::kThetaddRms)] = std::sqrt(acc_sq[1] * inv);
  m[static_cast<int>(Metric::kThetaddPeak)] = acc_peak[1];
  m[static_cast<int>(Metric::kPhiddRms)] = std::sqrt(acc_sq[2] * inv);
  m[static_cast<int>(Metric::kPhiddPeak)] = acc_peak[2];
  m[static_cast<int>(Metric::kTravelRms)] = std::sqrt(travel_sq.maxCoeff() * inv);
  m[static_cast<int>(Metric::kTravelPeak)] = travel_peak.maxCoeff();
  m[static_cast<int>(Metric::kTyreLoadRms)] = std::sqrt(tyre_sq.sum() * inv / kNumCorners);
  m[static_cast<int>(Metric::kTyreLoadPeak)] = tyre_peak.maxCoeff();
  m[static_cast<int>(Metric::kAirborneFraction)] =
      static_cast<double>(*std::max_element(airborne.begin(), airborne.end())) * inv;
  const Vector4 static_n = plant.static_wheel_load_n();
  out.tyre_load_rms_over_static = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    out.tyre_load_rms_over_static =
        std::max(out.tyre_load_rms_over_static, std::sqrt(tyre_sq[i] * inv) / static_n[i]);
  }
  return out;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return q + "\"";
}

std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

namespace {

const char* const kLeading[] = {"index", "role",      "sensor",    "kind",    "magnitude",  "value",
                                "sigma", "amplitude", "rate_hz",   "onset_s", "duration_s", "ftc",
                                "mode",  "road",      "speed_m_s", "seed"};

std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{}", v) : std::string();
}

double parse_num(const std::string& s) {
  if (s.empty()) return kNaN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return (end && *end == '\0') ? v : kNaN;
}

// A count column; 0 when empty (a failed run's row, or a row from before the column).
std::int64_t parse_count(const std::string& s) {
  const double v = parse_num(s);
  return std::isfinite(v) && v >= 0.0 ? static_cast<std::int64_t>(v) : 0;
}

}  // namespace

std::size_t parameter_columns(const Plan& plan) {
  return std::size(kLeading) + plan.parameter_keys.size() + 2;
}

std::string csv_header(const Plan& plan) {
  std::vector<std::string> cols(std::begin(kLeading), std::end(kLeading));
  for (const auto& k : plan.parameter_keys) cols.push_back(k);
  for (const char* c :
       {"reference_row", "passive_row", "status", "error", "samples", "max_abs_pressure_pa"})
    cols.emplace_back(c);
  for (auto m : kMetricNames) cols.emplace_back(m);
  for (auto m : kMetricNames) cols.push_back(std::string(m) + "_vs_ref");
  for (auto m : kMetricNames) cols.push_back(std::string(m) + "_vs_passive");
  cols.emplace_back("degradation");
  cols.emplace_back("passive_fraction");
  for (const char* c : {"sim_s", "fdi_alarms", "fdi_alarm_samples", "fdi_first_alarm_s",
                        "fdi_isolation_s", "fdi_isolated", "tyre_load_rms_over_static"})
    cols.emplace_back(c);
  std::string line;
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (i) line += ',';
    line += csv_field(cols[i]);
  }
  return line;
}

std::string csv_prefix(const Plan& plan, const Run& run) {
  std::vector<std::string> f;
  f.push_back(fmt::format("{}", run.index));
  f.emplace_back(to_string(run.role));
  if (run.fault) {
    const FaultSpec& x = *run.fault;
    f.emplace_back(to_string(x.sensor));
    f.emplace_back(to_string(x.kind));
    f.push_back(run.magnitude);
    f.push_back(x.value ? num(*x.value) : "");
    f.push_back(x.kind == FaultKind::kNoise ? num(x.sigma) : "");
    f.push_back(x.kind == FaultKind::kOutliers ? num(x.amplitude) : "");
    f.push_back(x.kind == FaultKind::kOutliers ? num(x.rate_hz) : "");
    f.push_back(num(x.start_s));
    f.push_back(x.duration_s ? num(*x.duration_s) : "permanent");
  } else {
    for (const char* v : {"none", "none", "", "", "", "", "", "", ""}) f.emplace_back(v);
  }
  f.push_back(run.ftc);
  f.push_back(run.mode);
  f.push_back(run.road);
  f.push_back(run.speed);
  f.push_back(run.seed);
  for (const auto& p : run.parameters) f.push_back(p);
  f.push_back(fmt::format("{}", run.reference));
  f.push_back(fmt::format("{}", run.passive));
  (void)plan;
  std::string line;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (i) line += ',';
    line += csv_field(f[i]);
  }
  return line;
}

std::string csv_row(const Plan& plan, const Run& run, const Outcome& out, const Outcome* ref,
                    const Outcome* passive) {
  std::string line = csv_prefix(plan, run);
  const bool ok = out.status == Outcome::Status::kOk;
  const auto field = [&line](const std::string& f) {
    line += ',';
    line += f;
  };
  field(ok ? "ok" : "error");
  field(ok ? std::string() : csv_field(out.error));
  field(ok ? fmt::format("{}", out.samples) : std::string());
  field(ok ? num(out.max_abs_pressure_pa) : std::string());
  for (int m = 0; m < kNumMetrics; ++m) field(ok ? num(out.metric[m]) : std::string());
  const auto usable = [](const Outcome* o) { return o && o->status == Outcome::Status::kOk; };
  // The degradation and the passive fraction: the largest ratio among the spec's metrics.
  std::array<double, 2> worst = {kNaN, kNaN};
  const std::array<const Outcome*, 2> bases = {ref, passive};
  for (std::size_t b = 0; b < bases.size(); ++b) {
    for (int m = 0; m < kNumMetrics; ++m) {
      double ratio = kNaN;
      if (ok && usable(bases[b]) && bases[b]->metric[m] > 0.0)
        ratio = out.metric[m] / bases[b]->metric[m];
      field(num(ratio));
      const bool counts = std::find(plan.degradation.begin(), plan.degradation.end(),
                                    static_cast<Metric>(m)) != plan.degradation.end();
      if (counts && std::isfinite(ratio))
        worst[b] = std::isfinite(worst[b]) ? std::max(worst[b], ratio) : ratio;
    }
  }
  field(num(worst[0]));
  field(num(worst[1]));
  field(ok ? num(out.sim_s) : std::string());
  field(ok ? fmt::format("{}", out.fdi_alarms) : std::string());
  field(ok ? fmt::format("{}", out.fdi_alarm_samples) : std::string());
  field(ok ? num(out.fdi_first_alarm_s) : std::string());
  field(ok ? num(out.fdi_isolation_s) : std::string());
  field(ok ? csv_field(out.fdi_isolated) : std::string());
  field(ok ? num(out.tyre_load_rms_over_static) : std::string());
  return line;
}

Outcome outcome_of_row(const std::vector<std::string>& header,
                       const std::vector<std::string>& fields) {
  std::map<std::string, std::string> by;
  for (std::size_t i = 0; i < header.size() && i < fields.size(); ++i) by[header[i]] = fields[i];
  Outcome o;
  if (by["status"] != "ok") {
    o.status = Outcome::Status::kError;
    o.error = by["error"];
    return o;
  }
  o.samples = static_cast<std::int64_t>(parse_num(by["samples"]));
  o.max_abs_pressure_pa = parse_num(by["max_abs_pressure_pa"]);
  for (int m = 0; m < kNumMetrics; ++m) o.metric[m] = parse_num(by[std::string(kMetricNames[m])]);
  o.sim_s = parse_num(by["sim_s"]);
  o.fdi_alarms = parse_count(by["fdi_alarms"]);
  o.fdi_alarm_samples = parse_count(by["fdi_alarm_samples"]);
  o.fdi_first_alarm_s = parse_num(by["fdi_first_alarm_s"]);
  o.fdi_isolation_s = parse_num(by["fdi_isolation_s"]);
  o.fdi_isolated = by["fdi_isolated"];
  o.tyre_load_rms_over_static = parse_num(by["tyre_load_rms_over_static"]);
  return o;
}

std::vector<Row> parse_rows(const std::vector<std::string>& header,
                            const std::vector<std::vector<std::string>>& rows) {
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  const auto at = [&](const std::vector<std::string>& f, const std::string& name) {
    const auto it = col.find(name);
    return it == col.end() || it->second >= f.size() ? std::string() : f[it->second];
  };
  // The parameter columns stand between "seed" and "reference_row".
  const std::size_t first_param = col.at("seed") + 1, end_param = col.at("reference_row");
  std::vector<Row> out;
  out.reserve(rows.size());
  for (const auto& f : rows) {
    Row r;
    r.index = static_cast<std::size_t>(std::stoull(at(f, "index")));
    r.role = at(f, "role");
    r.sensor = at(f, "sensor");
    r.kind = at(f, "kind");
    r.magnitude = at(f, "magnitude");
    r.onset = at(f, "onset_s");
    r.duration = at(f, "duration_s");
    r.ftc = at(f, "ftc");
    r.mode = at(f, "mode");
    r.road = at(f, "road");
    r.speed = at(f, "speed_m_s");
    r.seed = at(f, "seed");
    for (std::size_t i = first_param; i < end_param && i < f.size(); ++i)
      r.parameters.push_back(f[i]);
    r.reference = static_cast<std::size_t>(std::stoull(at(f, "reference_row")));
    r.passive = static_cast<std::size_t>(std::stoull(at(f, "passive_row")));
    r.ok = at(f, "status") == "ok";
    r.error = at(f, "error");
    for (int m = 0; m < kNumMetrics; ++m) {
      const std::string name(kMetricNames[m]);
      r.metric[m] = parse_num(at(f, name));
      r.vs_ref[m] = parse_num(at(f, name + "_vs_ref"));
      r.vs_passive[m] = parse_num(at(f, name + "_vs_passive"));
    }
    r.degradation = parse_num(at(f, "degradation"));
    r.passive_fraction = parse_num(at(f, "passive_fraction"));
    r.sim_s = parse_num(at(f, "sim_s"));
    r.fdi_alarms = parse_count(at(f, "fdi_alarms"));
    r.fdi_first_alarm_s = parse_num(at(f, "fdi_first_alarm_s"));
    r.fdi_isolation_s = parse_num(at(f, "fdi_isolation_s"));
    r.fdi_isolated = at(f, "fdi_isolated");
    r.tyre_load_rms_over_static = parse_num(at(f, "tyre_load_rms_over_static"));
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace suspftc::campaign::detail
