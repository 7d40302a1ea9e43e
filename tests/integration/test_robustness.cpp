// Robustness over loopback DDS with the real processes: a solver failure halts the vehicle
// but neither the daemon nor another vehicle's server on the domain; a recorder and a dash
// survive a server restart; a killed controller is replaced (lockstep and realtime; the
// watchdog's own tests are test_watchdog); a
// recorder of a paused server that exits, or is killed, ends; a killed one is seen gone within
// the status lease; a recorder of a vehicle that halts ends with the halt, one of a paused
// vehicle waits for the resume. (The 20-recorder load test is test_load.)
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/endpoints.hpp"  // kServerLease
#include "suspftc/util/log_text.hpp"
#include "wire.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::count_of;
using suspftc::testing::halting_vehicle;
using suspftc::testing::kHaltStep;
using suspftc::testing::kScenarios;
using suspftc::testing::lines_of;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;
using suspftc::testing::TmuxSession;
using suspftc::testing::wait_for_text;
std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_rb", name);
}

// A `susp control` process on the active car's gains, logging to dir/log.
std::unique_ptr<ChildProcess> start_controller(int domain, const std::filesystem::path& dir,
                                               const char* log,
                                               std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"--domain", std::to_string(domain), "control"};
  args.insert(args.end(), extra.begin(), extra.end());
  args.insert(args.end(), {"--scenario", kScenarios + "active.yaml"});
  return std::make_unique<ChildProcess>(SUSP_PATH, args, (dir / log).string());
}

