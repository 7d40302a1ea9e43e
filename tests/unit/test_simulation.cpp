// The sampled loop's guards: no accepted command may halt the vehicle. A corrupt reading is
// clipped to its sensor's range, an external command beyond the actuator is clipped to it
// (counted, one event), a non-finite one is refused with the last input held (one event).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

Scenario paper_active() {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml");
}

std::vector<SimEvent> events_of(const Simulation& sim, SimEvent::Type type) {
  std::vector<SimEvent> out;
  for (const SimEvent& e : sim.events()) {
    if (e.type == type) out.push_back(e);
  }
  return out;
}

TEST(NoHalt, TheIssuesSpoolOffsetOf1e308LeavesTheCarRunning) {
  Scenario s = paper_active();
  s.ftc.enabled = true;
  s.ftc.source = FtcSource::kTruth;  // acts at the onset's sample (the detector, 5 samples later)
  Simulation sim(s);
  const std::uint64_t onset = 5000, end = 20000;  // 0.5 s, then 1.5 s of the fault
  FaultSpec f;
  f.sensor = SensorId::kSpoolRr;
  f.kind = FaultKind::kOffset;
  f.value = 1e308;
  f.start_s = 0.5;
  sim.add_fault(f);
  const HydraulicParams& h = s.plant.hydraulic;
  for (std::uint64_t k = 0; k <= end; ++k) {
    const Sample& x = sim.begin_step();
    ASSERT_TRUE(x.x.allFinite() && x.y.allFinite() && x.servo_input_m.allFinite()) << k;
    if (k >= onset) {
      ASSERT_EQ(x.y[idx::spool_position(2)], 0.015) << k;  // the LVDT's limit
      ASSERT_EQ(x.saturated_sensors, 1u << static_cast<int>(SensorId::kSpoolRr)) << k;
      // The supervisor (ground truth here) gives the controller the spool model instead.
      ASSERT_EQ(x.ftc.action, FtcAction::kCompensated) << k;
      ASSERT_EQ(x.ftc.substituted, 1u << static_cast<int>(SensorId::kSpoolRr)) << k;
    }
    ASSERT_LE(std::abs(x.x[idx::spool_position(2)]), 1.001 * h.spool_stroke_m) << k;
    if (k < end) {
      ASSERT_TRUE(sim.finish_step().ok) << "halted at step " << k;
    }
  }
  EXPECT_EQ(sim.step_index(), end);
}

class External : public ::testing::Test {
 protected:
  External() : sim_(make()) {}
  static Scenario make() {
    Scenario s = paper_active();
    s.initial_mode = ControllerMode::kExternal;
    return s;
  }
  // One sample answered with `c` (or refused), then integrated.
  bool answer(const ExternalCommand& c) {
    sim_.begin_step();
    const bool applied = sim_.apply_external(c);
    if (!applied) sim_.hold_external();
    EXPECT_TRUE(sim_.finish_step().ok);
    return applied;
  }
  Simulation sim_;
};

TEST_F(External, AValveInputBeyondTheRangeIsClippedCountedAndAnnouncedOnce) {
  const double limit = sim_.plant().params().hydraulic.servo_input_limit_m;
  ExternalCommand c;
  c.level = CommandLevel::kValve;
  c.value = Vector4(1e300, -0.001, -1e300, 0.0);
  std::size_t clip_events = 0;
  for (int k = 0; k < 50; ++k) {
    EXPECT_TRUE(answer(c));
    clip_events += events_of(sim_, SimEvent::Type::kExternalClipped).size();
    // A sample is recorded as it was published: the answer to sample k shows from k + 1.
    if (k > 0) {
      EXPECT_EQ(sim_.last_sample().servo_input_m, Vector4(limit, -0.001, -limit, 0.0));
    }
  }
  EXPECT_EQ(clip_events, 1u);
  EXPECT_EQ(sim_.run_stats().external_clip_samples, 50);
  EXPECT_EQ(sim_.run_stats().servo_input_clip_samples, 50);
  EXPECT_TRUE(sim_.state().allFinite());
}

TEST_F(External, AForceBeyondTheActuatorIsClippedToSPs) {
  const HydraulicParams& h = sim_.plant().params().hydraulic;
  ExternalCommand c;
  c.level = CommandLevel::kForce;
  c.value = Vector4(1e300, -1e300, 100.0, -std::numeric_limits<double>::max());
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(answer(c));
  const double fmax = h.piston_area_m2 * h.supply_pressure_pa;
  const Vector4 fd = sim_.last_sample().desired_force_n;
  EXPECT_DOUBLE_EQ(fd[0], fmax);
  EXPECT_DOUBLE_EQ(fd[1], -fmax);
  EXPECT_NEAR(fd[2], 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(fd[3], -fmax);
  EXPECT_EQ(sim_.run_stats().external_clip_samples, 20);
  EXPECT_TRUE(sim_.last_sample().servo_input_m.allFinite());
}

TEST_F(External, ANonFiniteCommandIsRefusedTheLastGoodOneActsAndOneEventSaysSo) {
  ExternalCommand good;
  good.value = Vector4(0.001, 0.002, -0.001, 0.0);
  EXPECT_TRUE(answer(good));
  ExternalCommand bad = good;
  bad.value[1] = std::numeric_limits<double>::quiet_NaN();
  std::size_t held_events = 0;
  for (int k = 0; k < 30; ++k) {
    bad.value[3] = (k % 2) ? std::numeric_limits<double>::infinity() : 0.0;
    EXPECT_FALSE(answer(bad));
    held_events += events_of(sim_, SimEvent::Type::kInputHeld).size();
    EXPECT_EQ(sim_.last_sample().servo_input_m, good.value) << k;
  }
  EXPECT_EQ(held_events, 1u);
  EXPECT_EQ(sim_.run_stats().held_input_samples, 30);
  // A good command again ends the holding; the next bad one is announced again.
  EXPECT_TRUE(answer(good));
  EXPECT_FALSE(answer(bad));
  EXPECT_EQ(events_of(sim_, SimEvent::Type::kInputHeld).size(), 1u);
  EXPECT_EQ(describe(events_of(sim_, SimEvent::Type::kInputHeld)[0]),
            "external controller output not finite: refused, the last input is held");
}

}  // namespace
}  // namespace suspftc
