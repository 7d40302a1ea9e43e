// The one fault path (sim/fault_bank.hpp): what a clear ends (a "clear all" ends the
// actuators' faults too), the started and ended events of both fault models, and the same run
// whether the faults come from the scenario's timeline (Simulation) or as commands (World).
#include <gtest/gtest.h>

#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/model/parameters.hpp"
#include "suspftc/service/world.hpp"
#include "suspftc/sim/fault_bank.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

constexpr double kTs = 0.01;

FaultSpec sensor_fault(SensorId sensor, FaultKind kind, double start_s, double value = 0.0) {
  FaultSpec f;
  f.sensor = sensor;
  f.kind = kind;
  f.start_s = start_s;
  if (kind != FaultKind::kBreakdown) f.value = value;
  return f;
}

ActuatorFaultSpec actuator_fault(ActuatorId actuator, ActuatorFaultKind kind, double start_s) {
  ActuatorFaultSpec f;
  f.actuator = actuator;
  f.kind = kind;
  f.start_s = start_s;
  return f;
}

// One sample of the bank at step k: both models applied, their events in the loop's order.
std::vector<SimEvent> sample(FaultBank& bank, std::uint64_t k) {
  State y = State::Zero();
  ActuatorConditions conditions{};
  std::vector<SimEvent> events;
  for (const SimEvent& e : bank.apply_sensors(k, static_cast<double>(k) * kTs, kTs, y))
    events.push_back(e);
  for (const SimEvent& e : bank.apply_actuators(k, static_cast<double>(k) * kTs, kTs, conditions))
    events.push_back(e);
  return events;
}

TEST(FaultBank, ClearAllEndsTheActuatorsFaultsToo) {
  FaultBank bank(1, HydraulicParams{});
  bank.add(sensor_fault(SensorId::kHeave, FaultKind::kBreakdown, 0.0));
  bank.add(actuator_fault(ActuatorId::kRr, ActuatorFaultKind::kBypass, 0.0));
  sample(bank, 0);
  ASSERT_NE(bank.sensors_active()[0], 0u);
  ASSERT_NE(bank.actuators_active()[2], 0u);
  bank.clear(std::nullopt, std::nullopt, 1 * kTs);
  const std::vector<SimEvent> ended = sample(bank, 1);
  EXPECT_EQ(bank.sensors_active(), FaultMask{});
  EXPECT_EQ(bank.actuators_active(), ActuatorFaultMask{}) << "a clear all left an actuator failing";
  ASSERT_EQ(ended.size(), 2u);
  EXPECT_EQ(ended[0].type, SimEvent::Type::kFaultEnded);
  EXPECT_EQ(ended[1].type, SimEvent::Type::kActuatorFaultEnded);
}

TEST(FaultBank, AClearOfOneSensorOrOneActuatorLeavesTheOthers) {
  FaultBank bank(1, HydraulicParams{});
  bank.add(sensor_fault(SensorId::kHeave, FaultKind::kBreakdown, 0.0));
  bank.add(sensor_fault(SensorId::kPitch, FaultKind::kOffset, 0.0, 0.01));
  bank.add(actuator_fault(ActuatorId::kRr, ActuatorFaultKind::kBypass, 0.0));
  bank.add(actuator_fault(ActuatorId::kFl, ActuatorFaultKind::kBypass, 0.0));
  sample(bank, 0);
  bank.clear(SensorId::kHeave, std::nullopt, 1 * kTs);
  sample(bank, 1);
  EXPECT_EQ(bank.sensors_active()[static_cast<int>(SensorId::kHeave)], 0u);
  EXPECT_NE(bank.sensors_active()[static_cast<int>(SensorId::kPitch)], 0u);
  EXPECT_NE(bank.actuators_active()[2], 0u) << "a sensor's clear ended an actuator's fault";
  EXPECT_NE(bank.actuators_active()[1], 0u);
  // An actuator named: that actuator's faults alone, even with a sensor named beside it.
  bank.clear(SensorId::kPitch, ActuatorId::kRr, 2 * kTs);
  sample(bank, 2);
  EXPECT_EQ(bank.actuators_active()[2], 0u);
  EXPECT_NE(bank.actuators_active()[1], 0u);
  EXPECT_NE(bank.sensors_active()[static_cast<int>(SensorId::kPitch)], 0u);
}

