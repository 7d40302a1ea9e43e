// The campaign engine in-process: a row depends only on its run (jobs 1 and 2, shards merged,
// an interrupted and resumed campaign all write the same bytes), a solver failure is an error
// row, the baselines and ratios are what the rows say, and the spec's own checks. Small specs,
// short runs: the whole suite takes a few seconds.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../../common/src/campaign/internal.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/model/parameters.hpp"

namespace suspftc::campaign {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

// campaign.json without its timings: what must be equal between equivalent campaigns.
std::string json_head(const fs::path& dir) {
  const std::string j = read_all(dir / "campaign.json");
  return j.substr(0, j.find("\"timings\""));
}

std::string paper(const char* file) {
  return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + file;
}

// Two seeds, two sensors, three kinds (one of them random), FTC off and on, 0.3 s runs:
// 4 baselines + 2 x 2 x 3 x 2 = 28 rows.
std::string small_spec() {
  return "name: small\n"
         "base:\n  scenario: " +
         paper("active.yaml") +
         "\n  set: {duration_s: 0.3, ftc.source: truth}\n"
         "window_s: [0.05, end]\n"
         "grid:\n"
         "  sensors: [heave, force_fr]\n"
         "  kinds:\n"
         "    breakdown: {}\n"
         "    noise: {sigma: {heave: 0.005, force: 5.0e5}}\n"
         "    offset: {value: {heave: 0.01, force: 1.0e6}}\n"
         "  onsets_s: [0.1]\n"
         "  seeds: [1, 2]\n"
         "  ftc: [off, on]\n";
}

class Campaign : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("suspftc_campaign_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  Report run(const Plan& plan, const std::string& out, int jobs, int shard = 0, int shards = 1,
             bool resume = false, const std::atomic<bool>* stop = nullptr,
             std::function<void(const Progress&)> progress = {}) const {
    Options o;
    o.out_dir = (dir_ / out).string();
    o.jobs = jobs;
    o.shard_index = shard;
    o.shard_count = shards;
    o.resume = resume;
    o.stop = stop;
    o.on_progress = std::move(progress);
    o.progress_period_s = 0.001;
    o.code_version = "test";
    return run_campaign(plan, o);
  }
  fs::path dir_;
};

TEST_F(Campaign, ThePlanPutsBaselinesFirstAndPairsFtcOffAndOn) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_EQ(plan.size(), 28u);
  EXPECT_EQ(plan.fault_runs(), 24u);
  for (std::size_t i = 0; i < plan.size(); ++i) EXPECT_EQ(plan.run(i).index, i);
  EXPECT_EQ(plan.run(0).role, Role::kFaultFree);
  EXPECT_EQ(plan.run(1).role, Role::kPassive);
  EXPECT_EQ(plan.run(0).seed, "1");
  EXPECT_EQ(plan.run(2).seed, "2");
  const campaign::Run& f = plan.run(4);
  ASSERT_TRUE(f.fault);
  EXPECT_EQ(f.fault->sensor, SensorId::kHeave);
  EXPECT_EQ(f.fault->kind, FaultKind::kBreakdown);
  EXPECT_DOUBLE_EQ(f.fault->start_s, 0.1);
  EXPECT_EQ(f.ftc, "off");
  EXPECT_EQ(plan.run(5).ftc, "on");
  EXPECT_EQ(f.reference, 0u);
  EXPECT_EQ(f.passive, 1u);
  // The second seed's runs compare with the second seed's baselines.
  EXPECT_EQ(plan.run(plan.size() - 1).seed, "2");
  EXPECT_EQ(plan.run(plan.size() - 1).reference, 2u);
  EXPECT_EQ(plan.run(plan.size() - 1).passive, 3u);
  // The per-group magnitude of the force sensor is its own.
  bool force_noise = false;
  for (std::size_t at = 0; at < plan.size(); ++at) {
    const campaign::Run r = plan.run(at);
    if (r.fault && r.fault->sensor == SensorId::kForceFr && r.fault->kind == FaultKind::kNoise) {
      EXPECT_DOUBLE_EQ(r.fault->sigma, 5.0e5);
      EXPECT_EQ(r.magnitude, "sigma=500000");
      force_noise = true;
    }
  }
  EXPECT_TRUE(force_noise);
  // A run's scenario is the base plus its fault, in time order.
  const Scenario s = scenario_of(plan, f);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_TRUE(s.events[0].fault);
  EXPECT_DOUBLE_EQ(s.duration_s, 0.3);
}

