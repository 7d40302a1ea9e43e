#include "suspftc/sim/fault_bank.hpp"

#include "suspftc/util/masks.hpp"

namespace suspftc {

namespace {
// The kinds that started and ended on each entry of a mask (a sensor's or an actuator's)
// since `last`, as events made by make(index, type, kinds), written to `out`; `last` becomes
// `now`. Returns how many were written (two per entry at most).
template <std::size_t N, class Make>
std::size_t diff(const std::array<std::uint8_t, N>& now, std::array<std::uint8_t, N>& last,
                 SimEvent::Type started_type, SimEvent::Type ended_type, Make make, SimEvent* out) {
  if (same_masks(now, last)) return 0;  // the common case: one compare per sample
  std::size_t n = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const auto started = static_cast<std::uint8_t>(now[i] & ~last[i]);
    const auto ended = static_cast<std::uint8_t>(last[i] & ~now[i]);
    if (started) out[n++] = make(static_cast<int>(i), started_type, started);
    if (ended) out[n++] = make(static_cast<int>(i), ended_type, ended);
  }
  last = now;
  return n;
}
}  // namespace

FaultBank::FaultBank(std::uint64_t scenario_seed, const HydraulicParams& hydraulics)
    : sensors_(scenario_seed), hydraulics_(hydraulics) {}

void FaultBank::clear(std::optional<SensorId> sensor, std::optional<ActuatorId> actuator,
                      double t_s) {
  if (actuator) {
    actuators_.clear(actuator, t_s);
    return;
  }
  sensors_.clear(sensor, t_s);
  if (!sensor) actuators_.clear(std::nullopt, t_s);
}

std::span<const SimEvent> FaultBank::apply_sensors(std::uint64_t step, double t_s, double dt_s,
                                                   State& y) {
  sensors_.apply(t_s, dt_s, y);
  const auto make = [&](int i, SimEvent::Type type, std::uint8_t kinds) {
    return SimEvent{type, step, t_s, {}, static_cast<SensorId>(i), kinds, {}};
  };
  const std::size_t n = diff(sensors_.active(), last_sensors_, SimEvent::Type::kFaultStarted,
                             SimEvent::Type::kFaultEnded, make, events_.data());
  return {events_.data(), n};
}

std::span<const SimEvent> FaultBank::apply_actuators(std::uint64_t step, double t_s, double dt_s,
                                                     ActuatorConditions& conditions) {
  actuators_.apply(t_s, dt_s, conditions);
  const auto make = [&](int c, SimEvent::Type type, std::uint8_t kinds) {
    return SimEvent{type, step, t_s, {}, {}, kinds, {}, 0, static_cast<ActuatorId>(c)};
  };
  const std::size_t n =
      diff(actuators_.active(), last_actuators_, SimEvent::Type::kActuatorFaultStarted,
           SimEvent::Type::kActuatorFaultEnded, make, events_.data());
  return {events_.data(), n};
}

}  // namespace suspftc
