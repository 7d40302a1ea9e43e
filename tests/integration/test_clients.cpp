// The susp clients end to end: the real daemon and the real susp processes over loopback DDS.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>
#include <tuple>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::count_of;
using suspftc::testing::fifo_threads;
using suspftc::testing::halting_vehicle;
using suspftc::testing::kScenarios;
using suspftc::testing::lines_of;
using suspftc::testing::may_use_fifo;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;
using suspftc::testing::thread_policies;
using suspftc::testing::TmuxSession;
std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_cl", name);
}

// Runs susp to completion; returns its exit code and its output (stdout + stderr).
std::pair<int, std::string> susp(const std::vector<std::string>& args,
                                 const std::filesystem::path& dir,
                                 std::chrono::milliseconds timeout = 20s) {
  static int n = 0;
  const auto log = dir / ("susp" + std::to_string(n++) + ".log");
  ChildProcess p(SUSP_PATH, args, log.string());
  const auto rc = p.wait(timeout);
  return {rc ? *rc : -1, slurp(log)};
}

std::vector<std::string> on(int domain, std::vector<std::string> args) {
  args.insert(args.end(), {"--domain", std::to_string(domain)});
  return args;
}

TEST(Susp, InjectIsAcknowledgedAndVisibleInTheStreamAtTheAcknowledgedTimeThenClearRemovesIt) {
  const int domain = 130;
  const auto dir = temp_dir("inject");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  const auto [rc, text] =
      susp(on(domain, {"inject", "--sensor", "heave", "--kind", "offset", "--value", "0.25"}), dir);
  ASSERT_EQ(rc, 0) << text;
  // "accepted: ... (takes effect at t = T s, step K)"
  suspftc::testing::expect_heave_offset_from_acked_step(watcher, text, 0.25);
  StateSample in;
  const Sample& st = in.sample;

  const auto [rc2, text2] = susp(on(domain, {"clear", "--sensor", "heave"}), dir);
  ASSERT_EQ(rc2, 0) << text2;
  const std::uint64_t k2 = std::stoull(text2.substr(text2.find("step ") + 5));
  while (watcher.wait_state(in, 5s) && st.step < k2) {
  }
  ASSERT_GE(st.step, k2);
  EXPECT_EQ(st.faults[0], 0);
  EXPECT_EQ(st.y[16], st.x[16]);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Susp, AnLvdtOffsetOf1e308InjectedNowOnTheRunningCarLeavesItRunningWithTheFaultInView) {
  // As reported: the paper's active car in realtime, then
  // `susp inject --sensor spool_rr --kind offset --value 1e308 --at now`. It was accepted and
  // the vehicle halted (the cascade made a 1e308 servo input of it). Now the LVDT reads the
  // limit of its range, the sample says so, the fault detector isolates the LVDT and the
  // supervisor hands the controller the spool model instead, and the car drives on for a
  // second of sim time with every published value finite.
  const int domain = 191;
  const auto dir = temp_dir("lvdt1e308");
  ChildProcess server(SUSPD_PATH, {"--pace", "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  ASSERT_TRUE(watcher.wait_for_state_writer(10s));
  const auto [rc_ftc, text_ftc] = susp(on(domain, {"ftc", "on"}), dir);
  ASSERT_EQ(rc_ftc, 0) << text_ftc;
  const auto [rc, text] = susp(on(domain, {"inject", "--sensor", "spool_rr", "--kind", "offset",
                                           "--value", "1e308", "--at", "now"}),
                               dir);
  ASSERT_EQ(rc, 0) << text;
  const auto at = text.find("step ");
  ASSERT_NE(at, std::string::npos) << text;
  const std::uint64_t k = std::stoull(text.substr(at + 5));

  constexpr int kSpoolRr = static_cast<int>(SensorId::kSpoolRr);
  const int zv_rr = idx::spool_position(2);
  const std::uint64_t last = k + 10000;  // 1 s of sim time after the fault
  std::uint64_t seen = 0;
  StateSample in;
  while (watcher.wait_state(in, 5s) && in.sample.step < last) {
    const Sample& st = in.sample;
    if (st.step < k) continue;
    ++seen;
    ASSERT_TRUE(st.x.allFinite() && st.y.allFinite() && st.servo_input_m.allFinite())
        << "step " << st.step;
    ASSERT_EQ(st.y[zv_rr], 0.015) << "step " << st.step;  // the LVDT's range limit
    ASSERT_EQ(st.saturated_sensors, 1u << kSpoolRr) << "step " << st.step;
    ASSERT_NE(st.faults[kSpoolRr], 0) << "step " << st.step;
    // 'susp ftc on' acts on the detector: the LVDT's residual isolates it at its fifth sample
    // above the threshold (hold_samples), once the detector is armed (0.5 s, step 5000), and
    // from then on the controller reads the spool model instead.
    if (st.step >= std::max<std::uint64_t>(k + 4, 5000)) {
      ASSERT_EQ(st.ftc.action, FtcAction::kCompensated) << st.step;
      ASSERT_EQ(st.ftc.substituted, 1u << kSpoolRr) << "step " << st.step;
      ASSERT_EQ(st.fdi.isolated[kSpoolRr], kIsolated) << "step " << st.step;
      ASSERT_NE(st.y_ctrl[zv_rr], st.y[zv_rr]) << "step " << st.step;
    }
    ASSERT_LE(std::abs(st.x[zv_rr]), 0.0121) << "step " << st.step;  // within the end stops
  }
  EXPECT_EQ(seen, last - k) << "the stream ended or had a gap after the fault";
  const auto status = status_until(
      watcher, [&](const ServerStatus& s) { return s.halted || s.step > last; }, 10s);
  ASSERT_TRUE(status);
  EXPECT_FALSE(status->halted);
  EXPECT_EQ(status->solver_failures, 0u);
  EXPECT_EQ(status->ftc_action, FtcAction::kCompensated);
  EXPECT_EQ(status->fdi.isolated[kSpoolRr], kIsolated);
  EXPECT_NE(status->faults[kSpoolRr], 0);
  const auto [rc_status, text_status] = susp(on(domain, {"status"}), dir);
  EXPECT_EQ(rc_status, 0) << text_status;
  EXPECT_NE(text_status.find("compensated"), std::string::npos) << text_status;
  EXPECT_NE(text_status.find("fault detector: spool_rr:isolated"), std::string::npos)
      << text_status;
  EXPECT_NE(text_status.find("spool_rr:offset"), std::string::npos) << text_status;
  EXPECT_EQ(text_status.find("HALTED"), std::string::npos) << text_status;
}

TEST(Susp, RejectionsAndUsageErrorsTellTheUserWhatToFix) {
  const int domain = 131;
  const auto dir = temp_dir("reject");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  dds::ServiceClient probe(o);
  ASSERT_TRUE(probe.wait_for_status(10s));
  struct Case {
    std::vector<std::string> args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"inject", "--sensor", "heavy", "--kind", "breakdown"},
       2,
       "susp: --sensor: 'heavy' is not a sensor; expected one of: heave, pitch"},
      {{"inject", "--sensor", "heave", "--kind", "broken"},
       2,
       "susp: --kind: 'broken' is not a fault kind; expected one of: breakdown"},
      {{"clear", "--sensor", "heavy"},
       2,
       "susp: --sensor: 'heavy' is not a sensor; expected one of: heave, pitch"},
      {{"inject", "--sensor", "pitch", "--kind", "noise", "--sigma", "-1"}, 3, "fault.sigma = -1"},
      {{"inject", "--sensor", "roll", "--kind", "gain"}, 2, "susp: --value: missing; --kind gain"},
      {{"inject", "--sensor", "roll", "--kind", "noise"},
       2,
       "susp: --sigma: missing; --kind noise"},
      {{"inject", "--sensor", "roll", "--kind", "breakdown", "--value", "1"},
       2,
       "susp: --value: does not apply to --kind breakdown; it is the offset, the gain, the drift "
       "rate or the stuck value for --kind stuck, offset, gain, drift"},
      {{"inject", "--sensor", "roll", "--kind", "offset", "--value", "1", "--sigma", "2"},
       2,
       "--sigma: does not apply to --kind offset"},
      {{"--domain", "999", "status"},
       2,
       "susp: --domain: Value 999 not in range 0 to 232 (susp --help lists the options)"},
      {{"inject", "--sensor", "heave", "--kind", "breakdown", "--at", "0"}, 3, "in the past"},
      {{"inject", "--sensor", "heave", "--kind", "breakdown", "--at", "soon"}, 2, "--at soon"},
      {{"clear"}, 2, "either --sensor NAME or --all"},
      {{"mode", "turbo"}, 2, "turbo"},
      {{"step", "0"}, 2, "step"},
      {{"run-until", "0"}, 3, "run_until"},
      {{"nonsense"}, 2, "'nonsense' is not a subcommand; expected one of: status, inject"},
  };
  for (const Case& c : cases) {
    const auto [rc, text] = susp(on(domain, c.args), dir);
    EXPECT_EQ(rc, c.code) << c.args[0] << ": " << text;
    EXPECT_NE(text.find(c.says), std::string::npos) << text;
  }
  // No server on a domain: exit 4, saying that none answered within its timeout. The wait for
  // it is bounded by susp()'s own (20 s, then rc -1: a client that ignored its 0.5 s fails the
  // exit code), not by a wall-clock budget that a loaded machine may overrun.
  const auto [rc, text] = susp({"--timeout", "0.5", "--domain", "132", "pause"}, dir);
  EXPECT_EQ(rc, 4);
  EXPECT_NE(text.find("no server answered for vehicle 'car1' on domain 132 within 0.5 s"),
            std::string::npos)
      << text;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Susp, RecordTenSecondsAt1kHzHasExactlyTheExpectedRows) {
  const int domain = 133;
  const auto dir = temp_dir("record");
  const auto own = dir / "server.csv";
  // The server records what it publishes: every 10th sample. Realtime x10, not fast: a fast
  // server outruns any recorder, and a reliable reader more than the writer's history (5 000
  // samples) behind loses the oldest and marks a gap (docs/suspd.md, the `fast` pace); under a
  // loaded machine that happened here now and then. At x10 the recorder has 0.5 s of slack.
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--pace", "realtime", "--rtf", "10",
       "--publish-rate", "1000", "--set", "record_every=10", "--record", own.string(), "--paused",
       "--until", "12", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  const auto csv = dir / "rec.csv";
  ChildProcess recorder(SUSP_PATH, on(domain, {"record", "--out", csv.string(), "--for", "10"}),
                        (dir / "record.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.subscribe_state = false;
  dds::ServiceClient ctl(o);
  ASSERT_TRUE(ctl.wait_for_status(10s));
  ASSERT_TRUE(state_readers_at_least(ctl, 1, 10s)) << "the recorder never subscribed";
  ASSERT_TRUE(ctl.send(Resume{}, 5s));
  ASSERT_EQ(recorder.wait(60s), 0) << slurp(dir / "record.log");
  EXPECT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  const auto lines = lines_of(csv);
  ASSERT_EQ(lines.size(), 1u + 10000u + 1u) << "header + 10 s x 1 kHz rows + the gap line";
  EXPECT_EQ(lines.back(), "# gaps: none");
  for (std::size_t i = 1; i <= 10000; ++i) {
    ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(10 * (i - 1))) << "row " << i;
  }
  // The server's own rows, byte for byte: the same header and the same first 10 000 rows.
  const auto server_lines = lines_of(own);
  ASSERT_GE(server_lines.size(), 1u + 10000u);
  for (std::size_t i = 0; i <= 10000; ++i) ASSERT_EQ(lines[i], server_lines[i]) << "line " << i;
}

// A run recorded twice: by the server (suspd --record) and through the state stream by
// `susp record`. The files must be the same bytes, the recorder's only adding its gap line.
void expect_identical_records(int domain, const std::string& name, const std::string& until,
                              std::vector<std::string> server_args,
                              std::vector<std::string> controller_args) {
  const auto dir = temp_dir("same_" + name);
  const auto own = dir / "server.csv", rec = dir / "rec.csv";
  server_args.insert(server_args.end(),
                     {"--until", until, "--paused", "--record", own.string(),
                      "--controller-timeout", "10", "--domain", std::to_string(domain)});
  ChildProcess server(SUSPD_PATH, server_args, (dir / "server.log").string());
  ChildProcess recorder(SUSP_PATH, on(domain, {"--timeout", "1", "record", "--out", rec.string()}),
                        (dir / "record.log").string());
  std::unique_ptr<ChildProcess> controller;
  if (!controller_args.empty()) {
    controller_args.insert(controller_args.begin(), "control");
    controller_args.insert(controller_args.end(), {"--timeout", "1"});
    controller = std::make_unique<ChildProcess>(SUSP_PATH, on(domain, controller_args),
                                                (dir / "control.log").string());
  }
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  o.subscribe_state = false;
  dds::ServiceClient ctl(o);
  ASSERT_TRUE(ctl.wait_for_status(10s)) << name;
  ASSERT_TRUE(state_readers_at_least(ctl, controller ? 2 : 1, 10s))
      << name << ": the recorder (and the controller) never subscribed";
  ASSERT_TRUE(ctl.send(Resume{}, 5s)) << name;
  ASSERT_EQ(server.wait(60s), 0) << name << ": " << slurp(dir / "server.log");
  ASSERT_EQ(recorder.wait(20s), 0) << name << ": " << slurp(dir / "record.log");
  if (controller) controller->wait(20s);
  const std::string a = slurp(own), b = slurp(rec);
  ASSERT_GT(a.size(), 2000u * 100u) << name;
  EXPECT_TRUE(b == a + "# gaps: none\n")
      << name << ": susp record and suspd --record wrote different files (" << a.size() << " and "
      << b.size() << " bytes)";
}

TEST(Susp, RecordWritesTheServersOwnRecordByteForBytePassive) {
  expect_identical_records(170, "passive", "0.2",
                           {"--scenario", kScenarios + "passive.yaml", "--pace", "fast"}, {});
}

TEST(Susp, RecordWritesTheServersOwnRecordByteForByteSmc) {
  // Through the heave sensor's breakdown at 0.5 s and the supervisor's substitution.
  expect_identical_records(
      171, "smc", "0.6", {"--scenario", kScenarios + "heave-fault-ftc.yaml", "--pace", "fast"}, {});
}

TEST(Susp, RecordWritesTheServersOwnRecordByteForByteExternalValve) {
  expect_identical_records(172, "valve", "0.2",
                           {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
                            "controller.mode=external"},
                           {"--level", "valve", "--scenario", kScenarios + "active.yaml"});
}

TEST(Susp, RecordWritesTheServersOwnRecordByteForByteExternalForce) {
  expect_identical_records(173, "force", "0.2",
                           {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
                            "controller.mode=external"},
                           {"--level", "force", "--scenario", kScenarios + "active.yaml"});
}

// susp --help names every subcommand, and for each one a line that shows it at work.
TEST(Susp, HelpListsEverySubcommandWithAnExample) {
  const auto dir = temp_dir("help");
  auto [rc, text] = susp({"--help"}, dir);
  ASSERT_EQ(rc, 0) << text;
  const auto commands_at = text.find("\nSubcommands:\n");
  const auto examples_at = text.find("Examples, one per subcommand");
  ASSERT_NE(commands_at, std::string::npos) << text;
  ASSERT_NE(examples_at, std::string::npos) << text;
  std::istringstream commands(text.substr(commands_at, examples_at - commands_at));
  std::string line;
  std::getline(commands, line);  // the new line before the heading
  std::getline(commands, line);  // the heading
  int listed = 0;
  while (std::getline(commands, line)) {
    std::istringstream words(line);
    std::string name;
    if (!(words >> name)) continue;
    ++listed;
    const std::string example = "  " + name;
    const auto at = text.find("\n" + example + " ", examples_at);
    ASSERT_NE(at, std::string::npos) << "no example for " << name << ":\n" << text;
    const auto end = text.find('\n', at + 1);
    EXPECT_NE(text.substr(at, end - at).find("susp " + name), std::string::npos)
        << "the example for " << name << " does not run it";
  }
  EXPECT_EQ(listed, 17) << text;  // status ... control, web, list and echo
}

// Every usage error is one line, prefixed with the program's name: the parser's own too.
TEST(Susp, UsageErrorsAreOneLineNamingTheProgram) {
  const auto dir = temp_dir("usage_line");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--domain", "999", "status"},
        {"--timeout", "0", "status"},
        {"nonsense"},
        {"record"},
        {"step", "x"}}) {
    const auto [rc, text] = susp(args, dir);
    EXPECT_EQ(rc, 2) << text;
    EXPECT_EQ(text.rfind("susp: ", 0), 0u) << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << "more than one line:\n" << text;
  }
}