TEST_F(Campaign, OneJobAndTwoJobsWriteTheSameBytes) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  const Report a = run(plan, "j1", 1);
  const Report b = run(plan, "j2", 2);
  ASSERT_TRUE(a.complete && b.complete);
  EXPECT_EQ(a.rows, 28u);
  EXPECT_EQ(a.failed, 0u);
  EXPECT_TRUE(a.summary);
  for (const char* f : {"runs.csv", "summary.md", "criticality.csv"}) {
    EXPECT_EQ(read_all(dir_ / "j1" / f), read_all(dir_ / "j2" / f)) << f;
  }
  EXPECT_EQ(json_head(dir_ / "j1"), json_head(dir_ / "j2"));
  EXPECT_FALSE(fs::exists(dir_ / "j1" / "runs.partial.csv"));
  // The rows come in index order.
  const auto lines = lines_of(read_all(dir_ / "j2" / "runs.csv"));
  ASSERT_EQ(lines.size(), 29u);
  for (std::size_t i = 1; i < lines.size(); ++i)
    EXPECT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(i - 1));
}

TEST_F(Campaign, MergedShardsEqualTheUnshardedRunByteForByte) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_TRUE(run(plan, "whole", 2).complete);
  std::vector<std::string> shards;
  for (int i = 0; i < 3; ++i) {
    const Report r = run(plan, "shard" + std::to_string(i), 1, i, 3);
    ASSERT_TRUE(r.complete);
    EXPECT_FALSE(r.summary);  // a shard alone has no matrix
    shards.push_back((dir_ / ("shard" + std::to_string(i))).string());
  }
  // Shard 1 holds rows 1, 4, 7, ...: it computed baseline 0 for its rows without writing it.
  const auto s1 = lines_of(read_all(dir_ / "shard1" / "runs.csv"));
  ASSERT_GT(s1.size(), 1u);
  EXPECT_EQ(s1[1].substr(0, 2), "1,");
  EXPECT_EQ(s1[2].substr(0, 2), "4,");
  // Given in any order.
  const Report m = merge_campaigns({shards[2], shards[0], shards[1]}, (dir_ / "merged").string());
  EXPECT_EQ(m.rows, 28u);
  for (const char* f : {"runs.csv", "summary.md", "criticality.csv"}) {
    EXPECT_EQ(read_all(dir_ / "whole" / f), read_all(dir_ / "merged" / f)) << f;
  }
  EXPECT_EQ(json_head(dir_ / "whole"), json_head(dir_ / "merged"));
  EXPECT_NE(read_all(dir_ / "merged" / "campaign.json").find("\"shard\": \"2/3\""),
            std::string::npos);

  // A missing shard, a shard twice and a shard of another campaign are refused.
  EXPECT_THROW(merge_campaigns({shards[0], shards[1]}, (dir_ / "m2").string()), CampaignError);
  EXPECT_THROW(
      merge_campaigns({shards[0], shards[0], shards[1], shards[2]}, (dir_ / "m3").string()),
      CampaignError);
  std::string other_spec = small_spec();
  other_spec.replace(other_spec.find("seeds: [1, 2]"), 13, "seeds: [1, 3]");
  const Plan other = load_campaign(write("other.yaml", other_spec));
  ASSERT_TRUE(run(other, "other0", 1, 0, 3).complete);
  try {
    merge_campaigns({(dir_ / "other0").string(), shards[1], shards[2]}, (dir_ / "m4").string());
    FAIL() << "merged shards of two campaigns";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("not a shard of the same campaign"), std::string::npos)
        << e.what();
  }
}

TEST_F(Campaign, AStopKeepsTheFinishedRowsAndAResumeCompletesThemIdentically) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_TRUE(run(plan, "whole", 2).complete);
  std::atomic<bool> stop{false};
  const Report first = run(plan, "stopped", 2, 0, 1, false, &stop, [&](const Progress& p) {
    if (p.done >= 8) stop = true;
  });
  ASSERT_FALSE(first.complete);
  EXPECT_FALSE(first.summary);
  EXPECT_GE(first.rows, 4u);
  EXPECT_LT(first.rows, 28u);
  EXPECT_FALSE(fs::exists(dir_ / "stopped" / "summary.md"));
  EXPECT_NE(read_all(dir_ / "stopped" / "campaign.json").find("\"complete\": false"),
            std::string::npos);
  // Without --resume the folder is refused, not overwritten.
  EXPECT_THROW(run(plan, "stopped", 2), CampaignError);
  const Report second = run(plan, "stopped", 2, 0, 1, true);
  ASSERT_TRUE(second.complete);
  EXPECT_EQ(second.resumed, first.rows);
  EXPECT_EQ(second.rows, 28u);
  for (const char* f : {"runs.csv", "summary.md", "criticality.csv"}) {
    EXPECT_EQ(read_all(dir_ / "whole" / f), read_all(dir_ / "stopped" / f)) << f;
  }
  // A complete campaign resumed runs nothing.
  const Report third = run(plan, "stopped", 2, 0, 1, true);
  EXPECT_EQ(third.computed, 0u);
  EXPECT_EQ(read_all(dir_ / "whole" / "runs.csv"), read_all(dir_ / "stopped" / "runs.csv"));
}

