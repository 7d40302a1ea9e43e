// Run length and the recorder's choices (docs/recording.md) with the real suspd and susp
// record over loopback DDS: a served run ends at its scenario's duration_s and the recorder
// with it, a killed server is marked lost (never "gaps: none"), and --for, --rate,
// --max-size and --split-duration do what they say. Domains 120-124.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"

namespace suspftc::testing {
namespace {

using namespace std::chrono_literals;

std::filesystem::path temp_dir(const std::string& name) {
  return testing::temp_dir("suspftc_recording", name);
}

std::vector<std::string> on(int domain, std::vector<std::string> args) {
  args.insert(args.begin(), {"--domain", std::to_string(domain)});
  return args;
}

// The rows of a CSV recording (not its header, not its "# ..." lines).
std::vector<std::string> rows_of(const std::filesystem::path& p) {
  std::vector<std::string> rows;
  const auto lines = lines_of(p);
  for (std::size_t i = 1; i < lines.size(); ++i)
    if (lines[i].rfind("#", 0) != 0) rows.push_back(lines[i]);
  return rows;
}

// A scenario of 0.2 s (2 001 samples at Ts = 1e-4 s): the paper's active car.
std::string short_scenario(const std::filesystem::path& dir) {
  const auto p = dir / "short.yaml";
  std::ofstream(p) << "name: short\nduration_s: 0.2\ncontroller: {mode: smc}\n";
  return p.string();
}

dds::ServiceClient starter(int domain) {
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  o.subscribe_state = false;
  return dds::ServiceClient(o);
}

// A paused server of the 0.2 s scenario, recorded by suspd --record and by `susp record
// ARGS`; resumed once the recorder subscribed. It must end by itself at t = 0.2 s.
struct ShortRun {
  ShortRun(int domain, const std::string& name, std::vector<std::string> record_args,
           std::vector<std::string> server_extra = {})
      : dir(temp_dir(name)), own(dir / "server.csv"), rec(dir / "rec.csv") {
    std::vector<std::string> args{"--scenario", short_scenario(dir), "--pace",
                                  "fast",       "--paused",          "--record",
                                  own.string(), "--domain",          std::to_string(domain)};
    args.insert(args.end(), server_extra.begin(), server_extra.end());
    server = std::make_unique<ChildProcess>(SUSPD_PATH, args, (dir / "server.log").string());
    record_args.insert(record_args.begin(), {"record", "--out", rec.string()});
    recorder = std::make_unique<ChildProcess>(SUSP_PATH, on(domain, record_args),
                                              (dir / "record.log").string());
    auto c = starter(domain);
    EXPECT_TRUE(c.wait_for_status(20s)) << slurp(dir / "server.log");
    EXPECT_TRUE(state_readers_at_least(c, 1, 20s)) << slurp(dir / "record.log");
    EXPECT_TRUE(c.send(Resume{}, 10s));
  }
  std::filesystem::path dir, own, rec;
  std::unique_ptr<ChildProcess> server, recorder;
};

TEST(Recording, AServedRunEndsAtItsDurationAndTheRecorderWithItEveryRowThere) {
  // --timeout 20: the recorder must end on the server's end event, not 20 s after it.
  ShortRun run(120, "duration", {"--timeout", "20"});
  ASSERT_EQ(run.server->wait(60s), 0) << slurp(run.dir / "server.log");
  EXPECT_NE(
      slurp(run.dir / "server.log").find("running until t = 0.2 s (the scenario's duration_s)"),
      std::string::npos)
      << slurp(run.dir / "server.log");
  // The wait is bounded below the recorder's --timeout 20, and that is its declared failure:
  // only the server's end event can end the recording sooner.
  const auto recorder_rc = run.recorder->wait(15s);
  ASSERT_TRUE(recorder_rc) << "the recorder waits for its timeout, not for the run's end: "
                           << slurp(run.dir / "record.log");
  ASSERT_EQ(*recorder_rc, 0) << slurp(run.dir / "record.log");
  const auto own = rows_of(run.own), rec = rows_of(run.rec);
  EXPECT_EQ(own.size(), 2001u);
  ASSERT_EQ(rec.size(), 2001u) << slurp(run.dir / "record.log");
  EXPECT_EQ(rec.back().rfind("2000,", 0), 0u);
  EXPECT_EQ(lines_of(run.rec).back(), "# gaps: none");
  EXPECT_EQ(slurp(run.rec), slurp(run.own) + "# gaps: none\n");
}

TEST(Recording, AKilledServerIsMarkedLostWithAnExitCodeOfItsOwnAndNoGapsNone) {
  const int domain = 121;
  const auto dir = temp_dir("lost");
  const auto csv = dir / "rec.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "1000", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  ChildProcess recorder(
      SUSP_PATH, on(domain, {"--timeout", "3", "record", "--out", csv.string(), "--for", "30"}),
      (dir / "record.log").string());
  auto c = starter(domain);
  ASSERT_TRUE(c.wait_for_status(20s));
  ASSERT_TRUE(state_readers_at_least(c, 1, 20s)) << slurp(dir / "record.log");
  const auto start = c.poll_status();
  ASSERT_TRUE(start);
  // Half a second of samples through the recorder, then no goodbye at all.
  ASSERT_TRUE(status_until(
      c, [&](const ServerStatus& s) { return s.step > start->step + 5000; }, 20s));
  server.signal(SIGKILL);
  server.wait(10s);
  const auto rc = recorder.wait(30s);
  ASSERT_TRUE(rc) << "the recorder still waits";
  EXPECT_EQ(*rc, 6) << slurp(dir / "record.log");
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 100u);
  const std::string& last = lines.back();
  EXPECT_EQ(last.rfind("# server lost at step ", 0), 0u) << last;
  EXPECT_NE(last.find("no state and no status for 3 s"), std::string::npos) << last;
  // The step it names is the last row's.
  const auto rows = rows_of(csv);
  const std::string last_step = rows.back().substr(0, rows.back().find(','));
  EXPECT_EQ(last.rfind("# server lost at step " + last_step + " (t = ", 0), 0u) << last;
  EXPECT_EQ(count_of(slurp(csv), "gaps: none"), 0u);
  EXPECT_NE(slurp(dir / "record.log").find("was lost at step"), std::string::npos);
}

