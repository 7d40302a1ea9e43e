// One server per vehicle id on a domain, with the real daemons over loopback DDS: a second
// suspd of a served id refuses to start and names the first, which runs on; another id on the
// same domain is served beside it; a killed server's id is claimed again by the next server;
// of two servers that claim the same id at once, exactly one serves on.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/endpoints.hpp"  // kServerLease

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::count_of;
using suspftc::testing::kScenarios;
using suspftc::testing::slurp;
using suspftc::testing::status_until;

constexpr int kExitVehicleTaken = 4;  // suspd's exit code (docs/suspd.md)

std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_claim", name);
}

std::string host_name() {
  char name[256] = {};
  gethostname(name, sizeof name - 1);
  return name;
}

std::unique_ptr<ChildProcess> start_server(int domain, const std::string& vehicle,
                                           const std::filesystem::path& log,
                                           std::vector<std::string> extra = {}) {
  std::vector<std::string> args{"--scenario",     kScenarios + "passive.yaml",
                                "--until",        "inf",
                                "--pace",         "realtime",
                                "--publish-rate", "100",
                                "--vehicle",      vehicle,
                                "--domain",       std::to_string(domain)};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<ChildProcess>(SUSPD_PATH, args, log.string());
}

dds::ServiceClient watcher(int domain, const std::string& vehicle) {
  dds::ClientOptions o;
  o.domain = domain;
  o.vehicle_id = vehicle;
  o.client_id = "watcher";
  o.subscribe_state = false;
  return dds::ServiceClient(o);
}

// The status of `vehicle` as published by the server process `pid`, once it is past `step`.
std::optional<ServerStatus> status_of(dds::ServiceClient& c, pid_t pid, std::uint64_t step,
                                      std::chrono::milliseconds timeout) {
  return status_until(
      c,
      [&](const ServerStatus& s) {
        return s.server.pid == static_cast<std::uint32_t>(pid) && s.step > step;
      },
      timeout);
}

TEST(Claim, ASecondServerOfAServedVehicleRefusesToStartNamingTheFirstWhichRunsOn) {
  const int domain = 175;
  const auto dir = temp_dir("second");
  auto first = start_server(domain, "car1", dir / "first.log");
  auto w = watcher(domain, "car1");
  const auto before = status_of(w, first->pid(), 0, 10s);
  ASSERT_TRUE(before) << slurp(dir / "first.log");
  EXPECT_EQ(before->server.host, host_name());
  EXPECT_GT(before->server.claimed_unix_ns, 0);

  auto second = start_server(domain, "car1", dir / "second.log");
  EXPECT_EQ(second->wait(10s), kExitVehicleTaken) << slurp(dir / "second.log");
  const std::string log = slurp(dir / "second.log");
  EXPECT_NE(log.find(fmt::format("vehicle 'car1' is already served on domain {} by suspd pid {} "
                                 "on host '{}'",
                                 domain, first->pid(), host_name())),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("stop that server first, or serve another vehicle id"), std::string::npos)
      << log;
  // It published nothing: every status of car1 since is the first server's, which runs on.
  const auto after = status_of(w, first->pid(), before->step + 100, 5s);
  ASSERT_TRUE(after) << slurp(dir / "first.log");
  for (int i = 0; i < 20; ++i) {
    const auto s = w.poll_status();
    ASSERT_TRUE(s);
    EXPECT_EQ(s->server.pid, static_cast<std::uint32_t>(first->pid()));
    std::this_thread::sleep_for(10ms);
  }

  // Another vehicle id on the same domain is served beside it.
  auto other = start_server(domain, "car2", dir / "car2.log");
  auto w2 = watcher(domain, "car2");
  EXPECT_TRUE(status_of(w2, other->pid(), 0, 10s)) << slurp(dir / "car2.log");
  EXPECT_FALSE(other->wait(0ms).has_value()) << slurp(dir / "car2.log");
  EXPECT_FALSE(first->wait(0ms).has_value()) << slurp(dir / "first.log");

  first->signal(SIGTERM);
  other->signal(SIGTERM);
  EXPECT_EQ(first->wait(10s), 0);
  EXPECT_EQ(other->wait(10s), 0);
}

