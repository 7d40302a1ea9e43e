// DDS Security end to end: the real suspd and susp over loopback with a PKI from
// scripts/make-pki.sh --test-material, tried as an attacker would. Each attack counts what it
// sent and what the server accepted (0), and checks that the vehicle's stream went on. The
// suite shares one domain, 230 (a RESOURCE_LOCK serialises its tests): Cyclone 0.10.2's
// security documents take no id above 230, and the ids below are other suites'.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/security.hpp"
#include "wire.hpp"

namespace suspftc {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::kScenarios;
using suspftc::testing::lines_of;
using suspftc::testing::RawCommands;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;

constexpr int kDomain = 230;
const std::string kDomainArg = std::to_string(kDomain);

fs::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_sec", name);
}

// The PKI of this test process, made once.
const fs::path& pki() {
  static const fs::path dir = [] {
    const fs::path d = temp_dir("pki");
    const std::string cmd = std::string(SUSPFTC_SOURCE_DIR) + "/scripts/make-pki.sh --force " +
                            "--test-material " + d.string() + " > " +
                            (d / "make-pki.log").string() + " 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      throw std::runtime_error("make-pki.sh failed: " + slurp(d / "make-pki.log"));
    }
    return d;
  }();
  return dir;
}

dds::SecurityOptions as(const std::string& identity, const fs::path& dir = pki()) {
  return {dir.string(), identity, "governance.p7s"};
}

std::vector<std::string> with(const std::string& identity, std::vector<std::string> args,
                              const fs::path& dir = pki()) {
  args.insert(args.end(),
              {"--security", dir.string(), "--identity", identity, "--domain", kDomainArg});
  return args;
}

// Runs susp to completion; returns its exit code and its output (stdout + stderr).
std::pair<int, std::string> susp(const std::vector<std::string>& args, const fs::path& dir,
                                 std::chrono::milliseconds timeout = 30s) {
  static int n = 0;
  const auto log = dir / ("susp" + std::to_string(n++) + ".log");
  ChildProcess p(SUSP_PATH, args, log.string());
  const auto rc = p.wait(timeout);
  return {rc ? *rc : -1, slurp(log)};
}

std::vector<std::string> server_args(std::vector<std::string> extra) {
  std::vector<std::string> a{"--scenario", kScenarios + "active.yaml"};
  // A served scenario ends at its duration_s: these servers run until the test stops them.
  if (std::find(extra.begin(), extra.end(), "--until") == extra.end())
    a.insert(a.end(), {"--until", "inf"});
  a.insert(a.end(), extra.begin(), extra.end());
  return with("suspd", a);
}

// A client of the suite's domain as `identity`; `best_effort`: the latest state only (a watcher
// that only checks that the stream goes on).
dds::ServiceClient client_as(const std::string& identity, const std::string& client_id,
                             bool state = true, bool best_effort = false,
                             const fs::path& dir = pki()) {
  dds::ClientOptions o;
  o.domain = kDomain;
  o.client_id = client_id;
  o.subscribe_state = state;
  o.best_effort_state = best_effort;
  o.security = as(identity, dir);
  return dds::ServiceClient(o);
}

// What an attacker writes: faults, world control, actuator answers; `rounds` of each.
std::uint64_t attack(RawCommands& a, int rounds) {
  std::uint64_t n = 0;
  for (int i = 0; i < rounds; ++i) {
    suspftc_msg_FaultCommand f{};
    dds::put_string(f.sensor, "heave");
    dds::put_string(f.kind, "breakdown");
    f.start_now = true;
    a.post(f);
    suspftc_msg_ControlCommand c{};
    dds::put_string(c.verb, i % 2 ? "reset" : "pause");
    a.post(c);
    suspftc_msg_ActuatorCommand u{};
    u.step = static_cast<std::uint64_t>(i);
    a.post(u);
    n += 3;
  }
  return n;
}

// The vehicle's stream went on, fault-free and in smc, past `beyond` steps from now.
void expect_stream_unaffected(dds::ServiceClient& watcher, std::uint64_t beyond) {
  StateSample s;
  ASSERT_TRUE(watcher.wait_state(s, 5s)) << "no state sample";
  const std::uint64_t from = s.sample.step;
  while (watcher.wait_state(s, 5s) && s.sample.step < from + beyond) {
  }
  EXPECT_GE(s.sample.step, from + beyond) << "the stream stalled";
  for (int f = 0; f < kNumSensors; ++f) EXPECT_EQ(s.sample.faults[f], 0) << "sensor " << f;
  const auto st = watcher.wait_for_status(5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->mode, ControllerMode::kSmc);
  EXPECT_FALSE(st->paused);
}

