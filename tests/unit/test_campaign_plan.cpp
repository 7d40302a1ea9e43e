// A campaign's plan computed from the run index: the rows' parameters are those of the eager
// expansion it replaced (the runs.csv columns of every run, hashed as that expansion's
// fingerprint was, for specs that use every axis), and a plan's size costs no memory: a spec
// of 3e8 runs is refused with its count, or, under a larger limit, is made in milliseconds
// without allocating its runs.
#include <gtest/gtest.h>
#include <malloc.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include "../../common/src/campaign/internal.hpp"
#include "suspftc/campaign/campaign.hpp"

namespace suspftc::campaign {
namespace {

std::string paper(const char* f) {
  return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + f;
}
std::string grid_spec() {
  return "name: grid-mix\nbase:\n  scenario: " + paper("active.yaml") +
         "\n  set: {duration_s: 0.3}\nwindow_s: [0.05, end]\n"
         "grid:\n  sensors: [heave, wheel_fl, spool_rr, force_fl]\n"
         "  kinds:\n    breakdown: {}\n    stuck: {}\n"
         "    outliers: {amplitude: {heave: [0.01, 0.02], wheel: 0.01, spool: 0.001, force: "
         "1.0e6}, rate_hz: [10, 50]}\n"
         "    gain: {value: [0.5, 1.5]}\n"
         "  onsets_s: [0.1, 0.2]\n  durations_s: [permanent, 0.1]\n  seeds: [1, 2]\n"
         "  roads: [{name: paper, road: base}, {name: bump, road: {kind: bump, height_m: 0.05}}]\n"
         "  speeds_m_s: [10, 20]\n  modes: [smc, passive]\n  ftc: [off, on]\n"
         "  parameters:\n    vehicle.sprung_mass_kg: [1200, 1800]\n    duration_s: [0.3, 0.25]\n";
}
std::string oat_spec() {
  return "name: oat\nbase:\n  scenario: " + paper("active.yaml") +
         "\n  set: {duration_s: 0.3}\n"
         "grid:\n  sensors: [heave, pitch]\n  kinds: {breakdown: {}, offset: {value: [0.01, "
         "0.02]}}\n"
         "  onsets_s: [0.1]\n  seeds: [3]\n  ftc: [off, on]\n"
         "  parameters:\n    vehicle.sprung_mass_kg: [1200, 1800]\n    duration_s: [0.25]\n"
         "  parameter_combination: one_at_a_time\n";
}
std::string sampled_spec() {
  return "name: sampled\nbase:\n  scenario: " + paper("active.yaml") +
         "\n  set: {duration_s: 0.3}\nsampling: {draws: 60, seed: 11}\n"
         "grid:\n  sensors: all\n  kinds:\n    breakdown: {}\n    stuck: {value: [last, 0.01]}\n"
         "    noise: {sigma: {heave: {log_uniform: [1.0e-4, 1.0e-2]}, pitch: 0.01, roll: [0.01, "
         "0.02], wheel: 0.01, spool: 0.001, force: 1.0e5}}\n"
         "  onsets_s: {uniform: [0.05, 0.2]}\n  durations_s: [permanent, 0.05]\n  seeds: "
         "{integers: [1, 3]}\n"
         "  roads: [{name: paper, road: base}, {name: bump, road: {kind: bump, height_m: 0.05}}]\n"
         "  speeds_m_s: [10, 20]\n  modes: [smc, passive]\n  ftc: [off, on]\n"
         "  parameters:\n    vehicle.sprung_mass_kg: {uniform: [1200, 1800]}\n";
}
// FNV-1a over the columns and every run's columns, as the eager expansion's fingerprint was.
// with_header false: the runs' columns alone (a metric column added since changes the header,
// not the runs).
std::uint64_t rows_hash(const Plan& plan, bool with_header = true) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  const auto feed = [&h](const std::string& s) {
    for (const char c : s) {
      h ^= static_cast<unsigned char>(c);
      h *= 0x100000001b3ULL;
    }
    h ^= '\n';
    h *= 0x100000001b3ULL;
  };
  if (with_header) feed(detail::csv_header(plan));
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const campaign::Run r = plan.run(i);
    EXPECT_EQ(r.index, i);
    feed(detail::csv_prefix(plan, r));
  }
  return h;
}

