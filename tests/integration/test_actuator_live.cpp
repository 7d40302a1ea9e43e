// Actuator faults through the live path: the real suspd and the real susp over
// loopback DDS. An actuator fault injected with susp is acknowledged with its step of effect,
// and the state stream shows it acting at exactly that step (the failed corner's force gone,
// the supervisor reallocating, the corner no longer commanded) and not one step before; a
// clear ends it at its acknowledged step; bad requests are refused with their reasons; and
// susp record writes the server's own record of an actuator-fault run byte for byte.
// Domains 220-229 belong to these tests.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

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
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;

const std::string kFaultScenarios = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/faults/";

std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_act", name);
}

std::pair<int, std::string> susp(const std::vector<std::string>& args,
                                 const std::filesystem::path& dir) {
  static int n = 0;
  const auto log = dir / ("susp" + std::to_string(n++) + ".log");
  ChildProcess p(SUSP_PATH, args, log.string());
  const auto rc = p.wait(20s);
  return {rc ? *rc : -1, slurp(log)};
}

std::vector<std::string> on(int domain, std::vector<std::string> args) {
  args.insert(args.end(), {"--domain", std::to_string(domain)});
  return args;
}

// "accepted: ... (takes effect at t = T s, step K)" -> K.
std::uint64_t effect_step(const std::string& text) {
  const auto at = text.rfind("step ");
  return at == std::string::npos ? 0 : std::stoull(text.substr(at + 5));
}

constexpr int kRr = 2;
constexpr std::uint8_t kBypassBit = 1u << static_cast<int>(ActuatorFaultKind::kBypass);

