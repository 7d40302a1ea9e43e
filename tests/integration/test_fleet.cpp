// Several vehicles in one suspd (--vehicles), with the real daemon over loopback DDS: each
// vehicle is commanded, paused and faulted on its own although they share one participant;
// a solver failure halts only its vehicle; an id served by another process refuses the whole
// start naming it; a silent external controller on one vehicle does not hold up another's;
// bad vehicle lists are clear errors before anything joins the domain.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::controller_matched;
using suspftc::testing::count_of;
using suspftc::testing::kHaltStep;
using suspftc::testing::kScenarios;
using suspftc::testing::slurp;
using suspftc::testing::status_until;

constexpr int kExitBadInput = 2;
constexpr int kExitVehicleTaken = 4;

std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_fleet", name);
}

dds::ServiceClient client_of(int domain, const std::string& vehicle, const std::string& id) {
  dds::ClientOptions o;
  o.domain = domain;
  o.vehicle_id = vehicle;
  o.client_id = id;
  o.subscribe_state = false;
  return dds::ServiceClient(o);
}

TEST(Fleet, ThreeVehiclesInOneProcessAreCommandedEachOnItsOwn) {
  const int domain = 186;
  const auto dir = temp_dir("three");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "1000", "--paused", "--vehicles",
                       "car1,car2,car3", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  std::vector<dds::ServiceClient> c;
  for (const char* v : {"car1", "car2", "car3"}) {
    c.push_back(client_of(domain, v, std::string("t-") + v));
    const auto st = c.back().wait_for_status(10s);
    ASSERT_TRUE(st) << v << "\n" << slurp(dir / "server.log");
    EXPECT_EQ(st->vehicle_id, v);
    EXPECT_TRUE(st->paused);
    EXPECT_EQ(st->server.pid, static_cast<std::uint32_t>(server.pid())) << "one process serves all";
  }
  // Steps for car2 only.
  auto ack = c[1].send(StepN{250}, 5s);
  ASSERT_TRUE(ack && ack->accepted) << (ack ? ack->reason : "no answer");
  EXPECT_TRUE(status_until(
      c[1], [](const auto& s) { return s.paused && s.step == 250; }, 5s));
  // car1 runs while car3 stays where it is.
  ack = c[0].send(Resume{}, 5s);
  ASSERT_TRUE(ack && ack->accepted);
  EXPECT_TRUE(status_until(
      c[0], [](const auto& s) { return !s.paused && s.step > 2000; }, 5s));
  // A fault into car3 is car3's alone.
  InjectFault f;
  f.spec.sensor = SensorId::kHeave;
  f.spec.kind = FaultKind::kBreakdown;
  ack = c[2].send(f, 5s);
  ASSERT_TRUE(ack && ack->accepted) << (ack ? ack->reason : "no answer");
  // It takes effect at car3's next sample: step it once.
  ASSERT_TRUE(c[2].send(StepN{1}, 5s));
  const auto faulted = [](const ServerStatus& s) {
    return s.faults[static_cast<int>(SensorId::kHeave)] != 0;
  };
  EXPECT_TRUE(status_until(c[2], faulted, 5s));
  const auto st1 = status_until(
      c[0], [](const auto& s) { return s.step > 3000; }, 5s);
  ASSERT_TRUE(st1);
  EXPECT_FALSE(faulted(*st1)) << "car1 got car3's fault";
  const auto st3 = c[2].wait_for_status(5s);
  ASSERT_TRUE(st3);
  EXPECT_TRUE(st3->paused);
  EXPECT_EQ(st3->step, 1u) << "car3 moved with car1";
  const auto st2 = c[1].wait_for_status(5s);
  ASSERT_TRUE(st2);
  EXPECT_EQ(st2->step, 250u) << "car2 moved with car1";

  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
  const std::string log = slurp(dir / "server.log");
  for (const char* v : {"car1", "car2", "car3"})
    EXPECT_EQ(count_of(log, std::string("vehicle '") + v + "': t = "), 1u) << log;
  EXPECT_EQ(count_of(log, "fleet: 3 vehicles"), 1u) << log;
}