TEST(Robustness, ASolverFailureHaltsTheVehicleWithAnEventAndTheDaemonStaysUp) {
  const int domain = 140;
  const auto dir = temp_dir("solver");
  // It halts by itself at sample kHaltStep (an unstable fixed-step solver, see helpers.hpp).
  ChildProcess server(SUSPD_PATH,
                      halting_vehicle({"--until", "inf", "--pace", "fast", "--paused", "--domain",
                                       std::to_string(domain)}),
                      (dir / "server.log").string());
  // Another vehicle's server on the same domain, with its own recorder: it must not notice.
  ChildProcess other(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--vehicle", "car2", "--pace",
       "realtime", "--publish-rate", "1000", "--domain", std::to_string(domain)},
      (dir / "other.log").string());
  const auto other_csv = dir / "car2.csv";
  ChildProcess other_recorder(SUSP_PATH,
                              {"--domain", std::to_string(domain), "--vehicle", "car2", "record",
                               "--out", other_csv.string(), "--for", "2"},
                              (dir / "car2_record.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  // Generous waits: three more processes start beside this one (ASan, ctest -j2 in CI).
  ASSERT_TRUE(c.wait_for_status(20s));
  ASSERT_TRUE(c.wait_for_event_writer(20s));  // the halt's event is not lost to this client
  ASSERT_TRUE(c.send(Resume{}, 20s));
  const auto halted = status_until(
      c, [](const auto& s) { return s.halted; }, 10s);
  ASSERT_TRUE(halted) << slurp(dir / "server.log");
  EXPECT_EQ(halted->solver_failures, 1u);
  EXPECT_EQ(halted->step, kHaltStep) << "the halt moved: update kHaltStep and its comment";
  bool announced = false;
  EventReport ev;
  for (int i = 0; i < 100 && !announced; ++i) {
    while (c.take_event(ev))
      announced = announced || ev.text.rfind("halted: solver failure", 0) == 0;
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(announced);
  // Still serving: resume is refused with the reason, reset brings the vehicle back.
  auto ack = c.send(Resume{}, 5s);
  ASSERT_TRUE(ack);
  EXPECT_FALSE(ack->accepted);
  EXPECT_NE(ack->reason.find("halted"), std::string::npos);
  ack = c.send(Reset{}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_TRUE(status_until(
      c, [](const auto& s) { return !s.halted && s.step == 0; }, 5s));
  EXPECT_FALSE(server.wait(100ms)) << "the daemon exited";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);

  // car2 ran on through car1's failure: its recording is whole.
  ASSERT_EQ(other_recorder.wait(30s), 0) << slurp(dir / "car2_record.log");
  const auto rows = lines_of(other_csv);
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(rows.back(), "# gaps: none");
  EXPECT_EQ(rows.size(), 2000u + 2u);  // the header, 2 s at 1 kHz, the gap line
  EXPECT_FALSE(other.wait(100ms)) << "car2's server exited";
  other.signal(SIGTERM);
  EXPECT_EQ(other.wait(10s), 0);
}

TEST(Robustness, AnUnexpectedErrorHaltsTheVehicleWithAnEventNotTheDaemon) {
  // The record cannot be written (/dev/full): an exception in the loop. It used to end the
  // daemon with exit code 2 (bad input); now the loop's one error edge halts this vehicle,
  // says why on the event topic and in the status, and the daemon goes on serving.
  const int domain = 157;
  const auto dir = temp_dir("unexpected");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace", "fast", "--paused",
       "--record", "/dev/full", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(20s));
  ASSERT_TRUE(c.wait_for_event_writer(20s));
  ASSERT_TRUE(c.send(Resume{}, 10s));
  const auto halted = status_until(
      c, [](const auto& s) { return s.halted; }, 10s);
  ASSERT_TRUE(halted) << slurp(dir / "server.log");
  EXPECT_EQ(halted->solver_failures, 0u);
  std::string reason;
  EventReport ev;
  for (int i = 0; i < 100 && reason.empty(); ++i) {
    while (c.take_event(ev)) {
      if (ev.text.rfind("halted: ", 0) == 0) reason = ev.text;
    }
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(reason.rfind("halted: unexpected error at t = ", 0), 0u) << reason;
  EXPECT_NE(reason.find("write to record file /dev/full failed"), std::string::npos) << reason;
  const auto ack = c.send(Resume{}, 5s);
  ASSERT_TRUE(ack);
  EXPECT_FALSE(ack->accepted);
  EXPECT_NE(ack->reason.find("vehicle halted: unexpected error"), std::string::npos) << ack->reason;
  EXPECT_FALSE(server.wait(100ms)) << "the daemon exited";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
}

TEST(Robustness, ARecorderAndADashSurviveAServerRestart) {
  const int domain = 141;
  const auto dir = temp_dir("restart");
  const auto csv = dir / "rec.csv";
  auto start_server = [&](const char* log) {
    return std::make_unique<ChildProcess>(
        SUSPD_PATH,
        std::vector<std::string>{"--scenario", kScenarios + "passive.yaml", "--until", "inf",
                                 "--pace", "realtime", "--publish-rate", "1000", "--domain",
                                 std::to_string(domain)},
        (dir / log).string());
  };
  auto first = start_server("server1.log");
  ChildProcess recorder(
      SUSP_PATH,
      {"--domain", std::to_string(domain), "record", "--out", csv.string(), "--for", "3"},
      (dir / "record.log").string());
  TmuxSession dash("suspdash_rs",
                   std::string(SUSP_PATH) + " dash --domain " + std::to_string(domain), dir);
  ASSERT_TRUE(dash.started());
  // The time the dash shows ("t = 1.2345 s"), or -1 when it shows none.
  auto shown_time = [](const std::string& screen) {
    const auto at = screen.find("   t = ");
    return at == std::string::npos ? -1.0 : std::stod(screen.substr(at + 7));
  };
  std::string screen =
      dash.wait_for([&](const std::string& s) { return shown_time(s) > 0.5; }, 10s);
  ASSERT_GT(shown_time(screen), 0.5) << screen;
  first->signal(SIGKILL);  // no clean shutdown: recorder and dash must notice by themselves
  first->wait(5s);
  screen = dash.wait_for(
      [](const std::string& s) { return s.find("no server") != std::string::npos; }, 5s);
  EXPECT_NE(screen.find("no server"), std::string::npos) << screen;
  auto second = start_server("server2.log");
  // The same dash process follows the new server: its clock starts again from 0.
  screen = dash.wait_for(
      [&](const std::string& s) {
        const double t = shown_time(s);
        return t > 0.0 && t < 0.5 && s.find("no server") == std::string::npos;
      },
      10s);
  EXPECT_EQ(screen.find("no server"), std::string::npos) << screen;
  EXPECT_GT(shown_time(screen), 0.0) << screen;
  EXPECT_TRUE(dash.running());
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

// A paused server (passive car) with `susp record --timeout 2` on it. No state flows from a
// paused server, so only its status says it is there.
struct PausedServerUnderRecorder {
  PausedServerUnderRecorder(int domain, const std::string& name)
      : dir(temp_dir(name)),
        csv(dir / "rec.csv"),
        server(SUSPD_PATH,
               {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--paused", "--domain",
                std::to_string(domain)},
               (dir / "server.log").string()),
        recorder(SUSP_PATH,
                 {"--domain", std::to_string(domain), "--timeout", "2", "record", "--out",
                  csv.string(), "--for", "10"},
                 (dir / "record.log").string()) {}

  // The recorder ends, its file closed: with no gap for a server that said goodbye (exit 0),
  // with the loss for one that died (exit 6, no "gaps: none"). The wait for it is bounded by
  // `bound`, whose failure `why_not` declares: the bound is no budget of the recorder's, it
  // separates the fixed behaviour from the defect it guards against.
  void expect_recorder_ends(std::chrono::steady_clock::time_point since,
                            std::chrono::steady_clock::duration bound, const char* why_not,
                            bool lost = false) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        since + bound - std::chrono::steady_clock::now());
    const auto rc = recorder.wait(std::max(left, std::chrono::milliseconds(0)));
    ASSERT_TRUE(rc) << why_not;
    EXPECT_EQ(*rc, lost ? 6 : 0) << slurp(dir / "record.log");
    const auto lines = lines_of(csv);
    ASSERT_FALSE(lines.empty());
    if (lost) {
      EXPECT_EQ(lines.back().rfind("# server lost at step 0 (t = 0.0000 s): ", 0), 0u)
          << lines.back();
      EXPECT_EQ(count_of(slurp(csv), "gaps: none"), 0u);
    } else {
      EXPECT_EQ(lines.back(), "# gaps: none");
    }
  }

  std::filesystem::path dir, csv;
  ChildProcess server, recorder;
};

TEST(Robustness, ARecorderOfAPausedServerEndsWithinItsTimeoutWhenTheServerExits) {
  // A server that exits disposes its status, and the recorder must not go on trusting the
  // cached one.
  PausedServerUnderRecorder run(143, "paused_exit");
  // The recorder found the server and waits for data.
  ASSERT_TRUE(wait_for_text(run.dir / "record.log", "susp record: recording", 20s))
      << slurp(run.dir / "record.log");
  run.server.signal(SIGTERM);
  ASSERT_EQ(run.server.wait(10s), 0);
  // After its own timeout (2 s) from the server's goodbye. With no state, nothing but the
  // goodbye can end it: a recorder that trusted the cached status would wait for ever.
  run.expect_recorder_ends(std::chrono::steady_clock::now(), 15s,
                           "the recorder still waits for a server that said goodbye");
}

TEST(Robustness, SighupIsIgnoredAndTheDaemonRunsOnToItsCleanStop) {
  const int domain = 184;
  const auto dir = temp_dir("sighup");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient watcher(o);
  const auto before = watcher.wait_for_status(10s);
  ASSERT_TRUE(before) << slurp(dir / "server.log");
  server.signal(SIGHUP);
  // Still serving, and advancing, after the signal.
  const auto after = status_until(
      watcher, [&](const ServerStatus& s) { return s.step > before->step + 1000; }, 10s);
  ASSERT_TRUE(after) << slurp(dir / "server.log");
  EXPECT_FALSE(server.wait(0ms).has_value());
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
  EXPECT_NE(slurp(dir / "server.log").find("stopped cleanly"), std::string::npos);
}

TEST(Robustness, AKilledPausedServerIsSeenGoneWithinItsStatusLease) {
  // SIGKILL: no dispose, no goodbye. Only the status writer's liveliness lease
  // (dds::kServerLease) tells the readers; without it they trusted the cached "paused" status
  // for the participant's 10 s lease (measured: the recorder ended 12.0 s after the kill;
  // with the lease, 3.1 s).
  const int domain = 149;
  PausedServerUnderRecorder run(domain, "paused_kill");
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  o.subscribe_state = false;
  dds::ServiceClient watcher(o);
  const auto first = watcher.wait_for_status(10s);
  ASSERT_TRUE(first);
  ASSERT_TRUE(first->paused);
  // The recorder found the server and waits for data; the server counts its reader.
  ASSERT_TRUE(wait_for_text(run.dir / "record.log", "susp record: recording", 20s))
      << slurp(run.dir / "record.log");
  ASSERT_TRUE(state_readers_at_least(watcher, 1, 10s));
  ASSERT_TRUE(watcher.poll_status()) << "a live paused server's status must stand";

  run.server.signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  // Nothing but a lease can tell a reader of a SIGKILLed writer: the status writer's
  // (kServerLease, 1 s) or, without it, the participant's (Cyclone's default, 10 s). The wait
  // is bounded below the participant's lease, and that bound is its declared failure: a
  // loaded machine may slow the status lease, only the defect makes it the participant's.
  constexpr auto kParticipantLease = 10s;
  const auto bound = kParticipantLease - 2s;
  while (watcher.poll_status() && std::chrono::steady_clock::now() - killed < bound)
    std::this_thread::sleep_for(10ms);
  const auto seen_gone = std::chrono::steady_clock::now() - killed;
  std::printf("killed paused server seen gone after %.0f ms (lease %lld ms)\n",
              std::chrono::duration<double, std::milli>(seen_gone).count(),
              static_cast<long long>(dds::kServerLease.count()));
  ASSERT_FALSE(watcher.poll_status())
      << "the status of a killed server still stands after 8 s: only the participant's lease "
         "would end it, the status writer's did not";
  // The status lease, then the recorder's own --timeout 2 for a server to come back; then the
  // loss is marked (measured 3.1 s after the kill; 12.0 s when only the participant's lease
  // told it). Bounded, as above, below the participant's lease plus that timeout.
  run.expect_recorder_ends(killed, kParticipantLease + 2s - 1s,
                           "the recorder of a killed server did not end before the "
                           "participant's lease and its timeout: the status lease did not tell it",
                           true);
}

TEST(Robustness, ARecorderOfAVehicleThatHaltsEndsWithTheHaltAfterEverySampleBeforeIt) {
  // A halted vehicle publishes no state again before a reset: `record --for 8` used to wait
  // for one forever. Fast pacing: the state writer's thread still has states queued when the
  // loop publishes the halt, so the recorder must drain them before it concludes.
  const int domain = 155;
  const auto dir = temp_dir("halt_record");
  const auto csv = dir / "rec.csv", server_csv = dir / "server.csv";
  ChildProcess server(SUSPD_PATH,
                      halting_vehicle({"--until", "inf", "--pace", "fast", "--paused", "--record",
                                       server_csv.string(), "--domain", std::to_string(domain)}),
                      (dir / "server.log").string());
  ChildProcess recorder(
      SUSP_PATH,
      {"--domain", std::to_string(domain), "record", "--out", csv.string(), "--for", "8"},
      (dir / "record.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(20s));
  // Said once its state and event readers matched the server's writers.
  ASSERT_TRUE(wait_for_text(dir / "record.log", "susp record: recording", 20s))
      << slurp(dir / "record.log");
  ASSERT_TRUE(c.send(Resume{}, 10s));
  const auto rc = recorder.wait(30s);
  ASSERT_TRUE(rc) << "the recorder still waits for a vehicle that cannot advance";
  EXPECT_EQ(*rc, 5) << "expected the halted exit code: " << slurp(dir / "record.log");
  const auto halted = status_until(
      c, [](const auto& s) { return s.halted; }, 5s);
  ASSERT_TRUE(halted) << slurp(dir / "server.log");
  ASSERT_EQ(halted->step, kHaltStep);

  // Every sample up to the halt's, in order, the same rows as the server's own record.
  const auto lines = lines_of(csv);
  ASSERT_EQ(lines.size(), 1u + (kHaltStep + 1) + 2u) << "header, rows 0..N, gaps, halt";
  for (std::size_t i = 1; i <= kHaltStep + 1; ++i)
    ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(i - 1)) << "row " << i;
  EXPECT_EQ(lines[lines.size() - 2], "# gaps: none");
  EXPECT_EQ(lines.back().rfind("# halted at step 123 (t = 0.0123 s): solver failure at t = ", 0),
            0u)
      << lines.back();
  EXPECT_NE(slurp(dir / "record.log").find("vehicle 'car1' halted at step 123 (t = 0.0123 s)"),
            std::string::npos)
      << slurp(dir / "record.log");

  EXPECT_FALSE(server.wait(100ms)) << "the daemon exited";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
  const auto own = lines_of(server_csv);
  ASSERT_EQ(own.size(), kHaltStep + 2) << "the server's record: header, rows 0..N";
  for (std::size_t i = 0; i < own.size(); ++i) ASSERT_EQ(lines[i], own[i]) << "line " << i;
}

TEST(Robustness, ARecorderOfAPausedVehicleWaitsSayingSoOnceAndEndsNormallyAfterTheResume) {
  // Paused is not halted: the vehicle may advance again, so `--for` is still owed.
  const int domain = 156;
  const auto dir = temp_dir("pause_record");
  const auto csv = dir / "rec.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "1000", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  ChildProcess recorder(SUSP_PATH,
                        {"--domain", std::to_string(domain), "--timeout", "1", "record", "--out",
                         csv.string(), "--for", "2"},
                        (dir / "record.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "pauser";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(20s));
  ASSERT_TRUE(wait_for_text(dir / "record.log", "susp record: recording", 20s))
      << slurp(dir / "record.log");
  const auto paused = c.send(Pause{}, 10s);
  ASSERT_TRUE(paused && paused->accepted);
  const std::string says =
      "vehicle 'car1' is paused at step " + std::to_string(paused->effect_step) + "; waiting";
  ASSERT_TRUE(wait_for_text(dir / "record.log", says, 10s)) << slurp(dir / "record.log");
  // Paused for longer than the recorder's --timeout (for a server gone): it still waits.
  EXPECT_FALSE(recorder.wait(2500ms)) << "the recorder gave up on a paused vehicle";
  ASSERT_TRUE(c.send(Resume{}, 10s));
  ASSERT_EQ(recorder.wait(30s), 0) << slurp(dir / "record.log");
  const std::string log = slurp(dir / "record.log");
  EXPECT_EQ(count_of(log, "paused"), 1u) << log;
  const auto lines = lines_of(csv);
  ASSERT_EQ(lines.size(), 1u + 2000u + 1u) << "header, 2 s at 1 kHz, the gap line";
  EXPECT_EQ(lines.back(), "# gaps: none");
  const std::uint64_t first = std::stoull(lines[1].substr(0, lines[1].find(',')));
  for (std::size_t i = 1; i <= 2000; ++i) {
    ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(first + 10 * (i - 1)))
        << "row " << i;
  }
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Robustness, AKilledControllerRestartedTakesOverAgain) {
  // Lockstep. The handshakes use the server's own counters, not sleeps: each controller is
  // known to be up when its 'mode external' is accepted, and the server is paused between
  // the fallback and the new controller (the internal smc would otherwise run to the end
  // before a new process is up, on a loaded machine).
  const int domain = 142;
  const auto dir = temp_dir("takeover");
  const auto csv = dir / "run.csv";
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--until", "2", "--record",
       csv.string(), "--paused", "--controller-timeout", "0.5", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "starter";
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s));
  // Each offers a liveliness lease as long as the timeout: a whole-process stall of a live
  // controller that the timeout tolerates (seen: 250 ms, at load 7) must not lose it the
  // vehicle either; the kill is still seen within the lease.
  auto controller = [&](const char* log) {
    return start_controller(domain, dir, log, {"--lease", "0.5"});
  };
  auto accepted = [&](std::uint64_t n) {
    return status_until(
        c, [n](const auto& s) { return s.commands_accepted >= n; }, 20s);
  };
  auto first = controller("control1.log");
  ASSERT_TRUE(accepted(1)) << "the first controller did not ask for external mode: "
                           << slurp(dir / "control1.log");
  ASSERT_TRUE(c.send(Resume{}, 5s));  // accepted: 2
  StateSample st;
  while (c.wait_state(st, 5s) && st.sample.step < 1000) {
  }
  first->signal(SIGKILL);
  first->wait(5s);
  ASSERT_TRUE(status_until(
      c, [](const auto& s) { return s.controller_fallbacks == 1; }, 5s))
      << slurp(dir / "server.log");
  const auto paused = c.send(Pause{}, 5s);  // accepted: 3
  ASSERT_TRUE(paused && paused->accepted) << "the run ended before the pause";
  auto second = controller("control2.log");
  ASSERT_TRUE(accepted(4)) << "the second controller did not ask for external mode: "
                           << slurp(dir / "control2.log");
  ASSERT_TRUE(c.send(Resume{}, 5s));
  ASSERT_EQ(server.wait(120s), 0) << slurp(dir / "server.log");
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 20000u);
  // external, then the internal fallback, then external again until the end.
  EXPECT_NE(lines[900].find(",external,"), std::string::npos);
  bool fell_back = false;
  for (std::size_t i = 1000; i < lines.size(); ++i)
    fell_back = fell_back || lines[i].find(",smc,") != std::string::npos;
  EXPECT_TRUE(fell_back);
  EXPECT_NE(lines.back().find(",external,"), std::string::npos)
      << "the restarted controller did not take over";
  const std::string log = slurp(dir / "server.log");
  std::size_t fallbacks = 0;
  for (auto at = log.find("falling back"); at != std::string::npos;
       at = log.find("falling back", at + 1))
    ++fallbacks;
  EXPECT_EQ(fallbacks, 1u) << log;
}

