// The commands of susp inject, clear, mode and ftc built from their arguments, checked here
// before any round trip so a typo is heard at once; and the one text of a server's answer.
// susp's command line and susp web's page both come through these, so the two cannot
// accept different things.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <stdexcept>

#include "susp.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/limits.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::cli {
namespace {

// --at: a sim time in seconds or 'now'. nullopt: 'now'.
Decoded<std::optional<double>> parse_at(const std::string& at) {
  if (at == "now") return std::optional<double>{};
  try {
    std::size_t used = 0;
    const double start_s = std::stod(at, &used);
    if (used == at.size() && std::isfinite(start_s)) {
      // The server refuses it too; said here, before anything is sent.
      if (start_s > limits::kMaxSimTime_s) {
        return Malformed{
            fmt::format("--at {}: expected a sim time of at most {} s (the horizon) or 'now'", at,
                        limits::kMaxSimTime_s)};
      }
      return std::optional<double>{start_s};
    }
  } catch (const std::exception&) {
  }
  return Malformed{fmt::format("--at {}: expected a sim time in seconds or 'now'", at)};
}

// Each option of a sensor fault applies to some kinds: one given to another kind is refused,
// naming the kinds it applies to, and one a kind needs is said to be missing (a default of 0
// once reached the server as "fault.sigma = 0", a value the user never typed). sigma, rate
// and amplitude are 0 when not given (0 is no valid value for any of them).
std::optional<std::string> kind_options_problem(FaultKind kind, const FaultArgs& a) {
  struct Rule {
    const char* option;
    bool given;
    std::initializer_list<FaultKind> applies, needs;
    const char* what;
  };
  using K = FaultKind;
  const Rule rules[] = {
      {"--value",
       a.value.has_value(),
       {K::kStuck, K::kOffset, K::kGain, K::kDrift},
       {K::kOffset, K::kGain, K::kDrift},
       "the offset, the gain, the drift rate or the stuck value"},
      {"--sigma", a.sigma != 0, {K::kNoise}, {K::kNoise}, "the noise's standard deviation"},
      {"--amplitude", a.amplitude != 0, {K::kOutliers}, {K::kOutliers}, "the outliers' size"},
      {"--rate", a.rate != 0, {K::kOutliers}, {K::kOutliers}, "outliers per second"},
      {"--seed", a.seed.has_value(), {K::kNoise, K::kOutliers}, {}, "the random stream's seed"},
  };
  auto names = [](std::initializer_list<FaultKind> kinds) {
    std::string out;
    for (FaultKind k : kinds) out += (out.empty() ? "" : ", ") + std::string(to_string(k));
    return out;
  };
  auto has = [](std::initializer_list<FaultKind> kinds, FaultKind k) {
    return std::find(kinds.begin(), kinds.end(), k) != kinds.end();
  };
  for (const Rule& r : rules) {
    if (r.given && !has(r.applies, kind)) {
      return fmt::format("{}: does not apply to --kind {}; it is {} for --kind {}", r.option,
                         to_string(kind), r.what, names(r.applies));
    }
    if (!r.given && has(r.needs, kind)) {
      return fmt::format("{}: missing; --kind {} needs it ({})", r.option, to_string(kind), r.what);
    }
  }
  return std::nullopt;
}

}  // namespace