// An attacker in its own process (a process joins a domain as one identity: Cyclone 0.10.2
// gives all its participants the first one's permissions): for `for_` it writes every command
// topic, 3 commands every 20 ms, and notes the most server readers its writers matched. Its
// result file: "SENT MATCHED", or "error: WHAT" when it could not even make its participant.
class Attacker {
 public:
  Attacker(std::function<dds::Participant()> make, fs::path result, std::chrono::milliseconds for_)
      : result_(std::move(result)) {
    pid_ = fork();
    if (pid_ != 0) return;
    std::ofstream out(result_);
    try {
      RawCommands a(make(), "car1", "intruder");
      std::uint64_t sent = 0;
      std::uint32_t matched = 0;
      const auto end = std::chrono::steady_clock::now() + for_;
      while (std::chrono::steady_clock::now() < end) {
        sent += attack(a, 1);
        matched = std::max(matched, a.matched());
        std::this_thread::sleep_for(20ms);  // the attack's pace
      }
      out << sent << " " << matched << "\n";
      out.close();
      _exit(0);
    } catch (const std::exception& e) {
      out << "error: " << e.what() << "\n";
      out.close();
      _exit(1);
    }
  }
  ~Attacker() {
    if (pid_ > 0 && !done_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  // Waits for the attack to end; its result line.
  std::string result(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done_ && std::chrono::steady_clock::now() < deadline) {
      done_ = waitpid(pid_, nullptr, WNOHANG) == pid_;
      if (!done_) std::this_thread::sleep_for(10ms);
    }
    return done_ ? slurp(result_) : "still running";
  }

 private:
  fs::path result_;
  pid_t pid_ = -1;
  bool done_ = false;
};

// One attack by a participant that is not one of ours, in its own process, while a legitimate
// operator commands: only the operator's commands may be accepted.
void expect_attack_refused(const std::string& name, std::function<dds::Participant()> make,
                           const fs::path& dir) {
  Attacker attacker(std::move(make), dir / "attacker.txt", 8s);
  ChildProcess server(SUSPD_PATH, server_args({"--pace", "realtime", "--publish-rate", "1000"}),
                      (dir / "server.log").string());
  auto op = client_as("operator", "op", true, true);  // watches the stream too
  ASSERT_TRUE(op.wait_for_status(20s)) << slurp(dir / "server.log");
  const auto first = op.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(first && first->accepted) << "the legitimate operator was not served";
  // The attack goes on while the server serves the operator.
  const std::string result = attacker.result(30s);
  std::uint64_t sent = 0;
  std::uint32_t matched = 99;
  std::istringstream(result) >> sent >> matched;
  EXPECT_GT(sent, 0u) << name << ": " << result;
  EXPECT_EQ(matched, 0u) << name << ": the attacker's writers matched a server reader: " << result;
  const auto barrier = op.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(barrier && barrier->accepted);
  const auto st = status_until(
      op, [](const ServerStatus& s) { return s.commands_accepted >= 2; }, 5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->commands_accepted, 2u) << name << ": only the operator's two commands";
  EXPECT_EQ(st->commands_rejected, 0u) << name << ": nothing of the attacker's even arrived";
  std::cout << "[attack] " << name << ": " << sent << " commands sent, "
            << (st->commands_accepted - 2) << " accepted\n";
  expect_stream_unaffected(op, 2000);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

// The properties an attacker's own Cyclone would get from an attack folder (no check of ours).
std::vector<std::pair<std::string, std::string>> attacker_props(const fs::path& d,
                                                                const std::string& identity) {
  dds::SecurityFiles f;
  f.identity_ca = (d / "identity_ca.pem").string();
  f.permissions_ca = (d / "permissions_ca.pem").string();
  f.governance = (d / "governance.p7s").string();
  f.certificate = (d / "identities" / identity / "cert.pem").string();
  f.private_key = (d / "identities" / identity / "key.pem").string();
  f.permissions = (d / "identities" / identity / "permissions.p7s").string();
  return dds::security_properties(f);
}

// The UDP ports a process has open (its sockets' inodes in /proc/PID/fd, their ports in
// /proc/net/udp): where its peers send it datagrams.
std::set<std::uint16_t> udp_ports_of(pid_t pid) {
  std::set<std::string> inodes;
  const fs::path fds = fs::path("/proc") / std::to_string(pid) / "fd";
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fds, ec)) {
    const std::string target = fs::read_symlink(e.path(), ec).string();
    if (target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::set<std::uint16_t> ports;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      std::string sl, local, remote, st, queues, timer, retr, uid, timeout, inode;
      ss >> sl >> local >> remote >> st >> queues >> timer >> retr >> uid >> timeout >> inode;
      if (inodes.count(inode)) {
        ports.insert(
            static_cast<std::uint16_t>(std::stoul(local.substr(local.find(':') + 1), nullptr, 16)));
      }
    }
  }
  return ports;
}