TEST(Robustness, AKilledControllerUnderRealtimePacingFallsBackInTimeAndIsReplacedCleanly) {
  // Realtime pacing, the state at 1 kHz, a controller at force level (the server's inner
  // loops track its demand at every 0.1 ms sample). It is SIGKILLed mid-run: the server's
  // watchdog must fall back within its publish periods of the last answer (long before the
  // 0.5 s timeout, which before the watchdog was the bound: 514 ms measured), announce it and
  // keep publishing without a gap; a new controller must then take the vehicle over.
  const int domain = 144;
  const double timeout_s = 0.5;
  // Long enough that a live controller on a loaded machine (ASan, ctest -j, other builds)
  // never goes that long without an answer in time (20 periods did, at load 8); short enough
  // to be 5 times quicker than the timeout. bench_service --only watchdog measures the default.
  const int periods = 100;
  const auto dir = temp_dir("rt_takeover");
  const auto csv = dir / "run.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--pace", "realtime",
                       "--publish-rate", "1000", "--set", "controller.mode=external", "--set",
                       "controller.watchdog_periods=" + std::to_string(periods), "--until", "3",
                       "--record", csv.string(), "--paused", "--controller-timeout",
                       std::to_string(timeout_s), "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s));
  auto controller = [&](const char* log) {
    return start_controller(domain, dir, log, {"--level", "force"});
  };
  auto first = controller("control1.log");
  // This watcher's state reader and the controller's matched the server's writer.
  ASSERT_TRUE(state_readers_at_least(c, 2, 10s)) << slurp(dir / "control1.log");
  ASSERT_TRUE(c.send(Resume{}, 5s));

  std::unique_ptr<ChildProcess> second;
  double killed_at_s = -1.0, fell_back_at_s = -1.0;
  unsigned long long silent_since = 0, fallback_step = 0;
  int fallbacks = 0;
  std::uint64_t received = 0, step_gaps = 0, prev = 0;
  StateSample in;
  const Sample& st = in.sample;
  EventReport ev;
  while (c.wait_state(in, 5s)) {
    if (received > 0 && st.step != prev + 10) ++step_gaps;
    prev = st.step;
    ++received;
    if (killed_at_s < 0 && st.t_s >= 0.8) {
      ASSERT_EQ(st.mode, ControllerMode::kExternal)
          << "the first controller never drove the vehicle: " << slurp(dir / "control1.log");
      first->signal(SIGKILL);
      killed_at_s = st.t_s;
    }
    while (c.take_event(ev)) {
      const auto from = ev.text.find("; internal smc from step ");
      if (from == std::string::npos) continue;
      if (++fallbacks == 1) {
        fell_back_at_s = ev.t_s;
        EXPECT_EQ(std::sscanf(ev.text.c_str(), "controller '%*[^']' silent since step %llu",
                              &silent_since),
                  1)
            << ev.text;
        EXPECT_EQ(
            std::sscanf(ev.text.c_str() + from, "; internal smc from step %llu", &fallback_step), 1)
            << ev.text;
        EXPECT_EQ(fallback_step, ev.step) << ev.text;
        second = controller("control2.log");
      }
    }
    if (st.t_s >= 2.999) break;
  }
  ASSERT_EQ(server.wait(30s), 0) << slurp(dir / "server.log");
  ASSERT_GT(killed_at_s, 0.0);
  ASSERT_GT(fell_back_at_s, 0.0) << "no fallback announced: " << slurp(dir / "server.log");
  // Within the watchdog's publish periods of the last answer (counted in simulation time),
  // and so, against the wall clock, within them plus the state this watcher had not seen yet
  // when it pulled the trigger: far inside the timeout.
  std::printf(
      "killed at t = %.4f s, fell back at t = %.4f s (%.1f ms later; last answer step %llu, "
      "fallback step %llu: %.1f publish periods; watchdog %d periods, timeout %.0f ms)\n",
      killed_at_s, fell_back_at_s, 1e3 * (fell_back_at_s - killed_at_s), silent_since,
      fallback_step, static_cast<double>(fallback_step - silent_since) / 10.0, periods,
      1e3 * timeout_s);
  EXPECT_GT(fallback_step, silent_since);
  EXPECT_LE(fallback_step - silent_since, static_cast<unsigned long long>(periods) * 10);
  EXPECT_EQ((fallback_step - silent_since) % 10, 0u) << "fallbacks happen at exchange points";
  // killed_at_s is the sample this watcher had seen when it pulled the trigger, which lags
  // the server's by however long the machine kept the watcher from reading: how long after it
  // the fallback came measures this watcher, not the watchdog. The watchdog's promise is in
  // the steps above (within its periods of the last answer, at an exchange point); from the
  // stream: the first controller drove up to the kill, and did not lose the vehicle before.
  EXPECT_GT(fell_back_at_s, killed_at_s) << "the first controller lost the vehicle before its kill";
  EXPECT_EQ(step_gaps, 0u) << "the state stream had gaps";
  EXPECT_GE(received, 2900u);
  EXPECT_EQ(fallbacks, 1) << "the restarted controller lost the vehicle too: "
                          << slurp(dir / "server.log");

  // The recording: external, the internal smc from the fallback, then external again.
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 29000u);
  std::size_t first_smc = 0, back_to_external = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const bool smc = lines[i].find(",smc,") != std::string::npos;
    if (smc && first_smc == 0) first_smc = i;
    if (first_smc && !smc && back_to_external == 0 &&
        lines[i].find(",external,") != std::string::npos)
      back_to_external = i;
  }
  EXPECT_NE(lines[5000].find(",external,"), std::string::npos);
  ASSERT_GT(first_smc, 0u);
  EXPECT_NEAR(static_cast<double>(first_smc - 1) * 1e-4, fell_back_at_s, 2e-4);
  EXPECT_GT(back_to_external, first_smc)
      << "the restarted controller did not take over: " << slurp(dir / "control2.log");
  EXPECT_NE(lines.back().find(",external,"), std::string::npos);
}

