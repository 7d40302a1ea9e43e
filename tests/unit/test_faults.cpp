// Sensor faults: the sensor -> state map, what each fault kind does to y, timing and clearing,
// composition order, seeded reproducibility, validation, and the faults as the scenario
// loader and the simulation loop see them.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "scenario_errors.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/faults/fault_model.hpp"
#include "suspftc/faults/sensors.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

constexpr double kTs = 1e-4;  // the paper's sample period
const std::string kOrigin = "test.yaml";

double t_of(int k) {  // sample instants as the loop computes them: from k, never accumulated
  return static_cast<double>(k) * kTs;
}

std::uint8_t bit(FaultKind k) {
  return static_cast<std::uint8_t>(1u << static_cast<int>(k));
}

int sensor_index(SensorId s) {
  return static_cast<int>(s);
}

// Distinct values, all exact in binary (multiples of 0.25), alternating in sign, none zero.
State distinct_state(double shift = 0.0) {
  State y;
  for (int i = 0; i < kNumStates; ++i)
    y[i] = (i % 2 == 0 ? 1.0 : -1.0) * 0.25 * static_cast<double>(i + 1) + shift;
  return y;
}

FaultSpec make(SensorId sensor, FaultKind kind, double start_s = 0.0,
               std::optional<double> value = std::nullopt) {
  FaultSpec f;
  f.sensor = sensor;
  f.kind = kind;
  f.start_s = start_s;
  f.value = value;
  return f;
}

FaultSpec noise(SensorId sensor, double sigma, std::optional<std::uint64_t> seed = std::nullopt) {
  FaultSpec f = make(sensor, FaultKind::kNoise);
  f.sigma = sigma;
  f.seed = seed;
  return f;
}

std::set<int> states_set(SensorId s) {
  const SensorStates st = states_of(s);
  std::set<int> out;
  for (int j = 0; j < st.count; ++j) out.insert(st.index[j]);
  return out;
}

using suspftc::testing::Contains;
using suspftc::testing::reported_line;

std::string error_of(const std::string& yaml) {
  return suspftc::testing::scenario_error_of(yaml, kOrigin);
}