TEST(Claim, AKilledServersVehicleIsClaimedAgainByTheNextServer) {
  const int domain = 176;
  const auto dir = temp_dir("killed");
  // Paused: its status is all it publishes, and SIGKILL leaves no dispose behind.
  auto first = start_server(domain, "car1", dir / "first.log", {"--paused"});
  auto w = watcher(domain, "car1");
  ASSERT_TRUE(status_until(
      w, [&](const ServerStatus& s) { return s.server.pid == std::uint32_t(first->pid()); }, 10s))
      << slurp(dir / "first.log");
  first->signal(SIGKILL);
  ASSERT_EQ(first->wait(5s), 128 + SIGKILL);

  // Started at once, while the watcher still holds the dead server's status (alive until its
  // lease ends): a dead process cannot send its transient-local history, so the new server
  // finds no live server of the id and claims it after its listening window.
  const auto started = std::chrono::steady_clock::now();
  auto second = start_server(domain, "car1", dir / "second.log");
  const auto claimed = status_of(w, second->pid(), 0, 10s);
  ASSERT_TRUE(claimed) << slurp(dir / "second.log");
  const auto took = std::chrono::steady_clock::now() - started;
  std::printf("claimed again and serving %.0f ms after its start (status lease %lld ms)\n",
              std::chrono::duration<double, std::milli>(took).count(),
              static_cast<long long>(dds::kServerLease.count()));
  EXPECT_EQ(slurp(dir / "second.log").find("already served"), std::string::npos);
  EXPECT_FALSE(second->wait(0ms).has_value()) << slurp(dir / "second.log");
  second->signal(SIGTERM);
  EXPECT_EQ(second->wait(10s), 0);
}

TEST(Claim, AServerThatPublishesNothingWhileItWaitsIsStillAliveAndKeepsTheVehicle) {
  const int domain = 178;
  const auto dir = temp_dir("waiting");
  // Lockstep in external mode with no controller: the loop waits up to 30 s for the answer
  // to its first sample and publishes nothing meanwhile; only its liveliness says it lives.
  auto first = std::make_unique<ChildProcess>(
      SUSPD_PATH,
      std::vector<std::string>{"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                               "lockstep", "--set", "controller.mode=external",
                               "--controller-timeout", "30", "--domain", std::to_string(domain)},
      (dir / "first.log").string());
  auto w = watcher(domain, "car1");
  ASSERT_TRUE(status_until(
      w, [&](const ServerStatus& s) { return s.server.pid == std::uint32_t(first->pid()); }, 10s))
      << slurp(dir / "first.log");
  const auto started = std::chrono::steady_clock::now();
  auto second = start_server(domain, "car1", dir / "second.log");
  EXPECT_EQ(second->wait(10s), kExitVehicleTaken) << slurp(dir / "second.log");
  const auto took = std::chrono::steady_clock::now() - started;
  // Its one status (the history) and then a lease and a half of liveliness: refused.
  EXPECT_GE(took, dds::kServerLease);
  EXPECT_NE(
      slurp(dir / "second.log")
          .find(fmt::format("already served on domain {} by suspd pid {}", domain, first->pid())),
      std::string::npos)
      << slurp(dir / "second.log");
  EXPECT_FALSE(first->wait(0ms).has_value()) << slurp(dir / "first.log");
  // SIGTERM ends its wait for the answer (it used to hold out for the whole 30 s).
  first->signal(SIGTERM);
  EXPECT_EQ(first->wait(5s), 0) << slurp(dir / "first.log");
}

TEST(Claim, OfTwoServersThatClaimTheSameVehicleAtOnceExactlyOneServesOn) {
  const int domain = 177;
  const auto dir = temp_dir("race");
  // No listening before the claim: both claim, then find each other by their statuses.
  auto a = start_server(domain, "car1", dir / "a.log", {"--claim-wait", "0"});
  auto b = start_server(domain, "car1", dir / "b.log", {"--claim-wait", "0"});
  auto w = watcher(domain, "car1");
  std::optional<int> a_exit, b_exit;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!a_exit && !b_exit && std::chrono::steady_clock::now() < deadline) {
    a_exit = a->wait(10ms);
    b_exit = b->wait(10ms);
  }
  ASSERT_TRUE(a_exit || b_exit) << "both still serve car1:\n"
                                << slurp(dir / "a.log") << slurp(dir / "b.log");
  ASSERT_FALSE(a_exit && b_exit) << slurp(dir / "a.log") << slurp(dir / "b.log");
  ChildProcess& survivor = a_exit ? *b : *a;
  const auto loser_log = slurp(dir / (a_exit ? "a.log" : "b.log"));
  EXPECT_EQ(a_exit ? *a_exit : *b_exit, kExitVehicleTaken) << loser_log;
  EXPECT_NE(loser_log.find(fmt::format("vehicle 'car1' is also served on domain {} by suspd pid {}",
                                       domain, survivor.pid())),
            std::string::npos)
      << loser_log;
  EXPECT_EQ(count_of(loser_log, "gives it up"), 1u) << loser_log;
  // The survivor serves on and is the only one publishing the status.
  const auto s = status_of(w, survivor.pid(), 0, 5s);
  ASSERT_TRUE(s);
  const auto later = status_of(w, survivor.pid(), s->step + 100, 5s);
  EXPECT_TRUE(later);
  EXPECT_FALSE(survivor.wait(0ms).has_value());
  survivor.signal(SIGTERM);
  EXPECT_EQ(survivor.wait(10s), 0);
}

}  // namespace
}  // namespace suspftc