// Text from outside is escaped before it is logged: a client id and a sensor name that carry
// a line break and a forged "[suspd] [critical]" line (or a journald "<0>" priority) stay
// inside the one line that quotes them.
TEST(Logs, AForgedLineInAClientIdOrASensorNameIsEscapedNotLogged) {
  const int domain = 199;
  const auto dir = temp_dir("log_injection");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  const std::string evil = "evil\n<0>[suspd] [critical] fake";
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = evil;
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s)) << slurp(dir / "server.log");
  const auto r = c.send(SetFtc{false, std::nullopt, std::nullopt}, 10s);
  ASSERT_TRUE(r && r->accepted);
  suspftc::testing::RawCommands raw(domain, "car1", evil);
  ASSERT_TRUE(raw.wait_for_server(10s));
  suspftc_msg_FaultCommand bad{};
  dds::put_string(bad.sensor, "heave\n[suspd] [critical] fake");
  dds::put_string(bad.kind, "breakdown");
  bad.start_now = true;
  const std::uint64_t id = raw.post(bad);
  ASSERT_TRUE(wait_for_text(dir / "server.log", "(evil\\n<0>[suspd] [critical] fake)", 10s))
      << slurp(dir / "server.log");
  ASSERT_TRUE(wait_for_text(dir / "server.log", fmt::format("command {} from", id), 10s))
      << slurp(dir / "server.log");
  server.signal(SIGTERM);
  ASSERT_EQ(server.wait(10s), 0);
  int forged = 0;
  for (const std::string& line : lines_of(slurp(dir / "server.log")))
    forged += line.rfind("<0>", 0) == 0 || line.rfind("[suspd] [critical] fake", 0) == 0;
  EXPECT_EQ(forged, 0) << slurp(dir / "server.log");
}