// With --json, a failure that printed no data is one JSON object on stdout (and its line on
// stderr): no server, and a usage error.
TEST(Susp, JsonFailuresAreJsonOnStdout) {
  const auto dir = temp_dir("json_fail");
  const auto out = dir / "out.json";
  for (const auto& [args, code, says] :
       {std::tuple<std::vector<std::string>, int, std::string>{
            {"--json", "--timeout", "0.3", "--domain", "103", "status"},
            4,
            "no server answered for vehicle 'car1' on domain 103 within 0.3 s"},
        {{"--json", "inject", "--sensor", "heave", "--kind", "noise"}, 2, "--sigma: missing"}}) {
    // stdout alone: through sh, stderr to /dev/null.
    std::string cmd = std::string(SUSP_PATH);
    for (const auto& a : args) cmd += " '" + a + "'";
    cmd += " 2>/dev/null > '" + out.string() + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), code);
    const std::string json = slurp(out);
    EXPECT_EQ(json.rfind(fmt::format("{{\"ok\": false, \"exit_code\": {}, \"error\": \"", code), 0),
              0u)
        << json;
    EXPECT_NE(json.find(says), std::string::npos) << json;
  }
}

// No answer names where to look: the domain and where it came from, the DDS configuration,
// susp list.
TEST(Susp, NoServerSaysWhichDomainAndConfigurationItLookedOn) {
  const auto dir = temp_dir("no_server_hint");
  // The default domain, 0, where other tests run servers: a vehicle id none of them serves.
  const auto [rc, text] =
      susp({"--timeout", "0.3", "--vehicle", "nobody-serves-this", "status"}, dir);
  EXPECT_EQ(rc, 4) << text;
  EXPECT_NE(text.find("for vehicle 'nobody-serves-this' on domain 0 within 0.3 s; the domain is "
                      "the default (--domain N sets "
                      "another), the DDS configuration CYCLONEDDS_URI=file://"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("susp list shows what is on this one"), std::string::npos) << text;
  const auto [rc2, text2] = susp({"--timeout", "0.3", "--domain", "104", "status"}, dir);
  EXPECT_NE(text2.find("the domain is from --domain"), std::string::npos) << text2;
}

// susp list names each vehicle's server and readers; susp echo state prints the stream as
// JSON lines thinned to --rate, each with its step and sample instant.
TEST(Susp, ListShowsTheServerAndEchoPrintsTheStreamAsJsonLines) {
  const int domain = 107;
  const auto dir = temp_dir("list_echo");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  dds::ServiceClient probe(o);
  ASSERT_TRUE(probe.wait_for_status(10s));
  const auto [rc, text] = susp(on(domain, {"list"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("vehicle  server"), std::string::npos) << text;
  EXPECT_NE(text.find(fmt::format("car1     "), 0), std::string::npos) << text;
  EXPECT_NE(text.find(fmt::format("pid {}", server.pid())), std::string::npos) << text;
  EXPECT_NE(text.find("paper-active"), std::string::npos) << text;
  const auto [rcj, json] = susp(on(domain, {"list", "--json"}), dir);
  ASSERT_EQ(rcj, 0) << json;
  EXPECT_NE(json.find(fmt::format("\"pid\": {}", server.pid())), std::string::npos) << json;
  EXPECT_NE(json.find("\"state_readers\": "), std::string::npos) << json;

  const auto [rce, lines] =
      susp(on(domain, {"echo", "state", "--rate", "100", "--count", "4"}), dir);
  ASSERT_EQ(rce, 0) << lines;
  std::istringstream in(lines);
  std::vector<std::uint64_t> steps;
  for (std::string line; std::getline(in, line);) {
    ASSERT_EQ(line.rfind("{\"vehicle\": \"car1\", \"step\": ", 0), 0u) << line;
    steps.push_back(std::stoull(line.substr(line.find("\"step\": ") + 8)));
    EXPECT_NE(line.find("\"x\": ["), std::string::npos) << line;
  }
  ASSERT_EQ(steps.size(), 4u) << lines;
  // 100 Hz of a 10 kHz stream: after the first, every 100th step, none missing.
  for (std::size_t i = 2; i < steps.size(); ++i) EXPECT_EQ(steps[i] - steps[i - 1], 100u) << lines;
  EXPECT_EQ(steps[1] % 100, 0u) << lines;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Susp, JsonIsRefusedWhereNothingIsPrinted) {
  const auto dir = temp_dir("json_dash");
  auto [rc, text] = susp({"--json", "dash"}, dir);
  EXPECT_EQ(rc, 2);
  EXPECT_NE(text.find("--json: dash draws a terminal screen, it prints no data"), std::string::npos)
      << text;
}

// susp record into a MAT file holds what the server wrote to its CSV, value by value, read
// by h5py (tests/integration/mat_vs_csv.py), through the fault and the supervisor's switch.
TEST(Susp, RecordToMatHoldsTheServersCsvValueByValue) {
  const int domain = 225;
  const auto dir = temp_dir("mat");
  const auto own = dir / "server.csv", rec = dir / "rec.mat";
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "heave-fault-ftc.yaml", "--pace", "fast", "--until", "0.6",
       "--paused", "--record", own.string(), "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  ChildProcess recorder(SUSP_PATH,
                        on(domain, {"--timeout", "1", "--json", "record", "--out", rec.string()}),
                        (dir / "record.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  o.subscribe_state = false;
  dds::ServiceClient ctl(o);
  ASSERT_TRUE(ctl.wait_for_status(10s));
  ASSERT_TRUE(state_readers_at_least(ctl, 1, 10s)) << "the recorder never subscribed";
  ASSERT_TRUE(ctl.send(Resume{}, 5s));
  ASSERT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  ASSERT_EQ(recorder.wait(20s), 0) << slurp(dir / "record.log");
  const std::string log = slurp(dir / "record.log");
  EXPECT_NE(
      log.find(R"({"vehicle": "car1", "out": ")" + rec.string() +
               R"(", "format": "mat", "rows": 6001, "gaps": 0, "halted": false, "lost": false})"),
      std::string::npos)
      << log;
  ChildProcess compare(
      "/usr/bin/python3",
      {std::string(SUSPFTC_SOURCE_DIR) + "/tests/integration/mat_vs_csv.py", own.string(),
       rec.string(), "--comments", "gaps: none", "--meta", "source=susp record", "vehicle=car1"},
      (dir / "compare.log").string());
  EXPECT_EQ(compare.wait(60s), 0) << slurp(dir / "compare.log");
}

TEST(Susp, CommandsPrintSimTimesAsSampleInstants) {
  // 4992 * 1e-4 is 0.49920000000000003 as a double: printed, it must be the instant 0.4992.
  const int domain = 139;
  const auto dir = temp_dir("instants");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "fast", "--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto [rc, text] = susp(on(domain, {"step", "4992"}), dir);
  ASSERT_EQ(rc, 0) << text;
  dds::ClientOptions o;
  o.domain = domain;
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(status_until(
      c, [](const ServerStatus& s) { return s.step == 4992 && s.paused; }, 20s));
  std::tie(rc, text) = susp(on(domain, {"inject", "--sensor", "heave", "--kind", "offset",
                                        "--value", "0.25", "--at", "now"}),
                            dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_EQ(text,
            "accepted: fault heave offset from t = 0.4992 s (takes effect at t = 0.4992 s, step "
            "4992)\n");
  std::tie(rc, text) = susp(on(domain, {"status"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("paused at t = 0.4992 s (step 4992"), std::string::npos) << text;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Susp, ControlSmcInLockstepGivesTheInternalControllersCsvAndAKilledControllerFallsBack) {
  const int domain = 134;
  const auto dir = temp_dir("control");
  {
    ChildProcess internal(
        SUSPD_PATH,
        {"--scenario", kScenarios + "active.yaml", "--pace", "fast", "--until", "0.3", "--record",
         (dir / "internal.csv").string(), "--domain", std::to_string(domain)});
    ASSERT_EQ(internal.wait(60s), 0);
  }
  const auto run_external = [&](const std::filesystem::path& csv, bool kill_mid_run) {
    ChildProcess server(
        SUSPD_PATH,
        {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
         "controller.mode=external", "--until", "0.3", "--record", csv.string(), "--paused",
         "--controller-timeout", "0.3", "--domain", std::to_string(domain)},
        (dir / "server.log").string());
    ChildProcess controller(
        SUSP_PATH,
        on(domain, {"control", "--law", "smc", "--scenario", kScenarios + "active.yaml"}),
        (dir / "control.log").string());
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "starter";
    dds::ServiceClient ctl(o);
    EXPECT_TRUE(ctl.wait_for_status(10s));
    // This client's state reader and the controller's.
    EXPECT_TRUE(state_readers_at_least(ctl, 2, 10s)) << "the controller never subscribed";
    EXPECT_TRUE(ctl.send(Resume{}, 5s));
    if (kill_mid_run) {
      StateSample st;
      while (ctl.wait_state(st, 5s) && st.sample.step < 1000) {
      }
      controller.signal(SIGKILL);
    }
    EXPECT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
    return slurp(dir / "server.log");
  };
  run_external(dir / "external.csv", false);
  // Same trajectory; only `mode` and the layer-1 demand columns (fd_*) may differ.
  const auto a = lines_of(dir / "internal.csv"), b = lines_of(dir / "external.csv");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 1; i < a.size(); ++i) {
    // x1..x22 are fields 2..23: compare the prefix up to the y columns exactly.
    auto prefix = [](const std::string& l) {
      std::size_t pos = 0;
      for (int f = 0; f < 24; ++f) pos = l.find(',', pos) + 1;
      return l.substr(0, pos);
    };
    ASSERT_EQ(prefix(a[i]), prefix(b[i])) << "row " << i;
  }
  const std::string log = run_external(dir / "killed.csv", true);
  EXPECT_NE(log.find("falling back to the internal smc"), std::string::npos) << log;
  const auto k = lines_of(dir / "killed.csv");
  ASSERT_GT(k.size(), 1u) << "no record of the killed run";
  EXPECT_NE(k.back().find(",smc,"), std::string::npos)
      << "the run did not end on the internal controller";
}

TEST(Susp, FtcSourceDetectorActsOnTheDetectorsIsolationNotOnTheFaultItself) {
  const int domain = 183;
  const auto dir = temp_dir("ftc_source");
  ChildProcess server(SUSPD_PATH, {"--pace", "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  ASSERT_TRUE(watcher.wait_for_state_writer(10s));
  const auto [rc_bad, text_bad] = susp(on(domain, {"ftc", "on", "--source", "oracle"}), dir);
  EXPECT_EQ(rc_bad, 2) << text_bad;
  EXPECT_NE(text_bad.find("oracle"), std::string::npos) << text_bad;
  const auto [rc_ftc, text_ftc] = susp(on(domain, {"ftc", "on", "--source", "detector"}), dir);
  ASSERT_EQ(rc_ftc, 0) << text_ftc;
  EXPECT_NE(text_ftc.find("ftc on (source detector"), std::string::npos) << text_ftc;
  const auto [rc_st, text_st] = susp(on(domain, {"status", "--json"}), dir);
  EXPECT_NE(text_st.find(R"("ftc_source": "detector")"), std::string::npos) << text_st;

  // The fault comes after 0.6 s, clear of the controller's engagement at the start.
  ASSERT_TRUE(status_until(
      watcher, [](const ServerStatus& s) { return s.sim_time_s > 0.6; }, 10s));
  const auto [rc, text] =
      susp(on(domain, {"inject", "--sensor", "heave", "--kind", "breakdown", "--at", "now"}), dir);
  ASSERT_EQ(rc, 0) << text;
  const std::uint64_t k = std::stoull(text.substr(text.find("step ") + 5));
  ASSERT_GT(k, 5000u) << "injected before the detector armed";
  // Ground truth with no delay would substitute at step k itself; the detector needs its
  // residual to cross and hold first, then the observer's estimate takes over.
  // The state writer is keep-last: a watcher that falls behind may lose samples (k among
  // them), so each sample's own step and action are checked: the first from k on is still
  // nominal when it is k's (the sample's own bits say so for any later one up to the
  // substitution), and the substitution comes after k.
  std::optional<std::uint64_t> first_from_k, first_action, substituted;
  StateSample in;
  while (watcher.wait_state(in, 5s) && in.sample.step < k + 2000 && !substituted) {
    const Sample& st = in.sample;
    if (st.step >= k && !first_from_k) {
      first_from_k = st.step;
      first_action = static_cast<std::uint64_t>(st.ftc.action);
    }
    if (st.step >= k && st.ftc.action == FtcAction::kHeaveObserver) substituted = st.step;
  }
  ASSERT_TRUE(first_from_k) << "no sample from the fault's step " << k;
  if (*first_from_k == k) {
    EXPECT_EQ(*first_action, static_cast<std::uint64_t>(FtcAction::kNominal));
  }
  ASSERT_TRUE(substituted) << "the detector did not isolate the heave breakdown at step " << k
                           << " within 0.2 s";
  EXPECT_GT(*substituted, k);
  std::printf("heave breakdown at step %llu, the observer substituted from step %llu\n",
              static_cast<unsigned long long>(k), static_cast<unsigned long long>(*substituted));
}

TEST(Susp, DashShowsTheVehicleAndQuitsOnQInTmux) {
  const int domain = 135;
  const auto dir = temp_dir("dash");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "realtime", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  TmuxSession dash("suspdash", std::string(SUSP_PATH) + " dash --domain " + std::to_string(domain),
                   dir);
  ASSERT_TRUE(dash.started());
  auto has = [](const char* text) {
    return [text](const std::string& s) { return s.find(text) != std::string::npos; };
  };
  std::string screen = dash.wait_for(has("ACTUATOR FORCE"), 5s);
  EXPECT_NE(screen.find("vehicle car1"), std::string::npos) << screen;
  EXPECT_NE(screen.find("mode smc"), std::string::npos) << screen;
  EXPECT_NE(screen.find("BODY"), std::string::npos) << screen;
  EXPECT_NE(screen.find("dtheta"), std::string::npos) << screen;
  EXPECT_NE(screen.find("ACTUATOR FORCE"), std::string::npos) << screen;
  EXPECT_EQ(screen.find("no server"), std::string::npos) << screen;
  // Server gone: the dashboard says so and keeps running.
  server.signal(SIGTERM);
  server.wait(10s);
  screen = dash.wait_for(has("no server"), 4s);
  EXPECT_NE(screen.find("no server"), std::string::npos) << screen;
  dash.send_keys("q");
  bool gone = false;
  for (int i = 0; i < 40 && !gone; ++i) {
    std::this_thread::sleep_for(100ms);
    gone = !dash.running();
  }
  EXPECT_TRUE(gone) << "susp dash did not quit on q";
}

// Road holding on the dashboard: the passive car on the unilateral tyre lifts its front wheels
// off the paper's road (36 % and 41 % of the run); the status line gives each wheel's time in
// the air so far, and the corner table the wheels in the air at the newest sample.
TEST(Susp, DashShowsWheelsInTheAirAndTheirTimeOffTheRoadInTmux) {
  const int domain = 138;
  const auto dir = temp_dir("dash_tyres");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--set", "vehicle.tyre_contact=unilateral",
       "--until", "inf", "--pace", "realtime", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  TmuxSession dash("suspdash_tyres",
                   std::string(SUSP_PATH) + " dash --domain " + std::to_string(domain), dir);
  ASSERT_TRUE(dash.started());
  // A wheel in the air at a drawn sample, and the status's fraction of the front right wheel
  // above 0. The front wheels spend over a third of each cycle of the road in the air, so a
  // 10 Hz screen shows one soon; 20 s is the declared bound on a loaded machine.
  const std::regex fraction(R"(tyres unilateral; airborne fr ([0-9.e+-]+) %)");
  const auto lifted = [&](const std::string& screen) {
    std::smatch m;
    return screen.find("in the air") != std::string::npos &&
           std::regex_search(screen, m, fraction) && std::stod(m[1].str()) > 0.0;
  };
  const std::string screen = dash.wait_for(lifted, 20s);
  EXPECT_TRUE(lifted(screen)) << screen;
  EXPECT_NE(screen.find("on the road"), std::string::npos) << screen;  // the rear wheels
  dash.send_keys("q");
  server.signal(SIGTERM);
  server.wait(10s);
}

TEST(Susp, DashFleetListsEveryVehicleFocusesOneAndComesBackInTmux) {
  const int domain = 174;
  const auto dir = temp_dir("dash_fleet");
  std::vector<std::unique_ptr<ChildProcess>> servers;
  for (const char* v : {"car2", "car1", "truck-3"}) {
    servers.push_back(std::make_unique<ChildProcess>(
        SUSPD_PATH,
        std::vector<std::string>{"--scenario", kScenarios + "active.yaml", "--until", "inf",
                                 "--pace", "realtime", "--vehicle", v, "--domain",
                                 std::to_string(domain)},
        (dir / (std::string(v) + ".log")).string()));
  }
  TmuxSession dash("suspdash_fleet",
                   std::string(SUSP_PATH) + " dash --fleet --domain " + std::to_string(domain),
                   dir);
  ASSERT_TRUE(dash.started());
  auto has = [](const char* text) {
    return [text](const std::string& s) { return s.find(text) != std::string::npos; };
  };
  // One line each, sorted by id, the first selected.
  std::string screen = dash.wait_for(has("3 vehicle(s)"), 10s);
  ASSERT_NE(screen.find("3 vehicle(s)"), std::string::npos) << screen;
  const auto car1 = screen.find(" > car1 "), car2 = screen.find("car2 "),
             truck = screen.find("truck-3 ");
  ASSERT_NE(car1, std::string::npos) << screen;
  ASSERT_NE(car2, std::string::npos) << screen;
  ASSERT_NE(truck, std::string::npos) << screen;
  EXPECT_LT(car1, car2);
  EXPECT_LT(car2, truck);
  // Down twice (an arrow and j), Enter: the truck's own view.
  dash.send_keys("Down");
  dash.send_keys("j");
  screen = dash.wait_for(has(" > truck-3 "), 5s);
  EXPECT_NE(screen.find(" > truck-3 "), std::string::npos) << screen;
  dash.send_keys("Enter");
  screen = dash.wait_for(has("ACTUATOR FORCE"), 5s);
  EXPECT_NE(screen.find("vehicle truck-3"), std::string::npos) << screen;
  EXPECT_NE(screen.find("BODY"), std::string::npos) << screen;
  // A vehicle whose server exits leaves the fleet; Esc comes back to it.
  servers[0]->signal(SIGTERM);
  EXPECT_EQ(servers[0]->wait(10s), 0);
  dash.send_keys("Escape");
  screen = dash.wait_for(has("2 vehicle(s)"), 5s);
  EXPECT_NE(screen.find("2 vehicle(s)"), std::string::npos) << screen;
  EXPECT_EQ(screen.find("car2 "), std::string::npos) << screen;
  dash.send_keys("q");
  bool gone = false;
  for (int i = 0; i < 40 && !gone; ++i) {
    std::this_thread::sleep_for(100ms);
    gone = !dash.running();
  }
  EXPECT_TRUE(gone) << "susp dash --fleet did not quit on q";
}

TEST(Susp, RecordAllWritesOneFilePerVehicleEachWhole) {
  const int domain = 182;
  const auto dir = temp_dir("record_all");
  // Paused, so that both recordings start before the runs do.
  std::vector<std::unique_ptr<ChildProcess>> servers;
  for (const char* v : {"car2", "car1"}) {
    servers.push_back(std::make_unique<ChildProcess>(
        SUSPD_PATH,
        std::vector<std::string>{"--scenario", kScenarios + "active.yaml", "--until", "inf",
                                 "--pace", "realtime", "--publish-rate", "1000", "--paused",
                                 "--vehicle", v, "--domain", std::to_string(domain)},
        (dir / (std::string(v) + ".log")).string()));
  }
  std::vector<dds::ServiceClient> watchers;
  for (const char* v : {"car1", "car2"}) {
    dds::ClientOptions o;
    o.domain = domain;
    o.vehicle_id = v;
    o.client_id = "watcher";
    o.subscribe_state = false;
    watchers.emplace_back(o);
    ASSERT_TRUE(watchers.back().wait_for_status(10s)) << v;
  }
  const auto out = dir / "records";
  ChildProcess recorder(SUSP_PATH,
                        {"--domain", std::to_string(domain), "--timeout", "20", "--json", "record",
                         "--all", "--out", out.string(), "--for", "1"},
                        (dir / "record.log").string());
  // Each vehicle's state writer counts both recorders (each reads the whole state topic).
  for (auto& w : watchers)
    ASSERT_TRUE(state_readers_at_least(w, 2, 10s)) << slurp(dir / "record.log");
  for (const char* v : {"car1", "car2"}) {
    // A fresh client beside another vehicle's server: its command must wait for this
    // vehicle's server to match (Service.OnADomainOfFourServers...).
    const auto [rc, text] =
        susp(on(domain, {"--timeout", "10", "--vehicle", v, "resume"}), dir, 20s);
    ASSERT_EQ(rc, 0) << text;
  }
  ASSERT_EQ(recorder.wait(30s), 0) << slurp(dir / "record.log");
  for (const char* v : {"car1", "car2"}) {
    const auto lines = lines_of(out / (std::string(v) + ".csv"));
    ASSERT_EQ(lines.size(), 1000u + 2u) << v;  // the header, 1 s at 1 kHz, "# gaps: none"
    EXPECT_EQ(lines.back(), "# gaps: none") << v;
  }
  const std::string log = slurp(dir / "record.log");
  EXPECT_EQ(count_of(log, R"("rows": 1000, "gaps": 0)"), 2u) << log;
  for (auto& s : servers) s->signal(SIGTERM);
  // No server: a clear error, exit 4.
  for (auto& s : servers) EXPECT_EQ(s->wait(10s), 0);
  const auto [rc_none, text_none] =
      susp(on(domain, {"--timeout", "0.5", "record", "--all", "--out", out.string()}), dir);
  EXPECT_EQ(rc_none, 4) << text_none;
}

TEST(Susp, DashShowsAHaltedVehicleItsStepTimeAndReasonUntilAReset) {
  const int domain = 137;
  const auto dir = temp_dir("dash_halt");
  // It halts by itself at sample kHaltStep (an unstable fixed-step solver, see helpers.hpp).
  ChildProcess server(SUSPD_PATH,
                      halting_vehicle({"--until", "inf", "--pace", "realtime", "--paused",
                                       "--domain", std::to_string(domain)}),
                      (dir / "server.log").string());
  TmuxSession dash("suspdash_halt",
                   std::string(SUSP_PATH) + " dash --domain " + std::to_string(domain), dir);
  ASSERT_TRUE(dash.started());
  auto has = [](const char* text) {
    return [text](const std::string& s) { return s.find(text) != std::string::npos; };
  };
  // The dash has the server's status (its readers are up): the vehicle is paused at step 0.
  std::string screen = dash.wait_for(has("  paused  mode passive"), 10s);
  ASSERT_NE(screen.find("  paused  mode passive"), std::string::npos) << screen;
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.send(Resume{}, 10s));
  screen = dash.wait_for(has("HALTED at step 123 (t = 0.0123 s): solver failure at t = "), 10s);
  EXPECT_NE(screen.find("HALTED at step 123 (t = 0.0123 s): solver failure at t = "),
            std::string::npos)
      << screen;
  EXPECT_NE(screen.find("  halted  mode passive"), std::string::npos) << screen;
  EXPECT_EQ(screen.find("no server"), std::string::npos) << screen;
  // Still there after the state stream's 1 s of silence: a halted vehicle is not a lost server.
  const auto halted_at = std::chrono::steady_clock::now();
  screen = dash.wait_for(
      [&](const std::string&) { return std::chrono::steady_clock::now() - halted_at > 1500ms; },
      5s);
  EXPECT_NE(screen.find("HALTED at step 123"), std::string::npos) << screen;
  EXPECT_EQ(screen.find("no server"), std::string::npos) << screen;
  // A reset brings it back (paused at step 0): no longer halted, and the dash still runs.
  const auto reset = c.send(Reset{}, 10s);
  ASSERT_TRUE(reset && reset->accepted);
  screen = dash.wait_for(
      [](const std::string& s) {
        return s.find("HALTED") == std::string::npos &&
               s.find("  paused  mode") != std::string::npos;
      },
      10s);
  EXPECT_EQ(screen.find("HALTED"), std::string::npos) << screen;
  EXPECT_TRUE(dash.running());
  dash.send_keys("q");
  bool gone = false;
  for (int i = 0; i < 40 && !gone; ++i) {
    std::this_thread::sleep_for(100ms);
    gone = !dash.running();
  }
  EXPECT_TRUE(gone) << "susp dash did not quit on q";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

// Waits up to 5 s for the count of the daemon's own FIFO threads (named suspd; Cyclone names
// its own) to become `want`; returns the last count seen.
int fifo_threads_become(pid_t pid, int want) {
  int n = -1;
  for (int i = 0; i < 500 && (n = fifo_threads(pid, "suspd")) != want; ++i)
    std::this_thread::sleep_for(10ms);
  return n;
}

TEST(Susp, RealtimePriorityHoldsWhileRealtimeAndIsDroppedForFastPacing) {
  if (!may_use_fifo()) GTEST_SKIP() << "this process may not use SCHED_FIFO (no CAP_SYS_NICE)";
  const int domain = 136;
  const auto dir = temp_dir("rtprio");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--realtime-priority", "20", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  // Of the daemon's own threads, the paced loop and the state writer.
  EXPECT_EQ(fifo_threads_become(server.pid(), 2), 2);
  // Cyclone's, the receive thread (the only one: no second, unicast one at the default), the
  // timed events and the two delivery queues, from the start and whatever the pace: they
  // wait for packets and timers, so they cannot starve the core (gc keeps the default).
  const auto transport_fifo = [&] {
    return fifo_threads(server.pid(), "recv") + fifo_threads(server.pid(), "tev") +
           fifo_threads(server.pid(), "dq.builtins") + fifo_threads(server.pid(), "dq.user");
  };
  EXPECT_EQ(transport_fifo(), 4);
  EXPECT_EQ(fifo_threads(server.pid(), "gc"), 0);
  int unicast_receivers = 0;
  for (const auto& t : thread_policies(server.pid())) unicast_receivers += t.name == "recvUC";
  EXPECT_EQ(unicast_receivers, 0) << "a second receive thread, left at the default scheduler";
  auto [rc, text] = susp(on(domain, {"pace", "fast"}), dir);
  ASSERT_EQ(rc, 0) << text;
  // Flat out at FIFO priority the loop would starve the core: both go back to the default.
  EXPECT_EQ(fifo_threads_become(server.pid(), 0), 0);
  EXPECT_EQ(transport_fifo(), 4);
  std::tie(rc, text) = susp(on(domain, {"pace", "realtime"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_EQ(fifo_threads_become(server.pid(), 2), 2);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
  const std::string log = slurp(dir / "server.log");
  EXPECT_NE(log.find("paced loop under SCHED_FIFO priority 20, state writer 19"), std::string::npos)
      << log;
  EXPECT_NE(log.find("pace fast: paced loop and state writer back on the default scheduler"),
            std::string::npos)
      << log;
}

// What a user sees after a command: the status that `susp status` prints after an acked
// inject or clear shows it, every time. The server writes the status that includes a batch
// of commands before their acks, and a new reader of the (transient-local, keep-last 1)
// status gets that one or a later one.
TEST(Susp, EveryStatusAfterAnAckedInjectOrClearShowsIt) {
  const int domain = 196;
  const auto dir = temp_dir("status_after_ack");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s)) << slurp(dir / "server.log");
  constexpr int kRuns = 20;
  int injected_seen = 0, cleared_seen = 0;
  for (int i = 0; i < kRuns; ++i) {
    const auto [rc, text] = susp(
        on(domain, {"inject", "--sensor", "pitch", "--kind", "offset", "--value", "0.1"}), dir);
    ASSERT_EQ(rc, 0) << text;
    const auto [rc_s, status] = susp(on(domain, {"status"}), dir);
    ASSERT_EQ(rc_s, 0) << status;
    injected_seen += status.find("faults: pitch:offset") != std::string::npos;
    EXPECT_NE(status.find("faults: pitch:offset"), std::string::npos) << "run " << i << ":\n"
                                                                      << status;
    const auto [rc_c, cleared] = susp(on(domain, {"clear", "--all"}), dir);
    ASSERT_EQ(rc_c, 0) << cleared;
    const auto [rc_s2, status2] = susp(on(domain, {"status"}), dir);
    ASSERT_EQ(rc_s2, 0) << status2;
    cleared_seen += status2.find("faults: none") != std::string::npos;
    EXPECT_NE(status2.find("faults: none"), std::string::npos) << "run " << i << ":\n" << status2;
  }
  std::printf("status after the ack showed the command: inject %d/%d, clear %d/%d\n", injected_seen,
              kRuns, cleared_seen, kRuns);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

// The status says which tyre the vehicle has and how long each wheel has been in the air.
TEST(Susp, TheStatusGivesTheTyreContactAndEachWheelsTimeInTheAir) {
  const int domain = 168;
  const auto dir = temp_dir("status_tyres");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "fast", "--paused", "--publish-rate", "100", "--set",
                       "vehicle.tyre_contact=unilateral", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto [rc, text] = susp(on(domain, {"run-until", "1"}), dir);
  ASSERT_EQ(rc, 0) << text << slurp(dir / "server.log");
  // The run pauses at t = 1 s: its status, polled (each poll a round trip of its own, bounded).
  std::string status;
  for (int poll = 0; poll < 200; ++poll) {
    std::tie(rc, status) = susp(on(domain, {"--json", "status"}), dir);
    ASSERT_EQ(rc, 0) << status;
    if (status.find("\"step\": 10000,") != std::string::npos) break;
  }
  ASSERT_NE(status.find("\"step\": 10000,"), std::string::npos) << status;
  EXPECT_NE(status.find("\"tyre_contact\": \"unilateral\""), std::string::npos) << status;
  // The rear-right wheel left the road at 0.1977 s, the front ones after 0.88 s; the rear-left
  // stays on it.
  EXPECT_EQ(status.find("\"airborne_fraction\": {\"fr\": 0,"), std::string::npos) << status;
  EXPECT_NE(status.find("\"rl\": 0}"), std::string::npos) << status;
  std::tie(rc, text) = susp(on(domain, {"status"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("tyres unilateral; airborne fr "), std::string::npos) << text;
  EXPECT_NE(text.find("; load RMS / static fr "), std::string::npos) << text;
  EXPECT_NE(text.find("; travel peak / stroke fr "), std::string::npos) << text;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
  // Road holding in the status is the summary's, computed apart (the run paused at the step
  // the status is of, so both read the same samples): the front right corner's load RMS over
  // its static load and its peak travel over the stroke, to the summary's two decimals.
  const std::string log = slurp(dir / "server.log");
  std::smatch summary, json_load, json_travel;
  ASSERT_TRUE(std::regex_search(
      log, summary,
      std::regex(
          R"(fr load RMS [^=]+= ([0-9.]+) x static, travel peak [^=]+= ([0-9.]+) x stroke)")))
      << log;
  ASSERT_TRUE(std::regex_search(
      status, json_load, std::regex(R"("tyre_load_rms_over_static": \{"fr": ([0-9.e+-]+),)")))
      << status;
  ASSERT_TRUE(std::regex_search(status, json_travel,
                                std::regex(R"("travel_peak_over_stroke": \{"fr": ([0-9.e+-]+),)")))
      << status;
  const double load = std::stod(json_load[1].str()), travel = std::stod(json_travel[1].str());
  EXPECT_GT(load, 0.0);
  EXPECT_GT(travel, 0.0);
  EXPECT_NEAR(load, std::stod(summary[1].str()), 0.0051) << status << log;
  EXPECT_NEAR(travel, std::stod(summary[2].str()), 0.0051) << status << log;
}

// `susp pace realtime` means factor 1 (not the factor an earlier --rtf left); after a reset
// the run's statistics start again: the lateness is not the sim time at the reset.
TEST(Susp, PaceRealtimeMeansFactorOneAndAResetRestartsTheRunStatistics) {
  const int domain = 197;
  const auto dir = temp_dir("pace_reset");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s)) << slurp(dir / "server.log");
  {
    const auto [rc, text] = susp(on(domain, {"pace", "realtime", "--rtf", "0.5"}), dir);
    ASSERT_EQ(rc, 0) << text;
    EXPECT_NE(text.find("(rtf 0.5)"), std::string::npos) << text;
  }
  {
    const auto [rc, text] = susp(on(domain, {"pace", "fast"}), dir);
    ASSERT_EQ(rc, 0) << text;
  }
  // Fast until 2 s of sim time, then a reset: the old deadlines would make every sample after
  // it ~2 s late.
  constexpr double kResetAt_s = 2.0;
  ASSERT_TRUE(status_until(
      watcher, [&](const ServerStatus& s) { return s.sim_time_s >= kResetAt_s; }, 20s));
  {
    const auto [rc, text] = susp(on(domain, {"pace", "realtime"}), dir);
    ASSERT_EQ(rc, 0) << text;
    EXPECT_NE(text.find("(rtf 1)"), std::string::npos) << text;
  }
  {
    const auto [rc, text] = susp(on(domain, {"reset"}), dir);
    ASSERT_EQ(rc, 0) << text;
  }
  ASSERT_TRUE(status_until(
      watcher, [&](const ServerStatus& s) { return s.sim_time_s >= 0.3 && s.sim_time_s < 1.0; },
      20s));
  server.signal(SIGTERM);
  ASSERT_EQ(server.wait(10s), 0);
  const std::string log = slurp(dir / "server.log");
  const auto at = log.find("lateness of published samples:");
  ASSERT_NE(at, std::string::npos) << log;
  const auto max_at = log.find("max ", at);
  ASSERT_NE(max_at, std::string::npos) << log;
  const double max_us = std::stod(log.substr(max_at + 4));
  EXPECT_LT(max_us, 0.5 * kResetAt_s * 1e6) << log;
}

// Fault slots: 64 faults pending far ahead fill every slot; `clear --all` frees them all, and
// status shows what holds them before. An inject and a clear in one batch leak no slot.
TEST(Susp, ClearAllFreesTheSlotsOfPendingFaultsAndStatusShowsThem) {
  const int domain = 198;
  const auto dir = temp_dir("slots");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "filler";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s)) << slurp(dir / "server.log");
  InjectFault pending;
  pending.spec.sensor = SensorId::kHeave;
  pending.spec.kind = FaultKind::kBreakdown;
  pending.spec.start_s = 100000.0;
  pending.start_now = false;
  for (int i = 0; i < 64; ++i) {
    const auto r = c.send(pending, 10s);
    ASSERT_TRUE(r && r->accepted) << i << ": " << (r ? r->reason : "no ack");
  }
  const auto [rc_s, status] = susp(on(domain, {"status"}), dir);
  EXPECT_NE(status.find("pending: heave:breakdown"), std::string::npos) << status;
  const auto [rc_full, full] =
      susp(on(domain, {"inject", "--sensor", "pitch", "--kind", "breakdown", "--at", "now"}), dir);
  EXPECT_NE(rc_full, 0) << full;
  EXPECT_NE(full.find("64 faults are already active or pending"), std::string::npos) << full;
  const auto [rc_c, cleared] = susp(on(domain, {"clear", "--all"}), dir);
  ASSERT_EQ(rc_c, 0) << cleared;
  const auto [rc_s2, status2] = susp(on(domain, {"status"}), dir);
  EXPECT_EQ(status2.find("pending:"), std::string::npos) << status2;
  // An inject and a clear posted together, 100 times over: each pair frees its slot.
  InjectFault now;
  now.spec.sensor = SensorId::kRoll;
  now.spec.kind = FaultKind::kOffset;
  now.spec.value = 0.1;
  for (int i = 0; i < 100; ++i) {
    c.post(now);
    ASSERT_TRUE(c.send(ClearFault{SensorId::kRoll, std::nullopt}, 10s));
  }
  const auto [rc, text] =
      susp(on(domain, {"inject", "--sensor", "pitch", "--kind", "breakdown", "--at", "now"}), dir);
  EXPECT_EQ(rc, 0) << text;
  const auto [rc_s3, status3] = susp(on(domain, {"status"}), dir);
  EXPECT_NE(status3.find("faults: pitch:breakdown\n"), std::string::npos) << status3;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

}  // namespace
}  // namespace suspftc
