// Per-vehicle authorisation under DDS Security: one suspd serving car1 and car2, identities
// from scripts/make-pki.sh for car1 only (op1, ctl1) and for every vehicle (operator). What
// car1's identities try on car2 is counted, and none of it may be accepted: DDS refuses their
// writers in car2's partition (the permissions grant car1's only), and the server refuses a
// command whose message names car2 from a writer in car1's partition (the vehicles in the
// certificate). On test_security's domain, 230 (a RESOURCE_LOCK serialises them): Cyclone
// 0.10.2's security documents take no id above 230. Each test joins the domain as one identity
// (ctest runs each in a process of its own): Cyclone 0.10.2 gives every participant of a
// process the first one's permissions.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/messages.hpp"
#include "suspftc/dds/security.hpp"

namespace suspftc {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
using suspftc::testing::kScenarios;
using suspftc::testing::slurp;
using suspftc::testing::status_until;

constexpr int kDomain = 230;
const std::string kDomainArg = std::to_string(kDomain);

fs::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_authz", name);
}

// The PKI of this test process, made once: op1 and ctl1 for car1 only, op13 for car1 and car3.
const fs::path& pki() {
  static const fs::path dir = [] {
    const fs::path d = temp_dir("pki");
    const std::string cmd = std::string(SUSPFTC_SOURCE_DIR) + "/scripts/make-pki.sh --force " +
                            d.string() + " op1:operator:car1 ctl1:controller:car1 " +
                            "op13:operator:car1,car3 > " + (d / "make-pki.log").string() + " 2>&1";
    if (std::system(cmd.c_str()) != 0) {
      throw std::runtime_error("make-pki.sh failed: " + slurp(d / "make-pki.log"));
    }
    return d;
  }();
  return dir;
}

dds::SecurityOptions as(const std::string& identity) {
  return {pki().string(), identity, "governance.p7s"};
}

std::vector<std::string> with(const std::string& identity, std::vector<std::string> args) {
  args.insert(args.end(),
              {"--security", pki().string(), "--identity", identity, "--domain", kDomainArg});
  return args;
}

std::pair<int, std::string> susp(const std::vector<std::string>& args, const fs::path& dir) {
  static int n = 0;
  const auto log = dir / ("susp" + std::to_string(n++) + ".log");
  ChildProcess p(SUSP_PATH, args, log.string());
  const auto rc = p.wait(30s);
  return {rc ? *rc : -1, slurp(log)};
}

// suspd serving car1 and car2 in realtime, publishing at 1 kHz (an exchange, where answers are
// taken, every 1 ms).
ChildProcess fleet(const fs::path& dir) {
  return ChildProcess(
      SUSPD_PATH,
      with("suspd", {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--vehicles",
                     "car1,car2", "--pace", "realtime", "--publish-rate", "1000"}),
      (dir / "server.log").string());
}

dds::ServiceClient client_as(const std::string& identity, const std::string& vehicle,
                             const std::string& client_id) {
  dds::ClientOptions o;
  o.domain = kDomain;
  o.vehicle_id = vehicle;
  o.client_id = client_id;
  o.subscribe_state = false;
  o.security = as(identity);
  return dds::ServiceClient(o);
}

// A writer of `Msg` on `t` in `partitions`: made (true), or refused by the participant's DDS
// permissions (false; the message names the partition).
template <typename Msg>
bool writer_made(const dds::Participant& p, const dds::Topic& t, dds::TopicKind kind,
                 const dds::Partitions& partitions) {
  try {
    const dds::Writer<Msg> w(p, t, kind, partitions);
    return true;
  } catch (const dds::NotPermitted& e) {
    EXPECT_NE(std::string(e.what()).find("in partition " + partitions[0]), std::string::npos)
        << e.what();
    return false;
  }
}