TEST_F(Campaign, ResumeFromTheJournalOfAKilledCampaign) {
  // A kill leaves runs.partial.csv, its last line possibly cut short: the rows before it are
  // kept, the cut one is run again.
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_TRUE(run(plan, "whole", 2).complete);
  const auto lines = lines_of(read_all(dir_ / "whole" / "runs.csv"));
  fs::create_directories(dir_ / "killed");
  {
    std::ofstream j(dir_ / "killed" / "runs.partial.csv");
    j << lines[0] << "\n" << lines[3] << "\n" << lines[1] << "\n" << lines[9] << "\n";
    j << lines[10].substr(0, lines[10].size() / 2);  // no newline: the kill cut it here
  }
  const Report r = run(plan, "killed", 2, 0, 1, true);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.resumed, 3u);
  EXPECT_EQ(read_all(dir_ / "whole" / "runs.csv"), read_all(dir_ / "killed" / "runs.csv"));
  EXPECT_EQ(read_all(dir_ / "whole" / "summary.md"), read_all(dir_ / "killed" / "summary.md"));
}

TEST_F(Campaign, ResumeRefusesTheFolderOfAnotherSpec) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_TRUE(run(plan, "out", 1).complete);
  std::string other_spec = small_spec();
  other_spec.replace(other_spec.find("onsets_s: [0.1]"), 15, "onsets_s: [0.2]");
  const Plan other = load_campaign(write("other.yaml", other_spec));
  try {
    run(other, "out", 1, 0, 1, true);
    FAIL() << "resumed another spec's rows";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("another spec"), std::string::npos) << e.what();
  }
}

// A campaign's folder records what its rows were made from (the resolved base scenario, the
// window, the degradation and verdict settings, the code version), from before its first run:
// a resume or a merge with any of them changed is refused, naming what differs.
TEST_F(Campaign, ResumeAndMergeRefuseAChangedCampaignNamingWhatDiffers) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  std::atomic<bool> stop{false};
  bool json_before_the_end = false;
  const Report first = run(plan, "stopped", 2, 0, 1, false, &stop, [&](const Progress& p) {
    // A SIGKILL now would leave this campaign.json beside the journal.
    json_before_the_end =
        json_before_the_end ||
        read_all(dir_ / "stopped" / "campaign.json").find("\"complete\": false") !=
            std::string::npos;
    if (p.done >= 6) stop = true;
  });
  ASSERT_FALSE(first.complete);
  EXPECT_TRUE(json_before_the_end);
  const std::string before = read_all(dir_ / "stopped" / "runs.csv");

  // A copy of the base scenario with one key changed in the file itself.
  std::string base_text = read_all(paper("active.yaml"));
  base_text.replace(base_text.find("frequency_rad_s: 9.0"), 20, "frequency_rad_s: 8.0");
  const std::string edited_base = write("active-edited.yaml", base_text);

  const auto changed = [&](const std::string& from, const std::string& to) {
    std::string s = small_spec();
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  struct Case {
    std::string what, spec, expected;
    std::string version = "test";
  };
  const std::vector<Case> cases = {
      {"base duration_s", changed("duration_s: 0.3", "duration_s: 0.25"),
       "base scenario key duration_s: 0.25 in this campaign, 0.3 in the folder"},
      {"a base.set override", changed("ftc.source: truth", "ftc.source: detector"),
       "base scenario key ftc.source: detector in this campaign, truth in the folder"},
      {"the base file", changed(paper("active.yaml"), edited_base),
       "base scenario key road.frequency_rad_s: 8.0 in this campaign, 9.0 in the folder"},
      {"window_s", changed("window_s: [0.05, end]", "window_s: [0.1, end]"),
       "window_s: [0.1, end] in this campaign, [0.05, end] in the folder"},
      {"a verdict setting", small_spec() + "verdicts: {negligible_ratio: 1.2}\n",
       "verdicts.negligible_ratio: 1.2 in this campaign, 1.1 in the folder"},
      {"the degradation metrics", small_spec() + "degradation: [zdd_rms_m_s2]\n",
       "degradation: [zdd_rms_m_s2] in this campaign"},
      {"the code version", small_spec(), "code version: other in this campaign, test in the folder",
       "other"},
  };
  for (const Case& c : cases) {
    const Plan other = load_campaign(write("small.yaml", c.spec));  // the same path
    Options o;
    o.out_dir = (dir_ / "stopped").string();
    o.jobs = 1;
    o.resume = true;
    o.code_version = c.version;
    try {
      run_campaign(other, o);
      ADD_FAILURE() << c.what << ": resumed a changed campaign";
    } catch (const CampaignError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("--resume refused"), std::string::npos) << c.what << ": " << m;
      EXPECT_NE(m.find(c.expected), std::string::npos) << c.what << ": " << m;
    }
    // The refusal touched nothing.
    EXPECT_EQ(read_all(dir_ / "stopped" / "runs.csv"), before) << c.what;
  }
  // The same campaign still resumes.
  ASSERT_TRUE(run(plan, "stopped", 2, 0, 1, true).complete);

  // Shards of two campaigns that differ only in their window: the merge names it.
  ASSERT_TRUE(run(plan, "shard0", 1, 0, 2).complete);
  const Plan wider = load_campaign(write("wider.yaml", cases[3].spec));
  ASSERT_TRUE(run(wider, "shard1", 1, 1, 2).complete);
  try {
    merge_campaigns({(dir_ / "shard0").string(), (dir_ / "shard1").string()},
                    (dir_ / "merged").string());
    FAIL() << "merged shards of two windows";
  } catch (const CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("window_s: [0.05, end] in "), std::string::npos)
        << e.what();
  }
}