// The message of the std::invalid_argument validate(spec) throws; a test failure otherwise.
std::string validation_error(const FaultSpec& spec) {
  try {
    validate(spec);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument for kind " << to_string(spec.kind) << " on "
                << to_string(spec.sensor);
  return {};
}

// ---------------------------------------------------------------------------------------
// 1. Sensors and the states they provide.

TEST(Sensors, StatesOfEverySensor) {
  struct Row {
    SensorId sensor;
    int count;
    int a, b;
  };
  const Row rows[] = {
      {SensorId::kHeave, 2, 16, 17},   {SensorId::kPitch, 2, 18, 19},
      {SensorId::kRoll, 2, 20, 21},    {SensorId::kWheelFr, 2, 0, 1},
      {SensorId::kWheelFl, 2, 4, 5},   {SensorId::kWheelRr, 2, 8, 9},
      {SensorId::kWheelRl, 2, 12, 13}, {SensorId::kSpoolFr, 1, 3, -1},
      {SensorId::kSpoolFl, 1, 7, -1},  {SensorId::kSpoolRr, 1, 11, -1},
      {SensorId::kSpoolRl, 1, 15, -1}, {SensorId::kForceFr, 1, 2, -1},
      {SensorId::kForceFl, 1, 6, -1},  {SensorId::kForceRr, 1, 10, -1},
      {SensorId::kForceRl, 1, 14, -1},
  };
  ASSERT_EQ(std::size(rows), static_cast<std::size_t>(kNumSensors));
  std::vector<int> covered(kNumStates, 0);
  for (const Row& r : rows) {
    SCOPED_TRACE(std::string(to_string(r.sensor)));
    const SensorStates st = states_of(r.sensor);
    ASSERT_EQ(st.count, r.count);
    EXPECT_EQ(st.index[0], r.a);
    if (r.count == 2) {
      EXPECT_EQ(st.index[1], r.b);
    }
    for (int j = 0; j < st.count; ++j) {
      ASSERT_GE(st.index[j], 0);
      ASSERT_LT(st.index[j], kNumStates);
      ++covered[st.index[j]];
    }
  }
  // Together the 15 sensors provide each of the 22 states exactly once.
  for (int i = 0; i < kNumStates; ++i) EXPECT_EQ(covered[i], 1) << "state x" << i + 1;
  // The named indices agree with the state layout.
  EXPECT_EQ(states_of(SensorId::kHeave).index[0], idx::kHeave);
  EXPECT_EQ(states_of(SensorId::kHeave).index[1], idx::kHeaveVelocity);
  EXPECT_EQ(states_of(SensorId::kSpoolRl).index[0], idx::spool_position(3));
  EXPECT_EQ(states_of(SensorId::kForceFr).index[0], idx::load_pressure(0));
}

TEST(Sensors, NamesRoundTrip) {
  const char* expected[] = {"heave",    "pitch",    "roll",     "wheel_fr", "wheel_fl",
                            "wheel_rr", "wheel_rl", "spool_fr", "spool_fl", "spool_rr",
                            "spool_rl", "force_fr", "force_fl", "force_rr", "force_rl"};
  for (int i = 0; i < kNumSensors; ++i) {
    const auto id = static_cast<SensorId>(i);
    EXPECT_EQ(to_string(id), expected[i]);
    const auto back = sensor_from_string(to_string(id));
    ASSERT_TRUE(back.has_value()) << expected[i];
    EXPECT_EQ(*back, id) << expected[i];
  }
  for (const char* bad : {"", "heavy", "Heave", "HEAVE", "heave ", " heave", "wheel", "wheel_FR",
                          "force-fr", "spool_rl2", "all"}) {
    EXPECT_FALSE(sensor_from_string(bad).has_value()) << "'" << bad << "'";
  }
}

TEST(Sensors, FaultKindNamesRoundTrip) {
  const char* expected[] = {"breakdown", "stuck", "offset", "gain", "drift", "noise", "outliers"};
  for (int k = 0; k < kNumFaultKinds; ++k) {
    const auto kind = static_cast<FaultKind>(k);
    EXPECT_EQ(to_string(kind), expected[k]);
    const auto back = fault_kind_from_string(expected[k]);
    ASSERT_TRUE(back.has_value()) << expected[k];
    EXPECT_EQ(*back, kind);
  }
  for (const char* bad : {"", "broken", "Breakdown", "outlier", "noise "})
    EXPECT_FALSE(fault_kind_from_string(bad).has_value()) << "'" << bad << "'";
}

// ---------------------------------------------------------------------------------------
// 2. What each kind does to y.

TEST(FaultApply, BreakdownZeroesEveryStateOfTheSensorAndNothingElse) {
  const State y0 = distinct_state();
  for (int s = 0; s < kNumSensors; ++s) {
    const auto sensor = static_cast<SensorId>(s);
    SCOPED_TRACE(std::string(to_string(sensor)));
    FaultModel m(1);
    m.add(make(sensor, FaultKind::kBreakdown));
    State y = y0;
    m.apply(0.0, kTs, y);
    const std::set<int> own = states_set(sensor);
    for (int i = 0; i < kNumStates; ++i) {
      EXPECT_EQ(y[i], own.count(i) ? 0.0 : y0[i]) << "state " << i;
    }
    FaultMask expected{};
    expected[s] = bit(FaultKind::kBreakdown);
    EXPECT_EQ(m.active(), expected);
  }
}

TEST(FaultApply, StuckWithValueReadsTheValue) {
  const State y0 = distinct_state();
  for (SensorId sensor : {SensorId::kHeave, SensorId::kWheelRl, SensorId::kForceRl}) {
    SCOPED_TRACE(std::string(to_string(sensor)));
    FaultModel m(1);
    m.add(make(sensor, FaultKind::kStuck, 0.0, 3.5));
    const std::set<int> own = states_set(sensor);
    for (int k = 0; k < 3; ++k) {
      State y = distinct_state(static_cast<double>(k));  // y changes; the reading does not
      m.apply(t_of(k), kTs, y);
      for (int i = 0; i < kNumStates; ++i)
        EXPECT_EQ(y[i], own.count(i) ? 3.5 : y0[i] + static_cast<double>(k)) << "state " << i;
    }
  }
}

TEST(FaultApply, StuckWithoutValueHoldsTheReadingAtTheFirstActiveSample) {
  FaultModel m(1);
  m.add(make(SensorId::kPitch, FaultKind::kStuck, 0.5));
  // Before the start the sensor reads true.
  State y = distinct_state(10.0);
  m.apply(t_of(4999), kTs, y);
  EXPECT_EQ(y, distinct_state(10.0));
  // At the first active sample it reads what it sees then ...
  const State at_start = distinct_state(20.0);
  y = at_start;
  m.apply(t_of(5000), kTs, y);
  EXPECT_EQ(y, at_start);
  // ... and holds it while the true value moves on; other states follow y.
  for (int k = 5001; k < 5010; ++k) {
    const State now = distinct_state(30.0 + static_cast<double>(k - 5000));
    y = now;
    m.apply(t_of(k), kTs, y);
    for (int i = 0; i < kNumStates; ++i) {
      const bool held = i == idx::kPitch || i == idx::kPitchRate;
      EXPECT_EQ(y[i], held ? at_start[i] : now[i]) << "state " << i << " at k = " << k;
    }
  }
}

TEST(FaultApply, OffsetAddsToEveryStateOfTheSensor) {
  const State y0 = distinct_state();
  FaultModel m(1);
  m.add(make(SensorId::kHeave, FaultKind::kOffset, 0.0, 0.75));
  State y = y0;
  m.apply(0.0, kTs, y);
  State expected = y0;
  expected[16] = y0[16] + 0.75;
  expected[17] = y0[17] + 0.75;
  EXPECT_EQ(y, expected);
  EXPECT_EQ(y[16], 4.25 + 0.75);
  EXPECT_EQ(y[17], -4.5 + 0.75);
}

TEST(FaultApply, GainMultipliesEveryStateOfTheSensor) {
  const State y0 = distinct_state();
  FaultModel m(1);
  m.add(make(SensorId::kSpoolFr, FaultKind::kGain, 0.0, -1.5));
  State y = y0;
  m.apply(0.0, kTs, y);
  State expected = y0;
  expected[3] = -1.5 * y0[3];
  EXPECT_EQ(y, expected);
  EXPECT_EQ(y[3], 1.5);  // y0[3] = -1.0
}

TEST(FaultApply, DriftAddsRateTimesElapsedTime) {
  const State y0 = distinct_state();
  FaultModel m(1);
  m.add(make(SensorId::kRoll, FaultKind::kDrift, 0.5, 0.5));
  State y = y0;
  m.apply(0.5, kTs, y);  // at the start: no drift yet
  EXPECT_EQ(y, y0);
  EXPECT_EQ(m.active()[sensor_index(SensorId::kRoll)], bit(FaultKind::kDrift));
  y = y0;
  m.apply(0.75, kTs, y);  // 0.25 s later: + 0.5 * 0.25 = 0.125 on both states
  State expected = y0;
  expected[20] = y0[20] + 0.125;
  expected[21] = y0[21] + 0.125;
  EXPECT_EQ(y, expected);
  y = y0;
  m.apply(2.5, kTs, y);  // 2 s later: + 1.0
  EXPECT_EQ(y[20], y0[20] + 1.0);
  EXPECT_EQ(y[21], y0[21] + 1.0);
}

TEST(FaultApply, NoiseHasZeroMeanAndTheGivenStandardDeviation) {
  constexpr int kN = 20000;
  constexpr double kSigma = 0.01;
  const State y0 = distinct_state();
  FaultModel m(42);
  m.add(noise(SensorId::kHeave, kSigma));
  double sum[2] = {0, 0}, sum_sq[2] = {0, 0}, sum_prod = 0;
  for (int k = 0; k < kN; ++k) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    for (int i = 0; i < kNumStates; ++i) {
      if (i != 16 && i != 17) {
        ASSERT_EQ(y[i], y0[i]) << "state " << i << " touched at k = " << k;
      }
    }
    const double d0 = y[16] - y0[16], d1 = y[17] - y0[17];
    sum[0] += d0;
    sum[1] += d1;
    sum_sq[0] += d0 * d0;
    sum_sq[1] += d1 * d1;
    sum_prod += d0 * d1;
  }
  const double n = static_cast<double>(kN);
  for (int j = 0; j < 2; ++j) {
    const double mean = sum[j] / n;
    const double sd = std::sqrt(sum_sq[j] / n - mean * mean);
    EXPECT_LT(std::abs(mean), 4.0 * kSigma / std::sqrt(n)) << "state " << 16 + j;
    EXPECT_NEAR(sd, kSigma, 0.03 * kSigma) << "state " << 16 + j;
  }
  // Independent on the two states: correlation within 4 / sqrt(N) of zero.
  const double corr = (sum_prod / n - sum[0] / n * sum[1] / n) /
                      std::sqrt((sum_sq[0] / n - sum[0] / n * sum[0] / n) *
                                (sum_sq[1] / n - sum[1] / n * sum[1] / n));
  EXPECT_LT(std::abs(corr), 4.0 / std::sqrt(n));
}

TEST(FaultApply, OutliersAreExactSpikesAtTheGivenRate) {
  constexpr int kN = 20000;
  constexpr double kAmplitude = 0.5, kRate = 50.0;
  const State y0 = distinct_state();
  FaultModel m(7);
  FaultSpec f = make(SensorId::kWheelRl, FaultKind::kOutliers);
  f.amplitude = kAmplitude;
  f.rate_hz = kRate;
  m.add(f);
  int spikes = 0, positive = 0;
  for (int k = 0; k < kN; ++k) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    const double d0 = y[12] - y0[12], d1 = y[13] - y0[13];
    for (int i = 0; i < kNumStates; ++i) {
      if (i != 12 && i != 13) {
        ASSERT_EQ(y[i], y0[i]) << "state " << i << " touched at k = " << k;
      }
    }
    ASSERT_TRUE(d0 == 0.0 || d0 == kAmplitude || d0 == -kAmplitude) << d0 << " at k = " << k;
    // A spike hits the sensor: both of its states jump together, by the same amount.
    ASSERT_EQ(d0, d1) << "at k = " << k;
    if (d0 != 0.0) ++spikes;
    if (d0 > 0.0) ++positive;
  }
  const double expected = kRate * kTs * static_cast<double>(kN);  // 100
  EXPECT_NEAR(static_cast<double>(spikes), expected, 4.0 * std::sqrt(expected));
  // Signs are fair: positive ~ Bin(spikes, 1/2).
  EXPECT_NEAR(static_cast<double>(positive), 0.5 * spikes, 4.0 * 0.5 * std::sqrt(spikes));
}