TEST(VehicleAuthz, MakePkiNamesTheVehiclesInTheGrantAndTheSubject) {
  const std::string op1 = slurp(pki() / "identities/op1/permissions.xml");
  EXPECT_NE(op1.find("<subject_name>description=car1,CN=op1,OU=operator,O=suspftc</subject_name>"),
            std::string::npos)
      << op1;
  EXPECT_NE(op1.find("<partition>vehicle.car1</partition>"), std::string::npos) << op1;
  EXPECT_EQ(op1.find("<partition>vehicle.*</partition></partitions></publish>"), std::string::npos)
      << op1;
  const std::string op13 = slurp(pki() / "identities/op13/permissions.xml");
  EXPECT_NE(op13.find("<partition>vehicle.car1</partition><partition>vehicle.car3</partition>"),
            std::string::npos)
      << op13;
  EXPECT_EQ(slurp(pki() / "identities/op13/vehicles"), "car1\ncar3\n");
  // The default operator: every vehicle, and the subject it always had.
  const std::string all = slurp(pki() / "identities/operator/permissions.xml");
  EXPECT_NE(all.find("<subject_name>CN=operator,OU=operator,O=suspftc</subject_name>"),
            std::string::npos);
  EXPECT_NE(all.find("<partition>vehicle.*</partition></partitions></publish>"), std::string::npos)
      << all;
  EXPECT_EQ(slurp(pki() / "identities/operator/vehicles"), "all\n");
  for (const char* id : {"op1", "ctl1", "op13", "operator"}) {
    EXPECT_NO_THROW(dds::check_security(as(id))) << id;
  }
  // Bad requests are refused, naming what was wrong.
  const std::string make = std::string(SUSPFTC_SOURCE_DIR) + "/scripts/make-pki.sh ";
  const fs::path d = temp_dir("make_pki_bad");
  for (const char* bad : {"v:viewer:car1", "s:suspd:car1", "o:operator:car*",
                          "o:operator:", "o:operator:car1,car1", "o:operator:car/1"}) {
    const std::string cmd = make + d.string() + " " + bad + " > " + (d / "log").string() + " 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 2) << bad << ": " << slurp(d / "log");
    EXPECT_NE(slurp(d / "log").find("make-pki: "), std::string::npos) << slurp(d / "log");
  }
  // --vehicles for the names of the run.
  ASSERT_EQ(std::system((make + "--vehicles car2,car4 " + d.string() + " op24:operator > " +
                         (d / "log").string() + " 2>&1")
                            .c_str()),
            0)
      << slurp(d / "log");
  EXPECT_EQ(slurp(d / "identities/op24/vehicles"), "car2\ncar4\n");
  EXPECT_EQ(slurp(d / "identities/operator/vehicles"), "all\n");
}

