#include "suspftc/faults/fault_model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "suspftc/util/names.hpp"
#include "suspftc/util/require.hpp"
#include "suspftc/util/splitmix64.hpp"

namespace suspftc {
namespace {

double gaussian(std::uint64_t& s) {  // Box-Muller, one draw of two uniforms per number
  const double u1 = uniform01(s), u2 = uniform01(s);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

std::optional<FaultKind> fault_kind_from_string(std::string_view name) {
  return from_name<FaultKind>(name, kFaultKindNames);
}

std::string not_a_fault_kind(std::string_view name) {
  return not_one_of(name, "a fault kind", kFaultKindNames);
}

void validate(const FaultSpec& f) {
  require(std::isfinite(f.start_s) && f.start_s >= 0.0, "fault.start_s", f.start_s,
          "a finite time >= 0 s");
  if (f.duration_s) {
    require(std::isfinite(*f.duration_s) && *f.duration_s > 0.0, "fault.duration_s", *f.duration_s,
            "a finite duration > 0 s (omit it for a fault that lasts until cleared)");
  }
  if (f.value) require(std::isfinite(*f.value), "fault.value", *f.value, "a finite number");
  switch (f.kind) {
    case FaultKind::kOffset:
    case FaultKind::kGain:
    case FaultKind::kDrift:
      if (!f.value) {
        throw std::invalid_argument(
            fmt::format("fault.value = (none): required for kind {}", to_string(f.kind)));
      }
      break;
    case FaultKind::kNoise:
      require(std::isfinite(f.sigma) && f.sigma > 0.0, "fault.sigma", f.sigma,
              "a finite standard deviation > 0");
      break;
    case FaultKind::kOutliers:
      require(std::isfinite(f.amplitude) && f.amplitude > 0.0, "fault.amplitude", f.amplitude,
              "a finite spike size > 0");
      require(std::isfinite(f.rate_hz) && f.rate_hz > 0.0, "fault.rate_hz", f.rate_hz,
              "a finite rate > 0 per second");
      break;
    case FaultKind::kBreakdown:
    case FaultKind::kStuck:
      break;
  }
}

std::string describe(const FaultMask& mask) {
  std::string out;
  for (int s = 0; s < kNumSensors; ++s) {
    for (int k = 0; k < kNumFaultKinds; ++k) {
      if (mask[s] & (1u << k)) {
        if (!out.empty()) out += ';';
        out += fmt::format("{}:{}", kSensorNames[s], kFaultKindNames[k]);
      }
    }
  }
  return out.empty() ? "none" : out;
}

FaultModel::FaultModel(std::uint64_t scenario_seed, std::size_t capacity)
    : scenario_seed_(scenario_seed) {
  faults_.reserve(capacity);
}

void FaultModel::add(const FaultSpec& spec) {
  validate(spec);
  // Forget faults that are over, so a long live session does not grow the list: those that
  // ended before this one starts, and those no sample can show any more (cleared before they
  // started, or over before the last sample applied). What is left is what status can show.
  std::erase_if(faults_, [&](const Entry& e) {
    return (e.end_s <= spec.start_s && e.started) || e.end_s <= e.spec.start_s ||
           e.end_s <= applied_s_;
  });
  // A bounded list: the loop stays allocation-free and its cost per sample bounded, however
  // many faults a client sends.
  if (faults_.size() >= faults_.capacity()) {
    throw std::invalid_argument(
        fmt::format("fault.sensor = {}: {} faults are already active or pending; expected a clear "
                    "before adding more",
                    to_string(spec.sensor), faults_.capacity()));
  }
  Entry e{
      spec,
      spec.duration_s ? spec.start_s + *spec.duration_s : std::numeric_limits<double>::infinity(),
      {},
      false,
      0};
  // Each fault's own stream: from its explicit seed, or from the scenario seed and ordinal.
  // Explicit seeds and ordinals are hashed with different tags, so
  // "seed: k" never repeats the stream of the k-th unseeded fault.
  std::uint64_t s = scenario_seed_;
  s ^= next_u64(s) ^ (spec.seed ? 0x5EEDull : 0x0BD1ull);
  std::uint64_t mix = s ^ (spec.seed ? *spec.seed : ++added_);
  e.rng_state = next_u64(mix) ^ next_u64(s);
  faults_.push_back(e);
}

void FaultModel::clear(std::optional<SensorId> sensor, double t_s) {
  for (Entry& e : faults_) {
    if (!sensor || e.spec.sensor == *sensor)
      e.end_s = std::min(e.end_s, std::max(t_s, e.spec.start_s));
  }
  // A fault cleared before it started (its window now empty) acts at no sample: its slot is
  // free at once. It used to be kept until it "ended after having acted", which it never
  // does, and so held a slot that no status showed until every add was refused. A fault
  // that acted and ends at t_s frees its slot at the next add (add() forgets what is over).
  std::erase_if(faults_, [](const Entry& e) { return e.end_s <= e.spec.start_s; });
}

FaultMask FaultModel::in_force(double t_s, double dt_s) const {
  const double eps = 1e-9 * dt_s;  // apply()'s tolerance
  FaultMask m{};
  for (const Entry& e : faults_) {
    if (t_s + eps < e.spec.start_s || t_s + eps >= e.end_s) continue;
    m[static_cast<int>(e.spec.sensor)] |=
        static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
  }
  return m;
}

FaultMask FaultModel::pending(double t_s, double dt_s) const {
  const double eps = 1e-9 * dt_s;  // apply()'s tolerance
  FaultMask m{};
  for (const Entry& e : faults_) {
    if (e.end_s > e.spec.start_s && t_s + eps < e.spec.start_s)
      m[static_cast<int>(e.spec.sensor)] |=
          static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
  }
  return m;
}

void FaultModel::reset() {
  faults_.clear();
  active_.fill(0);
  added_ = 0;
  applied_s_ = -std::numeric_limits<double>::infinity();
}

void FaultModel::apply(double t_s, double dt_s, State& y) {
  active_.fill(0);
  // A half-sample tolerance makes "start at 0.5 s" take effect at the sample t = 0.5 exactly.
  const double eps = 1e-9 * dt_s;
  applied_s_ = t_s + eps;  // a fault that ends by then acts at no later sample
  for (Entry& e : faults_) {
    if (t_s + eps < e.spec.start_s || t_s + eps >= e.end_s) continue;
    const SensorStates st = states_of(e.spec.sensor);
    if (!e.started) {
      for (int j = 0; j < st.count; ++j) e.last_good[j] = y[st.index[j]];
      e.started = true;
    }
    active_[static_cast<int>(e.spec.sensor)] |=
        static_cast<std::uint8_t>(1u << static_cast<int>(e.spec.kind));
    const double v = e.spec.value.value_or(0.0);
    // One outlier decision per sample for the whole sensor (a spike hits the sensor).
    const bool spike =
        e.spec.kind == FaultKind::kOutliers && uniform01(e.rng_state) <= e.spec.rate_hz * dt_s;
    const double spike_sign = spike && (next_u64(e.rng_state) & 1u) ? -1.0 : 1.0;
    for (int j = 0; j < st.count; ++j) {
      double& m = y[st.index[j]];
      switch (e.spec.kind) {
        case FaultKind::kBreakdown:
          m = 0.0;
          break;
        case FaultKind::kStuck:
          m = e.spec.value ? v : e.last_good[j];
          break;
        case FaultKind::kOffset:
          m += v;
          break;
        case FaultKind::kGain:
          m *= v;
          break;
        case FaultKind::kDrift:
          m += v * (t_s - e.spec.start_s);
          break;
        case FaultKind::kNoise:
          m += e.spec.sigma * gaussian(e.rng_state);
          break;
        case FaultKind::kOutliers:
          if (spike) m += spike_sign * e.spec.amplitude;
          break;
      }
    }
  }
}

}  // namespace suspftc