// ---------------------------------------------------------------------------------------
// 3. Timing and clearing.

TEST(FaultTiming, ActiveFromStartExactlyToStartPlusDuration) {
  FaultModel m(1);
  FaultSpec f = make(SensorId::kHeave, FaultKind::kBreakdown, 0.5);
  f.duration_s = 0.1;
  m.add(f);
  const State y0 = distinct_state();
  auto active_at = [&](int k) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    const bool zeroed = y[16] == 0.0 && y[17] == 0.0;
    const bool mask = m.active()[sensor_index(SensorId::kHeave)] == bit(FaultKind::kBreakdown);
    EXPECT_EQ(zeroed, mask) << "y and active() disagree at k = " << k;
    if (!zeroed) {
      EXPECT_EQ(y, y0) << "k = " << k;
    }
    return zeroed;
  };
  EXPECT_FALSE(active_at(0));
  EXPECT_FALSE(active_at(4999));
  EXPECT_TRUE(active_at(5000));  // t = 0.5 exactly
  EXPECT_TRUE(active_at(5500));
  EXPECT_TRUE(active_at(5999));
  EXPECT_FALSE(active_at(6000));  // start + duration: over
  EXPECT_FALSE(active_at(6001));
  EXPECT_FALSE(active_at(20000));
  EXPECT_EQ(m.active(), FaultMask{});
}

TEST(FaultTiming, StartOnASampleThatIsNotExactInBinary) {
  // 0.3 and 3000 * 1e-4 need not be the same double; the fault must still start at k = 3000
  // and, lasting 0.1 s, end at k = 4000.
  FaultModel m(1);
  FaultSpec f = make(SensorId::kForceFr, FaultKind::kOffset, 0.3, 1.0);
  f.duration_s = 0.1;
  m.add(f);
  const State y0 = distinct_state();
  for (int k : {2999, 3000, 3001, 3999, 4000, 4001}) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    const bool on = k >= 3000 && k < 4000;
    EXPECT_EQ(y[2], on ? y0[2] + 1.0 : y0[2]) << "k = " << k;
    EXPECT_EQ(m.active()[sensor_index(SensorId::kForceFr)], on ? bit(FaultKind::kOffset) : 0)
        << "k = " << k;
  }
}

TEST(FaultTiming, ClearOneSensorThenAll) {
  FaultModel m(1);
  m.add(make(SensorId::kHeave, FaultKind::kOffset, 0.0, 1.0));
  m.add(make(SensorId::kPitch, FaultKind::kGain, 0.0, 2.0));
  m.add(make(SensorId::kForceRr, FaultKind::kBreakdown, 0.0));
  const State y0 = distinct_state();
  State y = y0;
  m.apply(t_of(1999), kTs, y);
  FaultMask all{};
  all[sensor_index(SensorId::kHeave)] = bit(FaultKind::kOffset);
  all[sensor_index(SensorId::kPitch)] = bit(FaultKind::kGain);
  all[sensor_index(SensorId::kForceRr)] = bit(FaultKind::kBreakdown);
  EXPECT_EQ(m.active(), all);

  m.clear(SensorId::kHeave, t_of(2000));  // the heave fault ends at this sample
  y = y0;
  m.apply(t_of(2000), kTs, y);
  FaultMask without_heave = all;
  without_heave[sensor_index(SensorId::kHeave)] = 0;
  EXPECT_EQ(m.active(), without_heave);
  EXPECT_EQ(y[16], y0[16]);
  EXPECT_EQ(y[17], y0[17]);
  EXPECT_EQ(y[18], 2.0 * y0[18]);
  EXPECT_EQ(y[10], 0.0);

  m.clear(std::nullopt, t_of(3000));  // everything ends
  y = y0;
  m.apply(t_of(2999), kTs, y);
  EXPECT_EQ(m.active(), without_heave);
  for (int k : {3000, 3001, 10000}) {
    y = y0;
    m.apply(t_of(k), kTs, y);
    EXPECT_EQ(m.active(), FaultMask{}) << "k = " << k;
    EXPECT_EQ(y, y0) << "k = " << k;
  }
}

TEST(FaultTiming, ClearBeforeStartCancelsAndALaterFaultStillActs) {
  FaultModel m(1);
  m.add(make(SensorId::kRoll, FaultKind::kBreakdown, 0.5));
  m.clear(SensorId::kRoll, 0.2);  // before it started: it never acts
  const State y0 = distinct_state();
  for (int k : {2000, 5000, 7000}) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    EXPECT_EQ(y, y0) << "k = " << k;
    EXPECT_EQ(m.active(), FaultMask{}) << "k = " << k;
  }
  // A clear ends the faults there were, not the ones added afterwards.
  m.add(make(SensorId::kRoll, FaultKind::kOffset, 0.8, 1.0));
  State y = y0;
  m.apply(t_of(8000), kTs, y);
  EXPECT_EQ(y[20], y0[20] + 1.0);
  EXPECT_EQ(m.active()[sensor_index(SensorId::kRoll)], bit(FaultKind::kOffset));
}

// Every slot a clear frees: a fault cleared before its start, and one injected and cleared in
// the same sample, never act; they used to hold their slots until every add was refused.
TEST(FaultSlots, ClearedPendingFaultsFreeTheirSlotsAndClearAllEmptiesEveryOne) {
  FaultModel m(1, 4);
  State y = distinct_state();
  m.apply(0.0, kTs, y);
  for (int i = 0; i < 4; ++i) m.add(make(SensorId::kHeave, FaultKind::kBreakdown, 10.0));
  EXPECT_EQ(m.pending(kTs, kTs)[sensor_index(SensorId::kHeave)], bit(FaultKind::kBreakdown));
  EXPECT_THROW(m.add(make(SensorId::kPitch, FaultKind::kBreakdown, 0.0)), std::invalid_argument);
  m.clear(std::nullopt, kTs);
  EXPECT_EQ(m.held(), 0u);
  EXPECT_EQ(m.pending(kTs, kTs), FaultMask{});
  // Four slots again, and each inject that a clear in the same sample undoes frees its slot.
  for (int k = 1; k <= 100; ++k) {
    m.add(make(SensorId::kPitch, FaultKind::kOffset, t_of(k), 1.0));
    m.clear(SensorId::kPitch, t_of(k));
    y = distinct_state();
    m.apply(t_of(k), kTs, y);
    EXPECT_EQ(y, distinct_state()) << "k = " << k;
  }
  EXPECT_EQ(m.held(), 0u);
  for (int i = 0; i < 4; ++i) EXPECT_NO_THROW(m.add(make(SensorId::kRoll, FaultKind::kBreakdown)));
}

// What status shows between samples: the faults the next sample will apply.
TEST(FaultSlots, InForceIncludesAnAddAndExcludesAClearBeforeTheNextSample) {
  FaultModel m(1);
  State y = distinct_state();
  m.apply(t_of(10), kTs, y);
  m.add(make(SensorId::kPitch, FaultKind::kOffset, t_of(11), 1.0));
  EXPECT_EQ(m.active(), FaultMask{});  // the last sample did not have it
  EXPECT_EQ(m.in_force(t_of(11), kTs)[sensor_index(SensorId::kPitch)], bit(FaultKind::kOffset));
  m.apply(t_of(11), kTs, y);
  m.clear(SensorId::kPitch, t_of(12));
  EXPECT_EQ(m.in_force(t_of(12), kTs), FaultMask{});
}

