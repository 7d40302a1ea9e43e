// The DDS service end to end: the real suspd as a separate process, real Cyclone DDS over
// loopback, a real client (common/dds/client.hpp). One domain per test.
#include <gtest/gtest.h>

#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <sstream>
#include <thread>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "wire.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::controller_matched;
using suspftc::testing::count_of;
using suspftc::testing::kScenarios;
using suspftc::testing::lines_of;
using suspftc::testing::RawCommands;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;
std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_it", name);
}

dds::ServiceClient make_client(int domain, const std::string& id = "test") {
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = id;
  return dds::ServiceClient(o);
}

// A fault command as it travels, for the tests of what the server makes of malformed ones.
suspftc_msg_FaultCommand wire_fault(const char* sensor, const char* kind) {
  suspftc_msg_FaultCommand c{};
  dds::put_string(c.sensor, sensor);
  dds::put_string(c.kind, kind);
  c.start_now = true;
  return c;
}

TEST(Service, StateStreamHasConsecutiveStepsAndSimTimeFromTheStepIndex) {
  const int domain = 110;
  const auto dir = temp_dir("stream");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--pace", "fast", "--until",
                       "0.3", "--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto client = make_client(domain);
  ASSERT_TRUE(client.wait_for_status(10s)) << slurp(dir / "server.log");
  const auto ack = client.send(Resume{}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  std::uint64_t expected = 0;
  StateSample st;
  while (expected <= 3000 && client.wait_state(st, 10s)) {
    ASSERT_EQ(st.sample.step, expected) << "gap or reorder in the state stream";
    ASSERT_EQ(st.sample.t_s, static_cast<double>(st.sample.step) * 1e-4);
    ASSERT_EQ(st.sample_period_s, 1e-4);
    ++expected;
  }
  EXPECT_EQ(expected, 3001u);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

TEST(Service, LiveFaultGivesTheSameTrajectoryAsTheScenarioFault) {
  const int domain = 111;
  const auto dir = temp_dir("live_fault");
  {
    ChildProcess file_run(
        SUSPD_PATH,
        {"--scenario", kScenarios + "heave-fault.yaml", "--pace", "fast", "--until", "0.7",
         "--record", (dir / "scenario.csv").string(), "--domain", std::to_string(domain)});
    ASSERT_EQ(file_run.wait(60s), 0);
  }
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--pace", "fast", "--until", "0.7", "--record",
       (dir / "live.csv").string(), "--paused", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  auto client = make_client(domain);
  ASSERT_TRUE(client.wait_for_status(10s));
  InjectFault f;
  f.spec.sensor = SensorId::kHeave;
  f.spec.kind = FaultKind::kBreakdown;
  f.start_now = false;
  f.spec.start_s = 0.5;
  const auto ack = client.send(f, 5s);
  ASSERT_TRUE(ack);
  EXPECT_TRUE(ack->accepted) << ack->reason;
  EXPECT_EQ(ack->effect_step, 5000u);
  EXPECT_DOUBLE_EQ(ack->effect_time_s, 0.5);
  ASSERT_TRUE(client.send(Resume{}, 5s));
  ASSERT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  const std::string a = slurp(dir / "scenario.csv"), b = slurp(dir / "live.csv");
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b) << "live injection differs from the scenario's fault";
}

TEST(Service, MalformedCommandsAreRejectedWithAReasonAndTheStreamHasNoGap) {
  const int domain = 112;
  const auto dir = temp_dir("malformed");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--pace", "realtime", "--until", "0.6",
       "--paused", "--publish-rate", "1000", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  auto client = make_client(domain);
  // The same client id: the server addresses its answers to the wire commands to `client`.
  RawCommands raw(domain, "car1", "test");
  ASSERT_TRUE(client.wait_for_status(10s));
  ASSERT_TRUE(raw.wait_for_server(10s));
  // This client's state reader matched the server's writer before the run starts, so that the
  // stream's first sample reaches it.
  ASSERT_TRUE(state_readers_at_least(client, 1, 10s));
  ASSERT_TRUE(client.send(Resume{}, 5s));

  struct Bad {
    suspftc_msg_FaultCommand cmd;
    const char* expect_in_reason;
  };
  std::vector<Bad> bad_faults;
  bad_faults.push_back({wire_fault("heavy", "breakdown"), "fault.sensor: 'heavy' is not a sensor"});
  bad_faults.push_back({wire_fault("heave", "broken"), "fault.kind: 'broken' is not a fault kind"});
  auto nan_offset = wire_fault("heave", "offset");
  nan_offset.has_value = true;
  nan_offset.value = std::nan("");
  bad_faults.push_back({nan_offset, "fault.value = nan"});
  auto neg_sigma = wire_fault("pitch", "noise");
  neg_sigma.sigma = -1.0;
  bad_faults.push_back({neg_sigma, "fault.sigma = -1"});
  auto no_value = wire_fault("roll", "gain");
  bad_faults.push_back({no_value, "fault.value"});
  auto past = wire_fault("heave", "breakdown");
  past.start_now = false;
  past.start_s = 0.0;
  // In the past once the clock has moved on from t = 0. Then the run is paused (acked) while
  // the commands are decided: a realtime run of 0.6 s would otherwise have to outlast their
  // 16 round trips, which a loaded machine does not promise; the stream's promise (every
  // published step, in order, to the end) is checked after the resume.
  ASSERT_TRUE(status_until(
      client, [](const ServerStatus& st) { return st.step > 0; }, 10s));
  const auto paused = client.send(Pause{}, 5s);
  ASSERT_TRUE(paused && paused->accepted);
  bad_faults.push_back({past, "in the past"});
  bad_faults.push_back({wire_fault("", ""), "fault.sensor: '' is not a sensor"});
  for (const Bad& b : bad_faults) {
    const auto ack = client.await_ack(raw.post(b.cmd), 5s);
    ASSERT_TRUE(ack);
    EXPECT_FALSE(ack->accepted);
    EXPECT_NE(ack->reason.find(b.expect_in_reason), std::string::npos) << ack->reason;
  }
  struct BadControl {
    const char* verb;
    double number;
    const char* text;
    const char* expect;
  };
  const BadControl bad_controls[] = {{"jump", 0, "", "verb: 'jump' is not a verb"},
                                     {"mode", 0, "turbo", "mode: 'turbo' is not a controller mode"},
                                     {"step", 0, "", "step 0"},
                                     {"run_until", NAN, "", "run_until"},
                                     {"pace", 1, "warp", "pace: 'warp' is not a pace"},
                                     {"pace", -5, "realtime", "rtf = -5"},
                                     {"ftc", 0, "maybe", "ftc: 'maybe' is not an ftc setting"},
                                     {"ftc", -0.0, "on", ""},
                                     {"", 0, "", "verb: '' is not a verb"}};
  int rejected = static_cast<int>(bad_faults.size());
  for (const BadControl& b : bad_controls) {
    suspftc_msg_ControlCommand m{};
    dds::put_string(m.verb, b.verb);
    m.number = b.number;
    dds::put_string(m.text, b.text);
    const auto ack = client.await_ack(raw.post(m), 5s);
    ASSERT_TRUE(ack);
    if (std::string(b.expect).empty()) {  // a valid one in the mix ("ftc on"): accepted
      EXPECT_TRUE(ack->accepted) << b.verb << " " << b.text << ": " << ack->reason;
      continue;
    }
    EXPECT_FALSE(ack->accepted) << b.verb << " " << b.text;
    EXPECT_NE(ack->reason.find(b.expect), std::string::npos) << ack->reason;
    ++rejected;
  }
  // Counted in the status.
  const auto counted = status_until(
      client,
      [&](const auto& st) { return st.commands_rejected == static_cast<std::uint64_t>(rejected); },
      10s);
  EXPECT_TRUE(counted) << "status never showed " << rejected << " rejected commands";
  ASSERT_TRUE(client.send(Resume{}, 5s));
  // The stream went on through all of it: every published step, in order.
  std::uint64_t expected = 0;
  StateSample st;
  while (expected <= 6000 && client.wait_state(st, 5s)) {
    ASSERT_EQ(st.sample.step, expected);
    expected += 10;
  }
  EXPECT_EQ(expected, 6010u);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

TEST(Service, PauseStepRunUntilResumeAndReset) {
  const int domain = 113;
  const auto dir = temp_dir("world");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto client = make_client(domain);
  const auto first = client.wait_for_status(10s);
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->paused);
  EXPECT_EQ(first->step, 0u);

  auto ack = client.send(StepN{250}, 5s);
  ASSERT_TRUE(ack && ack->accepted) << (ack ? ack->reason : "no ack");
  auto st = status_until(
      client, [](const auto& s) { return s.step == 250 && s.paused; }, 5s);
  ASSERT_TRUE(st) << "step 250 did not end paused at step 250";

  ack = client.send(RunUntil{0.05}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  st = status_until(
      client, [](const auto& s) { return s.step == 500 && s.paused; }, 5s);
  ASSERT_TRUE(st) << "run_until 0.05 did not stop at step 500";
  // And it stays there: a command handled later still finds the clock at step 500.
  ack = client.send(SetFtc{false, std::nullopt, std::nullopt}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_EQ(ack->effect_step, 500u);

  ASSERT_TRUE(client.send(Resume{}, 5s));
  st = status_until(
      client, [](const auto& s) { return s.step > 1500; }, 5s);
  ASSERT_TRUE(st) << "resume did not advance";
  ack = client.send(Pause{}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  const std::uint64_t held = ack->effect_step;
  EXPECT_TRUE(status_until(
      client, [&](const auto& s) { return s.paused && s.step == held; }, 5s));
  ack = client.send(SetFtc{false, std::nullopt, std::nullopt}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_EQ(ack->effect_step, held) << "the paused clock moved";

  ack = client.send(Reset{7}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_EQ(ack->effect_step, 0u);
  st = status_until(
      client, [](const auto& s) { return s.step == 0; }, 5s);
  ASSERT_TRUE(st);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Service, SigtermMidRunExitsCleanlyWithACompleteRecord) {
  const int domain = 114;
  const auto dir = temp_dir("sigterm");
  const auto csv = dir / "run.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--record", csv.string(), "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto client = make_client(domain);
  ASSERT_TRUE(client.wait_for_status(10s));
  ASSERT_TRUE(status_until(
      client, [](const auto& s) { return s.step >= 1000; }, 10s));
  server.signal(SIGTERM);
  ASSERT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
  const std::string text = slurp(csv);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 100u);
  const auto commas = std::count(lines[0].begin(), lines[0].end(), ',');
  for (std::size_t i = 1; i < lines.size(); ++i) {
    ASSERT_EQ(std::count(lines[i].begin(), lines[i].end(), ','), commas) << "line " << i;
    ASSERT_EQ(lines[i].substr(0, lines[i].find(',')), std::to_string(i - 1)) << "line " << i;
  }
}

// A CSV split into what an external valve-level run must reproduce exactly (the state,
// measurements, accelerations, forces, road, estimate, faults, supervisor) and its servo
// inputs u_*; without who controlled (mode) and the layer-1 demand (fd_*), which a valve-level
// controller does not report. Rows are data rows, in order.
struct SplitCsv {
  std::vector<std::string> rest, inputs;
};
SplitCsv split_controller_columns(const std::string& csv) {
  std::istringstream in(csv);
  std::vector<char> role;  // 'k' keep, 'u' input, 'x' drop
  SplitCsv out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("# units: ", 0) == 0) continue;  // the header's second line
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (role.empty()) {
      for (const auto& name : f) {
        role.push_back(name == "mode" || name.rfind("fd_", 0) == 0 ? 'x'
                       : name.rfind("u_", 0) == 0                  ? 'u'
                                                                   : 'k');
      }
      continue;
    }
    std::string rest, inputs;
    for (std::size_t i = 0; i < f.size() && i < role.size(); ++i) {
      if (role[i] == 'k') rest += f[i] + ',';
      if (role[i] == 'u') inputs += f[i] + ',';
    }
    out.rest.push_back(rest);
    out.inputs.push_back(inputs);
  }
  return out;
}

std::string lockstep_run(int domain, const std::filesystem::path& csv,
                         const std::vector<std::string>& controller_args,
                         const std::filesystem::path& dir, int* exit_code) {
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
       "controller.mode=external", "--until", "0.3", "--record", csv.string(), "--paused",
       "--controller-timeout", "10", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  std::vector<std::string> args = {"--domain",   std::to_string(domain),
                                   "--scenario", kScenarios + "active.yaml",
                                   "--resume",   "1"};
  args.insert(args.end(), controller_args.begin(), controller_args.end());
  ChildProcess controller(CONTROLLER_PATH, args, (dir / "controller.log").string());
  const auto rc = server.wait(120s);
  *exit_code = rc ? *rc : -1;
  controller.wait(10s);
  return slurp(csv);
}

TEST(Lockstep, SmcOverDdsEqualsTheInternalControllerAndIsDeterministic) {
  const int domain = 116;
  const auto dir = temp_dir("lockstep");
  {
    ChildProcess internal(
        SUSPD_PATH,
        {"--scenario", kScenarios + "active.yaml", "--pace", "fast", "--until", "0.3", "--record",
         (dir / "internal.csv").string(), "--domain", std::to_string(domain)});
    ASSERT_EQ(internal.wait(60s), 0);
  }
  int rc1 = -1, rc2 = -1;
  const std::string run1 = lockstep_run(domain, dir / "external1.csv", {"--law", "smc"}, dir, &rc1);
  ASSERT_EQ(rc1, 0) << slurp(dir / "server.log");
  const std::string run2 = lockstep_run(domain, dir / "external2.csv", {"--law", "smc"}, dir, &rc2);
  ASSERT_EQ(rc2, 0) << slurp(dir / "server.log");
  ASSERT_GT(run1.size(), 10000u);
  EXPECT_TRUE(run1 == run2) << "two lockstep runs differ";
  const std::string internal = slurp(dir / "internal.csv");
  EXPECT_NE(run1.find(",external,"), std::string::npos);
  const SplitCsv ext = split_controller_columns(run1), in = split_controller_columns(internal);
  ASSERT_EQ(ext.rest.size(), in.rest.size());
  EXPECT_TRUE(ext.rest == in.rest) << "the external cascade does not reproduce the internal one";
  // The servo inputs too, one row later: a row is the sample as published, before the external
  // answer to it came (it acts from t_k and shows in row k + 1), where the internal cascade's
  // output for t_k is in row k.
  for (std::size_t k = 0; k + 1 < in.inputs.size(); ++k)
    ASSERT_EQ(ext.inputs[k + 1], in.inputs[k]) << "servo inputs at step " << k;
}

TEST(Lockstep, ASilentControllerTriggersTheDeclaredFallbackInTime) {
  const int domain = 117;
  const auto dir = temp_dir("fallback");
  const auto csv = dir / "run.csv";
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
                       "controller.mode=external", "--until", "0.2", "--record", csv.string(),
                       "--paused", "--controller-timeout", "1", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto client = make_client(domain, "observer");
  ASSERT_TRUE(client.wait_for_status(10s));
  ChildProcess controller(CONTROLLER_PATH,
                          {"--domain", std::to_string(domain), "--scenario",
                           kScenarios + "active.yaml", "--resume", "1", "--silent-after", "1000"},
                          (dir / "controller.log").string());
  // Lockstep: the loop waits at step 1000 for an answer that never comes, and no simulation
  // time passes meanwhile, so only the declared fallback, the wall-clock --controller-timeout,
  // can end the wait. What that promises is checked: the stream goes on past the silent step,
  // the fallback is at step 1000 exactly (below), and the log names the timeout as the cause.
  // Its length in wall time is the arbiter's, tested with a clock of its own (Arbiter.*): a
  // gap measured here would measure this watcher's scheduling as much as the timeout.
  StateSample st;
  bool past_silence = false;
  while (client.wait_state(st, 10s)) {
    if (st.sample.step >= 1001) {
      past_silence = true;
      break;
    }
  }
  ASSERT_TRUE(past_silence) << slurp(dir / "server.log");
  ASSERT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  bool announced = false;
  EventReport ev;
  while (client.take_event(ev)) {
    if (ev.text.find("internal smc from step 1000") != std::string::npos) {
      announced = true;
      EXPECT_EQ(ev.step, 1000u);
    }
  }
  EXPECT_TRUE(announced);
  EXPECT_NE(
      slurp(dir / "server.log")
          .find("no command for 1 s (--controller-timeout): falling back to the internal smc"),
      std::string::npos)
      << slurp(dir / "server.log");
  const auto lines = lines_of(csv);
  ASSERT_GT(lines.size(), 1003u);
  // A row is the sample as published: step 1000 went out (external) before the silence; the
  // fallback's input acts from t_1000 on and shows from step 1001.
  EXPECT_NE(lines[1001].find(",external,"), std::string::npos);  // step 1000
  EXPECT_NE(lines[1002].find(",smc,"), std::string::npos);       // step 1001
}

TEST(Lockstep, ASecondControllerIsRefusedAndToldWhy) {
  const int domain = 118;
  const auto dir = temp_dir("second");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--pace", "lockstep", "--set",
                       "controller.mode=external", "--until", "2", "--paused",
                       "--controller-timeout", "5", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto intruder = make_client(domain, "intruder");
  ASSERT_TRUE(intruder.wait_for_status(10s));
  ChildProcess controller(CONTROLLER_PATH,
                          {"--domain", std::to_string(domain), "--scenario",
                           kScenarios + "active.yaml", "--resume", "1", "--id", "first"},
                          (dir / "controller.log").string());
  StateSample st;
  ASSERT_TRUE(intruder.wait_state(st, 10s));
  while (st.sample.step < 100 && intruder.wait_state(st, 5s)) {
  }
  ASSERT_TRUE(intruder.wait_for_actuator_reader(5s));
  std::optional<CommandResult> ack;
  for (int attempt = 0; attempt < 20 && !ack; ++attempt) {
    while (intruder.take_state(st)) {
    }
    intruder.send_actuator(st.sample.step + 1, ExternalCommand{});
    ack = intruder.await_ack(st.sample.step + 1, 500ms);
  }
  ASSERT_TRUE(ack) << "the intruder was never answered";
  EXPECT_FALSE(ack->accepted);
  EXPECT_NE(ack->reason.find("driven by controller 'first'"), std::string::npos) << ack->reason;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Lockstep, AControllerAnsweringOnTheReceiveThreadDrivesEveryStepInOrder) {
  const int domain = 181;
  const auto dir = temp_dir("on_state");
  // Lockstep until t = 0.2 s: 2 001 samples, each answered before the next is computed.
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--pace", "lockstep", "--set",
                       "controller.mode=external", "--until", "0.2", "--paused",
                       "--controller-timeout", "5", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto ctl = make_client(domain, "reactive");
  ASSERT_TRUE(controller_matched(ctl, 10s));
  std::mutex m;
  std::vector<std::uint64_t> steps;
  ctl.on_state([&](const StateSample& st) {
    ctl.send_actuator(st.sample.step, ExternalCommand{});
    std::lock_guard<std::mutex> lock(m);
    steps.push_back(st.sample.step);
  });
  ASSERT_TRUE(state_readers_at_least(ctl, 1, 10s));
  ASSERT_TRUE(ctl.send(Resume{}, 5s));
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
  ctl.on_state(nullptr);
  std::lock_guard<std::mutex> lock(m);
  ASSERT_EQ(steps.size(), 2001u);
  for (std::size_t i = 0; i < steps.size(); ++i) ASSERT_EQ(steps[i], i);
  const std::string log = slurp(dir / "server.log");
  EXPECT_NE(log.find("external control: 2001 answers applied"), std::string::npos) << log;
}

// While a lockstep controller answers on its receive thread, the daemon steps on the thread
// the answer arrives on; a pause, a step budget and a change of mode (away from external and
// back) must still reach the vehicle, and every published state be answered once, in order.
TEST(Lockstep, CommandsReachAVehicleDrivenFromTheReceiveThread) {
  const int domain = 232;
  const auto dir = temp_dir("receive_thread_commands");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace", "lockstep", "--set",
       "controller.mode=external", "--paused", "--controller-timeout", "5", "--record",
       (dir / "run.csv").string(), "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  // What the controller's callbacks touch outlives the client (an assertion may return early).
  std::mutex m;
  std::vector<std::uint64_t> steps;
  auto ctl = make_client(domain, "reactive");
  ASSERT_TRUE(controller_matched(ctl, 10s));
  ctl.on_state([&](const StateSample& st) {
    ctl.send_actuator(st.sample.step, ExternalCommand{});
    std::lock_guard<std::mutex> lock(m);
    steps.push_back(st.sample.step);
  });
  ASSERT_TRUE(state_readers_at_least(ctl, 1, 10s));
  const auto accepted = [&](const Command& c) {
    const auto ack = ctl.send(c, 5s);
    return ack && ack->accepted;
  };
  ASSERT_TRUE(accepted(Resume{}));
  ASSERT_TRUE(status_until(
      ctl, [](const auto& s) { return s.step >= 1000; }, 10s));
  // A pause stops it where it is; a budget of 500 steps is spent exactly.
  ASSERT_TRUE(accepted(Pause{}));
  const auto paused = status_until(
      ctl, [](const auto& s) { return s.paused; }, 5s);
  ASSERT_TRUE(paused);
  ASSERT_TRUE(accepted(StepN{500}));
  const std::uint64_t target = paused->step + 500;
  EXPECT_TRUE(status_until(
      ctl, [&](const auto& s) { return s.paused && s.step == target; }, 10s))
      << slurp(dir / "server.log");
  // Away from external mode (the internal smc drives, flat out) and back: the controller's
  // next answer takes the vehicle again.
  ASSERT_TRUE(accepted(SetMode{ControllerMode::kSmc}));
  ASSERT_TRUE(accepted(Resume{}));
  EXPECT_TRUE(status_until(
      ctl, [&](const auto& s) { return s.mode == ControllerMode::kSmc && s.step > target + 1000; },
      10s));
  ASSERT_TRUE(accepted(SetMode{ControllerMode::kExternal}));
  const auto retaken = status_until(
      ctl,
      [&](const auto& s) {
        return s.mode == ControllerMode::kExternal && s.external_controller == "reactive";
      },
      10s);
  ASSERT_TRUE(retaken) << slurp(dir / "server.log");
  EXPECT_TRUE(status_until(
      ctl, [&](const auto& s) { return s.step > retaken->step + 1000; }, 10s));
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
  ctl.on_state(nullptr);
  std::lock_guard<std::mutex> lock(m);
  ASSERT_GT(steps.size(), 3500u);
  for (std::size_t i = 1; i < steps.size(); ++i)
    ASSERT_GT(steps[i], steps[i - 1]) << "at " << i << ": a state twice or out of order";
  const std::string log = slurp(dir / "server.log");
  EXPECT_EQ(log.find("falling back"), std::string::npos) << log;
}

// A stop that comes while a lockstep sample awaits its answer (the controller fell silent,
// still watching) finishes that sample: the record reaches the last state the controller saw.
TEST(Lockstep, AStopWhileASampleAwaitsItsAnswerFinishesAndRecordsIt) {
  const int domain = 162;
  const auto dir = temp_dir("stop_awaiting");
  std::mutex m;  // what the callbacks touch outlives the client
  std::condition_variable seen_cv;
  std::vector<std::uint64_t> seen;
  std::uint64_t answered = 0;
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace", "lockstep", "--set",
       "controller.mode=external", "--paused", "--controller-timeout", "5", "--record",
       (dir / "run.csv").string(), "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  auto ctl = make_client(domain, "watcher");
  ASSERT_TRUE(controller_matched(ctl, 10s));
  // Answers the first 300 states, then only watches.
  ctl.on_state([&](const StateSample& st) {
    const std::lock_guard<std::mutex> lock(m);
    seen.push_back(st.sample.step);
    if (answered < 300) {
      ctl.send_actuator(st.sample.step, ExternalCommand{});
      ++answered;
    }
    seen_cv.notify_all();
  });
  ASSERT_TRUE(state_readers_at_least(ctl, 1, 10s));
  ASSERT_TRUE(ctl.send(Resume{}, 5s));
  {
    std::unique_lock<std::mutex> lock(m);
    ASSERT_TRUE(seen_cv.wait_for(lock, 10s, [&] { return seen.size() > 300; }));
  }
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
  ctl.on_state(nullptr);
  const std::lock_guard<std::mutex> lock(m);
  ASSERT_EQ(seen.size(), 301u) << "the vehicle went on without an answer";
  const std::string csv = slurp(dir / "run.csv");
  const std::size_t last_line = csv.rfind('\n', csv.size() - 2);
  ASSERT_NE(last_line, std::string::npos);
  EXPECT_EQ(std::stoull(csv.substr(last_line + 1)), seen.back())
      << "the sample the controller saw last is not recorded";
  EXPECT_EQ(count_of(csv, "\n"), 303u) << "a header, its units line and samples 0..300";
}

// On a domain with several servers a fresh client's command writer matches their readers in
// whatever order discovery brings them. A command written as soon as *a* reader matched went,
// whenever another vehicle's server came first, to that server only (the topic is volatile: a
// reader matched later never gets it), and the client waited out its timeout for an answer.
TEST(Service, OnADomainOfFourServersEveryFreshClientsCommandReachesItsOwnVehicle) {
  const int domain = 185;
  const auto dir = temp_dir("four_servers");
  const std::vector<std::string> vehicles = {"v0", "v1", "v2", "v3"};
  std::vector<std::unique_ptr<ChildProcess>> servers;
  for (const auto& v : vehicles) {
    servers.push_back(std::make_unique<ChildProcess>(
        SUSPD_PATH,
        std::vector<std::string>{"--scenario", kScenarios + "passive.yaml", "--until", "inf",
                                 "--pace", "realtime", "--paused", "--vehicle", v, "--domain",
                                 std::to_string(domain)},
        (dir / (v + ".log")).string()));
  }
  for (const auto& v : vehicles) {
    dds::ClientOptions o;
    o.domain = domain;
    o.vehicle_id = v;
    o.subscribe_state = false;
    ASSERT_TRUE(dds::ServiceClient(o).wait_for_status(10s)) << v;
  }
  for (int round = 0; round < 16; ++round) {
    dds::ClientOptions o;
    o.domain = domain;
    o.vehicle_id = vehicles[round % vehicles.size()];
    o.client_id = "fresh-" + std::to_string(round);
    o.subscribe_state = false;
    dds::ServiceClient c(o);
    const auto ack = c.send(SetFtc{false, std::nullopt, std::nullopt}, 10s);
    ASSERT_TRUE(ack) << "round " << round << ": no answer from " << o.vehicle_id;
    EXPECT_TRUE(ack->accepted) << ack->reason;
  }
  // A vehicle nobody serves gets no answer, although four servers' readers match its writer.
  dds::ClientOptions o;
  o.domain = domain;
  o.vehicle_id = "nobody";
  o.subscribe_state = false;
  EXPECT_FALSE(dds::ServiceClient(o).send(Pause{}, 500ms));
  for (auto& s : servers) s->signal(SIGTERM);
  for (auto& s : servers) EXPECT_EQ(s->wait(10s), 0);
}

TEST(Service, AClientWithNoServerTimesOut) {
  auto client = make_client(115);
  // Both calls give up at their own timeout. They run beside this thread, which waits for them
  // with a bound 50 times theirs and a declared failure: a client that ignored its timeout
  // would hang there, while one that merely ran slow on a loaded machine passes.
  auto gave_up = std::async(std::launch::async, [&] {
    return !client.wait_for_status(300ms) && !client.send(Pause{}, 300ms);
  });
  ASSERT_EQ(gave_up.wait_for(30s), std::future_status::ready)
      << "the client ignored its 300 ms timeout: still waiting after 30 s";
  EXPECT_TRUE(gave_up.get()) << "a status or an answer came from a domain with no server";
}

}  // namespace
}  // namespace suspftc
