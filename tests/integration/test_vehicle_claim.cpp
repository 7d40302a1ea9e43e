// One server per vehicle id on a domain, with the real daemons over loopback DDS: a second
// suspd of a served id refuses to start and names the first, which runs on; another id on the
// same domain is served beside it; a killed server's id is claimed again by the next server;
// a server that holds its vehicle keeps it: of two that claim the same id at once both serve
// on, and a forged status cannot make a serving daemon give its vehicle up.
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
#include "suspftc/dds/messages.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::count_of;
using suspftc::testing::kScenarios;
using suspftc::testing::slurp;
using suspftc::testing::status_until;
using suspftc::testing::wait_for_text;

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

// The incumbent rule: a server that holds a vehicle never gives it up to a status claiming
// it, whatever claim time that status names. Of two that claim at once (no listening), both
// serve on and each logs the other once (rate-limited); none exits.
TEST(Claim, OfTwoServersThatClaimTheSameVehicleAtOnceNeitherGivesItUpAndEachLogsTheOther) {
  const int domain = 177;
  const auto dir = temp_dir("race");
  auto a = start_server(domain, "car1", dir / "a.log", {"--claim-wait", "0"});
  auto b = start_server(domain, "car1", dir / "b.log", {"--claim-wait", "0"});
  const std::string line = fmt::format("vehicle 'car1' is also claimed on domain {}", domain);
  ASSERT_TRUE(wait_for_text(dir / "a.log", line, 20s)) << slurp(dir / "a.log");
  ASSERT_TRUE(wait_for_text(dir / "b.log", line, 20s)) << slurp(dir / "b.log");
  // Each serves on: its status moves on after it saw the other.
  auto w = watcher(domain, "car1");
  for (ChildProcess* p : {a.get(), b.get()}) {
    const auto s = status_of(w, p->pid(), 0, 10s);
    ASSERT_TRUE(s);
    EXPECT_TRUE(status_of(w, p->pid(), s->step + 100, 10s));
    EXPECT_FALSE(p->wait(0ms).has_value());
  }
  EXPECT_EQ(count_of(slurp(dir / "a.log"), line), 1u) << slurp(dir / "a.log");
  EXPECT_EQ(count_of(slurp(dir / "b.log"), line), 1u) << slurp(dir / "b.log");
  a->signal(SIGTERM);
  b->signal(SIGTERM);
  EXPECT_EQ(a->wait(10s), 0);
  EXPECT_EQ(b->wait(10s), 0);
}

// A forged status (a raw writer, no server behind it) that claims the served vehicle since
// the epoch: the serving daemon logs it once and serves on. It used to give the vehicle up
// and exit 4, and the shipped unit does not restart on 4.
TEST(Claim, AForgedStatusClaimingTheVehicleEarlierDoesNotStopTheServer) {
  const int domain = 179;
  const auto dir = temp_dir("forged");
  auto server = start_server(domain, "car1", dir / "server.log");
  auto w = watcher(domain, "car1");
  auto s = status_of(w, server->pid(), 0, 10s);
  ASSERT_TRUE(s) << slurp(dir / "server.log");

  dds::Participant forger(domain);
  dds::Topic topic(forger, dds::kStatusTopic);
  dds::Writer<suspftc_msg_ServerStatus> writer(forger, topic, dds::TopicKind::kStatus);
  ASSERT_TRUE(writer.wait_for_readers(10s));
  ServerStatus fake = *s;
  fake.server = ServerIdentity{"forger", 1, 1};  // claimed at 1 ns after the epoch
  suspftc_msg_ServerStatus m{};
  dds::to_msg(fake, m);
  dds::put_string(m.server_host, fake.server.host);
  m.server_pid = fake.server.pid;
  m.server_claimed_unix_ns = fake.server.claimed_unix_ns;
  // One forged sample per status period of the server, each followed by a fresh status of
  // its own (it looks for other servers just before it writes one).
  constexpr int kForged = 30;
  for (int i = 0; i < kForged; ++i) {
    writer.write(m);
    s = status_of(w, server->pid(), s->step, 10s);
    ASSERT_TRUE(s) << "forged sample " << i << ":\n" << slurp(dir / "server.log");
  }
  EXPECT_FALSE(server->wait(0ms).has_value()) << slurp(dir / "server.log");
  const std::string log = slurp(dir / "server.log");
  EXPECT_EQ(log.find("gives it up"), std::string::npos) << log;
  // Logged once: the rate limit's window (60 s) outlasts the run.
  EXPECT_EQ(count_of(log, "is also claimed on domain"), 1u) << log;
  EXPECT_NE(log.find("suspd pid 1 on host 'forger'"), std::string::npos) << log;
  server->signal(SIGTERM);
  EXPECT_EQ(server->wait(10s), 0) << slurp(dir / "server.log");
}

}  // namespace
}  // namespace suspftc
