// Load over loopback DDS with the real processes: 20 reliable recorders on one realtime
// daemon lose nothing. Its own executable, run alone (RUN_SERIAL): 21 processes at once would
// starve whatever other test ctest ran beside it.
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
using suspftc::testing::lines_of;
using suspftc::testing::slurp;

TEST(Load, TwentyReliableRecordersOnOneRealtimeDaemonLoseNothing) {
  // The load case's correctness half (its timing is bench_service --only load): 20 recorder
  // processes on one daemon publishing at 1 kHz; every one gets every sample.
  const int domain = 145, n = 20;
  const auto dir = suspftc::testing::temp_dir("suspftc_load", "recorders");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--pace", "realtime", "--publish-rate", "1000",
       "--paused", "--until", "2.5", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  std::vector<std::unique_ptr<ChildProcess>> recorders;
  for (int i = 0; i < n; ++i) {
    const std::string name = "rec" + std::to_string(i);
    recorders.push_back(std::make_unique<ChildProcess>(
        SUSP_PATH,
        std::vector<std::string>{"--domain", std::to_string(domain), "--timeout", "20", "record",
                                 "--out", (dir / (name + ".csv")).string(), "--for", "2"},
        (dir / (name + ".log")).string()));
  }
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = "load-starter";
  o.subscribe_state = false;
  dds::ServiceClient c(o);
  ASSERT_TRUE(c.wait_for_status(20s));
  // Every recorder subscribed: the server's state writer matched all 20 readers.
  ASSERT_TRUE(suspftc::testing::state_readers_at_least(c, n, 60s))
      << "not every recorder subscribed: "
      << (c.poll_status() ? c.poll_status()->state_readers : 0u);
  ASSERT_TRUE(c.send(Resume{}, 5s));
  for (int i = 0; i < n; ++i) {
    const std::string name = "rec" + std::to_string(i);
    ASSERT_EQ(recorders[static_cast<std::size_t>(i)]->wait(60s), 0) << slurp(dir / (name + ".log"));
    const auto lines = lines_of(dir / (name + ".csv"));
    ASSERT_FALSE(lines.empty()) << name;
    std::size_t rows = 0;
    std::int64_t prev = -10;
    bool consecutive = true;
    for (const auto& l : lines) {
      if (l.empty() || l[0] == '#' || l[0] == 's') continue;  // comments, the header
      const std::int64_t step = std::stoll(l.substr(0, l.find(',')));
      consecutive = consecutive && step == prev + 10;
      prev = step;
      ++rows;
    }
    EXPECT_EQ(rows, 2000u) << name;
    EXPECT_TRUE(consecutive) << name << ": a row missing or duplicated";
    EXPECT_EQ(lines.back(), "# gaps: none") << name;
  }
  EXPECT_EQ(server.wait(30s), 0) << slurp(dir / "server.log");
}

}  // namespace
}  // namespace suspftc