TEST(FaultBank, EventsSayWhichKindsStartedAndEndedWhereAndWhen) {
  FaultBank bank(1, HydraulicParams{});
  bank.add(sensor_fault(SensorId::kRoll, FaultKind::kOffset, 2 * kTs, 0.01));
  FaultSpec gain = sensor_fault(SensorId::kRoll, FaultKind::kGain, 2 * kTs, 2.0);
  gain.duration_s = 2 * kTs;  // ends at sample 4
  bank.add(gain);
  ActuatorFaultSpec leak = actuator_fault(ActuatorId::kRl, ActuatorFaultKind::kLeakage, 3 * kTs);
  leak.value = 1.0;
  bank.add(leak);
  EXPECT_TRUE(sample(bank, 0).empty());
  EXPECT_TRUE(sample(bank, 1).empty());
  const std::vector<SimEvent> at2 = sample(bank, 2);
  ASSERT_EQ(at2.size(), 1u);
  EXPECT_EQ(at2[0].type, SimEvent::Type::kFaultStarted);
  EXPECT_EQ(at2[0].step, 2u);
  EXPECT_EQ(at2[0].t_s, 2 * kTs);
  EXPECT_EQ(at2[0].sensor, SensorId::kRoll);
  EXPECT_EQ(at2[0].kinds, (1u << static_cast<int>(FaultKind::kOffset)) |
                              (1u << static_cast<int>(FaultKind::kGain)));
  const std::vector<SimEvent> at3 = sample(bank, 3);
  ASSERT_EQ(at3.size(), 1u);
  EXPECT_EQ(at3[0].type, SimEvent::Type::kActuatorFaultStarted);
  EXPECT_EQ(at3[0].actuator, ActuatorId::kRl);
  EXPECT_EQ(at3[0].kinds, 1u << static_cast<int>(ActuatorFaultKind::kLeakage));
  const std::vector<SimEvent> at4 = sample(bank, 4);
  ASSERT_EQ(at4.size(), 1u);
  EXPECT_EQ(at4[0].type, SimEvent::Type::kFaultEnded);
  EXPECT_EQ(at4[0].kinds, 1u << static_cast<int>(FaultKind::kGain)) << "only the gain ended";
  EXPECT_TRUE(sample(bank, 5).empty()) << "nothing changed: no event";
}

// The same faults, once on the scenario's timeline and once as commands at the same samples:
// the same samples, bit for bit, and the same events.
TEST(FaultBank, TheTimelineAndTheWorldsCommandsGiveTheSameRun) {
  const std::string base =
      "sample_period_s: 0.001\n"
      "controller: {mode: smc}\n"
      "ftc: {enabled: true, source: truth}\n"
      "initial_state: {wheels_on_road: true}\n";
  const Scenario timeline =
      parse_scenario(base +
                         "events:\n"
                         "  - {at_s: 0.02, fault: {sensor: heave, kind: breakdown}}\n"
                         "  - {at_s: 0.03, fault: {actuator: rr, kind: bypass}}\n"
                         "  - {at_s: 0.04, fault: {sensor: roll, kind: noise, sigma: 0.001}}\n"
                         "  - {at_s: 0.06, clear: all}\n"
                         "  - {at_s: 0.07, fault: {actuator: fl, kind: leakage, value: 2}}\n"
                         "  - {at_s: 0.08, clear: actuator_fl}\n",
                     "timeline.yaml");
  Simulation sim(timeline);
  World world(parse_scenario(base, "commands.yaml"), Pace::kFast, 1.0);
  const auto inject = [](FaultSpec f) { return InjectFault{f, true}; };
  FaultSpec noise = sensor_fault(SensorId::kRoll, FaultKind::kNoise, 0.0);
  noise.sigma = 0.001;
  ActuatorFaultSpec leak = actuator_fault(ActuatorId::kFl, ActuatorFaultKind::kLeakage, 0.0);
  leak.value = 2.0;
  std::size_t sensor_events = 0, actuator_events = 0;
  for (std::uint64_t k = 0; k < 100; ++k) {
    CommandResult r{true, ""};
    if (k == 20)
      r = world.apply(inject(sensor_fault(SensorId::kHeave, FaultKind::kBreakdown, 0.0)));
    if (k == 30)
      r = world.apply(InjectActuatorFault{
          actuator_fault(ActuatorId::kRr, ActuatorFaultKind::kBypass, 0.0), true});
    if (k == 40) r = world.apply(inject(noise));
    if (k == 60) r = world.apply(ClearFault{});
    if (k == 70) r = world.apply(InjectActuatorFault{leak, true});
    if (k == 80) r = world.apply(ClearFault{std::nullopt, ActuatorId::kFl});
    ASSERT_TRUE(r.accepted) << r.reason;
    const Sample& a = sim.begin_step();
    const Sample& b = world.begin_step();
    ASSERT_EQ(a.faults, b.faults) << "at sample " << k;
    ASSERT_EQ(a.actuator_faults, b.actuator_faults) << "at sample " << k;
    ASSERT_TRUE(a.y == b.y) << "the readings differ at sample " << k;
    ASSERT_TRUE(a.x == b.x) << "the state differs at sample " << k;
    ASSERT_TRUE(a.ftc == b.ftc) << "at sample " << k;
    const auto ea = sim.events();
    const auto eb = world.sim().events();
    ASSERT_EQ(ea.size(), eb.size()) << "at sample " << k;
    for (std::size_t i = 0; i < ea.size(); ++i) {
      EXPECT_EQ(describe(ea[i]), describe(eb[i])) << "at sample " << k;
      sensor_events +=
          ea[i].type == SimEvent::Type::kFaultStarted || ea[i].type == SimEvent::Type::kFaultEnded;
      actuator_events += ea[i].type == SimEvent::Type::kActuatorFaultStarted ||
                         ea[i].type == SimEvent::Type::kActuatorFaultEnded;
    }
    ASSERT_TRUE(sim.finish_step().ok);
    ASSERT_TRUE(world.finish_step().ok);
  }
  // Heave and roll started and ended (4); rr's bypass started and ended at the clear all,
  // fl's leakage started and ended (4): the clear all ended the actuator's fault on both paths.
  EXPECT_EQ(sensor_events, 4u);
  EXPECT_EQ(actuator_events, 4u);
}

}  // namespace
}  // namespace suspftc
