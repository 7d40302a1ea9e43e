// The suspd command line, run as the real built binary (SUSPD_PATH): a short batch run that
// records a CSV, and bad scenarios that must fail with a precise message and no record file.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef SUSPD_PATH
#error "SUSPD_PATH must name the suspd binary"
#endif

namespace {

namespace fs = std::filesystem;

::testing::AssertionResult Contains(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << needle << "' not found in: [" << haystack << "]";
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream ss(line);
  while (std::getline(ss, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

struct RunResult {
  int exit_code = -1;  // -1: did not exit normally
  std::string out;
  std::string err;
};

class SuspdCli : public ::testing::Test {
 protected:
  // Not domain 0, where a user's own suspd or another build tree's tests would meet these;
  // no other test of the suite uses 119 (the integration tests' domains: tests/integration).
  static constexpr int kDomain = 119;
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "suspftc_cli_";
    name += info->name();
    name += "_";
    name += std::to_string(::getpid());
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // prefix: a command that runs suspd (e.g. setpriv with fewer capabilities), or none.
  RunResult run(const std::vector<std::string>& args,
                const std::vector<std::string>& prefix = {}) const {
    std::string cmd;
    for (const auto& p : prefix) cmd.append(quote(p)).append(" ");
    cmd.append(quote(SUSPD_PATH));
    for (const auto& a : args) cmd.append(" ").append(quote(a));
    // A served run claims its vehicle id on its domain (one server per id): these tests run
    // side by side on a domain of their own (kDomain), so each serves a vehicle of its own.
    if (std::find(args.begin(), args.end(), "--vehicle") == args.end())
      cmd.append(" --vehicle ").append(quote(dir_.filename().string()));
    if (std::find(args.begin(), args.end(), "--domain") == args.end())
      cmd.append(" --domain ").append(std::to_string(kDomain));
    const fs::path out = dir_ / "stdout.txt";
    const fs::path err = dir_ / "stderr.txt";
    cmd.append(" >")
        .append(quote(out.string()))
        .append(" 2>")
        .append(quote(err.string()))
        .append(" </dev/null");
    const int status = std::system(cmd.c_str());
    RunResult r;
    if (status != -1 && WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
    r.out = read_all(out);
    r.err = read_all(err);
    return r;
  }

  static std::string paper(const std::string& file) {
    return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + file;
  }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

  fs::path dir_;
};

std::vector<std::string> expected_leading_columns() {
  std::vector<std::string> c = {"step", "t"};
  for (const char* prefix : {"x", "y"}) {
    for (int i = 1; i <= 22; ++i) c.push_back(std::string(prefix).append(std::to_string(i)));
  }
  for (const char* a : {"zdd", "thetadd", "phidd"}) c.emplace_back(a);
  for (const char* prefix : {"f_", "fd_", "u_"}) {
    for (const char* corner : {"fr", "fl", "rr", "rl"}) c.push_back(std::string(prefix) + corner);
  }
  return c;
}

TEST_F(SuspdCli, PassiveRunRecordsEverySample) {
  const fs::path csv = dir_ / "out.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.5",
                           "--record", csv.string()});
  ASSERT_EQ(r.exit_code, 0) << "stdout:\n" << r.out << "\nstderr:\n" << r.err;
  ASSERT_TRUE(fs::exists(csv));

  std::ifstream in(csv);
  std::string header_line;
  ASSERT_TRUE(std::getline(in, header_line));
  const std::vector<std::string> header = split(header_line, ',');
  const std::vector<std::string> expected = expected_leading_columns();
  ASSERT_GE(header.size(), expected.size()) << header_line;
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_EQ(header[i], expected[i]) << "column " << i;

  std::uint64_t rows = 0;
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(split(line, ',').size(), header.size()) << "the units line: " << line;
  EXPECT_EQ(line.rfind("# units: -,s,", 0), 0u) << line;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line, ',');
    ASSERT_EQ(f.size(), header.size()) << "row " << rows << ": " << line;
    const std::uint64_t step = std::stoull(f[0]);
    const double t = std::stod(f[1]);
    ASSERT_EQ(step, rows) << "row " << rows << ": " << line;
    ASSERT_NEAR(t, static_cast<double>(step) * 1e-4, 1e-12) << "row " << rows;
    // Every state and output is a finite number.
    for (std::size_t i = 2; i < expected.size(); ++i) {
      ASSERT_TRUE(std::isfinite(std::stod(f[i]))) << "row " << rows << ", column " << header[i];
    }
    ++rows;
  }
  EXPECT_EQ(rows, 5001u);  // samples 0 .. 5000 at Ts = 1e-4 s over 0.5 s
}

// The unilateral tyre through the daemon: the passive car on the paper's road leaves it, each
// lift-off and landing is logged with its step, the CSV's airborne bits show it, and the summary
// gives the road holding; the linear tyre's summary warns that it pulled the wheels down.
TEST_F(SuspdCli, AWheelLeavingTheRoadIsLoggedRecordedAndSummarised) {
  const fs::path csv = dir_ / "uni.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--set",
                           "vehicle.tyre_contact=unilateral", "--record", csv.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "(step 1977): wheel rr left the road")) << r.err;
  EXPECT_TRUE(Contains(r.err, "wheel fr back on the road")) << r.err;
  EXPECT_TRUE(Contains(r.err, "road holding (tyres unilateral): fr load RMS")) << r.err;
  EXPECT_TRUE(Contains(r.err, "airborne 36.4 %")) << r.err;
  EXPECT_FALSE(Contains(r.err, "optimistic")) << r.err;
  // The CSV's last column: bit 2 (rr) set from step 1977 on, for a while.
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = split(line, ',');
  ASSERT_EQ(header.back(), "airborne");
  std::getline(in, line);  // units
  EXPECT_EQ(split(line, ',').back(), "bits");
  std::uint64_t rows = 0, airborne_rows = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line, ',');
    const int bits = std::stoi(f.back());
    if (rows == 1976 || rows == 1977) {
      EXPECT_EQ(bits, rows == 1977 ? 4 : 0) << line.substr(0, 20);
    }
    airborne_rows += bits != 0;
    ++rows;
  }
  EXPECT_EQ(rows, 40001u);
  EXPECT_GT(airborne_rows, 10000u);

  const RunResult lin = run({"--scenario", paper("passive.yaml"), "--pace", "fast"});
  ASSERT_EQ(lin.exit_code, 0) << lin.err;
  EXPECT_TRUE(Contains(lin.err, "road holding (tyres linear)")) << lin.err;
  EXPECT_TRUE(Contains(lin.err, "tyre pulling 30.3 %")) << lin.err;
  EXPECT_TRUE(Contains(lin.err, "these results are optimistic")) << lin.err;
  EXPECT_FALSE(Contains(lin.err, "left the road")) << lin.err;
}