TEST(Recording, ForZeroIsRefusedAsAUsageErrorAndForInfIsTheRunsEnd) {
  const auto dir = temp_dir("for0");
  const auto csv = dir / "rec.csv";
  for (const char* bad : {"0", "-1", "soon", "nan"}) {
    ChildProcess p(SUSP_PATH, on(122, {"record", "--out", csv.string(), "--for", bad}),
                   (dir / "record.log").string());
    EXPECT_EQ(p.wait(20s), 2) << bad;
    EXPECT_NE(slurp(dir / "record.log")
                  .find(std::string("susp: --for ") + bad +
                        ": expected sim seconds above 0 (e.g. --for 60), or --for inf"),
              std::string::npos)
        << slurp(dir / "record.log");
    EXPECT_FALSE(std::filesystem::exists(csv));
  }
  ShortRun run(122, "forinf", {"--for", "inf"});
  ASSERT_EQ(run.server->wait(60s), 0) << slurp(run.dir / "server.log");
  ASSERT_EQ(run.recorder->wait(30s), 0) << slurp(run.dir / "record.log");
  EXPECT_EQ(rows_of(run.rec).size(), 2001u);
}

TEST(Recording, RateThinsTheStreamKeepingItsStepsAndRefusesWhatItCannotReach) {
  // A 1 kHz stream (one sample in 10); --rate 100 keeps one in 10 of those: steps 0, 100, ...
  ShortRun run(123, "rate", {"--rate", "100", "--split-duration", "0.1"},
               {"--publish-rate", "1000"});
  ASSERT_EQ(run.server->wait(60s), 0) << slurp(run.dir / "server.log");
  ASSERT_EQ(run.recorder->wait(30s), 0) << slurp(run.dir / "record.log");
  EXPECT_EQ(slurp(run.dir / "rec_index.csv"),
            "part,file,rows,first_step,last_step,first_t_s,last_t_s\n"
            "0,rec_0000.csv,10,0,900,0.0000,0.0900\n"
            "1,rec_0001.csv,10,1000,1900,0.1000,0.1900\n"
            "2,rec_0002.csv,1,2000,2000,0.2000,0.2000\n");
  EXPECT_EQ(lines_of(run.dir / "rec_0002.csv").back(), "# gaps: none");
  EXPECT_EQ(lines_of(run.dir / "rec_0000.csv").back(), "# continued in rec_0001.csv");

  // Above the stream's 1 kHz (but below the 10 kHz sample rate): refused once the stream's
  // stride shows, as a usage error.
  ShortRun over(123, "rate_over", {"--rate", "2000"}, {"--publish-rate", "1000"});
  ASSERT_EQ(over.recorder->wait(30s), 2) << slurp(over.dir / "record.log");
  EXPECT_NE(slurp(over.dir / "record.log").find("susp: --rate 2000: not reachable"),
            std::string::npos)
      << slurp(over.dir / "record.log");
  over.server->wait(60s);
}

TEST(Recording, MaxSizeEndsTheRecordingWithItsMarker) {
  ShortRun run(124, "maxsize", {"--max-size", "64K"});
  ASSERT_EQ(run.recorder->wait(60s), 0) << slurp(run.dir / "record.log");
  ASSERT_EQ(run.server->wait(60s), 0) << slurp(run.dir / "server.log");
  const auto lines = lines_of(run.rec);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[lines.size() - 2].rfind("# max-size reached: ", 0), 0u)
      << lines[lines.size() - 2];
  EXPECT_EQ(lines.back(), "# gaps: none");
  const auto size = std::filesystem::file_size(run.rec);
  EXPECT_GE(size, 64u * 1024u);
  EXPECT_LT(size, 64u * 1024u + 4096u);
  EXPECT_LT(rows_of(run.rec).size(), 2001u);
}

}  // namespace
}  // namespace suspftc::testing
