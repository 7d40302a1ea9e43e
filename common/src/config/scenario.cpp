#include "suspftc/config/scenario.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "suspftc/util/limits.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {

void validate(const Scenario& s) {
  // Bounded, not only positive: 1e-300 was accepted, and a run never ended (limits.hpp).
  require(std::isfinite(s.sample_period_s) && s.sample_period_s >= limits::kMinSamplePeriod_s &&
              s.sample_period_s <= limits::kMaxSamplePeriod_s,
          "sample_period_s", s.sample_period_s,
          fmt::format("a sample period in [{}, {}] s", limits::kMinSamplePeriod_s,
                      limits::kMaxSamplePeriod_s));
  require(limits::sim_time_ok(s.duration_s), "duration_s", s.duration_s,
          fmt::format("a finite time in [0, {}] s (the horizon)", limits::kMaxSimTime_s));
  require_at_least("record_every", s.record_every, 1);
  require(s.watchdog_periods >= 1 && s.watchdog_periods <= 1000, "controller.watchdog_periods",
          s.watchdog_periods, "an integer in [1, 1000] (publish periods)");
  if (!s.initial_state.allFinite())
    throw std::invalid_argument("initial_state: expected finite values");

  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const TimelineEvent& e = s.events[i];
    require(limits::sim_time_ok(e.at_s), fmt::format("events[{}].at_s", i), e.at_s,
            fmt::format("a finite time in [0, {}] s (the horizon)", limits::kMaxSimTime_s));
    if (i > 0 && e.at_s < s.events[i - 1].at_s) {
      throw std::invalid_argument(
          fmt::format("events[{}].at_s = {}: events must be in time order", i, e.at_s));
    }
    if (e.fault && e.actuator_fault) {
      throw std::invalid_argument(fmt::format(
          "events[{}].fault: one fault per event; expected a sensor or an actuator", i));
    }
    try {
      // The fault's own message starts with "fault.<field>": prefix the event's key.
      if (e.fault) validate(*e.fault);
      if (e.actuator_fault) validate(*e.actuator_fault, s.plant.hydraulic);
    } catch (const std::invalid_argument& err) {
      throw std::invalid_argument(fmt::format("events[{}].{}", i, err.what()));
    }
  }
  validate(s.observer);
  validate(s.ftc);
  validate(s.fdi);
  validate(s.solver);
  validate(s.plant);
  validate(s.smc);
  validate(s.sensor_ranges);
  Road(s.road, s.plant.vehicle.wheelbase_m());  // checks the road's own values
}

}  // namespace suspftc