TEST(ActuatorLive, InjectIsAcknowledgedAndActsAtTheAcknowledgedStepThenClearEndsIt) {
  const int domain = 220;
  const auto dir = temp_dir("inject");
  // The paper's active car with fault tolerance on, paused until the watcher subscribed.
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--set", "ftc.enabled=true",
       "--pace", "fast", "--paused", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "watcher";
  dds::ServiceClient watcher(o);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  ASSERT_TRUE(state_readers_at_least(watcher, 1, 10s)) << "the watcher never subscribed";

  // Bad requests first: a corner that does not exist (usage, 2), a kind that needs a value
  // (the server's reason, 3), a sensor fault's field (usage, 2).
  auto [rc, text] = susp(on(domain, {"inject", "--actuator", "rx", "--kind", "bypass"}), dir);
  EXPECT_EQ(rc, 2) << text;
  EXPECT_NE(text.find("susp: --actuator: 'rx' is not an actuator corner; expected one of: fr, fl, "
                      "rr, rl"),
            std::string::npos)
      << text;
  std::tie(rc, text) = susp(on(domain, {"inject", "--actuator", "rr", "--kind", "leakage"}), dir);
  EXPECT_EQ(rc, 3) << text;
  EXPECT_NE(text.find("fault.value = (none): required for kind leakage"), std::string::npos)
      << text;
  std::tie(rc, text) = susp(
      on(domain, {"inject", "--actuator", "rr", "--kind", "supply_loss", "--value", "2"}), dir);
  EXPECT_EQ(rc, 3) << text;
  EXPECT_NE(text.find("fault.value = 2: expected the fraction of the supply pressure left"),
            std::string::npos)
      << text;
  std::tie(rc, text) =
      susp(on(domain, {"inject", "--actuator", "rr", "--kind", "bypass", "--sigma", "1"}), dir);
  EXPECT_EQ(rc, 2) << text;

  // The fault at 0.3 s, while the vehicle is paused at t = 0: acknowledged with its step.
  std::tie(rc, text) =
      susp(on(domain, {"inject", "--actuator", "rr", "--kind", "bypass", "--at", "0.3"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("accepted: fault actuator_rr bypass from t = 0.3000 s"), std::string::npos)
      << text;
  const std::uint64_t k = effect_step(text);
  ASSERT_EQ(k, 3000u) << text;
  ASSERT_EQ(susp(on(domain, {"run-until", "0.35"}), dir).first, 0);

  // The state writer is keep-last: a watcher that falls behind may lose samples, k - 1 and k
  // among them. Each sample carries its own step and fault bits: every one that arrives
  // before k is healthy, every one from k on (to k + 10) bypassed and reallocated, and some of
  // each arrive.
  StateSample in;
  const Sample& st = in.sample;
  int before = 0, after = 0, early = 0, missing = 0;
  while (watcher.wait_state(in, 10s) && st.step <= k + 10) {
    if (st.step < k) {
      ++before;
      // The sample's own bits: no fault and no reallocation yet; the sample just before k,
      // when it arrives, also shows the healthy actuator at work.
      early += st.actuator_faults[kRr] != 0 || st.ftc.actuators_reallocated != 0;
      if (st.step == k - 1) {
        early += !(st.actuator_force_n[kRr] != 0.0 && st.servo_input_m[kRr] != 0.0 &&
                   st.ftc.action == FtcAction::kNominal);
      }
    } else {
      ++after;
      missing += !(st.actuator_faults[kRr] == kBypassBit && st.actuator_force_n[kRr] == 0.0 &&
                   st.ftc.actuators_reallocated == (1u << kRr) &&
                   st.ftc.action == FtcAction::kReallocated && st.desired_force_n[kRr] == 0.0 &&
                   st.servo_input_m[kRr] == 0.0 && st.desired_force_n[0] != 0.0);
    }
  }
  EXPECT_GT(before, 0) << "no sample before the acknowledged step " << k << " arrived";
  EXPECT_EQ(early, 0) << "the fault acted before its acknowledged step";
  EXPECT_GT(after, 0) << "no sample from the acknowledged step " << k << " arrived";
  EXPECT_EQ(missing, 0) << "the fault or the reallocation was not in the stream from step " << k;

  const auto paused = status_until(
      watcher, [](const ServerStatus& s) { return s.paused && s.step >= 3500; }, 20s);
  ASSERT_TRUE(paused);
  EXPECT_EQ(paused->actuator_faults[kRr], kBypassBit);
  EXPECT_EQ(paused->ftc_action, FtcAction::kReallocated);
  std::tie(rc, text) = susp(on(domain, {"status"}), dir);
  EXPECT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("faults: actuator_rr:bypass"), std::string::npos) << text;
  EXPECT_NE(text.find("reallocated"), std::string::npos) << text;

  // Clear it: it ends at the acknowledged step.
  std::tie(rc, text) = susp(on(domain, {"clear", "--actuator", "rr"}), dir);
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("cleared faults on actuator_rr"), std::string::npos) << text;
  const std::uint64_t k2 = effect_step(text);
  ASSERT_EQ(k2, 3500u) << text;
  ASSERT_EQ(susp(on(domain, {"step", "5"}), dir).first, 0);
  int from_k2 = 0, still = 0;
  while (watcher.wait_state(in, 10s) && st.step < k2 + 4) {
    if (st.step < k2) continue;
    ++from_k2;
    still += !(st.actuator_faults[kRr] == 0 && st.ftc.action == FtcAction::kNominal);
  }
  EXPECT_GT(from_k2, 0) << "no sample from the acknowledged step " << k2 << " arrived";
  EXPECT_EQ(still, 0) << "the fault did not end at the acknowledged step " << k2;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0) << slurp(dir / "server.log");
}

TEST(ActuatorLive, RecordOfABypassWithReallocationIsTheServersOwnByteForByte) {
  const int domain = 221;
  const auto dir = temp_dir("record");
  const auto own = dir / "server.csv", rec = dir / "rec.csv";
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kFaultScenarios + "actuator-bypass.yaml", "--pace", "fast", "--until", "0.6",
       "--paused", "--record", own.string(), "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  ChildProcess recorder(SUSP_PATH, on(domain, {"--timeout", "1", "record", "--out", rec.string()}),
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
  const std::string a = slurp(own), b = slurp(rec);
  EXPECT_TRUE(b == a + "# gaps: none\n")
      << "susp record and suspd --record differ (" << a.size() << " and " << b.size() << ")";
  // Row 5001 is t = 0.5 s: the fault and the reallocation in the faults and ftc columns.
  const auto lines = lines_of(own);
  ASSERT_GT(lines.size(), 5002u);
  EXPECT_NE(lines[5000].find(",none,nominal,"), std::string::npos) << lines[5000];
  EXPECT_NE(lines[5001].find(",actuator_rr:bypass,actuator_rr->reallocated,"), std::string::npos)
      << lines[5001];
  EXPECT_NE(slurp(dir / "server.log").find("fault started: actuator_rr bypass"), std::string::npos);
}

}  // namespace
}  // namespace suspftc