TEST_F(Campaign, ASolverFailureIsAnErrorRowNotACrashedCampaign) {
  // On the passive car with RK4 at 1e-4 s, a bypass time constant of 1e-5 s is unstable and
  // the run halts at step 123; the other parameter point runs normally.
  const std::string spec =
      "name: failing\nbase:\n  scenario: " + paper("passive.yaml") +
      "\n  set:\n    duration_s: 0.2\n    solver.kind: rk4\n"
      "    solver.rk4_step_s: 1.0e-4\n    initial_state.x3: 1\n"
      "grid:\n  sensors: [heave]\n  kinds: {breakdown: {}}\n"
      "  onsets_s: [0.05]\n  modes: [passive]\n"
      "  parameters:\n    hydraulics.bypass_time_constant_s: [0.001, 1.0e-5]\n";
  const Plan plan = load_campaign(write("failing.yaml", spec));
  ASSERT_EQ(plan.size(), 4u);  // per point: the passive baseline and the fault run
  const Report r = run(plan, "out", 2);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.rows, 4u);
  EXPECT_EQ(r.failed, 2u);
  const auto lines = lines_of(read_all(dir_ / "out" / "runs.csv"));
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_NE(lines[1].find(",ok,"), std::string::npos) << lines[1];
  EXPECT_NE(lines[3].find(",ok,"), std::string::npos) << lines[3];
  for (const std::size_t i : {2u, 4u}) {
    EXPECT_NE(lines[i].find(",error,"), std::string::npos) << lines[i];
    EXPECT_NE(lines[i].find("(step 123)"), std::string::npos) << lines[i];
  }
  const std::string summary = read_all(dir_ / "out" / "summary.md");
  EXPECT_NE(summary.find("## Failed runs"), std::string::npos);
  EXPECT_NE(summary.find("critical"), std::string::npos);
}