TEST(FaultTiming, ResetForgetsEveryFault) {
  FaultModel m(1);
  m.add(make(SensorId::kHeave, FaultKind::kBreakdown));
  State y = distinct_state();
  m.apply(0.0, kTs, y);
  EXPECT_NE(m.active(), FaultMask{});
  m.reset();
  y = distinct_state();
  m.apply(kTs, kTs, y);
  EXPECT_EQ(y, distinct_state());
  EXPECT_EQ(m.active(), FaultMask{});
}

// ---------------------------------------------------------------------------------------
// 4. Composition.

TEST(FaultCompose, InInsertionOrderOnOneSensor) {
  const State y0 = distinct_state();
  {
    FaultModel m(1);
    m.add(make(SensorId::kHeave, FaultKind::kGain, 0.0, 2.0));
    m.add(make(SensorId::kHeave, FaultKind::kOffset, 0.0, 1.0));
    State y = y0;
    m.apply(0.0, kTs, y);
    EXPECT_EQ(y[16], 2.0 * y0[16] + 1.0);  // 9.5
    EXPECT_EQ(y[17], 2.0 * y0[17] + 1.0);  // -8
    EXPECT_EQ(y[16], 9.5);
    EXPECT_EQ(m.active()[sensor_index(SensorId::kHeave)],
              bit(FaultKind::kGain) | bit(FaultKind::kOffset));
  }
  {
    FaultModel m(1);
    m.add(make(SensorId::kHeave, FaultKind::kOffset, 0.0, 1.0));
    m.add(make(SensorId::kHeave, FaultKind::kGain, 0.0, 2.0));
    State y = y0;
    m.apply(0.0, kTs, y);
    EXPECT_EQ(y[16], 2.0 * (y0[16] + 1.0));  // 10.5
    EXPECT_EQ(y[17], 2.0 * (y0[17] + 1.0));  // -7
    EXPECT_EQ(y[16], 10.5);
  }
}

TEST(FaultCompose, FaultsOnTwoSensorsBothAct) {
  const State y0 = distinct_state();
  FaultModel m(1);
  m.add(make(SensorId::kHeave, FaultKind::kOffset, 0.0, 1.0));
  m.add(make(SensorId::kForceFr, FaultKind::kGain, 0.0, 3.0));
  State y = y0;
  m.apply(0.0, kTs, y);
  State expected = y0;
  expected[16] += 1.0;
  expected[17] += 1.0;
  expected[2] *= 3.0;
  EXPECT_EQ(y, expected);
  FaultMask mask{};
  mask[sensor_index(SensorId::kHeave)] = bit(FaultKind::kOffset);
  mask[sensor_index(SensorId::kForceFr)] = bit(FaultKind::kGain);
  EXPECT_EQ(m.active(), mask);
}

// ---------------------------------------------------------------------------------------
// 5. Reproducibility.

// The noisy heave readings (z and dz) over n samples, as bit patterns.
std::vector<std::uint64_t> noisy_heave(FaultModel& m, int n = 500) {
  std::vector<std::uint64_t> out;
  out.reserve(static_cast<std::size_t>(2 * n));
  const State y0 = distinct_state();
  for (int k = 0; k < n; ++k) {
    State y = y0;
    m.apply(t_of(k), kTs, y);
    out.push_back(std::bit_cast<std::uint64_t>(y[16]));
    out.push_back(std::bit_cast<std::uint64_t>(y[17]));
  }
  return out;
}

std::vector<std::uint64_t> heave_noise_run(std::uint64_t scenario_seed,
                                           std::optional<std::uint64_t> fault_seed) {
  FaultModel m(scenario_seed);
  m.add(noise(SensorId::kHeave, 0.1, fault_seed));
  return noisy_heave(m);
}

// How many of the samples differ.
int differences(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  EXPECT_EQ(a.size(), b.size());
  int d = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) d += a[i] != b[i] ? 1 : 0;
  return d;
}

TEST(FaultSeeds, SameSeedsGiveBitIdenticalNoise) {
  EXPECT_EQ(heave_noise_run(1, std::nullopt), heave_noise_run(1, std::nullopt));
  EXPECT_EQ(heave_noise_run(123, 7), heave_noise_run(123, 7));
  // reset() starts the same streams again.
  FaultModel m(5);
  m.add(noise(SensorId::kHeave, 0.1));
  const auto first = noisy_heave(m);
  m.reset();
  m.add(noise(SensorId::kHeave, 0.1));
  EXPECT_EQ(noisy_heave(m), first);
  EXPECT_EQ(first, heave_noise_run(5, std::nullopt));
}

TEST(FaultSeeds, OtherScenarioSeedOrFaultSeedGivesOtherNoise) {
  const auto base = heave_noise_run(1, std::nullopt);
  EXPECT_EQ(differences(base, heave_noise_run(2, std::nullopt)), static_cast<int>(base.size()));
  const auto seeded = heave_noise_run(1, 7);
  EXPECT_EQ(differences(seeded, heave_noise_run(1, 8)), static_cast<int>(seeded.size()));
  EXPECT_EQ(differences(seeded, heave_noise_run(2, 7)), static_cast<int>(seeded.size()));
  EXPECT_EQ(differences(seeded, base), static_cast<int>(seeded.size()));
}

TEST(FaultSeeds, AnotherNoiseFaultDoesNotDisturbAnExplicitlySeededOne) {
  const auto alone = heave_noise_run(9, 11);
  {
    FaultModel m(9);
    m.add(noise(SensorId::kHeave, 0.1, 11));
    m.add(noise(SensorId::kPitch, 0.2));  // added after
    EXPECT_EQ(noisy_heave(m), alone);
  }
  {
    FaultModel m(9);
    m.add(noise(SensorId::kPitch, 0.2));  // added before, unseeded
    m.add(noise(SensorId::kRoll, 0.2, 3));
    m.add(noise(SensorId::kHeave, 0.1, 11));
    EXPECT_EQ(noisy_heave(m), alone);
  }
}