// Records, off the loopback interface, every UDP datagram sent to one of `to` from a port not
// among them: what an eavesdropper on the host sees of the traffic to a server. Needs
// CAP_NET_RAW (ok() false otherwise).
class LoopbackRecorder {
 public:
  explicit LoopbackRecorder(std::set<std::uint16_t> to) : to_(std::move(to)) {
    fd_ = socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd_ < 0) return;
    // It sees every test's loopback traffic (ctest -j: state streams at 10 kHz beside it); a
    // default buffer dropped the one datagram wanted once under the whole suite.
    const int bytes = 64 << 20;
    if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) != 0)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes);
    sockaddr_ll sll{};
    sll.sll_family = AF_PACKET;
    sll.sll_protocol = htons(ETH_P_IP);
    sll.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    if (bind(fd_, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0) {
      close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] { loop(); });
  }
  ~LoopbackRecorder() {
    stop();
    if (fd_ >= 0) close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  // The datagrams so far: (destination port, payload).
  std::vector<std::pair<std::uint16_t, std::string>> datagrams() {
    std::lock_guard<std::mutex> lock(m_);
    return datagrams_;
  }

 private:
  void loop() {
    std::vector<unsigned char> buf(70000);
    for (;;) {
      // Once stopped, what is queued still counts: drain it, then end.
      const bool stopping = stop_.load();
      pollfd p{fd_, POLLIN, 0};
      if (poll(&p, 1, stopping ? 0 : 20) <= 0) {
        if (stopping) break;
        continue;
      }
      sockaddr_ll from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
      // Loopback shows each packet twice, going out and coming in: keep the arrivals.
      if (n < 28 || from.sll_pkttype == PACKET_OUTGOING) continue;
      const std::size_t ihl = (buf[0] & 0x0f) * 4u;
      if ((buf[0] >> 4) != 4 || buf[9] != 17 || static_cast<std::size_t>(n) < ihl + 8) continue;
      const std::uint16_t src = static_cast<std::uint16_t>(buf[ihl] << 8 | buf[ihl + 1]);
      const std::uint16_t dst = static_cast<std::uint16_t>(buf[ihl + 2] << 8 | buf[ihl + 3]);
      if (!to_.count(dst) || to_.count(src)) continue;
      std::lock_guard<std::mutex> lock(m_);
      datagrams_.emplace_back(dst, std::string(reinterpret_cast<const char*>(&buf[ihl + 8]),
                                               static_cast<std::size_t>(n) - ihl - 8));
    }
  }
  std::set<std::uint16_t> to_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex m_;
  std::vector<std::pair<std::uint16_t, std::string>> datagrams_;
};

// Sends recorded datagrams again, as recorded, to 127.0.0.1.
std::size_t replay(const std::vector<std::pair<std::uint16_t, std::string>>& datagrams) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  std::size_t sent = 0;
  for (const auto& [port, payload] : datagrams) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (sendto(fd, payload.data(), payload.size(), 0, reinterpret_cast<sockaddr*>(&to),
               sizeof to) == static_cast<ssize_t>(payload.size()))
      ++sent;
  }
  close(fd);
  return sent;
}

TEST(Security, MakePkiKeepsKeysUnlessForcedAndKeepsTheTwoCasApart) {
  const fs::path d = temp_dir("make_pki");
  const std::string make = std::string(SUSPFTC_SOURCE_DIR) + "/scripts/make-pki.sh ";
  ASSERT_EQ(std::system((make + d.string() + " alice:operator > /dev/null").c_str()), 0);
  const std::string key = slurp(d / "identities/operator/key.pem");
  const std::string ca = slurp(d / "identity_ca.key.pem");
  ASSERT_EQ(std::system((make + d.string() + " > /dev/null").c_str()), 0);
  EXPECT_EQ(slurp(d / "identities/operator/key.pem"), key) << "a re-run replaced a key";
  EXPECT_EQ(slurp(d / "identity_ca.key.pem"), ca);
  EXPECT_EQ(slurp(d / "identities/alice/role"), "operator\n");
  EXPECT_NE(slurp(d / "identity_ca.pem"), slurp(d / "permissions_ca.pem"));
  // Every document verifies as ours, for every identity.
  for (const char* id : {"suspd", "operator", "controller", "viewer", "alice"}) {
    EXPECT_NO_THROW(dds::check_security(as(id, d))) << id;
  }
  // The viewer publishes nothing; the operator's grant names the code's topic names.
  EXPECT_EQ(slurp(d / "identities/viewer/permissions.xml").find("<publish>"), std::string::npos);
  EXPECT_NE(slurp(d / "identities/operator/permissions.xml").find("suspftc/fault_command"),
            std::string::npos);
  ASSERT_EQ(std::system((make + "--force " + d.string() + " > /dev/null").c_str()), 0);
  EXPECT_NE(slurp(d / "identities/operator/key.pem"), key) << "--force kept the key";
  EXPECT_NE(std::system((make + d.string() + " bob:admin > /dev/null 2>&1").c_str()), 0)
      << "an unknown role was accepted";
}