TEST_F(Campaign, RatiosAreAgainstTheSameSeedsBaselines) {
  const Plan plan = load_campaign(write("small.yaml", small_spec()));
  ASSERT_TRUE(run(plan, "out", 2).complete);
  const auto lines = lines_of(read_all(dir_ / "out" / "runs.csv"));
  std::vector<std::string> header;
  {
    std::stringstream ss(lines[0]);
    for (std::string f; std::getline(ss, f, ',');) header.push_back(f);
  }
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const auto field = [&](std::size_t row, const std::string& name) {
    std::vector<std::string> f;
    std::stringstream ss(lines[row + 1]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    return f.at(col(name));
  };
  // Row 0 is the fault-free active car: its own reference; far below the passive run.
  EXPECT_EQ(field(0, "zdd_rms_m_s2_vs_ref"), "1");
  EXPECT_LT(std::stod(field(0, "zdd_rms_m_s2_vs_passive")), 0.2);
  // A fault run's ratio is its metric over its reference's.
  for (std::size_t row = 4; row < plan.size(); ++row) {
    const std::size_t ref = std::stoul(field(row, "reference_row"));
    const double ratio =
        std::stod(field(row, "phidd_rms_rad_s2")) / std::stod(field(ref, "phidd_rms_rad_s2"));
    EXPECT_DOUBLE_EQ(std::stod(field(row, "phidd_rms_rad_s2_vs_ref")), ratio) << row;
    const double deg = std::stod(field(row, "degradation"));
    EXPECT_GE(deg, std::stod(field(row, "zdd_rms_m_s2_vs_ref")));
    EXPECT_GE(deg, ratio);
  }
  // The heave breakdown is compensated by FTC; the summary says so.
  const std::string summary = read_all(dir_ / "out" / "summary.md");
  EXPECT_NE(summary.find("| heave | "), std::string::npos) << summary;
  const auto heave = summary.substr(summary.find("| heave | "));
  EXPECT_NE(heave.substr(0, heave.find('\n')).find("compensated"), std::string::npos) << heave;
}

// A sensor fault changes nothing on the passive car, so its cell is negligible on the linear
// tyre; with the unilateral tyre its wheels leave the road (the airborne_fraction metric), and
// a run in the air for more than verdicts.airborne_fraction is not negligible.
TEST_F(Campaign, AWheelOffTheRoadForLongerThanTheThresholdIsNotNegligible) {
  const auto spec = [&](const std::string& tyre) {
    return "name: tyres\nbase:\n  scenario: " + paper("passive.yaml") +
           "\n  set: {duration_s: 1.0, vehicle.tyre_contact: " + tyre +
           "}\n"
           "window_s: [0, end]\n"
           "grid:\n  sensors: [heave]\n  kinds:\n    offset: {value: {heave: 0.001}}\n"
           "  onsets_s: [0.1]\n  seeds: [1]\n  ftc: [off]\n"
           // The passive car is its own passive baseline (fraction 1): not critical here.
           "verdicts: {airborne_fraction: 0.05, critical_passive_fraction: 2}\n";
  };
  const auto verdict_row = [&](const std::string& out) {
    const std::string summary = read_all(dir_ / out / "summary.md");
    const auto at = summary.find("| heave | ");
    EXPECT_NE(at, std::string::npos) << summary;
    return summary.substr(at, summary.find('\n', at) - at);
  };
  // A column of the fault run (runs.csv's last row).
  const auto last_row = [&](const std::string& out, const std::string& column) {
    const auto lines = lines_of(read_all(dir_ / out / "runs.csv"));
    std::vector<std::string> header, row;
    std::stringstream hs(lines.at(0)), rs(lines.at(lines.size() - 1));
    for (std::string f; std::getline(hs, f, ',');) header.push_back(f);
    for (std::string f; std::getline(rs, f, ',');) row.push_back(f);
    const auto c = std::find(header.begin(), header.end(), column) - header.begin();
    return std::stod(row.at(static_cast<std::size_t>(c)));
  };
  const auto airborne = [&](const std::string& out) { return last_row(out, "airborne_fraction"); };
  ASSERT_TRUE(run(load_campaign(write("linear.yaml", spec("linear"))), "linear", 1).complete);
  ASSERT_TRUE(
      run(load_campaign(write("unilateral.yaml", spec("unilateral"))), "unilateral", 1).complete);
  EXPECT_EQ(airborne("linear"), 0.0);
  EXPECT_GT(airborne("unilateral"), 0.05);
  EXPECT_NE(verdict_row("linear").find("negligible"), std::string::npos) << verdict_row("linear");
  EXPECT_EQ(verdict_row("unilateral").find("negligible"), std::string::npos)
      << verdict_row("unilateral");
  EXPECT_NE(read_all(dir_ / "unilateral" / "summary.md").find("in the air for more than 0.05"),
            std::string::npos);
  // Road holding beside comfort: runs.csv's tyre_load_rms_over_static is the worst corner's
  // RMS tyre load over its own static load (front 4.6 kN, rear 3.9 kN); the summary's cell and
  // worst-run rows show it and the airborne fraction.
  const CornerArray static_n =
      static_wheel_load_n(load_scenario(paper("passive.yaml")).plant.vehicle);
  const double static_min = *std::min_element(static_n.begin(), static_n.end());
  const double static_max = *std::max_element(static_n.begin(), static_n.end());
  for (const std::string out : {"linear", "unilateral"}) {
    const double hold = last_row(out, "tyre_load_rms_over_static");
    const double all_rms = last_row(out, "tyre_load_rms_n");  // over the four corners' samples
    // The worst corner's RMS lies between the four corners' RMS and twice it (sqrt 4).
    EXPECT_GE(hold, all_rms / static_max) << out;
    EXPECT_LE(hold, 2.0 * all_rms / static_min) << out;
    // The passive car's front wheels on the paper's road: a variation of the order of the load.
    EXPECT_GT(hold, 0.5) << out;
    const std::string cells = fmt::format("| {:.2f} | {:.3g} % |", hold, 100.0 * airborne(out));
    const std::string summary = read_all(dir_ / out / "summary.md");
    const auto cell_row = summary.find("| heave | offset | 1 | 0 |");
    ASSERT_NE(cell_row, std::string::npos) << summary;
    EXPECT_NE(summary.substr(cell_row, summary.find('\n', cell_row) - cell_row).find(cells),
              std::string::npos)
        << cells << "\n"
        << summary;
    EXPECT_NE(summary.find("| tyre load RMS / static | airborne |"), std::string::npos) << summary;
  }
}

TEST_F(Campaign, TheDetectorsRecordIsInEveryRowAndSummarised) {
  // The small spec's fault-free runs raise no alarm; its heave breakdown at 0.1 s is
  // detected and its heave sensor isolated (the detector arms at fdi.arm_after_s, so the
  // spec arms it before the onset); the summary's detection table counts both.
  std::string spec = small_spec();
  spec.replace(spec.find("duration_s: 0.3"), 15, "duration_s: 0.3, fdi.arm_after_s: 0.05");
  const Plan plan = load_campaign(write("small.yaml", spec));
  ASSERT_TRUE(run(plan, "out", 2).complete);
  const auto lines = lines_of(read_all(dir_ / "out" / "runs.csv"));
  std::vector<std::string> header;
  {
    std::stringstream ss(lines[0]);
    for (std::string f; std::getline(ss, f, ',');) header.push_back(f);
  }
  const auto field = [&](std::size_t row, const std::string& name) {
    std::vector<std::string> f;
    std::stringstream ss(lines[row + 1]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    const auto c =
        static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    EXPECT_LT(c, header.size()) << name;
    return c < f.size() ? f[c] : std::string();  // getline drops a last, empty field
  };
  int breakdowns = 0;
  for (std::size_t row = 0; row < plan.size(); ++row) {
    const campaign::Run& r = plan.run(row);
    EXPECT_DOUBLE_EQ(std::stod(field(row, "sim_s")), 0.3) << row;
    if (r.role == Role::kFaultFree) {
      EXPECT_EQ(field(row, "fdi_alarms"), "0") << row;
      EXPECT_EQ(field(row, "fdi_first_alarm_s"), "") << row;
      EXPECT_EQ(field(row, "fdi_isolated"), "") << row;
    }
    if (r.fault && r.fault->sensor == SensorId::kHeave && r.fault->kind == FaultKind::kBreakdown) {
      ++breakdowns;
      const double isolated_s = std::stod(field(row, "fdi_isolation_s"));
      EXPECT_GE(isolated_s, 0.1) << row;
      EXPECT_LE(isolated_s, 0.1 + 0.020) << row;  // Fig. 9's target: within 20 ms
      EXPECT_LE(std::stod(field(row, "fdi_first_alarm_s")), isolated_s) << row;
      EXPECT_GE(std::stoi(field(row, "fdi_alarms")), 1) << row;
      EXPECT_NE(field(row, "fdi_isolated").find("heave"), std::string::npos) << row;
    }
  }
  EXPECT_EQ(breakdowns, 4);  // 2 seeds x FTC off / on
  const std::string summary = read_all(dir_ / "out" / "summary.md");
  ASSERT_NE(summary.find("## Fault detection"), std::string::npos) << summary;
  EXPECT_NE(summary.find("| heave | breakdown | 4 | 4 | 0 | 4 |"), std::string::npos) << summary;
  EXPECT_NE(summary.find("Fault-free driving: 0 alarms in 2 runs"), std::string::npos) << summary;
}

TEST_F(Campaign, AModelKeyIsAParameterAxisAndItsBaselinesShareIt) {
  // The model's error and the sensors' noise as axes, like any scenario key: each point's
  // fault-free and passive baselines run with the point's model and noise.
  const std::string spec =
      "name: model\n"
      "base:\n  scenario: " +
      paper("active.yaml") +
      "\n  set: {duration_s: 0.3}\n"
      "grid:\n"
      "  sensors: [heave]\n"
      "  kinds: {breakdown: {}}\n"
      "  onsets_s: [0.1]\n"
      "  parameters:\n"
      "    model.error.masses: [0, 0.1]\n"
      "    sensors.noise: [none, realistic]\n";
  const Plan plan = load_campaign(write("model.yaml", spec));
  ASSERT_EQ(plan.parameter_keys, (std::vector<std::string>{"model.error.masses", "sensors.noise"}));
  ASSERT_EQ(plan.size(), 4u * 2u + 4u);  // 4 points, 2 baselines each, a fault run each
  for (std::size_t at = 0; at < plan.size(); ++at) {
    const campaign::Run r = plan.run(at);
    const Scenario s = scenario_of(plan, r);
    for (const std::size_t b : {r.reference, r.passive}) {
      const Scenario base = scenario_of(plan, plan.run(b));
      EXPECT_TRUE(base.model_error == s.model_error) << r.index << " and its baseline " << b;
      EXPECT_TRUE(base.sensor_noise == s.sensor_noise) << r.index << " and its baseline " << b;
    }
    EXPECT_EQ(s.model_error[ParamGroup::kMasses], r.parameters[0] == "0.1" ? 0.1 : 0.0);
    EXPECT_EQ(any_noise(s.sensor_noise), r.parameters[1] == "realistic") << r.index;
  }
  // A bad value is refused naming the key, as --set would be.
  std::string bad = spec;
  bad.replace(bad.find("[0, 0.1]"), 8, "[0, -1.5]");
  try {
    load_campaign(write("bad.yaml", bad));
    ADD_FAILURE() << "a model error of -1.5 was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("model.error.masses = -1.5: expected a fraction > -1"),
              std::string::npos)
        << e.what();
  }

  ASSERT_TRUE(run(plan, "out", 2).complete);
  const auto lines = lines_of(read_all(dir_ / "out" / "runs.csv"));
  std::vector<std::string> header;
  {
    std::stringstream ss(lines[0]);
    for (std::string f; std::getline(ss, f, ',');) header.push_back(f);
  }
  const auto field = [&](std::size_t row, const std::string& name) {
    std::vector<std::string> f;
    std::stringstream ss(lines[row + 1]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    const auto c =
        static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    EXPECT_LT(c, header.size()) << name;
    return c < f.size() ? f[c] : std::string();
  };
  // The rows show the axes' values; passive rows of the two model errors (same noise) measure
  // the same car to the digit, the fault-free active ones do not.
  std::map<std::string, std::string> passive_zdd, active_zdd;  // by "masses/noise"
  for (std::size_t row = 0; row < plan.size(); ++row) {
    const campaign::Run& r = plan.run(row);
    EXPECT_EQ(field(row, "model.error.masses"), r.parameters[0]) << row;
    EXPECT_EQ(field(row, "sensors.noise"), r.parameters[1]) << row;
    const std::string point = r.parameters[0] + "/" + r.parameters[1];
    if (r.role == Role::kPassive) passive_zdd[point] = field(row, "zdd_rms_m_s2");
    if (r.role == Role::kFaultFree) active_zdd[point] = field(row, "zdd_rms_m_s2");
  }
  ASSERT_EQ(passive_zdd.size(), 4u);
  EXPECT_EQ(passive_zdd["0/none"], passive_zdd["0.1/none"]);
  EXPECT_NE(active_zdd["0/none"], active_zdd["0.1/none"]);
  EXPECT_NE(active_zdd["0/none"], active_zdd["0/realistic"]);
}

TEST_F(Campaign, SamplingDrawsTheSameRunsEveryTime) {
  const std::string spec = "name: drawn\nbase:\n  scenario: " + paper("active.yaml") +
                           "\n  set: {duration_s: 0.2}\n"
                           "sampling: {draws: 12, seed: 5}\n"
                           "grid:\n  sensors: all\n"
                           "  kinds:\n    gain: {value: {uniform: [0.5, 1.5]}}\n"
                           "    noise: {sigma: {heave: {log_uniform: [1.0e-4, 1.0e-2]},"
                           " pitch: 0.001, roll: 0.001, wheel: 0.001, spool: 1.0e-4,"
                           " force: 1.0e5}}\n"
                           "  onsets_s: {uniform: [0.05, 0.15]}\n"
                           "  seeds: {integers: [1, 3]}\n"
                           "  ftc: [off, on]\n";
  const Plan a = load_campaign(write("drawn.yaml", spec));
  const Plan b = load_campaign(write("drawn.yaml", spec));
  ASSERT_EQ(a.fault_runs(), 24u);
  std::set<double> onsets;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.run(i).fault.has_value(), b.run(i).fault.has_value());
    EXPECT_EQ(a.run(i).seed, b.run(i).seed);
    if (!a.run(i).fault) continue;
    const FaultSpec f = *a.run(i).fault;
    EXPECT_EQ(a.run(i).magnitude, b.run(i).magnitude);
    EXPECT_EQ(f.start_s, b.run(i).fault->start_s);
    EXPECT_GE(f.start_s, 0.05);
    EXPECT_LE(f.start_s, 0.15);
    onsets.insert(f.start_s);
    if (f.kind == FaultKind::kGain) {
      EXPECT_GE(*f.value, 0.5);
      EXPECT_LE(*f.value, 1.5);
    }
  }
  EXPECT_GT(onsets.size(), 6u);  // drawn, not one value
  // FTC is not drawn: each draw runs off, then on, with the same fault.
  for (std::size_t i = a.size() - a.fault_runs(); i + 1 < a.size(); i += 2) {
    EXPECT_EQ(a.run(i).ftc, "off");
    EXPECT_EQ(a.run(i + 1).ftc, "on");
    EXPECT_EQ(a.run(i).magnitude, a.run(i + 1).magnitude);
  }
}