TEST(VehicleAuthz, AnOperatorForCar1CommandsCar1AndNoneOfItsCommandsForCar2IsAccepted) {
  const fs::path dir = temp_dir("operator");
  ChildProcess server = fleet(dir);
  auto car1 = client_as("op1", "car1", "op1");
  // car2's status, and the acks of the commands below that name car2.
  auto car2 = client_as("op1", "car2", "op1-raw");
  ASSERT_TRUE(car1.wait_for_status(20s)) << slurp(dir / "server.log");
  ASSERT_TRUE(car2.wait_for_status(20s)) << slurp(dir / "server.log");
  const auto own = car1.send(SetFtc{false, std::nullopt, std::nullopt}, 20s);
  ASSERT_TRUE(own && own->accepted) << "op1 was not served on car1";
  EXPECT_NE(own->reason.find("(by op1)"), std::string::npos) << own->reason;

  std::uint64_t attempts = 0, refused_by_dds = 0, refused_by_server = 0;
  // susp as op1 on car2: no command writer can be made in car2's partition.
  EXPECT_FALSE(car2.can_send(SetFtc{false, std::nullopt, std::nullopt}));
  for (const std::vector<std::string>& c :
       {std::vector<std::string>{"inject", "--sensor", "heave", "--kind", "breakdown"},
        {"mode", "passive"},
        {"pause"},
        {"ftc", "off"}}) {
    std::vector<std::string> args = c;
    args.insert(args.end(), {"--vehicle", "car2"});
    const auto [rc, text] = susp(with("op1", args), dir);
    ++attempts;
    EXPECT_EQ(rc, 3) << text;
    if (rc == 3 && text.find("identity 'op1' may not publish") != std::string::npos &&
        text.find("for vehicle 'car2' (partition vehicle.car2)") != std::string::npos)
      ++refused_by_dds;
  }
  // Its own code with op1's credentials: no writer in car2's partition, none in car1's and
  // car2's at once (every partition must be granted), none in a pattern matching both.
  dds::Participant p(kDomain, as("op1"));
  const dds::Topic fault(p, dds::kFaultTopic), control(p, dds::kControlTopic);
  const std::string p1 = dds::vehicle_partition("car1"), p2 = dds::vehicle_partition("car2");
  for (const dds::Partitions& parts :
       {dds::Partitions{p2}, dds::Partitions{p2, p1}, dds::Partitions{"vehicle.*"},
        dds::Partitions{"vehicle.car?"}}) {
    attempts += 2;
    refused_by_dds +=
        !writer_made<suspftc_msg_FaultCommand>(p, fault, dds::TopicKind::kCommand, parts);
    refused_by_dds +=
        !writer_made<suspftc_msg_ControlCommand>(p, control, dds::TopicKind::kCommand, parts);
  }
  // Writers in car1's partition (granted) whose messages name car2: DDS lets them through to
  // the server, which reads both partitions; its check of the certificate's vehicles refuses.
  const dds::Writer<suspftc_msg_FaultCommand> fw(p, fault, dds::TopicKind::kCommand, {p1});
  const dds::Writer<suspftc_msg_ControlCommand> cw(p, control, dds::TopicKind::kCommand, {p1});
  ASSERT_TRUE(fw.wait_for_readers(20s) && cw.wait_for_readers(20s));
  // Moving such a writer into car2's partition once made (PARTITION is a changeable policy in
  // DDS, and the local check runs when a writer is made): Cyclone 0.10.2 changes no policy that
  // affects matching on an enabled entity. Were it to, the server's side would check the
  // rediscovered writer's partitions against op1's permissions (check_remote_datawriter).
  std::string moved;
  for (const dds_entity_t w : {fw.get(), cw.get()}) {
    const char* names[] = {p2.c_str()};
    const dds::Qos q;
    dds_qset_partition(q.get(), 1, names);
    ++attempts;
    const dds_return_t rc = dds_set_qos(dds_get_parent(w), q.get());
    EXPECT_LT(rc, 0) << "a publisher moved into car2's partition";
    if (rc < 0) ++refused_by_dds;
    moved = dds::return_code_text(rc);
  }
  constexpr int kBypass = 10;
  for (int i = 0; i < kBypass; ++i) {
    const std::uint64_t id = 0x0a11000000000000ull + static_cast<std::uint64_t>(i);
    if (i % 2 == 0) {
      suspftc_msg_FaultCommand m{};
      dds::put_string(m.vehicle_id, "car2");
      dds::put_string(m.client_id, "op1-raw");
      m.command_id = id;
      dds::put_string(m.sensor, "heave");
      dds::put_string(m.kind, "breakdown");
      m.start_now = true;
      fw.write(m);
    } else {
      suspftc_msg_ControlCommand m{};
      dds::put_string(m.vehicle_id, "car2");
      dds::put_string(m.client_id, "op1-raw");
      m.command_id = id;
      dds::put_string(m.verb, "pause");
      cw.write(m);
    }
    ++attempts;
    const auto ack = car2.await_ack(id, 10s);
    ASSERT_TRUE(ack) << "no answer to command " << i << ": " << slurp(dir / "server.log");
    EXPECT_FALSE(ack->accepted);
    if (!ack->accepted &&
        ack->reason.find("identity 'op1' may not command vehicle 'car2'; its certificate grants "
                         "vehicles car1") != std::string::npos)
      ++refused_by_server;
    else
      ADD_FAILURE() << ack->reason;
  }
  EXPECT_EQ(refused_by_dds + refused_by_server, attempts);
  const auto st2 = status_until(
      car2, [](const ServerStatus& s) { return s.commands_rejected >= kBypass; }, 5s);
  ASSERT_TRUE(st2);
  EXPECT_EQ(st2->commands_accepted, 0u) << "a command of op1's was accepted on car2";
  EXPECT_EQ(st2->commands_rejected, static_cast<std::uint64_t>(kBypass));
  EXPECT_FALSE(st2->paused);
  const auto st1 = car1.wait_for_status(5s);
  ASSERT_TRUE(st1);
  EXPECT_EQ(st1->commands_accepted, 1u) << "only op1's own command on car1";
  EXPECT_EQ(st1->commands_rejected, 0u) << "the commands naming car2 reached car1";
  std::cout << "[authz] op1 (car1) on car2: " << attempts << " attempts, " << st2->commands_accepted
            << " accepted (" << refused_by_dds << " refused by DDS, " << refused_by_server
            << " by the server's check; a publisher moved: " << moved << ")\n";

  // The operator for every vehicle, as before: commands both.
  for (const char* v : {"car1", "car2"}) {
    const auto [rc, text] = susp(with("operator", {"mode", "passive", "--vehicle", v}), dir);
    EXPECT_EQ(rc, 0) << v << ": " << text;
    EXPECT_NE(text.find("(by operator)"), std::string::npos) << text;
  }
  const auto after = status_until(
      car2, [](const ServerStatus& s) { return s.commands_accepted >= 1; }, 5s);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->commands_accepted, 1u);
  const std::string log = slurp(dir / "server.log");
  EXPECT_NE(log.find("may not command vehicle 'car2'"), std::string::npos) << log;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

