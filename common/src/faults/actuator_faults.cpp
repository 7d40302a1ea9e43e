#include "suspftc/faults/actuator_faults.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "suspftc/faults/sensors.hpp"
#include "suspftc/util/names.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

// A leakage this large drains the chamber in 10 us: that is a bypass (the kind says so), and
// it would make the pressure equation stiffer than any explicit step can follow.
constexpr double kMaxLeakagePerS = 1e5;

}  // namespace

std::optional<ActuatorId> actuator_from_string(std::string_view name) {
  return from_name<ActuatorId>(name, kActuatorNames);
}

std::optional<ActuatorId> actuator_from_corner(std::string_view name) {
  return from_name<ActuatorId>(name, kCornerNames);
}

std::string not_an_actuator(std::string_view name) {
  return not_one_of(name, "an actuator", kActuatorNames);
}

std::string not_an_actuator_corner(std::string_view name) {
  return not_one_of(name, "an actuator corner", kCornerNames);
}

std::optional<ActuatorFaultKind> actuator_fault_kind_from_string(std::string_view name) {
  return from_name<ActuatorFaultKind>(name, kActuatorFaultKindNames);
}

std::string not_an_actuator_fault_kind(std::string_view name) {
  return not_one_of(name, "an actuator fault kind", kActuatorFaultKindNames);
}

void validate(const ActuatorFaultSpec& f, const HydraulicParams& h) {
  require(std::isfinite(f.start_s) && f.start_s >= 0.0, "fault.start_s", f.start_s,
          "a finite time >= 0 s");
  if (f.duration_s) {
    require(std::isfinite(*f.duration_s) && *f.duration_s > 0.0, "fault.duration_s", *f.duration_s,
            "a finite duration > 0 s (omit it for a fault that lasts until cleared)");
  }
  const auto required = [&](std::string_view what) {
    if (!f.value) {
      throw std::invalid_argument(
          fmt::format("fault.value = (none): required for kind {}; {}", to_string(f.kind), what));
    }
  };
  switch (f.kind) {
    case ActuatorFaultKind::kStuckSpool:
      if (f.value) {
        require(std::isfinite(*f.value) && std::abs(*f.value) <= h.spool_stroke_m, "fault.value",
                *f.value,
                fmt::format("a spool position [m] within the stroke +-{} (omit it to freeze the "
                            "spool where it is)",
                            h.spool_stroke_m));
      }
      break;
    case ActuatorFaultKind::kLeakage:
      required("expected a leakage coefficient [1/s] added to beta");
      require(std::isfinite(*f.value) && *f.value > 0.0 && *f.value <= kMaxLeakagePerS,
              "fault.value", *f.value,
              "a leakage coefficient [1/s] in (0, 1e5], added to beta (a larger one is a bypass)");
      break;
    case ActuatorFaultKind::kSupplyLoss:
      required("expected the fraction of the supply pressure left, in [0, 1]");
      require(std::isfinite(*f.value) && *f.value >= 0.0 && *f.value <= 1.0, "fault.value",
              *f.value, "the fraction of the supply pressure left, in [0, 1]");
      break;
    case ActuatorFaultKind::kGainLoss:
      required("expected the fraction of the valve's flow gain left, in [0, 1]");
      require(std::isfinite(*f.value) && *f.value >= 0.0 && *f.value <= 1.0, "fault.value",
              *f.value, "the fraction of the valve's flow gain left, in [0, 1]");
      break;
    case ActuatorFaultKind::kBypass:
      if (f.value) {
        throw std::invalid_argument(
            fmt::format("fault.value = {}: kind bypass takes no value; expected none", *f.value));
      }
      break;
  }
}

std::string describe(const ActuatorFaultMask& mask) {
  std::string out;
  for (int a = 0; a < kNumActuators; ++a) {
    for (int k = 0; k < kNumActuatorFaultKinds; ++k) {
      if (mask[a] & (1u << k)) {
        if (!out.empty()) out += ';';
        out += fmt::format("{}:{}", kActuatorNames[a], kActuatorFaultKindNames[k]);
      }
    }
  }
  return out.empty() ? "none" : out;
}

