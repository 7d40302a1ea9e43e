// The step loop allocates nothing after set-up. malloc/calloc/realloc and operator new are
// interposed for the whole process (CVODE, Eigen and our code all go through them) and
// counted while the loop runs.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <optional>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/estimation/fault_detector.hpp"
#include "suspftc/sim/simulation.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void note() {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t m) {
  note();
  return __libc_calloc(n, m);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}

namespace suspftc {
namespace {

long allocations_during_steps(Scenario s, int steps) {
  Simulation sim(s);
  for (int k = 0; k < 10; ++k) {  // warm-up outside the counted window
    sim.begin_step();
    sim.finish_step();
  }
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < steps; ++k) {
    sim.begin_step();
    if (!sim.finish_step().ok) {
      // A failed step would end the count early and let a loop that allocates pass.
      g_counting = false;
      ADD_FAILURE() << "step " << k << " failed: the allocation count would cover only part";
      return -1;
    }
  }
  g_counting = false;
  return g_allocations.load();
}

TEST(NoAllocation, CountingWorks) {
  g_allocations = 0;
  g_counting = true;
  void* volatile p = std::malloc(64);
  auto* q = new int[8];
  g_counting = false;
  std::free(p);
  delete[] q;
  EXPECT_GE(g_allocations.load(), 2);
}

TEST(NoAllocation, ActiveStepLoopWithCvode) {
  Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml");
  s.solver.kind = IntegratorKind::kCvode;
  EXPECT_EQ(allocations_during_steps(s, 2000), 0);
}

TEST(NoAllocation, ActiveStepLoopWithEachEmbeddedPair) {
  for (IntegratorKind kind : {IntegratorKind::kBs32, IntegratorKind::kDopri5}) {
    Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml");
    s.solver.kind = kind;
    // At Ps the error control rejects and retries steps: that path must not allocate either.
    s.smc.pressure_limit_fraction = 1.0;
    EXPECT_EQ(allocations_during_steps(s, 5000), 0);
  }
}

TEST(NoAllocation, ActiveStepLoopWithAModelApartAndSensorNoise) {
  Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml");
  s.model_error[ParamGroup::kMasses] = 0.1;
  s.sensor_noise = realistic_sensor_noise();
  EXPECT_EQ(allocations_during_steps(s, 5000), 0);
}

TEST(NoAllocation, PassiveStepLoopWithRk4) {
  Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/passive.yaml");
  s.solver.kind = IntegratorKind::kRk4;
  EXPECT_EQ(allocations_during_steps(s, 2000), 0);
}

TEST(NoAllocation, ModeSwitchInsideTheLoop) {
  Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/passive.yaml");
  s.events.push_back(TimelineEvent::switch_mode(0.05, ControllerMode::kSmc));
  s.events.push_back(TimelineEvent::switch_mode(0.15, ControllerMode::kPassive));
  EXPECT_EQ(allocations_during_steps(s, 2000), 0);
}

TEST(NoAllocation, ActuatorFaultsAndTheReallocationInsideTheLoop) {
  // A bypass, a stuck spool and a supply loss start (and one ends) inside the counted window,
  // with fault tolerance on: the allocation runs at every sample from 0.01 s.
  Scenario s = load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml");
  s.ftc.enabled = true;
  auto fault = [&](double at_s, ActuatorId a, ActuatorFaultKind k, std::optional<double> value,
                   std::optional<double> duration_s) {
    TimelineEvent e;
    e.at_s = at_s;
    e.actuator_fault = ActuatorFaultSpec{a, k, at_s, duration_s, value};
    s.events.push_back(e);
  };
  fault(0.01, ActuatorId::kRr, ActuatorFaultKind::kBypass, std::nullopt, std::nullopt);
  fault(0.05, ActuatorId::kFl, ActuatorFaultKind::kSupplyLoss, 0.5, 0.05);
  fault(0.12, ActuatorId::kFr, ActuatorFaultKind::kStuckSpool, std::nullopt, std::nullopt);
  EXPECT_EQ(allocations_during_steps(s, 2000), 0);
}

TEST(NoAllocation, ADetectorToldAnUncertaintyAndANoise) {
  // Its thresholds evaluate the models at each group's edge every sample (the edge models are
  // built with the detector), its validity tests read every sensor: none of it allocates.
  const Plant plant{PlantParams{}};
  ModelUncertainty u;
  u.fraction.fill(0.1);
  FaultDetector d(plant, FdiConfig{}, u, realistic_sensor_noise());
  State y = State::Zero();
  d.reset(y);
  PlantInput held;
  held.servo_input_m.fill(1e-3);
  for (int k = 0; k < 10; ++k) d.update(k * 1e-4, y, held, 1e-4, 0);
  g_allocations = 0;
  g_counting = true;
  for (int k = 10; k < 2000; ++k) {
    y[idx::kHeave] = 1e-6 * k;  // readings that live, and one saturated now and then
    y[idx::load_pressure(1)] = 10.0 * k;
    d.update(k * 1e-4, y, held, 1e-4, static_cast<SaturationMask>(k % 100 == 0 ? 1u << 4 : 0u));
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace suspftc
