// suspd --campaign and --merge as the real binary: SIGINT keeps the finished rows and --resume
// completes them into the rows of an uninterrupted run (SIGKILL too, from the journal); two
// shards run under GNU parallel and merged equal the unsharded run byte for byte; bad options
// and specs exit 2 naming what is wrong. No DDS: a campaign runs in-process.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t line_count(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

std::string json_head(const fs::path& dir) {
  const std::string j = read_all(dir / "campaign.json");
  return j.substr(0, j.find("\"timings\""));
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

class CampaignCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("suspftc_campaign_cli_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // 5 sensors x 3 kinds x 2 seeds x FTC off/on = 60 fault runs of 0.5 s, and 4 baselines.
    spec_ = (dir_ / "spec.yaml").string();
    std::ofstream(spec_) << "name: cli\nbase:\n  scenario: " << SUSPFTC_SOURCE_DIR
                         << "/scenarios/paper/active.yaml\n  set: {duration_s: 0.5}\n"
                            "window_s: [0.1, end]\n"
                            "grid:\n  sensors: [heave, pitch, roll, force_fr, force_fl]\n"
                            "  kinds:\n    breakdown: {}\n"
                            "    noise: {sigma: {heave: 0.005, pitch: 0.005, roll: 0.005, "
                            "force: 5.0e5}}\n"
                            "    offset: {value: {heave: 0.01, pitch: 0.01, roll: 0.01, "
                            "force: 1.0e6}}\n"
                            "  onsets_s: [0.2]\n  seeds: [1, 2]\n  ftc: [off, on]\n";
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Starts suspd with args, stdout and stderr to files; returns its pid.
  pid_t start(const std::vector<std::string>& args, const std::string& log) const {
    std::vector<std::string> all = {SUSPD_PATH};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    const std::string path = (dir_ / log).string();
    posix_spawn_file_actions_addopen(&fa, 1, path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, SUSPD_PATH, &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    return rc == 0 ? pid : -1;
  }
  static int wait_exit(pid_t pid) {
    int status = 0;
    if (waitpid(pid, &status, 0) != pid) return -1;
    if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  int run(const std::vector<std::string>& args, const std::string& log = "log.txt") const {
    return wait_exit(start(args, log));
  }
  // Waits until the journal holds at least `rows` rows (or the process ended).
  bool wait_for_rows(const fs::path& journal, std::size_t rows, pid_t pid) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      if (fs::exists(journal) && line_count(journal) >= rows + 1) return true;
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
  }
  std::string log(const std::string& name = "log.txt") const { return read_all(dir_ / name); }

  fs::path dir_;
  std::string spec_;
};

TEST_F(CampaignCli, SigintKeepsFinishedRowsAndResumeGivesTheSameRunsCsv) {
  const fs::path whole = dir_ / "whole";
  ASSERT_EQ(run({"--campaign", spec_, "--out", whole.string(), "--jobs", "2", "--no-plot"}), 0)
      << log();
  EXPECT_EQ(line_count(whole / "runs.csv"), 65u);
  EXPECT_NE(log().find("simulated s per wall s"), std::string::npos) << log();

  const fs::path out = dir_ / "interrupted";
  const pid_t pid =
      start({"--campaign", spec_, "--out", out.string(), "--jobs", "1", "--no-plot"}, "first.txt");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_rows(out / "runs.partial.csv", 8, pid)) << log("first.txt");
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  ASSERT_EQ(wait_exit(pid), 130) << log("first.txt");
  EXPECT_NE(log("first.txt").find("--resume"), std::string::npos) << log("first.txt");
  const std::size_t kept = line_count(out / "runs.csv") - 1;
  EXPECT_GE(kept, 8u);
  EXPECT_LT(kept, 64u);
  EXPECT_FALSE(fs::exists(out / "runs.partial.csv"));
  EXPECT_FALSE(fs::exists(out / "summary.md"));

  // Without --resume the unfinished folder is refused.
  EXPECT_EQ(run({"--campaign", spec_, "--out", out.string(), "--no-plot"}, "refused.txt"), 2);
  EXPECT_NE(log("refused.txt").find("add --resume"), std::string::npos) << log("refused.txt");

  ASSERT_EQ(
      run({"--campaign", spec_, "--out", out.string(), "--jobs", "2", "--resume", "--no-plot"},
          "second.txt"),
      0)
      << log("second.txt");
  EXPECT_NE(log("second.txt").find(std::to_string(kept) + " resumed"), std::string::npos)
      << log("second.txt");
  for (const char* f : {"runs.csv", "summary.md", "criticality.csv"})
    EXPECT_EQ(read_all(whole / f), read_all(out / f)) << f;
}

TEST_F(CampaignCli, SigkillLosesOnlyTheRunsInProgress) {
  const fs::path whole = dir_ / "whole";
  ASSERT_EQ(run({"--campaign", spec_, "--out", whole.string(), "--jobs", "2", "--no-plot"}), 0);
  const fs::path out = dir_ / "killed";
  const pid_t pid =
      start({"--campaign", spec_, "--out", out.string(), "--jobs", "2", "--no-plot"}, "first.txt");
  ASSERT_TRUE(wait_for_rows(out / "runs.partial.csv", 8, pid)) << log("first.txt");
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  ASSERT_EQ(wait_exit(pid), 128 + SIGKILL);
  ASSERT_EQ(run({"--campaign", spec_, "--out", out.string(), "--resume", "--no-plot"}), 0) << log();
  EXPECT_EQ(read_all(whole / "runs.csv"), read_all(out / "runs.csv"));
}

// A killed campaign's folder already says what campaign it is: a resume with the base's
// duration changed is refused (exit 2) naming the key, and the unchanged spec still resumes.
TEST_F(CampaignCli, ResumeAfterAKillRefusesAChangedBaseScenario) {
  const fs::path out = dir_ / "killed";
  const pid_t pid =
      start({"--campaign", spec_, "--out", out.string(), "--jobs", "2", "--no-plot"}, "first.txt");
  ASSERT_TRUE(wait_for_rows(out / "runs.partial.csv", 4, pid)) << log("first.txt");
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  ASSERT_EQ(wait_exit(pid), 128 + SIGKILL);
  const std::string original = read_all(spec_);
  std::string changed = original;
  changed.replace(changed.find("duration_s: 0.5"), 15, "duration_s: 0.4");
  std::ofstream(spec_) << changed;
  EXPECT_EQ(run({"--campaign", spec_, "--out", out.string(), "--resume", "--no-plot"}, "r.txt"), 2);
  EXPECT_NE(log("r.txt").find("base scenario key duration_s: 0.4 in this campaign, 0.5 in the "
                              "folder"),
            std::string::npos)
      << log("r.txt");
  EXPECT_FALSE(fs::exists(out / "runs.csv")) << "the refusal wrote rows";
  std::ofstream(spec_) << original;
  EXPECT_EQ(run({"--campaign", spec_, "--out", out.string(), "--resume", "--no-plot"}, "s.txt"), 0)
      << log("s.txt");
}

TEST_F(CampaignCli, TwoShardsUnderGnuParallelMergeIntoTheUnshardedRun) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "GNU parallel is not installed (scripts/setup.sh installs it)";
  const fs::path whole = dir_ / "whole";
  ASSERT_EQ(run({"--campaign", spec_, "--out", whole.string(), "--jobs", "2", "--no-plot"}), 0);
  // The documented way (docs/campaigns.md): one shard per job, then --merge.
  const std::string cmd = "parallel --will-cite --halt now,fail=1 " + quote(SUSPD_PATH) +
                          " --campaign " + quote(spec_) + " --out " +
                          quote((dir_ / "shard").string()) +
                          "{} --shard {}/2 --jobs 1 --no-plot ::: 0 1 >" +
                          quote((dir_ / "parallel.txt").string()) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << log("parallel.txt");
  for (const char* s : {"shard0", "shard1"}) {
    EXPECT_TRUE(fs::exists(dir_ / s / "runs.csv")) << s;
    EXPECT_FALSE(fs::exists(dir_ / s / "summary.md")) << s;
  }
  const fs::path merged = dir_ / "merged";
  // With the plot, when Debian's Python has matplotlib.
  ASSERT_EQ(run({"--merge", (dir_ / "shard1").string(), (dir_ / "shard0").string(), "--out",
                 merged.string()},
                "merge.txt"),
            0)
      << log("merge.txt");
  for (const char* f : {"runs.csv", "summary.md", "criticality.csv"})
    EXPECT_EQ(read_all(whole / f), read_all(merged / f)) << f;
  EXPECT_EQ(json_head(whole), json_head(merged));
  // Both plot paths, each asserted whatever this machine has: the plot itself needs Debian's
  // matplotlib, which the suite requires (paper_report.py draws the paper's figures with it);
  // the path without it is made by hiding matplotlib behind a module that fails to import.
  ASSERT_EQ(std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1"), 0)
      << "the suite needs python3-matplotlib (apt-get install python3-matplotlib)";
  const std::string png = read_all(merged / "criticality.png");
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << log("merge.txt");
  const fs::path stub = dir_ / "no_matplotlib" / "matplotlib";
  fs::create_directories(stub);
  std::ofstream(stub / "__init__.py") << "raise ImportError('hidden by the test')\n";
  const char* before = std::getenv("PYTHONPATH");
  const std::string kept = before ? before : "";
  setenv("PYTHONPATH", (dir_ / "no_matplotlib").c_str(), 1);
  const fs::path unplotted = dir_ / "merged_without_matplotlib";
  const int rc = run({"--merge", (dir_ / "shard1").string(), (dir_ / "shard0").string(), "--out",
                      unplotted.string()},
                     "merge_without.txt");
  if (before) {
    setenv("PYTHONPATH", kept.c_str(), 1);
  } else {
    unsetenv("PYTHONPATH");
  }
  EXPECT_EQ(rc, 0) << log("merge_without.txt");  // the plot is optional; the merge is not
  EXPECT_FALSE(fs::exists(unplotted / "criticality.png"));
  EXPECT_EQ(read_all(whole / "runs.csv"), read_all(unplotted / "runs.csv"));
  EXPECT_NE(log("merge_without.txt").find("apt-get install python3-matplotlib"), std::string::npos)
      << log("merge_without.txt");
}

TEST_F(CampaignCli, BadOptionsAndSpecsExit2NamingWhatIsWrong) {
  EXPECT_EQ(run({"--campaign", spec_}, "a.txt"), 2);
  EXPECT_NE(log("a.txt").find("--out"), std::string::npos) << log("a.txt");
  EXPECT_EQ(run({"--campaign", spec_, "--out", (dir_ / "o").string(), "--shard", "2/2"}, "b.txt"),
            2);
  EXPECT_NE(log("b.txt").find("expected I/N with 0 <= I < N"), std::string::npos) << log("b.txt");
  const std::string bad = (dir_ / "bad.yaml").string();
  std::ofstream(bad) << "name: bad\nbase: {scenario: " << SUSPFTC_SOURCE_DIR
                     << "/scenarios/paper/active.yaml}\ngrid:\n  sensors: [heavy]\n"
                        "  kinds: {breakdown: {}}\n  onsets_s: [0.5]\n";
  EXPECT_EQ(run({"--campaign", bad, "--out", (dir_ / "o").string()}, "c.txt"), 2);
  EXPECT_NE(log("c.txt").find("bad.yaml line 4: grid.sensors[0]: 'heavy' is not a sensor"),
            std::string::npos)
      << log("c.txt");
  EXPECT_FALSE(fs::exists(dir_ / "o" / "runs.csv"));
  EXPECT_EQ(run({"--merge", (dir_ / "nothing").string(), "--out", (dir_ / "m").string()}, "d.txt"),
            2);
  EXPECT_NE(log("d.txt").find("cannot open"), std::string::npos) << log("d.txt");
  // An option of a served vehicle would be silently ignored by a campaign: it is refused,
  // and nothing is run.
  EXPECT_EQ(run({"--campaign", spec_, "--out", (dir_ / "e").string(), "--set", "ftc.source=truth"},
                "e.txt"),
            2);
  EXPECT_NE(log("e.txt").find("--set does not apply to --campaign"), std::string::npos)
      << log("e.txt");
  EXPECT_NE(log("e.txt").find("base.set"), std::string::npos) << log("e.txt");
  EXPECT_FALSE(fs::exists(dir_ / "e" / "runs.csv"));
}

}  // namespace