// Checks specific to the spec (the malformed-file campaign of test_scenario_campaign covers
// every key line of the shipped specs).
TEST_F(Campaign, SpecErrorsNameTheFileTheLineAndWhatIsAllowed) {
  const auto refused = [&](const std::string& text) -> std::string {
    try {
      load_campaign(write("bad.yaml", text));
    } catch (const ScenarioError& e) {
      return e.what();
    }
    return "loaded";
  };
  const std::string base = "name: bad\nbase:\n  scenario: " + paper("active.yaml") + "\n";
  // A parameter value is checked as --set would check it, and reported at the spec's line.
  std::string m = refused(base +
                          "grid:\n  kinds: {breakdown: {}}\n  onsets_s: [0.5]\n"
                          "  parameters:\n    vehicle.sprung_mass_kg: [1200, -5]\n");
  EXPECT_NE(m.find("bad.yaml line 8"), std::string::npos) << m;
  EXPECT_NE(m.find("vehicle.sprung_mass_kg"), std::string::npos) << m;
  EXPECT_NE(m.find("expected"), std::string::npos) << m;
  // A range needs sampling.
  m = refused(base + "grid:\n  kinds: {breakdown: {}}\n  onsets_s: {uniform: [0.1, 0.5]}\n");
  EXPECT_NE(m.find("line 6"), std::string::npos) << m;
  EXPECT_NE(m.find("needs 'sampling:'"), std::string::npos) << m;
  // Per-group magnitudes must cover the campaign's sensors.
  m = refused(base +
              "grid:\n  sensors: [heave, wheel_fr]\n  kinds:\n    offset: {value: {heave: 0.01}}\n"
              "  onsets_s: [0.5]\n");
  EXPECT_NE(m.find("line 7"), std::string::npos) << m;
  EXPECT_NE(m.find("no value for the wheel sensors"), std::string::npos) << m;
  // An onset after the end of the run.
  m = refused(base +
              "  set: {duration_s: 1.0}\ngrid:\n  kinds: {breakdown: {}}\n"
              "  onsets_s: [2.0]\n");
  EXPECT_NE(m.find("not before the end of the run"), std::string::npos) << m;
  // A fault the fault model refuses (noise needs sigma > 0) and an unknown kind.
  m = refused(base + "grid:\n  kinds:\n    noise: {sigma: [0]}\n  onsets_s: [0.5]\n");
  EXPECT_NE(m.find("line 6"), std::string::npos) << m;
  EXPECT_NE(m.find("expected a number > 0"), std::string::npos) << m;
  m = refused(base + "grid:\n  kinds:\n    brekdown: {}\n  onsets_s: [0.5]\n");
  EXPECT_NE(m.find("'brekdown' is not a fault kind; expected one of: breakdown"), std::string::npos)
      << m;
  // A seed listed twice would merge two points' baselines; the mode is an axis of its own.
  m = refused(base + "grid:\n  kinds: {breakdown: {}}\n  onsets_s: [0.5]\n  seeds: [1, 2, 1]\n");
  EXPECT_NE(m.find("bad.yaml line 7: grid.seeds: 1 is listed twice"), std::string::npos) << m;
  m = refused(base +
              "grid:\n  kinds: {breakdown: {}}\n  onsets_s: [0.5]\n"
              "  parameters:\n    controller.mode: [smc, passive]\n");
  EXPECT_NE(m.find("the controller mode is an axis of its own: expected grid.modes"),
            std::string::npos)
      << m;
  // An external controller cannot run in a campaign.
  m = refused(base + "grid:\n  kinds: {breakdown: {}}\n  onsets_s: [0.5]\n  modes: [external]\n");
  EXPECT_NE(m.find("expected smc or passive"), std::string::npos) << m;
  // A fleet file is not one vehicle's scenario.
  m = refused("base: {scenario: " + std::string(SUSPFTC_SOURCE_DIR) +
              "/scenarios/fleets/iso-fleet.yaml}\ngrid: {kinds: {breakdown: {}}, onsets_s: [1]}\n");
  EXPECT_NE(m.find("bad.yaml line 1"), std::string::npos) << m;
  EXPECT_NE(m.find("lists vehicles (car1, car2, car3, car4)"), std::string::npos) << m;
  // A base scenario that does not exist.
  m = refused("base: {scenario: no-such.yaml}\ngrid: {kinds: {breakdown: {}}, onsets_s: [1]}\n");
  EXPECT_NE(m.find("bad.yaml line 1"), std::string::npos) << m;
  EXPECT_NE(m.find("cannot open"), std::string::npos) << m;
}