TEST_F(SuspdCli, UnknownKeyFailsNamingKeyAndLineWithoutRecording) {
  const std::string scenario = write("bad.yaml",
                                     "name: bad\n"
                                     "duration_s: 1.0\n"
                                     "road:\n"
                                     "  kind: sine\n"
                                     "  bogus_key: 3\n");
  const fs::path csv = dir_ / "bad.csv";
  const RunResult r =
      run({"--scenario", scenario, "--pace", "fast", "--until", "0.1", "--record", csv.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(csv)) << "a bad scenario must not leave a record file";
  // The message is printed somewhere...
  EXPECT_TRUE(Contains(r.out + r.err, "road.bogus_key"));
  EXPECT_TRUE(Contains(r.out + r.err, "line 5"));
  // ... and, being an error, on stderr.
  EXPECT_TRUE(Contains(r.err, "road.bogus_key"));
  EXPECT_TRUE(Contains(r.err, "line 5"));
  EXPECT_TRUE(Contains(r.err, scenario));
}

TEST_F(SuspdCli, BadOverrideFailsNamingKeyAndSetWithoutRecording) {
  const fs::path csv = dir_ / "c.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.1",
                           "--record", csv.string(), "--set", "vehicle.sprung_mass_kg=-1"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(csv)) << "a bad override must not leave a record file";
  EXPECT_TRUE(Contains(r.out + r.err, "vehicle.sprung_mass_kg"));
  EXPECT_TRUE(Contains(r.out + r.err, "--set"));
  EXPECT_TRUE(Contains(r.err, "vehicle.sprung_mass_kg"));
  EXPECT_TRUE(Contains(r.err, "--set"));
}