TEST(FaultSeeds, NoTwoFaultsShareAStream) {
  // Each fault has its own generator: no two noise faults of one model may draw the same
  // numbers, whether unseeded (ordinals 1, 2, ...), explicitly seeded, or a mix of both.
  // The noise is read from y = 0, so the deviation is the draw itself, bit for bit.
  auto equal_draws = [](const std::vector<std::optional<std::uint64_t>>& seeds) {
    FaultModel m(1);
    for (std::size_t i = 0; i < seeds.size(); ++i)
      m.add(noise(static_cast<SensorId>(static_cast<int>(SensorId::kForceFr) + static_cast<int>(i)),
                  1.0, seeds[i]));
    int worst = 0;  // the most samples any two of the faults drew alike
    std::vector<std::vector<double>> draws(seeds.size());
    for (int k = 0; k < 200; ++k) {
      State y = State::Zero();
      m.apply(t_of(k), kTs, y);
      for (std::size_t i = 0; i < seeds.size(); ++i)
        draws[i].push_back(y[idx::load_pressure(static_cast<int>(i))]);
    }
    for (std::size_t a = 0; a < seeds.size(); ++a) {
      for (std::size_t b = a + 1; b < seeds.size(); ++b) {
        int same = 0;
        for (int k = 0; k < 200; ++k)
          same += draws[a][static_cast<std::size_t>(k)] == draws[b][static_cast<std::size_t>(k)];
        worst = std::max(worst, same);
      }
    }
    return worst;
  };
  using Seeds = std::vector<std::optional<std::uint64_t>>;
  EXPECT_EQ(equal_draws(Seeds{std::nullopt, std::nullopt, std::nullopt, std::nullopt}), 0);
  EXPECT_EQ(equal_draws(Seeds{5, 6, 7, 8}), 0);
  // An explicit seed k must not reproduce the stream of the (k+1)-th unseeded fault.
  EXPECT_EQ(equal_draws(Seeds{0, std::nullopt}), 0) << "seed 0 vs the 1st unseeded fault";
  EXPECT_EQ(equal_draws(Seeds{std::nullopt, 0}), 0) << "1st unseeded fault vs seed 0";
  EXPECT_EQ(equal_draws(Seeds{std::nullopt, std::nullopt, 1}), 0)
      << "seed 1 vs the 2nd unseeded fault";
  EXPECT_EQ(equal_draws(Seeds{2, std::nullopt, std::nullopt, std::nullopt}), 0)
      << "seed 2 vs the 3rd unseeded fault";
}

// ---------------------------------------------------------------------------------------
// 6. Validation.

TEST(FaultValidate, GoodSpecsPass) {
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kBreakdown)));
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kStuck)));
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kStuck, 0.0, 0.0)));
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kOffset, 0.0, -1.0)));
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kGain, 0.0, 0.0)));
  EXPECT_NO_THROW(validate(make(SensorId::kHeave, FaultKind::kDrift, 1.5, 0.1)));
  EXPECT_NO_THROW(validate(noise(SensorId::kHeave, 1e-6)));
  FaultSpec o = make(SensorId::kHeave, FaultKind::kOutliers);
  o.amplitude = 1.0;
  o.rate_hz = 1.0;
  o.duration_s = 0.5;
  EXPECT_NO_THROW(validate(o));
}

TEST(FaultValidate, BadSpecsNameTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* what;
    FaultSpec spec;
    const char* field;
  };
  std::vector<Case> cases;
  for (double s : {-1.0, 0.0, nan, inf})
    cases.push_back({"noise sigma", noise(SensorId::kHeave, s), "fault.sigma"});
  for (double a : {0.0, -0.5, nan}) {
    FaultSpec f = make(SensorId::kHeave, FaultKind::kOutliers);
    f.amplitude = a;
    f.rate_hz = 10.0;
    cases.push_back({"outlier amplitude", f, "fault.amplitude"});
  }
  for (double r : {0.0, -10.0, nan}) {
    FaultSpec f = make(SensorId::kHeave, FaultKind::kOutliers);
    f.amplitude = 1.0;
    f.rate_hz = r;
    cases.push_back({"outlier rate", f, "fault.rate_hz"});
  }
  for (FaultKind k : {FaultKind::kOffset, FaultKind::kGain, FaultKind::kDrift})
    cases.push_back({"missing value", make(SensorId::kHeave, k), "fault.value"});
  for (FaultKind k : {FaultKind::kOffset, FaultKind::kGain, FaultKind::kDrift, FaultKind::kStuck})
    cases.push_back({"NaN value", make(SensorId::kHeave, k, 0.0, nan), "fault.value"});
  cases.push_back(
      {"infinite value", make(SensorId::kHeave, FaultKind::kOffset, 0.0, inf), "fault.value"});
  for (double t : {-0.1, nan, inf}) {
    cases.push_back(
        {"bad start", make(SensorId::kHeave, FaultKind::kBreakdown, t), "fault.start_s"});
  }
  for (double d : {0.0, -1.0, nan}) {
    FaultSpec f = make(SensorId::kHeave, FaultKind::kBreakdown);
    f.duration_s = d;
    cases.push_back({"bad duration", f, "fault.duration_s"});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string msg = validation_error(c.spec);
    // The field comes first: the loader takes the first word as the key to locate.
    EXPECT_EQ(msg.rfind(c.field, 0), 0u) << msg;
    // ... as a whole word ("fault.value: ..." or "fault.sigma = ..."), not a prefix of one.
    ASSERT_GT(msg.size(), std::string(c.field).size()) << msg;
    const char next = msg[std::string(c.field).size()];
    EXPECT_TRUE(next == ' ' || next == ':') << msg;
    // FaultModel::add refuses it too, and the model stays empty.
    FaultModel m(1);
    EXPECT_THROW(m.add(c.spec), std::invalid_argument);
    State y = distinct_state();
    m.apply(0.0, kTs, y);
    EXPECT_EQ(y, distinct_state());
  }
  EXPECT_TRUE(Contains(validation_error(noise(SensorId::kHeave, -1.0)), "fault.sigma = -1"));
}

// ---------------------------------------------------------------------------------------
// 7. describe().

TEST(FaultDescribe, NamesSensorsAndKinds) {
  EXPECT_EQ(describe(FaultMask{}), "none");
  FaultMask m{};
  m[sensor_index(SensorId::kHeave)] = bit(FaultKind::kBreakdown);
  m[sensor_index(SensorId::kForceFr)] = bit(FaultKind::kOffset);
  EXPECT_EQ(describe(m), "heave:breakdown;force_fr:offset");
  FaultMask last{};
  last[sensor_index(SensorId::kForceRl)] = bit(FaultKind::kOutliers);
  EXPECT_EQ(describe(last), "force_rl:outliers");
  // As the model reports it.
  FaultModel model(1);
  model.add(make(SensorId::kForceFr, FaultKind::kOffset, 0.0, 1.0));
  model.add(make(SensorId::kHeave, FaultKind::kBreakdown));
  State y = distinct_state();
  model.apply(0.0, kTs, y);
  EXPECT_EQ(describe(model.active()), "heave:breakdown;force_fr:offset");
}

// ---------------------------------------------------------------------------------------
// 8. Through the scenario loader.

TEST(FaultLoader, FaultEventLoads) {
  const Scenario s = parse_scenario(
      "events:\n  - {at_s: 0.5, fault: {sensor: heave, kind: breakdown}}\n", kOrigin);
  ASSERT_EQ(s.events.size(), 1u);
  const TimelineEvent& e = s.events[0];
  EXPECT_EQ(e.at_s, 0.5);
  ASSERT_TRUE(e.fault.has_value());
  EXPECT_EQ(e.fault->sensor, SensorId::kHeave);
  EXPECT_EQ(e.fault->kind, FaultKind::kBreakdown);
  EXPECT_EQ(e.fault->start_s, 0.5);
  EXPECT_FALSE(e.fault->duration_s.has_value());
  EXPECT_FALSE(e.fault->value.has_value());
  EXPECT_FALSE(e.fault->seed.has_value());
  EXPECT_FALSE(e.mode.has_value());
  EXPECT_FALSE(e.clear.has_value());
  EXPECT_FALSE(e.ftc.has_value());
}