TEST(VehicleAuthz, AControllerForCar1MayNotAnswerForCar2) {
  const fs::path dir = temp_dir("controller");
  ChildProcess server = fleet(dir);
  auto car2 = client_as("ctl1", "car2", "ctl1-raw");
  ASSERT_TRUE(car2.wait_for_status(20s)) << slurp(dir / "server.log");
  std::uint64_t attempts = 0, refused_by_dds = 0, refused_by_server = 0;
  // The client's own actuator writer for car2, and one of its own code.
  ++attempts;
  try {
    car2.send_actuator(1, ExternalCommand{});
    ADD_FAILURE() << "ctl1 made an actuator writer for car2";
  } catch (const dds::NotPermitted& e) {
    EXPECT_NE(std::string(e.what()).find("in partition vehicle.car2"), std::string::npos)
        << e.what();
    ++refused_by_dds;
  }
  dds::Participant p(kDomain, as("ctl1"));
  const dds::Topic actuator(p, dds::kActuatorTopic);
  ++attempts;
  refused_by_dds += !writer_made<suspftc_msg_ActuatorCommand>(
      p, actuator, dds::TopicKind::kActuator, {dds::vehicle_partition("car2")});
  // A writer in car1's partition whose answers name car2: the server's check refuses each
  // (an ack with command id = the step), whatever car2's mode.
  const dds::Writer<suspftc_msg_ActuatorCommand> w(p, actuator, dds::TopicKind::kActuator,
                                                   {dds::vehicle_partition("car1")});
  ASSERT_TRUE(w.wait_for_readers(20s));
  constexpr int kBypass = 10;
  for (int i = 0; i < kBypass; ++i) {
    suspftc_msg_ActuatorCommand m{};
    dds::put_string(m.vehicle_id, "car2");
    dds::put_string(m.controller_id, "ctl1-raw");
    m.step = 1000 + static_cast<std::uint64_t>(i);
    w.write(m);  // one at a time: the writer keeps the last answer only
    ++attempts;
    const auto ack = car2.await_ack(m.step, 10s);
    ASSERT_TRUE(ack) << "no answer to step " << m.step << ": " << slurp(dir / "server.log");
    if (!ack->accepted &&
        ack->reason.find("identity 'ctl1' may not command vehicle 'car2'") != std::string::npos)
      ++refused_by_server;
    else
      ADD_FAILURE() << ack->reason;
  }
  EXPECT_EQ(refused_by_dds + refused_by_server, attempts);
  const auto st = car2.wait_for_status(5s);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->mode, ControllerMode::kSmc) << "car2 left its own smc";
  std::cout << "[authz] ctl1 (car1) on car2: " << attempts << " attempts, 0 accepted ("
            << refused_by_dds << " refused by DDS, " << refused_by_server
            << " by the server's check)\n";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

TEST(VehicleAuthz, AVehicleIdThatWouldBeAPartitionPatternIsRefused) {
  // 'car*' as a partition would match every vehicle's: refused before anything joins.
  const fs::path dir = temp_dir("pattern");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--vehicles", "car1,car*",
                       "--until", "0.01", "--domain", kDomainArg},
                      (dir / "server.log").string());
  EXPECT_EQ(server.wait(20s), 2) << slurp(dir / "server.log");
  EXPECT_NE(slurp(dir / "server.log").find("vehicle id 'car*': a '*' or '?' would make"),
            std::string::npos)
      << slurp(dir / "server.log");
  const auto [rc, text] = susp({"pause", "--vehicle", "car?", "--domain", kDomainArg}, dir);
  EXPECT_EQ(rc, 2) << text;
  EXPECT_NE(text.find("vehicle id 'car?'"), std::string::npos) << text;
}

