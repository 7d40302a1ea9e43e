// Robustness over loopback DDS with the real processes: a solver failure halts the vehicle
// but not the daemon; a recorder survives a server restart and marks it; a controller that
// was killed takes over again when restarted.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::kScenarios;
using suspftc::testing::lines_of;
using suspftc::testing::slurp;
using suspftc::testing::status_until;
std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_rb", name);
}

TEST(Robustness, ASolverFailureHaltsTheVehicleWithAnEventAndTheDaemonStaysUp) {
  const int domain = 140;
  const auto dir = temp_dir("solver");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--pace", "lockstep", "--set",
                       "controller.mode=external", "--paused", "--controller-timeout", "5",
                       "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "wild-controller";
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s));
  ASSERT_TRUE(c.wait_for_actuator_reader(5s));
  ASSERT_TRUE(c.control("resume", 0, "", 5s));
  suspftc_msg_VehicleState st;
  while (c.wait_state(st, 5s)) {
    // Sane answers first, then a finite but absurd servo input that makes the plant blow up.
    const double u = st.step < 100 ? 0.0 : 1e300;
    const double v[4] = {u, u, u, u};
    c.send_actuator(st.step, 0, v);
    if (st.step >= 100) break;
  }
  const auto halted = status_until(
      c, [](const auto& s) { return s.halted; }, 10s);
  ASSERT_TRUE(halted) << slurp(dir / "server.log");
  EXPECT_EQ(halted->solver_failures, 1u);
  bool announced = false;
  suspftc_msg_SimEventMsg ev;
  for (int i = 0; i < 100 && !announced; ++i) {
    while (c.take_event(ev))
      announced = announced ||
                  std::string(dds::get_string(ev.text)).rfind("halted: solver failure", 0) == 0;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(announced);
  // Still serving: resume is refused with the reason, reset brings the vehicle back.
  auto ack = c.control("resume", 0, "", 5s);
  ASSERT_TRUE(ack);
  EXPECT_FALSE(ack->accepted);
  EXPECT_NE(std::string(dds::get_string(ack->reason)).find("halted"), std::string::npos);
  ack = c.control("reset", -1, "", 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_TRUE(status_until(
      c, [](const auto& s) { return !s.halted && s.step == 0; }, 5s));
  EXPECT_FALSE(server.wait(100ms)) << "the daemon exited";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Robustness, ARecorderSurvivesAServerRestartAndMarksItExactly) {
  const int domain = 141;
  const auto dir = temp_dir("restart");
  const auto csv = dir / "rec.csv";
  auto start_server = [&](const char* log) {
    return std::make_unique<ChildProcess>(
        SUSPD_PATH,
        std::vector<std::string>{"--scenario", kScenarios + "passive.yaml", "--pace", "realtime",
                                 "--publish-rate", "1000", "--domain", std::to_string(domain)},
        (dir / log).string());
  };
  auto first = start_server("server1.log");
  ChildProcess recorder(
      SUSP_PATH,
      {"--domain", std::to_string(domain), "record", "--out", csv.string(), "--for", "1.5"},
      (dir / "record.log").string());
  std::this_thread::sleep_for(1s);
  first->signal(SIGKILL);  // no clean shutdown: the recorder must notice by itself
  first->wait(5s);
  std::this_thread::sleep_for(300ms);
  auto second = start_server("server2.log");
  ASSERT_EQ(recorder.wait(30s), 0) << slurp(dir / "record.log");
  second->signal(SIGTERM);
  second->wait(10s);
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 100u);
  int restarts = 0;
  std::int64_t prev = -1;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].rfind("# ", 0) == 0) {
      if (lines[i].find("server restarted") != std::string::npos) ++restarts;
      continue;
    }
    const std::int64_t step = std::stoll(lines[i].substr(0, lines[i].find(',')));
    if (step <= prev) {
      prev = -1;  // the new server's stream
    }
    ASSERT_TRUE(prev < 0 || step == prev + 10) << "a row missing or duplicated at line " << i;
    prev = step;
  }
  EXPECT_EQ(restarts, 1) << slurp(csv).substr(0, 0) << lines.back();
}

TEST(Robustness, ARecorderOfAPausedServerEndsWithinItsTimeoutWhenTheServerExits) {
  // No state flows from a paused server, so only its status says it is there: a server that
  // exits disposes its status, and the recorder must not go on trusting the cached one.
  const int domain = 143;
  const auto dir = temp_dir("paused_exit");
  const auto csv = dir / "rec.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--paused", "--domain",
                       std::to_string(domain)},
                      (dir / "server.log").string());
  ChildProcess recorder(SUSP_PATH,
                        {"--domain", std::to_string(domain), "--timeout", "2", "record", "--out",
                         csv.string(), "--for", "10"},
                        (dir / "record.log").string());
  std::this_thread::sleep_for(1500ms);  // the recorder found the server and waits for data
  server.signal(SIGTERM);
  ASSERT_EQ(server.wait(10s), 0);
  const auto started = std::chrono::steady_clock::now();
  const auto rc = recorder.wait(15s);
  ASSERT_TRUE(rc) << "the recorder still waits for a server that exited";
  EXPECT_EQ(*rc, 0) << slurp(dir / "record.log");
  // Its own timeout (2 s) after the server's goodbye, not much later.
  EXPECT_LT(std::chrono::steady_clock::now() - started, 6s);
  const auto lines = lines_of(csv);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines.back(), "# gaps: none");
}

TEST(Robustness, AKilledControllerRestartedTakesOverAgain) {
  const int domain = 142;
  const auto dir = temp_dir("takeover");
  const auto csv = dir / "run.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
                       "controller.mode=external", "--until", "0.6", "--record", csv.string(),
                       "--paused", "--controller-timeout", "0.2", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s));
  auto first = std::make_unique<ChildProcess>(
      SUSP_PATH,
      std::vector<std::string>{"--domain", std::to_string(domain), "control", "--scenario",
                               kScenarios + "active.yaml"},
      (dir / "control1.log").string());
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(c.control("resume", 0, "", 5s));
  suspftc_msg_VehicleState st;
  while (c.wait_state(st, 5s) && st.step < 1000) {
  }
  first->signal(SIGKILL);
  first->wait(5s);
  ASSERT_TRUE(status_until(
      c, [](const auto& s) { return s.controller_fallbacks == 1; }, 5s))
      << slurp(dir / "server.log");
  ChildProcess second(
      SUSP_PATH,
      {"--domain", std::to_string(domain), "control", "--scenario", kScenarios + "active.yaml"},
      (dir / "control2.log").string());
  ASSERT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 6000u);
  // external, then the internal fallback, then external again until the end.
  EXPECT_NE(lines[900].find(",external,"), std::string::npos);
  bool fell_back = false;
  for (std::size_t i = 1000; i < lines.size(); ++i)
    fell_back = fell_back || lines[i].find(",smc,") != std::string::npos;
  EXPECT_TRUE(fell_back);
  EXPECT_NE(lines.back().find(",external,"), std::string::npos)
      << "the restarted controller did not take over";
}

}  // namespace
}  // namespace suspftc