TEST(FaultLoader, FaultEventWithEveryField) {
  const Scenario s = parse_scenario(
      "events:\n"
      "  - at_s: 1.25\n"
      "    fault: {sensor: force_rl, kind: outliers, amplitude: 100.0, rate_hz: 5,\n"
      "            duration_s: 0.5, seed: 17}\n"
      "  - {at_s: 2, fault: {sensor: pitch, kind: drift, value: -0.01}}\n",
      kOrigin);
  ASSERT_EQ(s.events.size(), 2u);
  const FaultSpec& f = *s.events[0].fault;
  EXPECT_EQ(f.sensor, SensorId::kForceRl);
  EXPECT_EQ(f.kind, FaultKind::kOutliers);
  EXPECT_EQ(f.start_s, 1.25);
  EXPECT_EQ(f.amplitude, 100.0);
  EXPECT_EQ(f.rate_hz, 5.0);
  EXPECT_EQ(f.duration_s, std::optional<double>(0.5));
  EXPECT_EQ(f.seed, std::optional<std::uint64_t>(17));
  const FaultSpec& g = *s.events[1].fault;
  EXPECT_EQ(g.kind, FaultKind::kDrift);
  EXPECT_EQ(g.start_s, 2.0);
  EXPECT_EQ(g.value, std::optional<double>(-0.01));
}