TEST(Security, BadSettingsAreClearErrorsNamingTheFileBeforeJoining) {
  const fs::path dir = temp_dir("bad_settings");
  {
    const auto [rc, text] = susp(with("operator", {"status"}, "/nonexistent/pki"), dir);
    EXPECT_EQ(rc, 2) << text;
    EXPECT_NE(text.find("/nonexistent/pki: no such folder"), std::string::npos) << text;
  }
  {
    const auto [rc, text] = susp(with("nobody", {"status"}), dir);
    EXPECT_EQ(rc, 2) << text;
    EXPECT_NE(text.find("--identity nobody: not an identity"), std::string::npos) << text;
    EXPECT_NE(text.find("expected one of: controller, operator"), std::string::npos) << text;
  }
  {
    const auto [rc, text] = susp({"status", "--identity", "operator"}, dir);
    EXPECT_EQ(rc, 2) << text;
    EXPECT_NE(text.find("needs --security DIR"), std::string::npos) << text;
  }
  {
    // A copy of the PKI whose viewer permissions are not a signed document.
    const fs::path copy = dir / "pki";
    fs::copy(pki(), copy, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    std::ofstream(copy / "identities/viewer/permissions.p7s") << "<permissions/>\n";
    const auto [rc, text] = susp(with("viewer", {"status"}, copy), dir);
    EXPECT_EQ(rc, 2) << text;
    EXPECT_NE(text.find((copy / "identities/viewer/permissions.p7s").string() +
                        ": not an S/MIME document"),
              std::string::npos)
        << text;
    fs::remove(copy / "identities/operator/cert.pem");
    const auto [rc2, text2] = susp(with("operator", {"status"}, copy), dir);
    EXPECT_EQ(rc2, 2) << text2;
    EXPECT_NE(text2.find("identities/operator/cert.pem: no such file"), std::string::npos) << text2;
  }
  {
    // suspd the same way, and an identity without suspd's permissions.
    ChildProcess bad(SUSPD_PATH, with("suspd", {"--until", "0.01"}, "/nonexistent/pki"),
                     (dir / "suspd_bad.log").string());
    EXPECT_EQ(bad.wait(20s), 2) << slurp(dir / "suspd_bad.log");
    EXPECT_NE(slurp(dir / "suspd_bad.log").find("no such folder"), std::string::npos);
    ChildProcess wrong(SUSPD_PATH, with("viewer", {"--until", "0.01"}),
                       (dir / "suspd_viewer.log").string());
    EXPECT_EQ(wrong.wait(20s), 2) << slurp(dir / "suspd_viewer.log");
    EXPECT_NE(slurp(dir / "suspd_viewer.log").find("identity 'viewer' may not publish"),
              std::string::npos)
        << slurp(dir / "suspd_viewer.log");
  }
}

TEST(Security, OperatorInjectIsAcknowledgedAsTheOperatorAndActsAtTheAcknowledgedStep) {
  const fs::path dir = temp_dir("operator");
  ChildProcess server(SUSPD_PATH, server_args({"--pace", "realtime"}),
                      (dir / "server.log").string());
  auto watcher = client_as("viewer", "watcher");
  ASSERT_TRUE(watcher.wait_for_status(20s)) << slurp(dir / "server.log");
  ASSERT_TRUE(watcher.wait_for_event_writer(20s));
  const auto [rc, text] =
      susp(with("operator", {"inject", "--sensor", "heave", "--kind", "offset", "--value", "0.25"}),
           dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("(by operator)"), std::string::npos) << text;
  suspftc::testing::expect_heave_offset_from_acked_step(watcher, text, 0.25);
  // Who did it is in the event stream, for every dashboard and log.
  EventReport e;
  bool named = false;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!named && std::chrono::steady_clock::now() < deadline) {
    if (!watcher.take_event(e)) {
      std::this_thread::sleep_for(5ms);
      continue;
    }
    named = e.text.find("fault heave offset") != std::string::npos &&
            e.text.find("(by operator)") != std::string::npos;
  }
  EXPECT_TRUE(named) << "no event named the operator";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
  EXPECT_NE(slurp(dir / "server.log").find("(by operator)"), std::string::npos);
}