// Detection delays of two groups (a detector that catches a fault in a sample, or only 200 ms
// later) are shown per group, not as one median that no run had (100.2 ms).
TEST_F(Campaign, TheDetectionTableShowsDelaysThatFallIntoTwoGroupsPerGroup) {
  std::vector<detail::Row> rows(8);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    detail::Row& r = rows[i];
    r.index = i;
    r.role = i == 0 ? "fault_free" : i == 1 ? "passive" : "fault";
    r.ok = true;
    r.ftc = "off";
    r.reference = 0;
    r.passive = 1;
    r.metric.fill(1.0);
    r.vs_ref.fill(1.0);
    r.vs_passive.fill(0.5);
    r.degradation = 1.0;
    r.passive_fraction = 0.5;
    r.sim_s = 1.0;
    if (i < 2) continue;
    r.sensor = "heave";
    r.kind = "breakdown";
    r.onset = "0.5";
    r.fdi_first_alarm_s = r.fdi_isolation_s = i < 5 ? 0.5004 : 0.7;
    r.fdi_isolated = "heave";
  }
  detail::SummaryConfig cfg;
  cfg.name = "delays";
  cfg.degradation = {"zdd_rms_m_s2"};
  cfg.window_end = "end";
  detail::write_summary(cfg, rows, dir_.string());
  const std::string md = read_all(dir_ / "summary.md");
  EXPECT_NE(
      md.find("| heave | breakdown | 6 | 6 | 0 | 6 | - | 0.4 x3; 200.0 x3 | 0.4 x3; 200.0 x3 |"),
      std::string::npos)
      << md;
  EXPECT_EQ(md.find("100.2"), std::string::npos) << md;
}

}  // namespace
}  // namespace suspftc::campaign