std::string describe_faults(const FaultMask& sensors, const ActuatorFaultMask& actuators) {
  const bool no_actuator =
      std::all_of(actuators.begin(), actuators.end(), [](std::uint8_t m) { return m == 0; });
  if (no_actuator) return describe(sensors);  // exactly the text of the sensor faults alone
  const std::string a = describe(actuators);
  const std::string s = describe(sensors);
  return s == "none" ? a : s + ";" + a;
}

ActuatorFaultModel::ActuatorFaultModel(std::size_t capacity) {
  faults_.reserve(capacity);
}

void ActuatorFaultModel::add(const ActuatorFaultSpec& spec, const HydraulicParams& hydraulics) {
  validate(spec, hydraulics);
  // Forget faults that no sample can show any more: over by the time this one starts after
  // having begun (the last sample applied reached their start), or cleared before they
  // started. Not by the new fault's start alone: a pending fault that ends before a later
  // one starts has still to act.
  std::erase_if(faults_, [&](const Entry& e) {
    return e.end_s <= e.spec.start_s || e.end_s <= applied_s_ ||
           (e.end_s <= spec.start_s && e.spec.start_s <= applied_s_);
  });
  if (faults_.size() >= faults_.capacity()) {
    throw std::invalid_argument(fmt::format(
        "fault.actuator = {}: {} actuator faults are already active or pending; expected a "
        "clear before adding more",
        to_string(spec.actuator), faults_.capacity()));
  }
  faults_.push_back({spec, spec.duration_s ? spec.start_s + *spec.duration_s
                                           : std::numeric_limits<double>::infinity()});
}

void ActuatorFaultModel::clear(std::optional<ActuatorId> actuator, double t_s) {
  for (Entry& e : faults_) {
    if (!actuator || e.spec.actuator == *actuator)
      e.end_s = std::min(e.end_s, std::max(t_s, e.spec.start_s));
  }
  // A fault cleared before it started (its window now empty) acts at no sample: its slot is
  // free at once; one that acted and ends at t_s frees it at the next add.
  std::erase_if(faults_, [](const Entry& e) { return e.end_s <= e.spec.start_s; });
}

ActuatorFaultMask ActuatorFaultModel::in_force(double t_s, double dt_s) const {
  const double eps = 1e-9 * dt_s;  // apply()'s tolerance
  ActuatorFaultMask m{};
  for (const Entry& e : faults_) {
    if (t_s + eps < e.spec.start_s || t_s + eps >= e.end_s) continue;
    m[corner_of(e.spec.actuator)] |= static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
  }
  return m;
}

ActuatorFaultMask ActuatorFaultModel::pending(double t_s, double dt_s) const {
  const double eps = 1e-9 * dt_s;  // apply()'s tolerance
  ActuatorFaultMask m{};
  for (const Entry& e : faults_) {
    if (e.end_s > e.spec.start_s && t_s + eps < e.spec.start_s)
      m[corner_of(e.spec.actuator)] |=
          static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
  }
  return m;
}

void ActuatorFaultModel::reset() {
  faults_.clear();
  active_.fill(0);
  applied_s_ = -std::numeric_limits<double>::infinity();
}

void ActuatorFaultModel::apply(double t_s, double dt_s, ActuatorConditions& conditions) {
  active_.fill(0);
  conditions.fill(ActuatorCondition{});
  // The sensor faults' half-sample tolerance: "start at 0.5 s" acts at the sample t = 0.5.
  const double eps = 1e-9 * dt_s;
  applied_s_ = t_s + eps;  // a fault that ends by then acts at no later sample
  for (const Entry& e : faults_) {
    if (t_s + eps < e.spec.start_s || t_s + eps >= e.end_s) continue;
    const int c = corner_of(e.spec.actuator);
    active_[c] |= static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
    ActuatorCondition& a = conditions[c];
    const double v = e.spec.value.value_or(0.0);
    switch (e.spec.kind) {
      case ActuatorFaultKind::kStuckSpool:
        a.spool_stuck = true;
        a.stuck_at_target = e.spec.value.has_value();
        a.stuck_spool_m = v;
        break;
      case ActuatorFaultKind::kLeakage:
        a.added_leakage_per_s += v;
        break;
      case ActuatorFaultKind::kSupplyLoss:
        a.supply_scale *= v;
        break;
      case ActuatorFaultKind::kGainLoss:
        a.flow_gain_scale *= v;
        break;
      case ActuatorFaultKind::kBypass:
        a.bypassed = true;
        break;
    }
  }
}

}  // namespace suspftc