// The figures are the eager expansion's (the commit before plans were computed from the
// index), for these specs: a grid of every axis (roads, speeds, seeds, modes smc and passive,
// durations, two parameter axes, per-group field lists), one parameter at a time, and a
// sampled campaign with ranges, integers, roads, modes and a parameter range.
TEST(CampaignPlan, EveryRunIsTheEagerExpansionsRun) {
  struct Case {
    const char* name;
    std::string spec;
    std::size_t runs;
    std::uint64_t hash;
  };
  // The runs' columns alone: taken where the plan's header-and-rows hash still equalled the
  // eager expansion's (0xea36cdcc3407a3df, 0x478f2dbf9283f141, 0x810ed2f054c012ee); the
  // header has grown a metric column since, the runs have not changed.
  for (const Case& c : {Case{"grid", grid_spec(), 13376, 0x59b5065e72e8a993ULL},
                        Case{"oat", oat_spec(), 56, 0xedad580b5a36b2a5ULL},
                        Case{"sampled", sampled_spec(), 207, 0xf2528eace7f32d5eULL}}) {
    const Plan plan = parse_campaign(c.spec, c.name, ".");
    EXPECT_EQ(plan.size(), c.runs) << c.name;
    EXPECT_EQ(rows_hash(plan, false), c.hash) << c.name;
    for (std::size_t i = 0; i < plan.size(); i += 97) {  // the cheap pair is the run's own
      const campaign::Run r = plan.run(i);
      EXPECT_EQ(plan.baselines_of(i), std::make_pair(r.reference, r.passive)) << c.name << i;
    }
  }
}

std::string huge_spec() {
  // 15 sensors x 2 kinds x 100 onsets x 1000 seeds x 100 speeds x ftc off/on = 6e8 fault runs.
  std::string onsets, seeds, speeds;
  for (int i = 0; i < 100; ++i) onsets += (i ? ", " : "") + std::to_string(0.1 + 0.001 * i);
  for (int i = 0; i < 1000; ++i) seeds += (i ? ", " : "") + std::to_string(i + 1);
  for (int i = 0; i < 100; ++i) speeds += (i ? ", " : "") + std::to_string(5 + i);
  return "name: huge\nbase:\n  scenario: " + paper("active.yaml") +
         "\n  set: {duration_s: 0.3}\n"
         "grid:\n  sensors: all\n  kinds: {breakdown: {}, stuck: {}}\n"
         "  onsets_s: [" +
         onsets + "]\n  seeds: [" + seeds + "]\n  speeds_m_s: [" + speeds + "]\n  ftc: [off, on]\n";
}

TEST(CampaignPlan, AHugeSpecIsRefusedWithItsCountOrMadeWithoutItsRuns) {
  const std::string spec = huge_spec();
  try {
    parse_campaign(spec, "huge.yaml", ".");
    FAIL() << "a plan of 6e8 runs was made under the default limit";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.yaml: the plan expands to 600200000 runs "
                                         "(600000000 fault runs and 200000 baselines): more than "
                                         "the limit of 10000000 runs"),
              std::string::npos)
        << e.what();
  }
  PlanLimits limits;
  limits.max_runs = 1'000'000'000;
  const std::size_t before = mallinfo2().uordblks;
  const auto t0 = std::chrono::steady_clock::now();
  const Plan plan = parse_campaign(spec, "huge.yaml", ".", limits);
  const campaign::Run last = plan.run(plan.size() - 1);
  const double made_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::size_t grown = mallinfo2().uordblks - before;
  EXPECT_EQ(plan.size(), 600'200'000u);
  // The eager expansion took ~8 KB a run (2.4 GB for 3e5 runs): this one keeps the axes and a
  // bounded cache of scenarios, well under a byte a run.
  EXPECT_LT(grown, 64u << 20) << "bytes held by the plan";
  EXPECT_LT(made_s, 30.0);  // seconds on a loaded machine; ~0.1 s idle
  ASSERT_TRUE(last.fault);
  EXPECT_EQ(last.fault->sensor, SensorId::kForceRl);
  EXPECT_EQ(last.fault->kind, FaultKind::kStuck);
  EXPECT_DOUBLE_EQ(last.fault->start_s, 0.199);
  EXPECT_EQ(last.ftc, "on");
  EXPECT_EQ(last.seed, "1000");
  EXPECT_EQ(last.speed, "104");
  EXPECT_EQ(last.reference, 2u * 99'999u);
  EXPECT_EQ(last.passive, 2u * 99'999u + 1u);
  RecordProperty("plan_bytes", std::to_string(grown));
  RecordProperty("plan_made_s", std::to_string(made_s));
}

}  // namespace
}  // namespace suspftc::campaign
