// Another vendor's DDS against the real suspd: the Fast DDS client (fastdds_client.cpp, built
// from idl/suspftc.idl by fastddsgen) and suspd (Cyclone DDS) as separate processes over
// loopback. Both directions: Cyclone's state stream read by a Fast DDS reader, every sample of
// it; a Fast DDS writer's commands accepted and acknowledged by suspd, and the injected fault
// seen in the state at the acknowledged step. Domains 216, 217 and 219.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct ClientRun {
  int client_exit = -1;
  std::string out;         // the client's key=value lines
  std::string server_log;  // suspd's
};

// suspd serves car1, paused, realtime at 1 kHz published (every 10th of its 10 kHz samples);
// the client starts the run itself once it is ready (its readers matched and suspd's status
// counts its state reader), so no sample of the counted second is sent before it listens.
ClientRun run_client(int domain, const std::string& name,
                     const std::vector<std::string>& vehicles = {"--vehicle", "car1"},
                     const std::string& vehicle = "car1") {
  const fs::path dir = fs::path(::testing::TempDir()) / ("fastdds_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> args{"--pace", "realtime", "--publish-rate",
                                "1000",   "--paused", "--until",
                                "inf",    "--domain", std::to_string(domain)};
  args.insert(args.end(), vehicles.begin(), vehicles.end());
  ChildProcess server(SUSPD_PATH, args, (dir / "server.log").string());
  // The Fast DDS side gets its loopback profile here, not from ctest's ENVIRONMENT: a second
  // variable there is cut off by gtest_discover_tests' list splitting, and the client then
  // ran with Fast DDS's defaults, which meet Cyclone only where loopback is the sole interface.
  if (!fs::exists(FASTDDS_PROFILES)) {
    ADD_FAILURE() << "the Fast DDS loopback profile is missing: " << FASTDDS_PROFILES;
    return {};
  }
  ::setenv("FASTRTPS_DEFAULT_PROFILES_FILE", FASTDDS_PROFILES, 1);
  ChildProcess client(
      FASTDDS_CLIENT_PATH,
      {"--domain", std::to_string(domain), "--vehicle", vehicle, "--stream-s", "1", "--sensor",
       "heave", "--kind", "offset", "--value", "0.01", "--timeout-s", "30"},
      (dir / "client.out").string());
  ClientRun r;
  // Every wait of the client is bounded by its --timeout-s; this bounds the client itself.
  r.client_exit = client.wait(90s).value_or(-1);
  server.signal(SIGTERM);
  const auto server_exit = server.wait(20s);
  r.out = slurp(dir / "client.out");
  r.server_log = slurp(dir / "server.log");
  EXPECT_EQ(server_exit, 0) << "suspd did not stop cleanly\n" << r.server_log;
  return r;
}

TEST(FastDdsInterop, AFastDdsReaderReceivesEverySampleOfASecondOfCycloneState) {
  const ClientRun r = run_client(216, "reader");
  const std::string all = r.out + "\n--- suspd:\n" + r.server_log;
  ASSERT_NE(r.out.find("ready "), std::string::npos) << "never ready\n" << all;
  // Both command writers were read by suspd before the counted second began.
  EXPECT_EQ(r.out.find("timeout=handshake"), std::string::npos) << all;
  EXPECT_NE(r.out.find("ack command=run_until accepted=1"), std::string::npos) << all;
  // The target: 1000 of 1000 samples of a 1 s reliable stream at 1 kHz, each once, in order.
  EXPECT_NE(r.out.find("stream samples_received=1000 samples_expected=1000 stride_steps=10 "
                       "publish_rate_hz=1000 duplicates=0 off_grid=0 ended=1"),
            std::string::npos)
      << all;
}

TEST(FastDdsInterop, AFastDdsWritersFaultIsAckedAndSeenInTheStateAtTheAckedStep) {
  const ClientRun r = run_client(217, "writer");
  const std::string all = r.out + "\n--- suspd:\n" + r.server_log;
  // The fault starts 10 published samples after the counted second (t = 1.01 s, step 10 100).
  EXPECT_NE(r.out.find("ack command=fault accepted=1 effect_step=10100 effect_time_s=1.010000"),
            std::string::npos)
      << all;
  EXPECT_NE(r.out.find("fault sensor=heave kind=offset state_at_effect_step=received "
                       "faults_at_effect_step=0x04 faults_one_sample_before=0x00"),
            std::string::npos)
      << all;
  EXPECT_NE(r.out.find("result=ok"), std::string::npos) << all;
  EXPECT_EQ(r.client_exit, 0) << all;
}

// Two vehicles in one suspd: the Fast DDS client keys its samples and commands by vehicle_id
// (instances) and writes in car2's partition; car2 runs, takes the fault and shows it, while
// car1, paused, is never commanded (its own summary: no command, no fault). Domain 219.
TEST(FastDdsInterop, AFastDdsClientCommandsOneVehicleOfAFleetByKeyAndPartition) {
  const ClientRun r = run_client(219, "fleet", {"--vehicles", "car1,car2"}, "car2");
  const std::string all = r.out + "\n--- suspd:\n" + r.server_log;
  EXPECT_NE(r.out.find("stream samples_received=1000 samples_expected=1000"), std::string::npos)
      << all;
  EXPECT_NE(r.out.find("faults_at_effect_step=0x04 faults_one_sample_before=0x00"),
            std::string::npos)
      << all;
  EXPECT_NE(r.out.find("result=ok"), std::string::npos) << all;
  EXPECT_EQ(r.client_exit, 0) << all;
  // suspd's summary per vehicle: car2 ran to the client's last run_until (10 120 steps), car1
  // never moved from step 0 and published nothing.
  EXPECT_NE(r.server_log.find("vehicle 'car2': t = 1.0120 s"), std::string::npos) << all;
  EXPECT_NE(r.server_log.find("vehicle 'car1': t = 0.0000 s, real-time factor 0.00 while running, "
                              "overruns 0, 0 states published"),
            std::string::npos)
      << all;
}

}  // namespace
