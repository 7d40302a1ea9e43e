// Service benchmarks over loopback DDS, with the real daemon as a separate process:
//   ./build/tests/bench/bench_service [--seconds 60] [--only
//   realtime|lockstep|control|load|ddsperf]
//                                     [--realtime-priority N]  (suspd's, in realtime and load)
// Prints:
//   realtime: pacing with the state published at 1 kHz for N s: overruns, p50/p99/max of
//      the period a subscriber sees (target: p99 within 200 us of the period, no overrun),
//      the daemon-side lateness of the published samples (suspd's own summary line), and the
//      daemon's resident memory;
//   lockstep: round trip (state out, command back) with a trivial controller: steps/s
//      (target >= 10,000, i.e. within ~3x of ddsperf's round trip);
//   control: susp control --law smc in lockstep on the active car: steps/s;
//   load: 20 reliable recorders (susp record processes) on one daemon at 1 kHz for 10 s: the
//      recorders' completeness, the daemon's overruns and the period a 21st subscriber sees;
//   ddsperf: ping/pong on the same machine and config, for comparison.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "../integration/process.hpp"
#include "suspftc/dds/client.hpp"

using namespace suspftc;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using suspftc::testing::ChildProcess;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// The line of a log that contains `text`, or "" (suspd's summary lines).
std::string line_with(const std::string& path, const std::string& text) {
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.find(text) != std::string::npos) return line;
  }
  return "";
}