TEST(Security, ViewerReadsEverythingButMayNotCreateAnyCommandWriter) {
  const fs::path dir = temp_dir("viewer");
  ChildProcess server(SUSPD_PATH, server_args({"--pace", "realtime", "--publish-rate", "1000"}),
                      (dir / "server.log").string());
  auto watcher = client_as("viewer", "watcher", true, true);
  ASSERT_TRUE(watcher.wait_for_status(20s)) << slurp(dir / "server.log");
  std::uint64_t attempts = 0, refused = 0;
  const std::vector<std::vector<std::string>> commands{
      {"inject", "--sensor", "heave", "--kind", "breakdown"},
      {"clear", "--all"},
      {"mode", "passive"},
      {"pause"},
      {"reset"},
      {"pace", "fast"}};
  for (const auto& c : commands) {
    const auto [rc, text] = susp(with("viewer", c), dir);
    ++attempts;
    if (rc == 3 && text.find("identity 'viewer' may not publish") != std::string::npos) ++refused;
    EXPECT_EQ(rc, 3) << text;
  }
  // susp control: the actuator topic.
  const auto [rc, text] = susp(with("viewer", {"control"}), dir);
  ++attempts;
  if (rc == 3 && text.find("may not publish suspftc/actuator_command") != std::string::npos)
    ++refused;
  EXPECT_EQ(rc, 3) << text;
  // And an attacker's own code with the viewer's credentials: no writer on any command topic.
  dds::Participant p(kDomain, as("viewer"));
  for (const auto* spec : {&dds::kFaultTopic, &dds::kControlTopic, &dds::kActuatorTopic}) {
    ++attempts;
    dds::Topic t(p, *spec);
    try {
      const dds::Writer<suspftc_msg_FaultCommand> w(p, t, dds::TopicKind::kCommand);
      ADD_FAILURE() << "a viewer made a writer on " << spec->name << " (" << w.get() << ")";
    } catch (const dds::NotPermitted&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, attempts);
  const auto [src, stext] = susp(with("viewer", {"status"}), dir);
  EXPECT_EQ(src, 0) << stext;
  const auto st = watcher.wait_for_status(5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->commands_accepted, 0u);
  std::cout << "[attack] viewer: " << attempts << " command attempts, " << st->commands_accepted
            << " accepted\n";
  expect_stream_unaffected(watcher, 2000);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
}

TEST(Security, AnUnauthenticatedParticipantMatchesNoReaderAndCommandsNothing) {
  const fs::path dir = temp_dir("unauthenticated");
  expect_attack_refused(
      "unauthenticated participant", [] { return dds::Participant(kDomain); }, dir);
}

TEST(Security, PermissionsSignedByTheParticipantsOwnCertificateAreRefused) {
  // CVE-2023-24011's layout: with one CA for identities and permissions Cyclone 0.10.2 takes
  // this file; with the two CAs of make-pki.sh the server refuses the participant.
  const fs::path dir = temp_dir("cve");
  const auto props = attacker_props(pki() / "attack/cve", "viewer");
  expect_attack_refused(
      "permissions signed by its own identity certificate",
      [&] { return dds::Participant(kDomain, props); }, dir);
  // The real client with the same folder passes its own checks and finds no server.
  const auto [rc, text] =
      susp(with("viewer", {"--timeout", "3", "pause"}, pki() / "attack/cve"), dir);
  EXPECT_EQ(rc, 4) << text;
}

TEST(Security, WithOneCaForBothTheCveReproducesAndTheServersRoleCheckStillRefuses) {
  // What make-pki.sh's two CAs prevent, shown on a single-CA layout: Cyclone 0.10.2 accepts the
  // viewer's self-signed grant of everything and matches its writers (if this expectation
  // fails, the Cyclone in use is fixed: good news, and this test must change); the server's
  // role check still accepts none of its commands.
  const fs::path dir = temp_dir("single_ca");
  const fs::path a = pki() / "attack/single_ca";
  auto props = attacker_props(a, "viewer");
  for (auto& [name, value] : props) {
    if (name == "dds.sec.access.permissions")
      value = "file:" + (a / "identities/viewer/forged.p7s").string();
  }
  Attacker attacker([&] { return dds::Participant(kDomain, props); }, dir / "attacker.txt", 8s);
  ChildProcess server(SUSPD_PATH,
                      with("suspd",
                           {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                            "realtime", "--publish-rate", "1000"},
                           a),
                      (dir / "server.log").string());
  auto op = client_as("operator", "op", true, true, a);
  ASSERT_TRUE(op.wait_for_status(20s)) << slurp(dir / "server.log");
  const std::string result = attacker.result(30s);
  std::uint64_t sent = 0;
  std::uint32_t matched = 0;
  std::istringstream(result) >> sent >> matched;
  EXPECT_GT(sent, 0u) << result;
  EXPECT_GT(matched, 0u) << "with one CA the forged permissions were refused: " << result;
  const auto barrier = op.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(barrier && barrier->accepted);
  const auto st = status_until(
      op, [](const ServerStatus& s) { return s.commands_accepted >= 1; }, 5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->commands_accepted, 1u) << "an attacker's command was accepted";
  EXPECT_GT(st->commands_rejected, 0u) << "nothing of the attacker's arrived: " << result;
  std::cout << "[attack] one CA, self-signed permissions: " << sent << " commands sent, "
            << st->commands_rejected << " arrived and were refused by role, "
            << (st->commands_accepted - 1) << " accepted\n";
  expect_stream_unaffected(op, 2000);
  EXPECT_NE(slurp(dir / "server.log").find("identity 'viewer' (role viewer) may not send"),
            std::string::npos);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
}

TEST(Security, PermissionsSignedByAnotherCaAreRefused) {
  const fs::path dir = temp_dir("wrong_ca");
  const auto props = attacker_props(pki() / "attack/wrong_ca", "viewer");
  expect_attack_refused(
      "permissions signed by the wrong CA", [&] { return dds::Participant(kDomain, props); }, dir);
}

TEST(Security, AnExpiredCertificateDoesNotEvenMakeAParticipant) {
  const fs::path dir = temp_dir("expired");
  // Our check names it; Cyclone's own refuses it too (an attacker would not run ours).
  const auto [rc, text] = susp(with("expired", {"status"}, pki() / "attack/expired"), dir);
  EXPECT_EQ(rc, 2) << text;
  EXPECT_NE(text.find("expired on"), std::string::npos) << text;
  EXPECT_THROW(dds::Participant(kDomain, attacker_props(pki() / "attack/expired", "expired")),
               dds::DdsError);
  // And a server sees nothing of it: its counters stay at 0.
  ChildProcess server(SUSPD_PATH, server_args({"--pace", "realtime", "--publish-rate", "1000"}),
                      (dir / "server.log").string());
  auto watcher = client_as("viewer", "watcher", true, true);
  ASSERT_TRUE(watcher.wait_for_status(20s));
  const auto [rc2, text2] = susp(with("expired", {"pause"}, pki() / "attack/expired"), dir);
  EXPECT_EQ(rc2, 2) << text2;
  const auto st = watcher.wait_for_status(5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->commands_accepted + st->commands_rejected, 0u);
  std::cout << "[attack] expired certificate: 2 attempts, " << st->commands_accepted
            << " accepted\n";
  expect_stream_unaffected(watcher, 1000);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
}

TEST(Security, MisgrantedPermissionsStillMeetTheServersRoleCheck) {
  // 'rogue' is a viewer whose permissions (signed by the real permissions CA: an operator's
  // mistake) allow every command topic. DDS lets its commands through; the server does not.
  const fs::path dir = temp_dir("misgranted");
  ChildProcess server(SUSPD_PATH,
                      server_args({"--pace", "lockstep", "--set", "controller.mode=external",
                                   "--paused", "--until", "0.05", "--controller-timeout", "0.3"}),
                      (dir / "server.log").string());
  auto op = client_as("operator", "op");
  ASSERT_TRUE(op.wait_for_status(20s)) << slurp(dir / "server.log");
  std::uint64_t attempts = 0;
  for (const std::vector<std::string>& c :
       {std::vector<std::string>{"inject", "--sensor", "heave", "--kind", "breakdown"},
        std::vector<std::string>{"mode", "smc"}}) {
    const auto [rc, text] = susp(with("rogue", c), dir);
    ++attempts;
    EXPECT_EQ(rc, 3) << text;
    EXPECT_NE(text.find("identity 'rogue' (role viewer) may not send"), std::string::npos) << text;
  }
  // As an external controller: every answer is refused, the vehicle falls back to its smc.
  ChildProcess rogue(SUSP_PATH, with("rogue", {"control", "--law", "smc"}),
                     (dir / "rogue.log").string());
  ASSERT_TRUE(state_readers_at_least(op, 2, 20s)) << "the rogue controller never subscribed";
  const auto resumed = op.send(Resume{}, 20s);
  ASSERT_TRUE(resumed && resumed->accepted);
  EXPECT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  const std::string log = slurp(dir / "server.log");
  EXPECT_NE(log.find("identity 'rogue' (role viewer) may not send actuator commands; expected "
                     "role controller"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("falling back to the internal smc"), std::string::npos) << log;
  EXPECT_EQ(log.find("drives vehicle"), std::string::npos) << "the rogue drove: " << log;
  // Accepted: the operator's resume only.
  EXPECT_NE(log.find("commands: 1 accepted"), std::string::npos) << log;
  std::cout << "[attack] misgranted viewer: " << attempts
            << " commands and a controller's answers, 0 accepted\n";
}

// The replay attack, with DDS Security on or (the control run) off: an eavesdropper on the
// host records the datagrams that carry one accepted command to the server, then sends them
// again, three times while the operator's writer is still there and three times after it left.
// How many replayed commands the server accepted in each phase; nullopt: loopback traffic
// could not be recorded (CAP_NET_RAW). Synchronised on acknowledged barrier commands and the
// status's counts, never on time.
struct ReplayOutcome {
  std::size_t datagrams = 0;
  std::uint64_t accepted_live = 0, accepted_later = 0, rejected = 0;
  int rounds = 0;  // rounds of replays after the writer left, up to the first accepted one
};
// from_discovery: the recording starts before the operator's participant exists, so that it
// holds the participant's and its writer's discovery too, not only the command's data.
void replay_attack(bool secure, bool from_discovery, int rounds, const fs::path& dir,
                   std::optional<ReplayOutcome>& out) {
  std::vector<std::string> args{"--pace", "realtime", "--publish-rate", "100"};
  if (!secure) {
    args.insert(args.begin(), {"--scenario", kScenarios + "active.yaml", "--until", "inf"});
    args.insert(args.end(), {"--domain", kDomainArg});
  }
  ChildProcess server(SUSPD_PATH, secure ? server_args(args) : args, (dir / "server.log").string());
  auto client = [&](const std::string& id, bool state, bool best_effort = false) {
    if (secure) return client_as("operator", id, state, best_effort);
    dds::ClientOptions o;
    o.domain = kDomain;
    o.client_id = id;
    o.subscribe_state = state;
    o.best_effort_state = best_effort;
    return dds::ServiceClient(o);
  };
  // One identity per process (see Attacker): the watcher is an operator too.
  auto watcher = client("watcher", false);
  ASSERT_TRUE(watcher.wait_for_status(20s)) << slurp(dir / "server.log");
  const std::set<std::uint16_t> ports = udp_ports_of(server.pid());
  ASSERT_FALSE(ports.empty());
  auto counts = [&](std::uint64_t accepted) {
    return status_until(
        watcher, [=](const ServerStatus& s) { return s.commands_accepted >= accepted; }, 5s);
  };
  ReplayOutcome r;
  std::vector<std::pair<std::uint16_t, std::string>> recorded;
  {
    std::optional<LoopbackRecorder> rec;
    if (from_discovery) rec.emplace(ports);
    auto op = client("op", false);
    // Matched first, so that (without from_discovery) the recording holds the command itself,
    // not the handshake.
    ASSERT_TRUE(op.send(SetFtc{false, std::nullopt, std::nullopt}, 20s));
    if (!rec) rec.emplace(ports);
    if (!rec->ok()) return;  // out stays empty: the caller skips
    const auto on = op.send(SetFtc{true, 0.0, std::nullopt}, 20s);
    ASSERT_TRUE(on && on->accepted);
    ASSERT_TRUE(counts(2));
    rec->stop();
    recorded = rec->datagrams();
    ASSERT_FALSE(recorded.empty())
        << "nothing recorded to the server's " << ports.size() << " UDP ports";
    r.datagrams = recorded.size();
    // While the operator is still there: the same packets again, three times.
    std::size_t sent = 0;
    for (int i = 0; i < 3; ++i) sent += replay(recorded);
    std::size_t bytes = 0;
    for (const auto& d : recorded) bytes += d.second.size();
    std::cout << "[attack] " << (secure ? "secure" : "control run, security off")
              << ": replay to a live writer: " << sent << " datagrams (" << bytes
              << " bytes recorded)\n";
    // The barrier: decided after every datagram sent before it (one reader, in order).
    const auto barrier = op.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
    ASSERT_TRUE(barrier && barrier->accepted);
  }
  // Later, the operator gone: `rounds` rounds of three replays, each closed by a barrier
  // command of another operator (acked, and counted in the status), until one is accepted.
  const auto st0 = counts(3);
  ASSERT_TRUE(st0);
  r.accepted_live = st0->commands_accepted - 3;
  std::size_t sent = 0;
  auto op2 = client("op2", false);
  std::uint64_t expected = st0->commands_accepted;
  std::optional<ServerStatus> st;
  for (int round = 0; round < rounds && r.accepted_later == 0; ++round) {
    for (int i = 0; i < 3; ++i) sent += replay(recorded);
    const auto barrier = op2.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
    ASSERT_TRUE(barrier && barrier->accepted);
    st = counts(++expected);
    ASSERT_TRUE(st);
    r.accepted_later = st->commands_accepted - expected;
    r.rounds = round + 1;
  }
  r.rejected = st->commands_rejected;
  std::cout << "[attack] " << (secure ? "secure" : "control run, security off") << ": replay "
            << recorded.size() << " recorded datagrams x 6 (" << sent
            << " after the writer left): " << r.accepted_live << " accepted while it was there, "
            << r.accepted_later << " after\n";
  auto states = client("states", true, true);
  expect_stream_unaffected(states, 50);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
  out = r;
}

TEST(Security, ARecordedCommandReplayedLaterIsNotAcceptedAgain) {
  std::optional<ReplayOutcome> r;
  replay_attack(true, false, 1, temp_dir("replay"), r);
  if (HasFatalFailure()) return;
  if (!r) GTEST_SKIP() << "recording loopback traffic needs CAP_NET_RAW";
  EXPECT_EQ(r->accepted_live, 0u) << "a replayed command was accepted while its writer was there";
  EXPECT_EQ(r->accepted_later, 0u) << "a replayed command was accepted after its writer left";
  EXPECT_EQ(r->rejected, 0u);
}

void print(const char* what, const ReplayOutcome& r) {
  std::printf("%s: %zu datagrams; %llu accepted live, %llu later (%d rounds), %llu rejected\n",
              what, r.datagrams, static_cast<unsigned long long>(r.accepted_live),
              static_cast<unsigned long long>(r.accepted_later), r.rounds,
              static_cast<unsigned long long>(r.rejected));
}

// The control runs: what the replay does with DDS Security off. The data alone is dropped by
// RTPS itself (its sequence numbers while the writer lives; an unknown writer once it left),
// so the secure test above shows no more than that. Recorded from before the operator's
// participant existed, its discovery included, the replay re-creates the participant and its
// writer once the server has forgotten them, and the recorded commands are accepted again:
// measured within 2-3 rounds (of 20 allowed). With security on, that replay is refused too.
constexpr int kReplayRounds = 20;

TEST(Security, ReplayControlRunsWithoutSecurityTheDataAloneIsDroppedTheWholeTrafficIsAccepted) {
  std::optional<ReplayOutcome> r;
  replay_attack(false, false, kReplayRounds, temp_dir("replay_control"), r);
  if (HasFatalFailure()) return;
  if (!r) GTEST_SKIP() << "recording loopback traffic needs CAP_NET_RAW";
  print("control, data only", *r);
  EXPECT_EQ(r->accepted_live, 0u);
  EXPECT_EQ(r->accepted_later, 0u) << "without security a replayed sample was taken for new";
  r.reset();
  replay_attack(false, true, kReplayRounds, temp_dir("replay_control_disc"), r);
  if (HasFatalFailure()) return;
  ASSERT_TRUE(r);
  print("control, from discovery", *r);
  EXPECT_EQ(r->accepted_live, 0u);
  EXPECT_GE(r->accepted_later, 1u)
      << "without security the replayed participant was never accepted again in " << kReplayRounds
      << " rounds: the control shows no attack for security to stop";
}

TEST(Security, AReplayOfAParticipantsWholeTrafficDiscoveryIncludedIsNotAccepted) {
  std::optional<ReplayOutcome> r;
  replay_attack(true, true, kReplayRounds, temp_dir("replay_disc"), r);
  if (HasFatalFailure()) return;
  if (!r) GTEST_SKIP() << "recording loopback traffic needs CAP_NET_RAW";
  print("secure, from discovery", *r);
  EXPECT_EQ(r->accepted_live, 0u);
  EXPECT_EQ(r->accepted_later, 0u) << "a replayed participant's command was accepted";
  EXPECT_EQ(r->rejected, 0u);
}

TEST(Security, DashRunsAsAViewer) {
  const fs::path dir = temp_dir("dash");
  ChildProcess server(SUSPD_PATH, server_args({"--pace", "realtime", "--publish-rate", "1000"}),
                      (dir / "server.log").string());
  std::string cmd = std::string(SUSP_PATH) + " dash";
  for (const auto& a : with("viewer", {})) cmd += " " + a;
  suspftc::testing::TmuxSession dash("suspsecdash", cmd, dir);
  ASSERT_TRUE(dash.started());
  // The state and the status come on their own topics: wait for both on the screen.
  const std::string screen = dash.wait_for(
      [](const std::string& s) {
        return s.find("ACTUATOR FORCE") != std::string::npos &&
               s.find("mode smc") != std::string::npos;
      },
      20s);
  EXPECT_NE(screen.find("vehicle car1"), std::string::npos) << screen;
  EXPECT_NE(screen.find("mode smc"), std::string::npos) << screen;
  EXPECT_EQ(screen.find("no server"), std::string::npos) << screen;
  dash.send_keys("q");
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0);
}

TEST(Security, ControllerDrivesALockstepRunAsTheInternalControllerWould) {
  const fs::path dir = temp_dir("controller");
  auto op = client_as("operator", "op");
  {
    // The internal controller's run, paused first: a controller may not switch it to
    // external mode, it says so and leaves.
    ChildProcess internal(SUSPD_PATH,
                          server_args({"--pace", "fast", "--paused", "--until", "0.2", "--record",
                                       (dir / "internal.csv").string()}),
                          (dir / "internal.log").string());
    ASSERT_TRUE(op.wait_for_status(20s)) << slurp(dir / "internal.log");
    const auto [rc, text] = susp(with("controller", {"control", "--law", "smc"}), dir);
    EXPECT_EQ(rc, 3) << text;
    EXPECT_NE(text.find("may not switch modes"), std::string::npos) << text;
    const auto resumed = op.send(Resume{}, 20s);
    ASSERT_TRUE(resumed && resumed->accepted);
    ASSERT_EQ(internal.wait(60s), 0) << slurp(dir / "internal.log");
  }
  // External mode from the start (a paused vehicle shows a mode switch in its status only once
  // it steps, and the controller reads the status).
  ChildProcess server(SUSPD_PATH,
                      server_args({"--pace", "lockstep", "--paused", "--set",
                                   "controller.mode=external", "--until", "0.2", "--record",
                                   (dir / "external.csv").string(), "--controller-timeout", "2"}),
                      (dir / "server.log").string());
  ASSERT_TRUE(status_until(
      op, [](const ServerStatus& s) { return s.mode == ControllerMode::kExternal; }, 20s))
      << slurp(dir / "server.log");
  ChildProcess controller(
      SUSP_PATH,
      with("controller", {"control", "--law", "smc", "--scenario", kScenarios + "active.yaml"}),
      (dir / "control.log").string());
  ASSERT_TRUE(state_readers_at_least(op, 2, 20s)) << slurp(dir / "control.log");
  const auto resumed = op.send(Resume{}, 20s);
  ASSERT_TRUE(resumed && resumed->accepted);
  ASSERT_EQ(server.wait(60s), 0) << slurp(dir / "server.log");
  const std::string log = slurp(dir / "server.log");
  EXPECT_NE(log.find("drives vehicle"), std::string::npos) << log;
  EXPECT_EQ(log.find("falling back"), std::string::npos) << log;
  const auto a = lines_of(dir / "internal.csv"), b = lines_of(dir / "external.csv");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 1; i < a.size(); ++i) {
    auto prefix = [](const std::string& l) {
      std::size_t pos = 0;
      for (int f = 0; f < 24; ++f) pos = l.find(',', pos) + 1;
      return l.substr(0, pos);
    };
    ASSERT_EQ(prefix(a[i]), prefix(b[i])) << "row " << i;
  }
}

}  // namespace
}  // namespace suspftc