TEST(FaultLoader, UnknownSensorNamesKeyValueChoicesAndLine) {
  const std::string msg = error_of(
      "name: t\n"
      "events:\n"
      "  - at_s: 0.5\n"
      "    fault:\n"
      "      sensor: heavy\n"
      "      kind: breakdown\n");
  EXPECT_TRUE(Contains(msg, kOrigin));
  EXPECT_TRUE(Contains(msg, "events[0].fault.sensor"));
  EXPECT_TRUE(Contains(msg, "'heavy'"));
  EXPECT_TRUE(Contains(msg,
                       "heave, pitch, roll, wheel_fr, wheel_fl, wheel_rr, wheel_rl, spool_fr, "
                       "spool_fl, spool_rr, spool_rl, force_fr, force_fl, force_rr, force_rl"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(5)) << msg;
}

TEST(FaultLoader, UnknownKindNamesKeyValueChoicesAndLine) {
  const std::string msg = error_of(
      "name: t\n"
      "events:\n"
      "  - at_s: 0.5\n"
      "    fault:\n"
      "      sensor: heave\n"
      "      kind: broken\n");
  EXPECT_TRUE(Contains(msg, "events[0].fault.kind"));
  EXPECT_TRUE(Contains(msg, "'broken'"));
  EXPECT_TRUE(Contains(msg, "breakdown, stuck, offset, gain, drift, noise, outliers"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(6)) << msg;
}

TEST(FaultLoader, BadSigmaIsRefusedAtItsLine) {
  const std::string msg = error_of(
      "name: t\n"
      "events:\n"
      "  - {at_s: 0.1, mode: smc}\n"
      "  - at_s: 0.5\n"
      "    fault:\n"
      "      sensor: heave\n"
      "      kind: noise\n"
      "      sigma: -1\n");
  EXPECT_TRUE(Contains(msg, "events[1].fault.sigma")) << msg;
  EXPECT_TRUE(Contains(msg, "-1")) << msg;
  EXPECT_EQ(reported_line(msg), std::optional<int>(8)) << msg;
}

TEST(FaultLoader, BadSigmaInTheFirstEvent) {
  const std::string msg = error_of(
      "events:\n"
      "  - {at_s: 0.5, fault: {sensor: heave, kind: noise, sigma: -1}}\n");
  EXPECT_TRUE(Contains(msg, "events[0].fault.sigma")) << msg;
  EXPECT_EQ(reported_line(msg), std::optional<int>(2)) << msg;
}

TEST(FaultLoader, OtherBadFaultValuesAreRefusedByTheLoader) {
  // Each would otherwise only throw from inside the run, when the event comes due.
  EXPECT_TRUE(Contains(error_of("events:\n  - {at_s: 0.5, fault: {sensor: heave, kind: offset}}\n"),
                       "events[0].fault.value"));
  EXPECT_TRUE(Contains(error_of("events:\n  - {at_s: 0.5, fault: {sensor: heave, kind: "
                                "breakdown, duration_s: 0}}\n"),
                       "events[0].fault.duration_s"));
  EXPECT_TRUE(Contains(error_of("events:\n  - {at_s: 0.5, fault: {sensor: heave, kind: "
                                "outliers, amplitude: 1}}\n"),
                       "events[0].fault.rate_hz"));
}

TEST(FaultLoader, ClearAllAndClearOneSensorLoad) {
  const Scenario s = parse_scenario(
      "events:\n"
      "  - {at_s: 0.5, fault: {sensor: wheel_fr, kind: offset, value: 0.01}}\n"
      "  - {at_s: 1.0, clear: wheel_fr}\n"
      "  - {at_s: 1.5, clear: all}\n",
      kOrigin);
  ASSERT_EQ(s.events.size(), 3u);
  ASSERT_TRUE(s.events[1].clear.has_value());
  EXPECT_EQ(s.events[1].clear->sensor, std::optional<SensorId>(SensorId::kWheelFr));
  EXPECT_EQ(s.events[1].at_s, 1.0);
  ASSERT_TRUE(s.events[2].clear.has_value());
  EXPECT_FALSE(s.events[2].clear->sensor.has_value());
  EXPECT_FALSE(s.events[2].fault.has_value());

  const std::string msg = error_of("events:\n  - {at_s: 1.0, clear: wheely}\n");
  EXPECT_TRUE(Contains(msg, "events[0].clear"));
  EXPECT_TRUE(Contains(msg, "'wheely'"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(2)) << msg;
}

TEST(FaultLoader, FtcEventsAndSectionLoad) {
  const Scenario s = parse_scenario(
      "ftc: {enabled: off, detection_delay_s: 0.02}\n"
      "events:\n"
      "  - {at_s: 0.5, ftc: on}\n"
      "  - {at_s: 0.7, ftc: false}\n",
      kOrigin);
  EXPECT_FALSE(s.ftc.enabled);
  EXPECT_EQ(s.ftc.detection_delay_s, 0.02);
  ASSERT_EQ(s.events.size(), 2u);
  EXPECT_EQ(s.events[0].ftc, std::optional<bool>(true));
  EXPECT_EQ(s.events[1].ftc, std::optional<bool>(false));
  EXPECT_TRUE(Contains(error_of("events:\n  - {at_s: 0.5, ftc: maybe}\n"), "events[0].ftc"));
}

TEST(FaultLoader, PaperFaultScenariosLoad) {
  const std::string dir = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";
  for (const auto& [file, sensor] : {std::pair{"heave-fault.yaml", SensorId::kHeave},
                                     std::pair{"heave-fault-ftc.yaml", SensorId::kHeave},
                                     std::pair{"force-fault.yaml", SensorId::kForceFr}}) {
    SCOPED_TRACE(file);
    const Scenario s = load_scenario(dir + file);
    ASSERT_EQ(s.events.size(), 1u);
    ASSERT_TRUE(s.events[0].fault.has_value());
    EXPECT_EQ(s.events[0].fault->sensor, sensor);
    EXPECT_EQ(s.events[0].fault->kind, FaultKind::kBreakdown);
    EXPECT_EQ(s.events[0].fault->start_s, 0.5);
  }
}

// ---------------------------------------------------------------------------------------
// 9. Through the simulation loop.

TEST(FaultSimulation, PaperHeaveBreakdown) {
  Scenario sc =
      load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/heave-fault.yaml");
  sc.duration_s = 0.6;
  Simulation sim(sc);
  const std::uint64_t n = sim.steps_for(0.6);
  ASSERT_EQ(n, 6000u);
  FaultMask heave_down{};
  heave_down[sensor_index(SensorId::kHeave)] = bit(FaultKind::kBreakdown);
  std::vector<SimEvent> fault_events;
  double max_abs_z_after = 0.0;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    for (const SimEvent& e : sim.events()) {
      if (e.type == SimEvent::Type::kFaultStarted || e.type == SimEvent::Type::kFaultEnded)
        fault_events.push_back(e);
    }
    ASSERT_EQ(s.step, k);
    if (k >= 5000) {
      ASSERT_EQ(s.y[idx::kHeave], 0.0) << "t = " << s.t_s;
      ASSERT_EQ(s.y[idx::kHeaveVelocity], 0.0) << "t = " << s.t_s;
      ASSERT_NE(s.x[idx::kHeave], 0.0) << "true state zeroed at t = " << s.t_s;
      ASSERT_NE(s.x[idx::kHeaveVelocity], 0.0) << "true state zeroed at t = " << s.t_s;
      ASSERT_EQ(s.faults, heave_down) << "t = " << s.t_s << ": " << describe(s.faults);
      for (int i = 0; i < kNumStates; ++i) {
        if (i != idx::kHeave && i != idx::kHeaveVelocity) {
          ASSERT_EQ(s.y[i], s.x[i]) << "state " << i << " at t = " << s.t_s;
        }
      }
      max_abs_z_after = std::max(max_abs_z_after, std::abs(s.x[idx::kHeave]));
    } else {
      ASSERT_EQ(s.y, s.x) << "t = " << s.t_s;
      ASSERT_EQ(s.faults, FaultMask{}) << "t = " << s.t_s << ": " << describe(s.faults);
    }
    if (k < n) {
      ASSERT_TRUE(sim.finish_step().ok) << "t = " << s.t_s;
    }
  }
  EXPECT_GT(max_abs_z_after, 1e-3);  // the body really moves while its sensor reads 0
  ASSERT_EQ(fault_events.size(), 1u);
  const SimEvent& e = fault_events[0];
  EXPECT_EQ(e.type, SimEvent::Type::kFaultStarted);
  EXPECT_EQ(e.step, 5000u);
  EXPECT_NEAR(e.t_s, 0.5, 1e-12);
  EXPECT_EQ(e.sensor, SensorId::kHeave);
  EXPECT_EQ(e.kinds, bit(FaultKind::kBreakdown));
}

TEST(FaultSimulation, ScenarioValidationChecksTheEventsFaults) {
  // validate(Scenario) "checks every value a scenario holds (... events)", so a bad fault in
  // the timeline is refused before the run, not thrown from begin_step when it comes due.
  Scenario sc;
  sc.duration_s = 0.01;
  sc.events.push_back(TimelineEvent::start_fault(0.0, make(SensorId::kHeave, FaultKind::kStuck)));
  FaultSpec bad = noise(SensorId::kHeave, -1.0);
  sc.events.push_back(TimelineEvent::start_fault(0.005, bad));
  try {
    validate(sc);
    ADD_FAILURE() << "validate(Scenario) accepted events[1].fault.sigma = -1";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("events[1].fault.sigma", 0), 0u) << e.what();
  }
  EXPECT_THROW(Simulation{sc}, std::invalid_argument);
}

TEST(FaultSimulation, LiveAddAndClearReachTheSamples) {
  // A few passive samples: a fault added live at step 10 and cleared at step 20.
  const Scenario sc = parse_scenario("controller: {mode: passive}\n", kOrigin);
  Simulation sim(sc);
  std::vector<SimEvent> fault_events;
  for (std::uint64_t k = 0; k < 30; ++k) {
    if (k == 10) {
      FaultSpec f = make(SensorId::kPitch, FaultKind::kOffset, sim.time_s(), 0.5);
      sim.add_fault(f);
    }
    if (k == 20) sim.clear_faults(std::nullopt);
    const Sample& s = sim.begin_step();
    for (const SimEvent& e : sim.events()) {
      if (e.type == SimEvent::Type::kFaultStarted || e.type == SimEvent::Type::kFaultEnded)
        fault_events.push_back(e);
    }
    const bool on = k >= 10 && k < 20;
    EXPECT_EQ(s.y[idx::kPitch], on ? s.x[idx::kPitch] + 0.5 : s.x[idx::kPitch]) << "k = " << k;
    EXPECT_EQ(s.y[idx::kPitchRate], on ? s.x[idx::kPitchRate] + 0.5 : s.x[idx::kPitchRate])
        << "k = " << k;
    EXPECT_EQ(s.faults[sensor_index(SensorId::kPitch)], on ? bit(FaultKind::kOffset) : 0)
        << "k = " << k;
    ASSERT_TRUE(sim.finish_step().ok);
  }
  ASSERT_EQ(fault_events.size(), 2u);
  EXPECT_EQ(fault_events[0].type, SimEvent::Type::kFaultStarted);
  EXPECT_EQ(fault_events[0].step, 10u);
  EXPECT_EQ(fault_events[0].sensor, SensorId::kPitch);
  EXPECT_EQ(fault_events[0].kinds, bit(FaultKind::kOffset));
  EXPECT_EQ(fault_events[1].type, SimEvent::Type::kFaultEnded);
  EXPECT_EQ(fault_events[1].step, 20u);
  EXPECT_EQ(fault_events[1].kinds, bit(FaultKind::kOffset));
}

// --- Sensor ranges: what a sensor can report --------------------------------------------

TEST(SensorRanges, DefaultsCoverEveryStateOfEverySensorAndValidate) {
  const SensorRanges r = default_sensor_ranges();
  EXPECT_NO_THROW(validate(r));
  for (int s = 0; s < kNumSensors; ++s) {
    const auto sensor = static_cast<SensorId>(s);
    for (int j = 0; j < states_of(sensor).count; ++j) EXPECT_GT(r[s].limit[j], 0.0) << s;
  }
  EXPECT_EQ(r[sensor_index(SensorId::kSpoolRr)].limit[0], 0.015);
  EXPECT_EQ(r[sensor_index(SensorId::kForceFr)].limit[0], 2.0 * 10342500.0);
  EXPECT_EQ(r[sensor_index(SensorId::kPitch)].limit[1], 5.24);
  EXPECT_EQ(range_key(SensorId::kHeave, 1), "range_m_s");
  EXPECT_EQ(range_key(SensorId::kRoll, 0), "range_rad");
  EXPECT_EQ(range_key(SensorId::kForceRl, 0), "range_pa");
}

TEST(SensorRanges, ABadLimitIsRefusedNamingItsKey) {
  SensorRanges r = default_sensor_ranges();
  r[sensor_index(SensorId::kWheelRl)].limit[1] = -1.0;
  try {
    validate(r);
    FAIL() << "a negative range validated";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Contains(e.what(), "sensors.wheel_rl.range_m_s = -1: expected"));
  }
  r = default_sensor_ranges();
  r[sensor_index(SensorId::kForceFl)].limit[0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(validate(r), std::invalid_argument);
}

TEST(SensorRanges, ReadingsBeyondARangeReadItsLimitAndAreFlagged) {
  const SensorRanges r = default_sensor_ranges();
  const State last = State::Zero();
  State y = State::Zero();
  y[idx::spool_position(2)] = 1e308;    // spool_rr
  y[idx::load_pressure(0)] = -1e300;    // force_fr
  y[idx::kPitchRate] = 5.24;            // pitch: exactly at its limit
  y[idx::kRoll] = 0.4999;               // roll: inside
  y[idx::unsprung_velocity(1)] = -4.0;  // wheel_fl: inside
  const State before = y;
  const SaturationMask m = clip_to_ranges(r, last, y);
  EXPECT_EQ(y[idx::spool_position(2)], 0.015);
  EXPECT_EQ(y[idx::load_pressure(0)], -2.0 * 10342500.0);
  EXPECT_EQ(y[idx::kPitchRate], 5.24);
  EXPECT_EQ(y[idx::kRoll], before[idx::kRoll]);
  EXPECT_EQ(y[idx::unsprung_velocity(1)], -4.0);
  const auto b = [](SensorId s) { return static_cast<SaturationMask>(1u << sensor_index(s)); };
  EXPECT_EQ(m, b(SensorId::kSpoolRr) | b(SensorId::kForceFr) | b(SensorId::kPitch));
  EXPECT_EQ(describe_saturation(m), "pitch;spool_rr;force_fr");
  EXPECT_EQ(describe_saturation(0), "none");
}

TEST(SensorRanges, InfinitiesReadTheLimitsAndANanHoldsThePreviousReading) {
  const SensorRanges r = default_sensor_ranges();
  State last = State::Zero();
  last[idx::kHeaveVelocity] = 0.125;
  State y = State::Zero();
  y[idx::kHeave] = std::numeric_limits<double>::infinity();
  y[idx::kHeaveVelocity] = std::numeric_limits<double>::quiet_NaN();
  y[idx::spool_position(0)] = -std::numeric_limits<double>::infinity();
  const SaturationMask m = clip_to_ranges(r, last, y);
  EXPECT_EQ(y[idx::kHeave], 0.5);
  EXPECT_EQ(y[idx::kHeaveVelocity], 0.125);
  EXPECT_EQ(y[idx::spool_position(0)], -0.015);
  EXPECT_TRUE(y.allFinite());
  EXPECT_EQ(m, (1u << sensor_index(SensorId::kHeave)) | (1u << sensor_index(SensorId::kSpoolFr)));
}

TEST(SensorRanges, TheLoopClipsAFaultyReadingAndFlagsItInTheSample) {
  // The command: an offset of 1e308 on the rear-right LVDT, on the active car.
  Scenario sc = parse_scenario("controller: {mode: smc}\n", kOrigin);
  Simulation sim(sc);
  for (std::uint64_t k = 0; k < 20; ++k) {
    if (k == 10) sim.add_fault(make(SensorId::kSpoolRr, FaultKind::kOffset, sim.time_s(), 1e308));
    const Sample& s = sim.begin_step();
    const bool on = k >= 10;
    EXPECT_EQ(s.y[idx::spool_position(2)], on ? 0.015 : s.x[idx::spool_position(2)]) << k;
    EXPECT_EQ(s.saturated_sensors, on ? 1u << sensor_index(SensorId::kSpoolRr) : 0u) << k;
    ASSERT_TRUE(sim.finish_step().ok) << k;
  }
  EXPECT_EQ(sim.run_stats().saturated_reading_samples, 10);
}

TEST(SensorRanges, LoadFromTheScenarioAndBadKeysNameFileLineAndWhatIsAllowed) {
  const Scenario sc = parse_scenario(
      "sensors:\n"
      "  spool_rr: {range_m: 0.02}\n"
      "  pitch:\n"
      "    range_rad_s: 3.0\n",
      kOrigin);
  EXPECT_EQ(sc.sensor_ranges[sensor_index(SensorId::kSpoolRr)].limit[0], 0.02);
  EXPECT_EQ(sc.sensor_ranges[sensor_index(SensorId::kPitch)].limit[1], 3.0);
  EXPECT_EQ(sc.sensor_ranges[sensor_index(SensorId::kPitch)].limit[0], 0.5);  // kept

  std::string msg = error_of("name: t\nsensors:\n  spool_rx: {range_m: 0.02}\n");
  EXPECT_TRUE(Contains(msg, kOrigin));
  EXPECT_TRUE(Contains(msg, "sensors.spool_rx: unknown key; expected one of: heave, pitch"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(3)) << msg;

  msg = error_of("name: t\nsensors:\n  spool_rr:\n    range_rad: 0.02\n");
  EXPECT_TRUE(Contains(msg, "sensors.spool_rr.range_rad: unknown key; expected one of: range_m"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(4)) << msg;

  msg = error_of("name: t\nsensors:\n  heave: {range_m: 0.5, range_m_s: 0}\n");
  EXPECT_TRUE(Contains(msg, "sensors.heave.range_m_s = 0: expected a finite value > 0"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(3)) << msg;

  msg = error_of("name: t\nsensors:\n  force_fr:\n    range_pa: lots\n");
  EXPECT_TRUE(Contains(msg, "sensors.force_fr.range_pa: 'lots' is not a number"));
  EXPECT_EQ(reported_line(msg), std::optional<int>(4)) << msg;

  msg = error_of("name: t\nsensors: [1, 2]\n");
  EXPECT_TRUE(Contains(msg, "sensors: expected a mapping of keys"));
}

TEST(SensorRanges, TheLoopsVectorClipIsClipToRangesForEveryKindOfReading) {
  // RangeClip takes a shortcut when every reading is inside its range; whatever the readings,
  // its readings and flags are clip_to_ranges' own. Readings drawn around each limit: inside,
  // exactly on it, beyond, infinite, NaN.
  SensorRanges r = default_sensor_ranges();
  r[sensor_index(SensorId::kRoll)].limit = {0.25, 2.0};  // not the defaults everywhere
  const RangeClip clip(r);
  State limit = State::Zero();
  for (int s = 0; s < kNumSensors; ++s) {
    const SensorStates st = states_of(static_cast<SensorId>(s));
    for (int j = 0; j < st.count; ++j) limit[st.index[j]] = r[s].limit[j];
  }
  const double kInf = std::numeric_limits<double>::infinity();
  const double kNan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> factors = {0.0, 0.5, -0.999999, 1.0, -1.0, 1.0000001, -3.0};
  std::uint64_t rng = 12345;
  auto next = [&rng] {
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return rng >> 33;
  };
  int shortcuts = 0, clipped = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    State y, last;
    for (int i = 0; i < kNumStates; ++i) {
      last[i] = 0.1 * limit[i];
      // Mostly inside (the common case), now and then one of the edge readings.
      const auto pick = next() % 64;
      y[i] = pick < 57   ? factors[pick % 3] * limit[i]
             : pick < 61 ? factors[pick - 57 + 3] * limit[i]
             : pick < 62 ? kInf
             : pick < 63 ? -kInf
                         : kNan;
    }
    State a = y, b = y;
    const SaturationMask ma = clip(last, a);
    const SaturationMask mb = clip_to_ranges(r, last, b);
    ASSERT_EQ(ma, mb) << "trial " << trial;
    for (int i = 0; i < kNumStates; ++i)
      ASSERT_EQ(a[i], b[i]) << "trial " << trial << " state " << i;
    (ma ? clipped : shortcuts) += 1;
  }
  EXPECT_GT(shortcuts, 100);  // both paths were taken
  EXPECT_GT(clipped, 100);
}

}  // namespace
}  // namespace suspftc