TEST_F(SuspdCli, AConfigFileHoldsTheSettingsTheCommandLineOverridesAndUnknownNamesAreErrors) {
  const fs::path csv = dir_ / "c.csv";
  const std::string config =
      write("suspd.toml", "# a service's settings\nscenario = \"" + paper("passive.yaml") +
                              "\"\npace = \"fast\"\nuntil = 0.01\nrecord = \"" + csv.string() +
                              "\"\nset = [\"record_every=10\"]\n");
  const RunResult r = run({"--config", config, "--until", "0.02"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(
      r.err,
      "scenario 'paper-passive', Ts = 0.0001 s, pace fast, running until t = 0.02 s (--until)"))
      << r.err;
  // 0.02 s from the command line, one row in 10 from the file's --set: rows 0, 10, ..., 200.
  std::ifstream in(csv);
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 2 + 21) << r.err;  // the header, its units, the rows

  const RunResult bad = run({"--config", write("bad.toml", "pace = \"fast\"\nbogus = 3\n")});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_TRUE(Contains(bad.err, "bogus")) << bad.err;
  const RunResult missing = run({"--config", (dir_ / "none.toml").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_TRUE(Contains(missing.err, "none.toml")) << missing.err;
}

TEST_F(SuspdCli, UnderSystemdEachLogLineStartsWithItsSyslogPriority) {
  // journald sets JOURNAL_STREAM for a service's stderr; "<N>" is the line's priority.
  const std::vector<std::string> journal{"env", "JOURNAL_STREAM=8:12345"};
  const RunResult ok =
      run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.001"}, journal);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(ok.err.rfind("<6>[suspd] [info] vehicle '", 0), 0u) << ok.err;
  const RunResult bad = run({"--scenario", paper("passive.yaml"), "--set", "nope=1"}, journal);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err.rfind("<3>[suspd] [error] ", 0), 0u) << bad.err;
  // Elsewhere no prefix.
  const RunResult plain =
      run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.001"},
          {"env", "-u", "JOURNAL_STREAM"});
  EXPECT_EQ(plain.err.rfind("[suspd] [info] vehicle '", 0), 0u) << plain.err;
}

TEST_F(SuspdCli, GoodOverrideIsApplied) {
  const fs::path csv = dir_ / "d.csv";
  const RunResult r =
      run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.01", "--record",
           csv.string(), "--set", "controller.mode=smc", "--set", "record_every=10"});
  ASSERT_EQ(r.exit_code, 0) << "stdout:\n" << r.out << "\nstderr:\n" << r.err;
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const std::vector<std::string> header = split(line, ',');
  std::size_t mode_column = header.size();
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "mode") mode_column = i;
  }
  ASSERT_LT(mode_column, header.size()) << "no mode column in: " << line;
  std::vector<std::uint64_t> steps;
  while (std::getline(in, line)) {
    if (line.rfind("# units: ", 0) == 0) continue;  // the header's second line
    const auto f = split(line, ',');
    ASSERT_EQ(f.size(), header.size()) << line;
    steps.push_back(std::stoull(f[0]));
    EXPECT_EQ(f[mode_column], "smc") << line;
  }
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100}));
}