TEST(Fleet, ASolverFailureHaltsOnlyItsVehicle) {
  const int domain = 187;
  const auto dir = temp_dir("halt");
  // car2 alone gets the settings under which the solver fails at sample kHaltStep
  // (helpers.hpp, halting_vehicle).
  std::vector<std::string> args{"--scenario",     kScenarios + "passive.yaml",
                                "--until",        "inf",
                                "--pace",         "realtime",
                                "--publish-rate", "1000",
                                "--vehicles",     "car1,car2,car3",
                                "--domain",       std::to_string(domain)};
  for (const char* s : {"solver.kind=rk4", "solver.rk4_step_s=1e-4",
                        "hydraulics.bypass_time_constant_s=1e-5", "initial_state.x3=1"}) {
    args.push_back("--vehicle-set");
    args.push_back(std::string("car2:") + s);
  }
  ChildProcess server(SUSPD_PATH, args, (dir / "server.log").string());
  auto c2 = client_of(domain, "car2", "t-car2");
  const auto halted = status_until(
      c2, [](const auto& s) { return s.halted; }, 10s);
  ASSERT_TRUE(halted) << slurp(dir / "server.log");
  EXPECT_EQ(halted->step, kHaltStep);
  // The others run on, in real time, past it.
  for (const char* v : {"car1", "car3"}) {
    auto c = client_of(domain, v, std::string("t-") + v);
    const auto st = status_until(
        c, [](const auto& s) { return s.step > 10000 && !s.halted; }, 10s);
    EXPECT_TRUE(st) << v << " stopped with car2\n" << slurp(dir / "server.log");
  }
  // And car2 comes back on a reset, as a vehicle of its own process would.
  const auto ack = c2.send(Reset{1}, 5s);
  ASSERT_TRUE(ack && ack->accepted) << (ack ? ack->reason : "no answer");
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

// Lockstep in external mode: car1's controller answers every sample on its receive thread;
// car2 has none, so each of its exchange points waits out --controller-timeout and falls back.
// car1 is driven on at its own rate meanwhile, never waiting for car2.
TEST(Fleet, ASilentControllerOnOneVehicleDoesNotHoldUpTheOthers) {
  const int domain = 194;
  const auto dir = temp_dir("silent");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace", "lockstep", "--set",
       "controller.mode=external", "--paused", "--controller-timeout", "0.5", "--vehicles",
       "car1,car2", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.vehicle_id = "car1";
  o.client_id = "ctl1";
  dds::ServiceClient ctl(o);
  ASSERT_TRUE(controller_matched(ctl, 10s));
  const ExternalCommand closed;  // valve level, zero inputs
  ctl.on_state(
      [&ctl, &closed](const StateSample& st) { ctl.send_actuator(st.sample.step, closed); });
  auto c2 = client_of(domain, "car2", "t-car2");
  ASSERT_TRUE(c2.wait_for_status(10s));
  ASSERT_TRUE(c2.send(Resume{}, 5s));
  ASSERT_TRUE(ctl.send(Resume{}, 5s));
  // Within car2's first timeout (0.5 s) car1 runs thousands of steps under its controller.
  const auto driven = status_until(
      ctl, [](const auto& s) { return s.step > 2000; }, 10s);
  ASSERT_TRUE(driven) << slurp(dir / "server.log");
  EXPECT_EQ(driven->controller_fallbacks, 0u);
  EXPECT_EQ(driven->external_controller, "ctl1");
  const auto fell_back = status_until(
      c2, [](const auto& s) { return s.controller_fallbacks > 0; }, 10s);
  ASSERT_TRUE(fell_back) << "car2's silence was not caught\n" << slurp(dir / "server.log");
  const auto still = status_until(
      ctl, [&](const auto& s) { return s.step > driven->step + 2000; }, 10s);
  ASSERT_TRUE(still);
  EXPECT_EQ(still->controller_fallbacks, 0u) << "car1 fell back with car2";
  ctl.on_state(nullptr);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Fleet, AnIdServedByAnotherProcessRefusesTheWholeStartNamingIt) {
  const int domain = 188;
  const auto dir = temp_dir("taken");
  ChildProcess first(
      SUSPD_PATH,
      {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--pace", "realtime",
       "--publish-rate", "100", "--vehicle", "car2", "--domain", std::to_string(domain)},
      (dir / "first.log").string());
  auto w = client_of(domain, "car2", "watcher");
  ASSERT_TRUE(w.wait_for_status(10s));
  ChildProcess fleet(SUSPD_PATH,
                     {"--scenario", kScenarios + "passive.yaml", "--until", "inf", "--vehicles",
                      "car1,car2", "--domain", std::to_string(domain)},
                     (dir / "fleet.log").string());
  EXPECT_EQ(fleet.wait(10s), kExitVehicleTaken);
  const std::string log = slurp(dir / "fleet.log");
  EXPECT_NE(log.find("vehicle 'car2' is already served on domain 188 by suspd pid " +
                     std::to_string(first.pid())),
            std::string::npos)
      << log;
  // Nothing of car1 was served.
  EXPECT_FALSE(client_of(domain, "car1", "watcher1").wait_for_status(500ms));
  first.signal(SIGTERM);
  EXPECT_EQ(first.wait(10s), 0);
}

// A fleet file: its vehicles, each with keys of its own, served by one suspd. Each vehicle's
// record equals that of a suspd of its own on the same scenario with the same keys given as
// --set, row for row; --vehicles picks some of the list; bad picks are clear errors.
TEST(Fleet, AFleetFileServesItsVehiclesEachAsItsOwnScenarioWould) {
  const auto dir = temp_dir("file");
  const std::string base =
      "name: fleet\nroad:\n  kind: sine\n  amplitude_m: 0.05\n  frequency_rad_s: 9.0\n"
      "  speed_m_s: 20.0\ncontroller:\n  mode: smc\n  smc:\n    k1: [7, 7, 7]\n"
      "initial_state:\n  wheels_on_road: true\n";
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  const std::string one = write("one.yaml", base);
  const std::string fleet = write(
      "fleet.yaml", base +
                        "vehicles:\n  - id: car1\n  - id: car2\n    road: {amplitude_m: 0.1}\n"
                        "  - id: car3\n    controller: {mode: passive}\n    events:\n"
                        "      - {at_s: 0.02, fault: {sensor: heave, kind: breakdown}}\n");
  const auto run = [&](std::vector<std::string> args, const std::string& log) {
    args.insert(args.end(), {"--pace", "fast", "--until", "0.05", "--domain", "231"});
    ChildProcess p(SUSPD_PATH, args, (dir / log).string());
    return p.wait(30s);
  };
  ASSERT_EQ(run({"--scenario", fleet, "--record", (dir / "fleet.csv").string()}, "fleet.log"), 0)
      << slurp(dir / "fleet.log");
  EXPECT_EQ(count_of(slurp(dir / "fleet.log"), "fleet: 3 vehicles"), 1u);
  const std::vector<std::pair<std::string, std::vector<std::string>>> alone = {
      {"car1", {}},
      {"car2", {"--set", "road.amplitude_m=0.1"}},
      {"car3",
       {"--set", "controller.mode=passive", "--set",
        "events=[{at_s: 0.02, fault: {sensor: heave, kind: breakdown}}]"}}};
  for (const auto& [id, sets] : alone) {
    std::vector<std::string> args = {"--scenario", one, "--record",
                                     (dir / ("alone_" + id + ".csv")).string()};
    args.insert(args.end(), sets.begin(), sets.end());
    ASSERT_EQ(run(args, "alone.log"), 0) << slurp(dir / "alone.log");
    const std::string served = slurp(dir / ("fleet_" + id + ".csv"));
    EXPECT_GT(count_of(served, "\n"), 400u) << id;
    EXPECT_EQ(served, slurp(dir / ("alone_" + id + ".csv"))) << id << " is not its own scenario";
  }
  EXPECT_NE(slurp(dir / "fleet_car1.csv"), slurp(dir / "fleet_car2.csv"));
  // Two of the list, as a second host would serve them.
  ASSERT_EQ(
      run({"--scenario", fleet, "--vehicles", "car3,car2", "--record", (dir / "pick.csv").string()},
          "pick.log"),
      0)
      << slurp(dir / "pick.log");
  EXPECT_FALSE(std::filesystem::exists(dir / "pick_car1.csv"));
  EXPECT_EQ(slurp(dir / "pick_car3.csv"), slurp(dir / "fleet_car3.csv"));
  // Picks that the list does not have, and a bad key of one vehicle's: refused before
  // anything joins, naming what was wrong.
  const std::string bad = write(
      "bad.yaml", base + "vehicles:\n  - id: car1\n  - id: car2\n    road: {speed_m_s: -3}\n");
  const std::vector<std::pair<std::vector<std::string>, std::string>> refusals = {
      {{"--scenario", fleet, "--vehicles", "car4"},
       "vehicle 'car4' is not in " + fleet + "'s vehicles list (car1, car2, car3)"},
      {{"--scenario", fleet, "--vehicles", "2"}, "lists its vehicles (car1, car2, car3)"},
      {{"--scenario", fleet, "--vehicle", "car1"}, "expected --vehicles with ids from it"},
      {{"--scenario", bad}, "vehicle 'car2': " + bad + " line 16: road.speed_m_s"},
  };
  for (const auto& [args, says] : refusals) {
    EXPECT_EQ(run(args, "bad.log"), kExitBadInput) << args[2];
    const std::string log = slurp(dir / "bad.log");
    EXPECT_NE(log.find(says), std::string::npos) << says << " not in: " << log;
  }
}

TEST(Fleet, BadVehicleListsAreClearErrorsBeforeAnythingJoins) {
  const auto dir = temp_dir("bad");
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const std::vector<Case> cases = {
      {{"--vehicles", "car1,car1"}, "vehicle id 'car1' is given twice"},
      {{"--vehicles", "car1,,car3"}, "an empty id"},
      {{"--vehicles", "0"}, "expected 1 to 1000 vehicles"},
      {{"--vehicles", "2", "--vehicle-set", "truck:road.speed_m_s=3"},
       "ID one of --vehicles (car1, car2)"},
      {{"--vehicles", "2", "--vehicle-set", "car2:no.such.key=3"},
       "vehicle 'car2': built-in scenario: no: unknown key"},
      {{"--vehicle-set", "car1:road.speed_m_s=3"}, "expected with --vehicles"},
      {{"--vehicles", "2", "--vehicle", "car1"}, "excludes"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--domain", "189", "--until", "0.01", "--pace", "fast"});
    ChildProcess p(SUSPD_PATH, args, (dir / "out.log").string());
    EXPECT_EQ(p.wait(10s), kExitBadInput) << c.args[0] << " " << c.args[1];
    const std::string log = slurp(dir / "out.log");
    EXPECT_NE(log.find(c.says), std::string::npos) << c.says << " not in: " << log;
  }
}

}  // namespace
}  // namespace suspftc