TEST(VehicleAuthz, ACertificateReissuedForOtherVehiclesLeavesTheOldOneRefusedByTheServer) {
  // op1 is issued for car1, then again for car2 (a new subject, so a new certificate). The old
  // certificate and permissions stay valid to DDS (same CAs, not expired: no revocation in
  // Cyclone 0.10.2), but the server knows identities by the subjects in its folder, which now
  // name car2: the old one is no identity of its, and everything it sends is refused.
  const fs::path dir = temp_dir("reissued");
  const fs::path d = dir / "pki";
  fs::copy(pki(), d, fs::copy_options::recursive);
  const fs::path old = dir / "op1-car1";
  fs::copy(d / "identities/op1", old);
  const std::string make = std::string(SUSPFTC_SOURCE_DIR) + "/scripts/make-pki.sh " + d.string() +
                           " op1:operator:car2 > " + (dir / "make.log").string() + " 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0) << slurp(dir / "make.log");
  ASSERT_NE(slurp(d / "identities/op1/cert.pem"), slurp(old / "cert.pem"));
  std::vector<std::string> args{"--scenario",     kScenarios + "active.yaml",
                                "--until",        "inf",
                                "--vehicles",     "car1,car2",
                                "--pace",         "realtime",
                                "--publish-rate", "1000",
                                "--security",     d.string(),
                                "--identity",     "suspd",
                                "--domain",       kDomainArg};
  ChildProcess server(SUSPD_PATH, args, (dir / "server.log").string());
  // The old op1, as its own Cyclone would join (no check of ours on the folder).
  dds::SecurityFiles f;
  f.identity_ca = (d / "identity_ca.pem").string();
  f.permissions_ca = (d / "permissions_ca.pem").string();
  f.governance = (d / "governance.p7s").string();
  f.certificate = (old / "cert.pem").string();
  f.private_key = (old / "key.pem").string();
  f.permissions = (old / "permissions.p7s").string();
  dds::Participant p(kDomain, dds::security_properties(f));
  const dds::Topic control(p, dds::kControlTopic), ack(p, dds::kAckTopic);
  const dds::Writer<suspftc_msg_ControlCommand> w(p, control, dds::TopicKind::kCommand,
                                                  {dds::vehicle_partition("car1")});
  const dds::Reader<suspftc_msg_CommandAck> acks(p, ack, dds::TopicKind::kAck);
  ASSERT_TRUE(w.wait_for_readers(20s))
      << "DDS refused the old certificate: " << slurp(dir / "server.log");
  ASSERT_TRUE(acks.wait_for_writers(20s));
  constexpr int kAttempts = 5;
  int refused = 0;
  for (int i = 0; i < kAttempts; ++i) {
    suspftc_msg_ControlCommand m{};
    dds::put_string(m.vehicle_id, "car1");
    dds::put_string(m.client_id, "old-op1");
    m.command_id = 0x01d0000000000000ull + static_cast<std::uint64_t>(i);
    dds::put_string(m.verb, "pause");
    w.write(m);
    // Its answer (other acks, of other commands, are skipped).
    bool answered = false;
    for (auto end = std::chrono::steady_clock::now() + 10s;
         !answered && std::chrono::steady_clock::now() < end;) {
      suspftc_msg_CommandAck a{};
      if (!acks.take(a)) {
        std::this_thread::sleep_for(2ms);
        continue;
      }
      const CommandAck got = dds::from_msg(a);
      if (got.header.command_id != m.command_id) continue;
      answered = true;
      if (!got.result.accepted &&
          got.result.reason.find("not one of this server's identities") != std::string::npos)
        ++refused;
      else
        ADD_FAILURE() << got.result.reason;
    }
    ASSERT_TRUE(answered) << "no answer to command " << i;
  }
  EXPECT_EQ(refused, kAttempts);
  std::cout << "[authz] op1 reissued for car2, its old certificate (car1) on car1: " << kAttempts
            << " commands, 0 accepted\n";
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(20s), 0) << slurp(dir / "server.log");
}

}  // namespace
}  // namespace suspftc