// Waits until the server's state writer matched n readers (its status says so).
bool readers_matched(dds::ServiceClient& c, std::uint32_t n, std::chrono::seconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (const auto st = c.poll_status(); st && st->state_readers >= n) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0;
  std::string only;
  std::string rt_priority;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--seconds") seconds = std::atof(argv[i + 1]);
    if (std::string(argv[i]) == "--only") only = argv[i + 1];
    if (std::string(argv[i]) == "--realtime-priority") rt_priority = argv[i + 1];
  }
  // suspd's arguments for a realtime daemon: the pacing, plus the loop's priority if asked.
  auto realtime_args = [&](std::vector<std::string> args) {
    if (!rt_priority.empty()) {
      args.push_back("--realtime-priority");
      args.push_back(rt_priority);
    }
    return args;
  };
  auto want = [&](const char* section) { return only.empty() || only == section; };
  if (!std::getenv("CYCLONEDDS_URI")) {
    setenv("CYCLONEDDS_URI", "file://" SUSPFTC_SOURCE_DIR "/scripts/dds-loopback.xml", 1);
  }
  const std::string scenarios = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";
  const std::string log_dir = std::filesystem::temp_directory_path() / "suspftc_bench";
  std::filesystem::create_directories(log_dir);

  // Realtime at 1 kHz publishing (10 kHz simulation, every 10th sample published).
  if (want("realtime")) {
    const int domain = 150;
    ChildProcess server(
        SUSPD_PATH,
        realtime_args({"--scenario", scenarios + "active.yaml", "--pace", "realtime",
                       "--publish-rate", "1000", "--paused", "--domain", std::to_string(domain)}),
        log_dir + "/realtime.log");
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench";
    dds::ServiceClient client(o);
    if (!client.wait_for_status(10s) || !readers_matched(client, 1, 10s) ||
        !client.send(Resume{}, 5s)) {
      std::cerr << "no server\n";
      return 4;
    }
    std::vector<double> gaps_us;
    std::uint64_t last_step = 0, gaps_in_steps = 0, received = 0;
    Clock::time_point last;
    StateSample st;
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    long rss_early = -1;
    while (Clock::now() < end && client.wait_state(st, 2s)) {
      const auto now = Clock::now();
      if (received > 0) {
        gaps_us.push_back(std::chrono::duration<double, std::micro>(now - last).count());
        if (st.sample.step != last_step + 10) ++gaps_in_steps;
      }
      if (received == 1000) rss_early = rss_kib(server.pid());
      last = now;
      last_step = st.sample.step;
      ++received;
    }
    const auto status = client.poll_status();
    const long rss = rss_kib(server.pid());
    server.signal(SIGTERM);
    server.wait(10s);
    std::printf(
        "realtime, publish 1 kHz, %.0f s: %llu samples, step gaps %llu, overruns %llu (> 1 publish "
        "period late), late samples %llu of %llu published\n",
        seconds, static_cast<unsigned long long>(received),
        static_cast<unsigned long long>(gaps_in_steps),
        static_cast<unsigned long long>(status ? status->overruns : 0),
        static_cast<unsigned long long>(status ? status->late_samples : 0),
        static_cast<unsigned long long>(status ? status->step / 10 : 0));
    std::printf(
        "  period seen by the subscriber: p50 %.1f us, p99 %.1f us, max %.1f us (nominal 1000 "
        "us)\n",
        percentile(gaps_us, 0.5), percentile(gaps_us, 0.99), percentile(gaps_us, 1.0));
    std::printf("  daemon resident memory: %ld KiB after 1 s, %ld KiB at the end\n", rss_early,
                rss);
    const std::string late = line_with(log_dir + "/realtime.log", "lateness of published samples");
    std::printf("  daemon-side %s\n", late.empty() ? "lateness: (not in suspd's log)"
                                                   : late.substr(late.find("lateness")).c_str());
  }

  // Lockstep round trip with a trivial controller (constant zero valve inputs).
  if (want("lockstep")) {
    const int domain = 151;
    ChildProcess server(SUSPD_PATH,
                        {"--scenario", scenarios + "passive.yaml", "--pace", "lockstep", "--set",
                         "controller.mode=external", "--paused", "--controller-timeout", "5",
                         "--domain", std::to_string(domain)},
                        log_dir + "/lockstep.log");
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench-controller";
    dds::ServiceClient client(o);
    if (!client.wait_for_status(10s) || !client.wait_for_actuator_reader(5s) ||
        !readers_matched(client, 1, 10s) || !client.send(Resume{}, 5s)) {
      std::cerr << "no server\n";
      return 4;
    }
    const ExternalCommand closed;  // valve level, zero inputs
    StateSample st;
    std::uint64_t steps = 0;
    const auto start = Clock::now();
    const auto end = start + std::chrono::duration<double>(std::min(seconds, 10.0));
    while (Clock::now() < end && client.wait_state(st, 2s)) {
      client.send_actuator(st.sample.step, closed);
      ++steps;
    }
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    const auto status = client.poll_status();
    server.signal(SIGTERM);
    server.wait(10s);
    std::printf(
        "lockstep, trivial controller: %llu steps in %.2f s = %.0f steps/s (%.1f us per round "
        "trip), "
        "fallbacks %llu\n",
        static_cast<unsigned long long>(steps), wall, static_cast<double>(steps) / wall,
        1e6 * wall / static_cast<double>(steps),
        static_cast<unsigned long long>(status ? status->controller_fallbacks : 0));
  }

  // susp control --law smc in lockstep on the active car (the cascade runs in the client,
  // the server integrates with CVODE at every sample).
  if (want("control")) {
    const int domain = 153;
    ChildProcess server(SUSPD_PATH,
                        {"--scenario", scenarios + "active.yaml", "--pace", "lockstep", "--set",
                         "controller.mode=external", "--paused", "--until", "2",
                         "--controller-timeout", "5", "--domain", std::to_string(domain)},
                        log_dir + "/control.log");
    ChildProcess controller(SUSP_PATH,
                            {"--domain", std::to_string(domain), "control", "--law", "smc",
                             "--scenario", scenarios + "active.yaml"},
                            log_dir + "/susp_control.log");
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench-starter";
    o.subscribe_state = false;
    dds::ServiceClient client(o);
    if (!client.wait_for_status(10s)) {
      std::cerr << "no server\n";
      return 4;
    }
    readers_matched(client, 1, 10s);  // the controller subscribed
    client.send(Resume{}, 5s);
    const auto start = Clock::now();
    server.wait(120s);
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf(
        "lockstep, susp control --law smc on the active car: 20000 steps in %.2f s = %.0f "
        "steps/s\n",
        wall, 20000.0 / wall);
  }

  // Load: 20 reliable recorders (susp record, separate processes) on one daemon publishing
  // at 1 kHz for 10 s of realtime: the daemon's pacing and the recorders' completeness.
  if (want("load")) {
    const int domain = 154, n = 20;
    ChildProcess server(SUSPD_PATH,
                        realtime_args({"--scenario", scenarios + "active.yaml", "--pace",
                                       "realtime", "--publish-rate", "1000", "--paused", "--until",
                                       "11", "--domain", std::to_string(domain)}),
                        log_dir + "/load.log");
    std::vector<std::unique_ptr<ChildProcess>> recorders;
    for (int i = 0; i < n; ++i) {
      recorders.push_back(std::make_unique<ChildProcess>(
          SUSP_PATH,
          std::vector<std::string>{"--domain", std::to_string(domain), "--timeout", "20", "record",
                                   "--out", log_dir + "/load" + std::to_string(i) + ".csv", "--for",
                                   "10"},
          log_dir + "/load" + std::to_string(i) + ".log"));
    }
    // This client is a 21st reliable subscriber: it measures the period it sees.
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench-load";
    dds::ServiceClient client(o);
    if (!client.wait_for_status(20s)) {
      std::cerr << "no server\n";
      return 4;
    }
    readers_matched(client, n + 1, 30s);  // every recorder subscribed, and this client
    client.send(Resume{}, 5s);
    std::vector<double> gaps_us;
    std::uint64_t received = 0, step_gaps = 0, last_step = 0;
    Clock::time_point last;
    StateSample st;
    while (client.wait_state(st, 3s)) {
      const auto now = Clock::now();
      if (received > 0) {
        gaps_us.push_back(std::chrono::duration<double, std::micro>(now - last).count());
        if (st.sample.step != last_step + 10) ++step_gaps;
      }
      last = now;
      last_step = st.sample.step;
      ++received;
      if (st.sample.t_s >= 10.0) break;
    }
    const auto status = client.poll_status();
    int complete = 0;
    long rows_min = 1L << 40, rows_max = 0;
    for (int i = 0; i < n; ++i) {
      recorders[static_cast<std::size_t>(i)]->wait(60s);
      std::ifstream in(log_dir + "/load" + std::to_string(i) + ".csv");
      long rows = 0;
      bool no_gap = false;
      for (std::string line; std::getline(in, line);) {
        if (line == "# gaps: none") no_gap = true;
        if (!line.empty() && line[0] != '#' && line[0] != 's') ++rows;
      }
      rows_min = std::min(rows_min, rows);
      rows_max = std::max(rows_max, rows);
      if (no_gap && rows == 10000) ++complete;
    }
    server.wait(30s);
    std::printf(
        "load, %d reliable recorders at 1 kHz for 10 s: %d complete (10000 rows, no gap), rows "
        "%ld..%ld\n",
        n, complete, rows_min, rows_max);
    std::printf(
        "  daemon: overruns %llu, late samples %llu of %llu published; a 21st subscriber saw "
        "%llu samples, step gaps %llu, period p50 %.1f us, p99 %.1f us, max %.1f us\n",
        static_cast<unsigned long long>(status ? status->overruns : 0),
        static_cast<unsigned long long>(status ? status->late_samples : 0),
        static_cast<unsigned long long>(status ? status->step / 10 : 0),
        static_cast<unsigned long long>(received), static_cast<unsigned long long>(step_gaps),
        percentile(gaps_us, 0.5), percentile(gaps_us, 0.99), percentile(gaps_us, 1.0));
  }

  // ddsperf ping/pong beside them, same config.
  if (want("ddsperf")) {
    const std::string pong_log = log_dir + "/pong.txt", ping_log = log_dir + "/ping.txt";
    ChildProcess pong("/usr/bin/ddsperf", {"-D", "6", "-i", "152", "pong"}, pong_log);
    std::this_thread::sleep_for(300ms);
    ChildProcess ping("/usr/bin/ddsperf", {"-D", "5", "-i", "152", "ping"}, ping_log);
    ping.wait(20s);
    pong.wait(20s);
    std::ifstream in(ping_log);
    std::string last;
    for (std::string line; std::getline(in, line);) {
      if (line.find(" mean ") != std::string::npos) last = line;
    }
    std::printf("ddsperf ping/pong (reliable, one-way latency, last 1 s): %s\n", last.c_str());
  }
  return 0;
}
