// suspsim, the offline program, as the real binary: a run's recording is the same bytes as
// the daemon's recording of the same run; a campaign's runs.csv is the same bytes as
// `suspd --campaign`'s (which says where the option moved); bad input exits 2 naming what was
// wrong; the program links no DDS.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "process.hpp"

namespace {

namespace fs = std::filesystem;
using suspftc::testing::ChildProcess;
using namespace std::chrono_literals;

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Suspsim : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("suspftc_suspsim_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Runs a program to its end (bounded) and returns its exit code; its output goes to `log`.
  int run(const std::string& program, const std::vector<std::string>& args,
          const std::string& log) {
    ChildProcess p(program, args, (dir_ / log).string());
    const auto code = p.wait(120s);
    EXPECT_TRUE(code.has_value()) << program << " did not finish in 120 s";
    return code.value_or(-1);
  }
  std::string log(const std::string& name) const { return read_all(dir_ / name); }
  fs::path dir_;
  const std::string scenario_ = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml";
};

TEST_F(Suspsim, RunRecordsTheSameBytesAsTheDaemonsRecordingOfTheSameRun) {
  const fs::path off = dir_ / "offline.csv", live = dir_ / "daemon.csv";
  ASSERT_EQ(run(SUSPSIM_PATH,
                {"run", scenario_, "--until", "0.5", "--record", off.string(), "--rate", "1000"},
                "suspsim.log"),
            0)
      << log("suspsim.log");
  ASSERT_EQ(run(SUSPD_PATH,
                {"--scenario", scenario_, "--pace", "fast", "--until", "0.5", "--domain", "102",
                 "--quiet", "--record", live.string(), "--record-rate", "1000"},
                "suspd.log"),
            0)
      << log("suspd.log");
  const std::string a = read_all(off), b = read_all(live);
  // 0.5 s at 1 kHz: the samples of steps 0, 10, ..., 5000, after the header and units lines.
  std::size_t rows = 0;
  for (char c : a) rows += c == '\n' ? 1 : 0;
  EXPECT_EQ(rows, 2u + 501u);
  EXPECT_EQ(a, b) << "the offline run's CSV differs from the daemon's";
  EXPECT_NE(log("suspsim.log").find("recorded 501 rows"), std::string::npos) << log("suspsim.log");
}

TEST_F(Suspsim, BadInputExitsTwoNamingWhatWasWrong) {
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"run", scenario_, "--until", "-1"}, "--until -1: expected a sim time"},
      {{"run", scenario_, "--until", "1", "--record", (dir_ / "x.csv").string(), "--rate", "20000"},
       "--rate"},
      {{"run", scenario_, "--set", "no_such_key=1"}, "no_such_key"},
      {{"run", scenario_, "--rate", "1000"}, "expected with --record FILE"},
      {{"run", (dir_ / "missing.yaml").string()}, "missing.yaml"},
      {{"campaign", scenario_}, "--out"},
      {{"report", dir_.string()}, "no runs.csv"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string name = "bad" + std::to_string(i) + ".log";
    EXPECT_EQ(run(SUSPSIM_PATH, cases[i].args, name), 2) << log(name);
    EXPECT_NE(log(name).find(cases[i].says), std::string::npos)
        << "case " << i << " should name '" << cases[i].says << "':\n"
        << log(name);
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.csv")) << "a refused run must record nothing";
}

TEST_F(Suspsim, CampaignRowsAreTheDaemonsByteForByte) {
  const fs::path spec = dir_ / "spec.yaml";
  std::ofstream(spec) << "name: offline\nbase:\n  scenario: " << scenario_
                      << "\n  set: {duration_s: 0.3}\n"
                         "grid:\n  sensors: [heave, force_fr]\n  kinds:\n    breakdown: {}\n"
                         "  onsets_s: [0.1]\n  ftc: [off, on]\n";
  ASSERT_EQ(run(SUSPSIM_PATH,
                {"campaign", spec.string(), "--out", (dir_ / "a").string(), "--no-plot"}, "a.log"),
            0)
      << log("a.log");
  ASSERT_EQ(
      run(SUSPD_PATH, {"--campaign", spec.string(), "--out", (dir_ / "b").string(), "--no-plot"},
          "b.log"),
      0)
      << log("b.log");
  EXPECT_EQ(read_all(dir_ / "a" / "runs.csv"), read_all(dir_ / "b" / "runs.csv"));
  EXPECT_EQ(read_all(dir_ / "a" / "summary.md").substr(0, 200),
            read_all(dir_ / "b" / "summary.md").substr(0, 200));
  EXPECT_NE(log("b.log").find("moved to `suspsim campaign`"), std::string::npos) << log("b.log");
}

// A plan states its count up front; --dry-run shows it with the first and last run and writes
// nothing; a plan over --max-runs is refused with its count (exit 2).
TEST_F(Suspsim, DryRunStatesTheCountAndMaxRunsRefusesALargerPlan) {
  const fs::path spec = dir_ / "spec.yaml";
  std::ofstream(spec) << "name: counted\nbase:\n  scenario: " << scenario_
                      << "\n  set: {duration_s: 0.3}\n"
                         "grid:\n  sensors: [heave, force_fr]\n  kinds:\n    breakdown: {}\n"
                         "  onsets_s: [0.1, 0.2]\n  seeds: [1, 2, 3]\n  ftc: [off, on]\n";
  ASSERT_EQ(run(SUSPSIM_PATH, {"campaign", spec.string(), "--dry-run"}, "dry.log"), 0)
      << log("dry.log");
  EXPECT_NE(log("dry.log").find("campaign 'counted': 30 runs: 24 fault runs and 6 baselines"),
            std::string::npos)
      << log("dry.log");
  EXPECT_NE(log("dry.log").find("run 29: fault force_fr breakdown at 0.2 s, ftc on"),
            std::string::npos)
      << log("dry.log");
  EXPECT_EQ(run(SUSPSIM_PATH,
                {"campaign", spec.string(), "--out", (dir_ / "o").string(), "--max-runs", "29"},
                "max.log"),
            2);
  EXPECT_NE(log("max.log").find("the plan expands to 30 runs (24 fault runs and 6 baselines): "
                                "more than the limit of 29 runs"),
            std::string::npos)
      << log("max.log");
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

TEST_F(Suspsim, LinksNoDds) {
  // An offline run pays no DDS start-up: the program does not even load Cyclone.
  std::array<char, 4096> buf{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(
      popen((std::string("ldd ") + SUSPSIM_PATH + " 2>&1").c_str(), "r"), pclose);
  ASSERT_TRUE(pipe);
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe.get())) out += buf.data();
  EXPECT_NE(out.find("libc.so"), std::string::npos) << out;  // ldd worked
  EXPECT_EQ(out.find("libddsc"), std::string::npos) << out;
}

}  // namespace