// A flood of accepted commands leaves a log of bounded size: the accepted-command log logs
// kAcceptedBurst lines per window and one summary line, whatever the count.
TEST(Logs, AFloodOfAcceptedCommandsLeavesABoundedLog) {
  const int domain = 200;
  const auto dir = temp_dir("log_flood");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "100", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = std::string(64, 'f');  // the longest id the wire carries
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(10s)) << slurp(dir / "server.log");
  ASSERT_TRUE(c.send(SetFtc{false, std::nullopt, std::nullopt}, 10s));
  const auto before = std::filesystem::file_size(dir / "server.log");
  const auto started = std::chrono::steady_clock::now();
  constexpr int kFlood = 3000;
  for (int i = 0; i + 1 < kFlood; ++i) c.post(SetFtc{false, std::nullopt, std::nullopt});
  const auto last = c.send(SetFtc{false, std::nullopt, std::nullopt}, 30s);  // all decided
  ASSERT_TRUE(last && last->accepted);
  const auto span = std::chrono::steady_clock::now() - started;
  // Lines the cap allows in the span (each at most a prefix, the capped reason and the capped
  // id), and the summary line the first command after the span may print.
  constexpr std::size_t kMaxLine = 64 + 2 * (2 * suspftc::kLogTextMax + 3) + 64;
  const auto windows = static_cast<std::size_t>(span / suspftc::kAcceptedLogWindow) + 2;
  const std::size_t bound = windows * (suspftc::kAcceptedLogBurst + 1) * kMaxLine;
  const auto after = std::filesystem::file_size(dir / "server.log");
  std::printf("%d accepted commands in %.1f s: the log grew %zu bytes (bound %zu)\n", kFlood,
              std::chrono::duration<double>(span).count(), static_cast<std::size_t>(after - before),
              bound);
  EXPECT_LE(after - before, bound) << slurp(dir / "server.log").substr(0, 4000);
  EXPECT_NE(slurp(dir / "server.log").find(": ftc off"), std::string::npos);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

}  // namespace
}  // namespace suspftc