TEST_F(SuspdCli, AModelApartFromTheCarAndNoisySensorsAreSaidAtTheStart) {
  const RunResult r = run({"--scenario", paper("active.yaml"), "--pace", "fast", "--until", "0.01",
                           "--set", "model.vehicle.sprung_mass_kg=1350", "--set",
                           "model.error.springs=-0.05", "--set", "sensors.noise=realistic"});
  ASSERT_EQ(r.exit_code, 0) << "stdout:\n" << r.out << "\nstderr:\n" << r.err;
  EXPECT_TRUE(Contains(r.out + r.err,
                       "model: vehicle.sprung_mass_kg 1350 (car 1500); error springs -0.05; "
                       "sensor noise realistic"));
  // The car as its own model says nothing of one.
  const RunResult plain = run({"--scenario", paper("active.yaml"), "--pace", "fast", "--until",
                               "0.01", "--set", "vehicle.sprung_mass_kg=1350"});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ((plain.out + plain.err).find("model:"), std::string::npos) << plain.out << plain.err;
  // A bad model value is refused before anything runs, naming the key and its --set.
  const RunResult bad = run({"--scenario", paper("active.yaml"), "--pace", "fast", "--until",
                             "0.01", "--set", "model.error.masses=-1"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_TRUE(Contains(bad.err,
                       "(--set model.error.masses): model.error.masses = -1: expected a "
                       "fraction > -1"));
}

// Rows of a recorded CSV (the header and comment lines not counted).
std::size_t csv_rows(const fs::path& csv) {
  std::ifstream in(csv);
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#' && line.rfind("step,", 0) != 0) ++rows;
  }
  return rows;
}

bool may_use_fifo() {
  return std::system("chrt -f 1 true >/dev/null 2>&1") == 0;
}

TEST_F(SuspdCli, RealtimePriorityPutsTheLoopAndTheWriterUnderFifo) {
  if (!may_use_fifo()) GTEST_SKIP() << "this process may not use SCHED_FIFO (no CAP_SYS_NICE)";
  const fs::path csv = dir_ / "rt.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "realtime", "--until",
                           "0.05", "--realtime-priority", "10", "--record", csv.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "paced loop under SCHED_FIFO priority 10, state writer 9"));
  EXPECT_EQ(csv_rows(csv), 501u);  // samples 0 .. 500
}

TEST_F(SuspdCli, RealtimePriorityRefusedFallsBackToTheDefaultSchedulerAndSaysSo) {
  // Without CAP_SYS_NICE (dropped from the bounding and inheritable sets, so even root loses
  // it across exec) SCHED_FIFO is refused: the run goes on at the default priority.
  const std::vector<std::string> no_nice = {"setpriv", "--bounding-set=-sys_nice",
                                            "--inh-caps=-sys_nice"};
  if (std::system("setpriv --bounding-set=-sys_nice --inh-caps=-sys_nice true") != 0)
    GTEST_SKIP() << "setpriv cannot drop CAP_SYS_NICE here";
  const fs::path csv = dir_ / "rt.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "realtime", "--until",
                           "0.05", "--realtime-priority", "10", "--record", csv.string()},
                          no_nice);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(
      Contains(r.err, "--realtime-priority 10: SCHED_FIFO refused (Operation not permitted)"));
  EXPECT_TRUE(Contains(r.err, "running at the default priority"));
  EXPECT_EQ(csv_rows(csv), 501u);
}

TEST_F(SuspdCli, RealtimePriorityWaitsForRealtimePacing) {
  // Fast pacing runs flat out: under SCHED_FIFO it would starve the core, so it stays on the
  // default scheduler and says when the priority would apply.
  const fs::path csv = dir_ / "rt.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.05",
                           "--realtime-priority", "10", "--record", csv.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "--realtime-priority 10 takes effect while the pacing is realtime"));
  EXPECT_FALSE(Contains(r.err, "SCHED_FIFO priority"));
  EXPECT_EQ(csv_rows(csv), 501u);
}

