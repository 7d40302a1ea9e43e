// The vehicle loop's limits with the real processes over loopback DDS (docs/limits.md): a
// paced wait is woken by a command and by SIGTERM; real-time factors, rates, sample periods,
// far-future times and negative seeds are refused naming their range; a wedged vehicle of a
// fleet does not hold back another vehicle's commands; a SIGSTOP of suspd is not blamed on a
// healthy external controller.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::kScenarios;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;

std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_ll", name);
}

dds::ClientOptions client_options(int domain, const std::string& vehicle, const std::string& id) {
  dds::ClientOptions o;
  o.domain = domain;
  o.vehicle_id = vehicle;
  o.client_id = id;
  o.subscribe_state = false;
  return o;
}

// Runs a program that must refuse its arguments: its exit code within 20 s, its output.
std::pair<std::optional<int>, std::string> refused(const std::string& path,
                                                   const std::vector<std::string>& args,
                                                   const std::filesystem::path& log) {
  ChildProcess p(path, args, log.string());
  const auto rc = p.wait(20s);
  return {rc, slurp(log)};
}

TEST(LoopLimits, APacedWaitIsWokenByACommandAndBySigterm) {
  // 10 ms samples at the floor of 1e-3 real time: a sample lasts 10 s of wall time. The
  // paced sleep used to be woken by nothing: a pause was answered only when the sample's
  // 10 s were over (at rtf 1e-12, never), and SIGTERM waited as long.
  const int domain = 163;
  const auto dir = temp_dir("woken");
  ChildProcess server(
      SUSPD_PATH,
      {"--set", "sample_period_s=0.01", "--rtf", "0.001", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  dds::ServiceClient c(client_options(domain, "car1", "waker"));
  // The first sample ran at once; the loop now waits for the second's deadline, 10 s away.
  ASSERT_TRUE(status_until(
      c, [](const ServerStatus& s) { return s.step >= 1; }, 20s))
      << slurp(dir / "server.log");
  // The wait for the answer is bounded below the 10 s the paced wait has left, and that is
  // its declared failure: only a woken wait answers sooner.
  const auto paused = c.send(Pause{}, 7s);
  ASSERT_TRUE(paused) << "no answer within 7 s: the paced wait was not woken";
  EXPECT_TRUE(paused->accepted) << paused->reason;
  const auto resumed = c.send(Resume{}, 3s);
  ASSERT_TRUE(resumed && resumed->accepted);
  // Back in a 10 s paced wait: SIGTERM ends it.
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(3s), 0) << "SIGTERM did not end the paced wait: "
                                << slurp(dir / "server.log");
  EXPECT_NE(slurp(dir / "server.log").find("stopped cleanly"), std::string::npos);
}

TEST(LoopLimits, BadFactorsRatesPeriodsTimesAndSeedsAreRefusedNamingTheirRange) {
  const auto dir = temp_dir("refused");
  struct Case {
    const char* path;
    std::vector<std::string> args;
    const char* expected;  // in the output
  };
  // (Each would run: --pace fast --until 0.001 ends a run that was wrongly accepted.)
  const std::vector<std::string> batch{"--pace", "fast", "--until", "0.001", "--domain", "167"};
  const auto with = [&](std::vector<std::string> a) {
    a.insert(a.end(), batch.begin(), batch.end());
    return a;
  };
  const std::vector<Case> cases{
      // NaN passed CLI::Range (every comparison with it is false) and ran unpaced.
      {SUSPD_PATH, with({"--rtf", "nan"}), "expected a real-time factor in [0.001, 1000]"},
      {SUSPD_PATH, with({"--rtf", "1e-12"}), "expected a real-time factor in [0.001, 1000]"},
      // A stride of 1e24 samples became 0: SIGFPE (exit 136) at the first sample.
      {SUSPD_PATH, with({"--publish-rate", "1e-20"}),
       "--publish-rate 1e-20 Hz: expected a rate from 1e-05 Hz"},
      {SUSPD_PATH, with({"--set", "sample_period_s=1e-30", "--publish-rate", "1000"}),
       "sample_period_s = 1e-30: expected a sample period in [1e-06, 1] s"},
      // Accepted, and the run never ended.
      {SUSPD_PATH, with({"--set", "sample_period_s=1e-300"}),
       "expected a sample period in [1e-06, 1] s"},
      {SUSPD_PATH,
       {"--until", "1e300", "--pace", "fast", "--domain", "167"},
       "--until 1e300: expected a sim time in seconds in [0, 1000000000] (the horizon"},
      {SUSP_PATH,
       {"--domain", "167", "pace", "realtime", "--rtf", "1e-12"},
       "1e-12: expected a real-time factor in [0.001, 1000]"},
      {SUSP_PATH,
       {"--domain", "167", "pace", "realtime", "--rtf", "nan"},
       "expected a real-time factor in [0.001, 1000]"},
      // CLI11 read -1 into the unsigned seed as 18446744073709551615.
      {SUSP_PATH,
       {"--domain", "167", "reset", "--seed", "-1"},
       "-1: expected a whole number from 0 to 18446744073709551615"},
      {SUSP_PATH,
       {"--domain", "167", "inject", "--sensor", "heave", "--kind", "breakdown", "--seed", "-5"},
       "-5: expected a whole number from 0"},
      {SUSP_PATH,
       {"--domain", "167", "--timeout", "0.5", "inject", "--sensor", "heave", "--kind", "breakdown",
        "--at", "1e300"},
       "--at 1e300: expected a sim time of at most 1000000000 s (the horizon)"},
  };
  int i = 0;
  for (const Case& k : cases) {
    const auto [rc, out] = refused(k.path, k.args, dir / ("case" + std::to_string(i++) + ".log"));
    std::string line;
    for (const auto& a : k.args) line += a + " ";
    EXPECT_EQ(rc, 2) << line << "\n" << out;
    EXPECT_NE(out.find(k.expected), std::string::npos) << line << "\n" << out;
  }
}

TEST(LoopLimits, TheServerRefusesFarFutureTimesAndTinyFactorsFromAnyClient) {
  // The client library sends what the susp command line would refuse: the server's own check
  // answers (a web page, a script). inject --at 1e300 was acked for step 9223372036854775809.
  const int domain = 164;
  const auto dir = temp_dir("far");
  ChildProcess server(SUSPD_PATH, {"--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ServiceClient c(client_options(domain, "car1", "far"));
  ASSERT_TRUE(c.wait_for_status(20s)) << slurp(dir / "server.log");
  InjectFault f;
  f.spec.sensor = SensorId::kHeave;
  f.spec.kind = FaultKind::kBreakdown;
  f.start_now = false;
  f.spec.start_s = 1e300;
  const auto far = c.send(f, 5s);
  ASSERT_TRUE(far);
  EXPECT_FALSE(far->accepted) << far->reason;
  EXPECT_NE(far->reason.find("fault.start_s = 1e+300: expected a finite sim time in [0, "
                             "1000000000] s (the horizon)"),
            std::string::npos)
      << far->reason;
  const auto until = c.send(RunUntil{1e300}, 5s);
  ASSERT_TRUE(until);
  EXPECT_FALSE(until->accepted);
  EXPECT_NE(until->reason.find("at most 1000000000 s (the horizon)"), std::string::npos)
      << until->reason;
  for (double rtf : {1e-12, std::numeric_limits<double>::quiet_NaN(), 1e-4, 2000.0}) {
    const auto pace = c.send(SetPace{Pace::kRealtime, rtf}, 5s);
    ASSERT_TRUE(pace);
    EXPECT_FALSE(pace->accepted) << rtf;
    EXPECT_NE(pace->reason.find("expected a real-time factor in [0.001, 1000]"), std::string::npos)
        << pace->reason;
  }
  const auto floor = c.send(SetPace{Pace::kRealtime, 1e-3}, 5s);
  ASSERT_TRUE(floor);
  EXPECT_TRUE(floor->accepted) << floor->reason;
  // A start at the horizon is still a time the server takes.
  f.spec.start_s = 1e9;
  const auto at_horizon = c.send(f, 5s);
  ASSERT_TRUE(at_horizon);
  EXPECT_TRUE(at_horizon->accepted) << at_horizon->reason;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
}

TEST(LoopLimits, AWedgedVehicleDoesNotHoldBackAnotherVehiclesCommands) {
  // car1 waits in lockstep for an external controller that never comes (its timeout an
  // hour): its loop takes no command meanwhile. Commands flood it past its mailbox's 1024.
  // The routing used to park the first one that did not fit, and with it every later
  // command of every vehicle stayed in the shared readers: car2 never heard its own.
  const int domain = 165;
  const auto dir = temp_dir("wedged");
  ChildProcess server(SUSPD_PATH,
                      {"--vehicles", "car1,car2", "--pace", "lockstep", "--paused", "--vehicle-set",
                       "car1:controller.mode=external", "--controller-timeout", "3600", "--domain",
                       std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ServiceClient flood(client_options(domain, "car1", "flood"));
  dds::ServiceClient other(client_options(domain, "car2", "other"));
  // Both matched and answered (paused, their loops take commands).
  const auto first = flood.send(SetFtc{true, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(first && first->accepted) << slurp(dir / "server.log");
  const auto second = other.send(SetFtc{true, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(second && second->accepted) << slurp(dir / "server.log");
  // car1 runs into its first exchange point and waits there for the answer.
  const auto resumed = flood.send(Resume{}, 5s);
  ASSERT_TRUE(resumed && resumed->accepted);
  const int n = 5000;  // past the old bound too (4096, whose overflow was parked)
  for (int i = 0; i < n; ++i) {
    try {
      flood.post(SetFtc{i % 2 == 0, std::nullopt, std::nullopt});
    } catch (const std::exception& e) {
      ADD_FAILURE() << "post " << i << ": " << e.what();
      break;
    }
  }
  // car2's command is answered at once, whatever car1 does.
  const auto answered = other.send(SetFtc{false, std::nullopt, std::nullopt}, 10s);
  ASSERT_TRUE(answered) << "car2's command was held back behind car1's";
  EXPECT_TRUE(answered->accepted) << answered->reason;
  // car1's overflow was refused, saying why.
  bool full = false;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!full && std::chrono::steady_clock::now() < deadline) {
    if (const auto ack = flood.poll_ack()) {
      full =
          !ack->result.accepted &&
          ack->result.reason.find("vehicle 'car1' has 1024 commands waiting") != std::string::npos;
    } else {
      std::this_thread::sleep_for(5ms);
    }
  }
  EXPECT_TRUE(full) << "no refusal of car1's overflow";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

TEST(LoopLimits, ASigstoppedServerDoesNotBlameItsHealthyController) {
  // A 1 s --controller-timeout, a live `susp control` answering every 1 kHz sample, and
  // suspd stopped for 2.5 s. At SIGCONT the silence clock had run for the whole stop: the
  // timeout fired at once, the vehicle fell back, and the controller exited 3.
  const int domain = 166;
  const auto dir = temp_dir("sigstop");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "1000", "--set", "controller.mode=external",
                       "--set", "controller.watchdog_periods=100", "--controller-timeout", "1",
                       "--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ServiceClient c(client_options(domain, "car1", "watcher"));
  ASSERT_TRUE(c.wait_for_status(20s)) << slurp(dir / "server.log");
  // Its own --timeout outlasts the stop: it waits for the next sample.
  ChildProcess controller(SUSP_PATH,
                          {"--domain", std::to_string(domain), "--timeout", "20", "control",
                           "--level", "force", "--scenario", kScenarios + "active.yaml"},
                          (dir / "control.log").string());
  ASSERT_TRUE(state_readers_at_least(c, 1, 20s)) << slurp(dir / "control.log");
  ASSERT_TRUE(c.send(Resume{}, 5s));
  // Driving: the controller owns the vehicle and 0.5 s of answers went by.
  const auto driving = status_until(
      c, [](const ServerStatus& s) { return !s.external_controller.empty() && s.step >= 5000; },
      20s);
  ASSERT_TRUE(driving) << slurp(dir / "server.log") << slurp(dir / "control.log");
  ASSERT_EQ(driving->controller_fallbacks, 0u) << slurp(dir / "server.log");
  server.signal(SIGSTOP);
  // The stop itself lasts this long (the stimulus, not a synchronisation).
  std::this_thread::sleep_for(2500ms);
  server.signal(SIGCONT);
  // One more second of simulation (realtime: a second of wall time, the timeout's length)
  // after the resumption, still driven by the same controller.
  const std::uint64_t resumed_from = driving->step;
  const auto after = status_until(
      c, [&](const ServerStatus& s) { return s.step >= resumed_from + 15000; }, 20s);
  ASSERT_TRUE(after) << slurp(dir / "server.log");
  EXPECT_EQ(after->controller_fallbacks, 0u) << slurp(dir / "server.log");
  EXPECT_FALSE(after->external_controller.empty()) << slurp(dir / "server.log");
  EXPECT_FALSE(controller.wait(0ms).has_value())
      << "the controller ended: " << slurp(dir / "control.log");
  // (Before the controller stops: its end is a silence the watchdog rightly trips on.)
  EXPECT_EQ(slurp(dir / "server.log").find("falling back"), std::string::npos)
      << slurp(dir / "server.log");
  controller.signal(SIGTERM);
  EXPECT_EQ(controller.wait(10s), 0) << slurp(dir / "control.log");
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
}

}  // namespace
}  // namespace suspftc