Decoded<Command> inject_command(const FaultArgs& a) {
  if (!a.sensor.empty() && !a.actuator.empty()) {
    return Malformed{"inject: give --sensor NAME or --actuator CORNER, not both"};
  }
  const auto at = parse_at(a.at);
  if (!a.actuator.empty()) {
    // An actuator fault: the corner and an actuator fault kind, a value and a duration.
    const auto actuator_id = actuator_from_corner(a.actuator);
    if (!actuator_id) return Malformed{"--actuator: " + not_an_actuator_corner(a.actuator)};
    const auto kind_id = actuator_fault_kind_from_string(a.kind);
    if (!kind_id) return Malformed{"--kind: " + not_an_actuator_fault_kind(a.kind)};
    if (a.sigma != 0 || a.rate != 0 || a.amplitude != 0 || a.seed) {
      return Malformed{
          "--sigma, --rate, --amplitude and --seed are for sensor faults; an actuator fault "
          "takes --value and --for"};
    }
    if (!at) return Malformed{at.error()};
    InjectActuatorFault f;
    f.spec.actuator = *actuator_id;
    f.spec.kind = *kind_id;
    f.spec.value = a.value;
    f.spec.duration_s = a.duration;
    f.start_now = !at->has_value();
    if (!f.start_now) f.spec.start_s = **at;
    return Command{f};
  }
  if (a.sensor.empty()) return Malformed{"inject: give --sensor NAME or --actuator CORNER"};
  const auto sensor_id = sensor_from_string(a.sensor);
  if (!sensor_id) return Malformed{"--sensor: " + not_a_sensor(a.sensor)};
  const auto kind_id = fault_kind_from_string(a.kind);
  if (!kind_id) return Malformed{"--kind: " + not_a_fault_kind(a.kind)};
  if (!at) return Malformed{at.error()};
  if (const auto problem = kind_options_problem(*kind_id, a)) return Malformed{*problem};
  InjectFault f;
  f.spec.sensor = *sensor_id;
  f.spec.kind = *kind_id;
  f.spec.value = a.value;
  f.spec.sigma = a.sigma;
  f.spec.rate_hz = a.rate;
  f.spec.amplitude = a.amplitude;
  f.spec.duration_s = a.duration;
  f.spec.seed = a.seed;
  f.start_now = !at->has_value();
  if (!f.start_now) f.spec.start_s = **at;
  return Command{f};
}

Decoded<Command> clear_command(const ClearArgs& a) {
  if ((a.all ? 1 : 0) + (a.sensor.empty() ? 0 : 1) + (a.actuator.empty() ? 0 : 1) != 1) {
    return Malformed{"clear: give either --sensor NAME or --all (or --actuator CORNER)"};
  }
  ClearFault f;
  if (!a.actuator.empty()) {
    f.actuator = actuator_from_corner(a.actuator);
    if (!f.actuator) return Malformed{"--actuator: " + not_an_actuator_corner(a.actuator)};
  } else if (!a.all) {
    f.sensor = sensor_from_string(a.sensor);
    if (!f.sensor) return Malformed{"--sensor: " + not_a_sensor(a.sensor)};
  }
  return Command{f};
}

Decoded<Command> mode_command(std::string_view mode) {
  const auto m = mode_from_string(mode);
  if (!m) return Malformed{"mode: " + not_a_mode(mode)};
  return Command{SetMode{*m}};
}

Decoded<Command> ftc_command(std::string_view state, std::optional<double> delay_s,
                             std::string_view source) {
  if (state != "on" && state != "off") {
    return Malformed{fmt::format("ftc: '{}' is not a state; expected one of: on, off", state)};
  }
  if (delay_s && !(std::isfinite(*delay_s) && *delay_s >= 0)) {
    return Malformed{fmt::format("--delay = {}: expected a detection delay >= 0 s", *delay_s)};
  }
  // On, the supervisor acts on the fault detector unless told otherwise; off, the
  // source stays as it is.
  std::optional<FtcSource> ftc_source;
  if (source.empty() && state == "on") {
    ftc_source = FtcSource::kDetector;
  } else if (source == "truth") {
    ftc_source = FtcSource::kTruth;
  } else if (source == "detector") {
    ftc_source = FtcSource::kDetector;
  } else if (!source.empty()) {
    return Malformed{fmt::format(
        "--source: '{}' is not an ftc source; expected one of: truth, detector", source)};
  }
  return Command{SetFtc{state == "on", delay_s, ftc_source}};
}

std::string ack_json(const CommandResult& r, double sample_period_s) {
  return fmt::format(
      R"({{"accepted": {}, "reason": "{}", "effect_step": {}, "effect_time_s": {}}})",
      r.accepted ? "true" : "false", json_escape(r.reason), r.effect_step,
      sim_time_text(r.effect_time_s, sample_period_s));
}

}  // namespace suspftc::cli