TEST_F(SuspdCli, RealtimePriorityOutOfRangeIsRefusedBeforeRunning) {
  const fs::path csv = dir_ / "rt.csv";
  const RunResult r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.01",
                           "--realtime-priority", "100", "--record", csv.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_TRUE(Contains(r.out + r.err, "--realtime-priority"));
  EXPECT_TRUE(Contains(r.out + r.err, "not in range 0 to 99"));
}

TEST_F(SuspdCli, MissingScenarioFileFails) {
  const fs::path csv = dir_ / "e.csv";
  const RunResult r = run(
      {"--scenario", (dir_ / "nowhere.yaml").string(), "--until", "0.1", "--record", csv.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(csv));
  EXPECT_TRUE(Contains(r.err, "nowhere.yaml"));
}

TEST_F(SuspdCli, ExitCodesTellBadInputFromARuntimeFailureAndFromTheIntegrator) {
  // 2: bad input, nothing runs (CLI11's own codes used to leak out: 105 for a range).
  RunResult r = run({"--scenario", paper("passive.yaml"), "--realtime-priority", "100"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = run({"--scenario", paper("passive.yaml"), "--until", "0.01", "--record",
           (dir_ / "no" / "such" / "dir.csv").string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "--record: cannot open record file")) << r.err;
  // 3: a runtime failure. The record cannot be written (/dev/full): the loop's error edge
  // halts the vehicle with the reason, and a batch run ends with its own code, not 2. The
  // writer thread meets the failure; the loop hears of it at its next write once the writer
  // has taken a chunk. That is sure only once the loop has filled more chunks than the queue
  // holds (8 of 1024 samples: 8192), so the run is 2 s (20 001 samples), not 0.5 s, which a
  // loaded machine could finish before the writer's first chunk.
  r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "2", "--record",
           "/dev/full"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(Contains(r.err, "unexpected error at t = ")) << r.err;
  EXPECT_TRUE(Contains(r.err, "write to record file /dev/full failed")) << r.err;
  EXPECT_TRUE(Contains(r.err, "' halted; send reset to continue")) << r.err;
  // 5: the integrator failed (an unstable fixed-step solver, see tests/integration/helpers.hpp).
  r = run({"--scenario", paper("passive.yaml"), "--pace", "fast", "--until", "0.05", "--set",
           "solver.kind=rk4", "--set", "solver.rk4_step_s=1e-4", "--set",
           "hydraulics.bypass_time_constant_s=1e-5", "--set", "initial_state.x3=1"});
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_TRUE(Contains(r.err, "solver failure at t = 0.0123 s (step 123)")) << r.err;
}

// Run length (docs/recording.md): a served scenario ends at its duration_s by itself, with
// every sample up to it recorded. Bounded by timeout(1): a run that outlasts its scenario
// ends as 124.
TEST_F(SuspdCli, AServedScenarioEndsAtItsDurationByItself) {
  const std::string scenario = write("short.yaml", "name: short\nduration_s: 0.2\n");
  // Paced in real time too: 0.2 s of wall time.
  const RunResult paced = run({"--scenario", scenario, "--pace", "realtime"}, {"timeout", "60"});
  EXPECT_EQ(paced.exit_code, 0) << paced.err;
  EXPECT_TRUE(
      Contains(paced.err, "pace realtime x1, running until t = 0.2 s (the scenario's duration_s)"));
  EXPECT_TRUE(Contains(paced.err, "done: t = 0.2000 s"));
  const fs::path csv = dir_ / "run.csv";
  const RunResult r =
      run({"--scenario", scenario, "--pace", "fast", "--record", csv.string()}, {"timeout", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "pace fast, running until t = 0.2 s (the scenario's duration_s)"));
  std::ifstream in(csv);
  std::uint64_t rows = 0;
  std::string line, last;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    if (line.rfind("# units: ", 0) == 0) continue;  // the header's second line
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 2001u);  // samples 0 .. 2000 at Ts = 1e-4 s
  EXPECT_EQ(last.rfind("2000,", 0), 0u) << last;
}

TEST_F(SuspdCli, UntilInfOrASecondsCountAndNothingElse) {
  // The built-in scenario has no duration_s: without end, and the start line says so.
  const RunResult bad = run({"--pace", "fast", "--until", "soon"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_TRUE(Contains(bad.err,
                       "--until soon: expected a sim time in seconds in [0, 1000000000] (the "
                       "horizon; e.g. --until 5), or inf to run without end until a signal"));
  for (const char* v : {"-1", "nan", "1e999", "5 s"}) {
    EXPECT_EQ(run({"--pace", "fast", "--until", v}).exit_code, 2) << v;
  }
  // --until overrides the scenario's duration_s.
  const std::string scenario = write("short.yaml", "name: short\nduration_s: 0.2\n");
  const RunResult r = run({"--scenario", scenario, "--pace", "fast", "--until", "0.01"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "running until t = 0.01 s (--until)"));
  EXPECT_TRUE(Contains(r.err, "done: t = 0.0100 s"));
}

TEST_F(SuspdCli, RecordRateKeepsEveryKthSampleAndRefusesAnUnreachableRate) {
  const std::string scenario = write("short.yaml", "name: short\nduration_s: 0.2\n");
  const fs::path csv = dir_ / "run.csv";
  const RunResult r = run(
      {"--scenario", scenario, "--pace", "fast", "--record", csv.string(), "--record-rate", "1000"},
      {"timeout", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::uint64_t rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("# units: ", 0) == 0) continue;                  // the header's second line
    ASSERT_EQ(std::stoull(line), 10 * rows) << line.substr(0, 40);  // the steps are kept
    ++rows;
  }
  EXPECT_EQ(rows, 201u);
  const fs::path refused = dir_ / "refused.csv";
  const RunResult no = run({"--scenario", scenario, "--pace", "fast", "--record", refused.string(),
                            "--record-rate", "3000"});
  EXPECT_EQ(no.exit_code, 2);
  EXPECT_TRUE(Contains(no.err, "--record-rate 3000: not reachable from the stream of 10000 Hz"));
  EXPECT_FALSE(fs::exists(refused));
}

TEST_F(SuspdCli, RecordSplitDurationWritesNumberedPartsAndAnIndex) {
  const std::string scenario = write("short.yaml", "name: short\nduration_s: 0.2\n");
  const fs::path csv = dir_ / "run.csv";
  const RunResult r = run({"--scenario", scenario, "--pace", "fast", "--record", csv.string(),
                           "--record-split-duration", "0.1"},
                          {"timeout", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_all(dir_ / "run_index.csv"),
            "part,file,rows,first_step,last_step,first_t_s,last_t_s\n"
            "0,run_0000.csv,1000,0,999,0.0000,0.0999\n"
            "1,run_0001.csv,1000,1000,1999,0.1000,0.1999\n"
            "2,run_0002.csv,1,2000,2000,0.2000,0.2000\n");
}

TEST_F(SuspdCli, RecordMaxSizeStopsTheRecordNotTheRun) {
  const std::string scenario = write("short.yaml", "name: short\nduration_s: 0.2\n");
  const fs::path csv = dir_ / "run.csv";
  const RunResult r = run({"--scenario", scenario, "--pace", "fast", "--record", csv.string(),
                           "--record-max-size", "100K"},
                          {"timeout", "60"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "--record-max-size reached at t = "));
  EXPECT_TRUE(Contains(r.err, "done: t = 0.2000 s"));
  const std::string text = read_all(csv);
  EXPECT_GE(text.size(), 100u * 1024u);
  EXPECT_LT(text.size(), 100u * 1024u + 4096u);
  EXPECT_TRUE(Contains(text, "\n# max-size reached: "));
}

}  // namespace
