// Service benchmarks over loopback DDS, with the real daemon as a separate process:
//   ./build/tests/bench/bench_service [--seconds 60] [--only
//   realtime|lockstep|control|load|ddsperf|watchdog|watchdog-kills|watchdog-false|security|
//   fleet|fleet-lockstep]  (the fleet sections only when asked; --seconds is each fleet
//   run's length)
//                                     [--realtime-priority N]  (suspd's, in realtime and load)
//                                     [--kills 20] [--minutes 10] [--watchdog-periods N]
//                                     [--with-load]  (watchdog-false: the 20 recorders too)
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
//   ddsperf: ping/pong on the same machine and config, for comparison;
//   security: DDS Security off / authentication and access control / signed / encrypted, side
//     by side: join time to the first ack, lockstep steps/s, realtime subscriber period;
//   watchdog (= watchdog-kills, then watchdog-false):
//     watchdog-kills: a `susp control --level force` SIGKILLed --kills times under realtime
//       pacing (1 kHz publishing) and as many times in lockstep: the distribution of (fallback
//       sample - last answered sample), in publish periods and ms (realtime), in steps
//       (lockstep), and the wall time from the kill to the event;
//     watchdog-false: --minutes of healthy realtime external control at 1 kHz (optionally
//       with the 20 recorders): spurious fallbacks (a controller that loses the vehicle is
//       restarted and the run goes on), the load average before and after.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../integration/process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/util/sample_time.hpp"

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

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

// "controller 'X' silent since step J (...); internal smc from step K (...)": J and K.
bool parse_trip(const std::string& text, unsigned long long& j, unsigned long long& k) {
  const auto at = text.find("; internal smc from step ");
  return at != std::string::npos &&
         std::sscanf(text.c_str(), "controller '%*[^']' silent since step %llu", &j) == 1 &&
         std::sscanf(text.c_str() + at, "; internal smc from step %llu", &k) == 1;
}

// min / p50 / p90 / max of a list, and how often each value came.
std::string distribution(std::vector<double> v, const char* unit) {
  if (v.empty()) return "(none)";
  std::sort(v.begin(), v.end());
  std::string counts;
  for (std::size_t i = 0; i < v.size();) {
    std::size_t j = i;
    while (j < v.size() && v[j] == v[i]) ++j;
    counts += fmt::format("{}{:g}: {}", counts.empty() ? "" : ", ", v[i], j - i);
    i = j;
  }
  return fmt::format("min {:g}, p50 {:g}, p90 {:g}, max {:g} {} (n = {}; {})", v.front(),
                     percentile(v, 0.5), percentile(v, 0.9), v.back(), unit, v.size(), counts);
}

// The process's CPU time so far (user + system) [s], from /proc/PID/stat.
double cpu_s(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1.0;
  std::istringstream rest(text.substr(close + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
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
  int kills = 20;
  double minutes = 10.0;
  std::string watchdog_periods;  // empty: the scenario's default
  bool with_load = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--with-load") with_load = true;
  }
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--kills") kills = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--minutes") minutes = std::atof(argv[i + 1]);
    if (std::string(argv[i]) == "--watchdog-periods") watchdog_periods = argv[i + 1];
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
  auto want = [&](const char* section) {
    const std::string sec = section;
    return only.empty() || only == sec || (only == "watchdog" && sec.rfind("watchdog-", 0) == 0);
  };
  auto watchdog_set = [&](std::vector<std::string> args) {
    if (!watchdog_periods.empty()) {
      args.push_back("--set");
      args.push_back("controller.watchdog_periods=" + watchdog_periods);
    }
    return args;
  };
  if (!std::getenv("CYCLONEDDS_URI")) {
    setenv("CYCLONEDDS_URI", "file://" SUSPFTC_SOURCE_DIR "/scripts/dds-loopback.xml", 1);
  }
  const std::string scenarios = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";
  const std::string log_dir = std::filesystem::temp_directory_path() / "suspftc_bench";
  std::filesystem::create_directories(log_dir);

  // A fleet in one daemon (suspd --vehicles N), realtime at 100 Hz and at 1 kHz publishing,
  // for --seconds: the worst vehicle's real-time factor, the overruns against the published
  // samples, the daemon's CPU (cores) and resident memory. N grows until it fails twice
  // (RTF < 0.99 or overruns > 0.1 %). Only with --only fleet (minutes). Rows also go to
  // $TMPDIR/suspftc_bench/fleet.csv for scripts/fleet_plot.py.
  if (only == "fleet") {
    const int domain = 192;
    std::ofstream csv(log_dir + "/fleet.csv");
    csv << "rate_hz,vehicles,cores,worst_rtf,overrun_pct,rss_mib,keeps_real_time\n";
    const std::vector<std::pair<int, std::vector<int>>> plan = {
        {100, {1, 10, 50, 100, 150, 200, 250, 300}}, {1000, {1, 10, 30, 50, 70, 90, 110}}};
    for (const auto& [rate, sizes] : plan) {
      int failures = 0;
      for (const int n : sizes) {
        if (failures >= 2) break;
        const std::string log = log_dir + fmt::format("/fleet_{}_{}.log", rate, n);
        ChildProcess server(
            SUSPD_PATH,
            {"--scenario", scenarios + "active.yaml", "--pace", "realtime", "--publish-rate",
             std::to_string(rate), "--vehicles", std::to_string(n), "--until",
             fmt::format("{}", seconds), "--domain", std::to_string(domain)},
            log);
        // CPU from 2 s in (the start and the claim left out) to 1 s before the end.
        std::this_thread::sleep_for(2s);
        const double cpu0 = cpu_s(server.pid());
        const auto t0 = Clock::now();
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds - 3.0));
        const double cores =
            (cpu_s(server.pid()) - cpu0) / std::chrono::duration<double>(Clock::now() - t0).count();
        const long rss = rss_kib(server.pid());
        const int rc =
            server.wait(std::chrono::seconds(static_cast<int>(seconds) + 60)).value_or(-1);
        const std::string fleet = line_with(log, "fleet: ");
        double worst = 0.0;
        unsigned long long overruns = 0, published = 0;
        const auto at = fleet.find("worst real-time factor");
        if (rc != 0 || at == std::string::npos ||
            std::sscanf(fleet.c_str() + at,
                        "worst real-time factor %lf, overruns %llu, %llu states published", &worst,
                        &overruns, &published) != 3) {
          std::printf("fleet, %d Hz, %d vehicles: suspd ended %d without its summary (%s)\n", rate,
                      n, rc, log.c_str());
          ++failures;
          continue;
        }
        const double overrun_pct =
            published ? 100.0 * static_cast<double>(overruns) / static_cast<double>(published)
                      : 0.0;
        const bool keeps = worst >= 0.99 && overrun_pct <= 0.1;
        if (!keeps) ++failures;
        std::printf(
            "fleet, %4d Hz, %3d vehicles, %.0f s: worst RTF %.3f, overruns %llu of %llu published "
            "(%.3f %%), %.2f cores, RSS %.1f MiB: %s\n",
            rate, n, seconds, worst, overruns, published, overrun_pct, cores,
            static_cast<double>(rss) / 1024.0,
            keeps ? "keeps real time" : "does not keep real time");
        std::fflush(stdout);
        csv << fmt::format("{},{},{:.3f},{:.4f},{:.4f},{:.1f},{}\n", rate, n, cores, worst,
                           overrun_pct, static_cast<double>(rss) / 1024.0, keeps ? 1 : 0);
      }
    }
    // Memory for 1, 10, 100 and 200 paused vehicles (every vehicle built, nothing run), and
    // the simulated seconds per wall second of N vehicles in fast pacing.
    for (const int n : {1, 10, 100, 200}) {
      const std::string log = log_dir + fmt::format("/fleet_mem_{}.log", n);
      ChildProcess server(SUSPD_PATH,
                          {"--scenario", scenarios + "active.yaml", "--until", "inf", "--paused",
                           "--vehicles", std::to_string(n), "--domain", std::to_string(domain)},
                          log);
      dds::ClientOptions o;
      o.domain = domain;
      o.vehicle_id = fmt::format("car{}", n);
      o.subscribe_state = false;
      dds::ServiceClient c(o);
      const bool up = c.wait_for_status(30s).has_value();
      std::this_thread::sleep_for(1s);
      std::printf("fleet memory, %3d paused vehicles: RSS %.1f MiB%s\n", n,
                  static_cast<double>(rss_kib(server.pid())) / 1024.0,
                  up ? "" : " (the last vehicle never came up)");
      server.signal(SIGTERM);
      server.wait(30s);
    }
    for (const int n : {1, 2, 4, 8}) {
      const std::string log = log_dir + fmt::format("/fleet_fast_{}.log", n);
      const auto t0 = Clock::now();
      ChildProcess server(SUSPD_PATH,
                          {"--scenario", scenarios + "active.yaml", "--pace", "fast",
                           "--publish-rate", "100", "--vehicles", std::to_string(n), "--until",
                           "20", "--claim-wait", "0", "--domain", std::to_string(domain)},
                          log);
      const int rc = server.wait(600s).value_or(-1);
      const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
      std::printf(
          "fleet, fast pacing, %d vehicles x 20 s: %.2f s wall, %.0f simulated s per wall s%s\n", n,
          wall, 20.0 * n / wall, rc == 0 ? "" : " (suspd failed)");
    }
  }

  // Realtime at 1 kHz publishing (10 kHz simulation, every 10th sample published).
  if (want("realtime")) {
    const int domain = 150;
    ChildProcess server(SUSPD_PATH,
                        realtime_args({"--scenario", scenarios + "active.yaml", "--until", "inf",
                                       "--pace", "realtime", "--publish-rate", "1000", "--paused",
                                       "--domain", std::to_string(domain)}),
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
  // A paused lockstep daemon of the passive car in external mode, and its controller's
  // client once the daemon's actuator reader and state writer have matched it.
  auto lockstep_server = [&](int domain, const std::string& log) {
    return ChildProcess(SUSPD_PATH,
                        {"--scenario", scenarios + "passive.yaml", "--until", "inf", "--pace",
                         "lockstep", "--set", "controller.mode=external", "--paused",
                         "--controller-timeout", "5", "--domain", std::to_string(domain)},
                        log_dir + "/" + log);
  };
  auto lockstep_controller = [&](int domain) -> std::optional<dds::ServiceClient> {
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench-controller";
    dds::ServiceClient client(o);
    if (!client.wait_for_status(10s) || !client.wait_for_actuator_reader(5s) ||
        !readers_matched(client, 1, 10s))
      return std::nullopt;
    return client;
  };
  if (want("lockstep")) {
    const int domain = 151;
    ChildProcess server = lockstep_server(domain, "lockstep.log");
    auto controller = lockstep_controller(domain);
    if (!controller || !controller->send(Resume{}, 5s)) {
      std::cerr << "no server\n";
      return 4;
    }
    dds::ServiceClient& client = *controller;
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

  // The same round trip answered on Cyclone's receive thread (ServiceClient::on_state): one
  // thread hand-off fewer on the controller's side, as ddsperf's pong answers in its listener.
  if (want("lockstep-listener")) {
    const int domain = 152;
    ChildProcess server = lockstep_server(domain, "lockstep_listener.log");
    auto controller = lockstep_controller(domain);
    if (!controller) {
      std::cerr << "no server\n";
      return 4;
    }
    dds::ServiceClient& client = *controller;
    std::atomic<std::uint64_t> steps{0};
    const ExternalCommand closed;  // valve level, zero inputs
    client.on_state([&](const StateSample& st) {
      client.send_actuator(st.sample.step, closed);
      steps.fetch_add(1, std::memory_order_relaxed);
    });
    if (!client.send(Resume{}, 5s)) {
      std::cerr << "no server\n";
      return 4;
    }
    const auto start = Clock::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(seconds, 10.0)));
    const std::uint64_t n = steps.load();
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();
    client.on_state(nullptr);
    const auto status = client.poll_status();
    server.signal(SIGTERM);
    server.wait(10s);
    std::printf(
        "lockstep, trivial controller answering in the receive thread: %llu steps in %.2f s = "
        "%.0f steps/s (%.1f us per round trip), fallbacks %llu\n",
        static_cast<unsigned long long>(n), wall, static_cast<double>(n) / wall,
        1e6 * wall / static_cast<double>(n),
        static_cast<unsigned long long>(status ? status->controller_fallbacks : 0));
  }

  // Lockstep in a fleet: one suspd of N vehicles in external mode, each under its own trivial
  // controller (a client each, answering in its receive thread), all started at once: the
  // aggregate steps/s and the slowest vehicle's. Only with --only fleet-lockstep.
  if (only == "fleet-lockstep") {
    const int domain = 193;
    for (const int n : {1, 10}) {
      ChildProcess server(
          SUSPD_PATH,
          {"--scenario", scenarios + "passive.yaml", "--until", "inf", "--pace", "lockstep",
           "--set", "controller.mode=external", "--paused", "--controller-timeout", "5",
           "--vehicles", std::to_string(n), "--domain", std::to_string(domain)},
          log_dir + fmt::format("/fleet_lockstep_{}.log", n));
      std::vector<std::unique_ptr<dds::ServiceClient>> controllers;
      std::vector<std::unique_ptr<std::atomic<std::uint64_t>>> steps;
      const ExternalCommand closed;  // valve level, zero inputs
      bool up = true;
      for (int i = 0; i < n && up; ++i) {
        dds::ClientOptions o;
        o.domain = domain;
        o.vehicle_id = fmt::format("car{}", i + 1);
        o.client_id = "bench-controller";
        controllers.push_back(std::make_unique<dds::ServiceClient>(o));
        steps.push_back(std::make_unique<std::atomic<std::uint64_t>>(0));
        dds::ServiceClient& c = *controllers.back();
        up = c.wait_for_status(20s) && c.wait_for_actuator_reader(10s) &&
             c.wait_for_state_writer(10s);
        std::atomic<std::uint64_t>& count = *steps.back();
        c.on_state([&c, &count, &closed](const StateSample& st) {
          c.send_actuator(st.sample.step, closed);
          count.fetch_add(1, std::memory_order_relaxed);
        });
      }
      for (auto& c : controllers) up = up && c->send(Resume{}, 5s).has_value();
      if (!up) {
        std::cerr << "no server\n";
        return 4;
      }
      std::vector<std::uint64_t> at_start;
      for (auto& k : steps) at_start.push_back(k->load());
      const auto start = Clock::now();
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(seconds, 10.0)));
      const double wall = std::chrono::duration<double>(Clock::now() - start).count();
      std::uint64_t total = 0, slowest = ~0ull;
      for (std::size_t i = 0; i < steps.size(); ++i) {
        const std::uint64_t k = steps[i]->load() - at_start[i];
        total += k;
        slowest = std::min(slowest, k);
      }
      for (auto& c : controllers) c->on_state(nullptr);
      server.signal(SIGTERM);
      server.wait(10s);
      std::printf(
          "fleet lockstep, %d vehicles each under its own controller: %.0f steps/s in all, the "
          "slowest vehicle %.0f steps/s\n",
          n, static_cast<double>(total) / wall, static_cast<double>(slowest) / wall);
    }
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

  // The watchdog: SIGKILLed controllers, realtime then lockstep.
  if (want("watchdog-kills")) {
    for (const bool lockstep : {false, true}) {
      const int domain = lockstep ? 214 : 213;
      const char* name = lockstep ? "lockstep" : "realtime";
      std::vector<std::string> args{"--scenario",
                                    scenarios + "active.yaml",
                                    "--until",
                                    "inf",
                                    "--pace",
                                    name,
                                    "--set",
                                    "controller.mode=external",
                                    "--paused",
                                    "--controller-timeout",
                                    "5",
                                    "--domain",
                                    std::to_string(domain)};
      if (!lockstep) {
        args.insert(args.end(), {"--publish-rate", "1000"});
        args = realtime_args(args);
      }
      ChildProcess server(SUSPD_PATH, watchdog_set(args), log_dir + "/watchdog_" + name + ".log");
      dds::ClientOptions o;
      o.domain = domain;
      o.client_id = "bench-watchdog";
      o.subscribe_state = false;
      dds::ServiceClient client(o);
      if (!client.wait_for_status(10s) || !client.wait_for_event_writer(10s)) {
        std::cerr << "no server\n";
        return 4;
      }
      const double ts = client.poll_status()->sample_period_s;
      const double stride = lockstep ? 1.0 : 10.0;  // samples per publish period
      std::vector<double> periods, wall_ms;
      int spurious = 0, missed = 0;
      bool resumed = false;
      // A controller that loses the vehicle before it is killed (a false trip) is counted and
      // replaced; that attempt is not a kill.
      for (int i = 0, attempt = 0; i < kills && attempt < 5 * kills; ++attempt) {
        const std::string log =
            log_dir + "/watchdog_" + name + "_control" + std::to_string(i) + ".log";
        auto controller = std::make_unique<ChildProcess>(
            SUSP_PATH,
            std::vector<std::string>{"--domain", std::to_string(domain), "control", "--level",
                                     "force", "--scenario", scenarios + "active.yaml"},
            log);
        const std::string id = "susp-control-" + std::to_string(controller->pid());
        // The controller subscribed (paused server), or drives (after a trip, it asked for
        // external mode and answers).
        const auto drives_from = [&]() -> std::optional<std::uint64_t> {
          const auto end = Clock::now() + 20s;
          while (Clock::now() < end) {
            const auto st = client.poll_status();
            if (!resumed && st && st->state_readers >= 1) {
              resumed = client.send(Resume{}, 5s).has_value();
              continue;
            }
            if (st && st->external_controller == id && st->mode == ControllerMode::kExternal)
              return st->step;
            if (controller->wait(0ms)) return std::nullopt;  // refused: it lost the vehicle
            std::this_thread::sleep_for(5ms);
          }
          return std::nullopt;
        }();
        EventReport ev;
        if (!drives_from) {
          ++spurious;
          std::fprintf(stderr, "controller %d lost the vehicle before it was seen driving: %s\n",
                       attempt, log.c_str());
          while (client.take_event(ev)) {
          }
          continue;
        }
        // Drive for 2000 samples (0.2 s), watching for a trip that must not come.
        bool tripped = false;
        for (auto end = Clock::now() + 20s; !tripped && Clock::now() < end;) {
          const auto st = client.poll_status();
          if (st && st->step >= *drives_from + 2000) break;
          while (client.take_event(ev)) {
            if (ev.text.find("internal smc from") != std::string::npos) tripped = true;
          }
          std::this_thread::sleep_for(2ms);
        }
        if (tripped) {
          ++spurious;
          std::fprintf(stderr, "controller %d lost the vehicle while driving: %s\n", attempt,
                       ev.text.c_str());
          controller->signal(SIGKILL);
          controller->wait(5s);
          continue;
        }
        ++i;
        controller->signal(SIGKILL);
        const auto killed = Clock::now();
        controller->wait(5s);
        bool seen = false;
        for (auto end = Clock::now() + 10s; !seen && Clock::now() < end;) {
          while (!seen && client.take_event(ev)) {
            unsigned long long j = 0, k = 0;
            if (!parse_trip(ev.text, j, k)) continue;
            seen = true;
            periods.push_back(static_cast<double>(k - j) / stride);
            wall_ms.push_back(
                std::chrono::duration<double, std::milli>(Clock::now() - killed).count());
          }
          if (!seen) std::this_thread::sleep_for(1ms);
        }
        if (!seen) ++missed;
      }
      const auto status = client.poll_status();
      server.signal(SIGTERM);
      server.wait(10s);
      std::vector<double> ms;
      for (double p : periods) ms.push_back(p * stride * ts * 1e3);
      std::printf("watchdog, %s, %d SIGKILLs of susp control --level force%s (watchdog %s):\n",
                  name, kills, lockstep ? "" : ", publish 1 kHz",
                  watchdog_periods.empty() ? "the default periods"
                                           : (watchdog_periods + " periods").c_str());
      std::printf("  fallback sample - last answered sample: %s\n",
                  distribution(periods, lockstep ? "steps" : "publish periods").c_str());
      if (!lockstep) std::printf("    = %s\n", distribution(ms, "ms").c_str());
      std::printf("  wall time from the kill to the event (as this client saw it): %s\n",
                  distribution(wall_ms, "ms").c_str());
      std::printf(
          "  trips while the controller drove: %d; kills without a trip event: %d; "
          "status: %llu fallbacks, %llu watchdog trips\n",
          spurious, missed,
          static_cast<unsigned long long>(status ? status->controller_fallbacks : 0),
          static_cast<unsigned long long>(status ? status->watchdog_trips : 0));
    }
  }

  // The watchdog: no false trips over minutes of healthy realtime external control.
  if (want("watchdog-false")) {
    const int domain = 215, n = with_load ? 20 : 0;
    const std::string uptime_before = load_average();
    ChildProcess server(
        SUSPD_PATH,
        watchdog_set(realtime_args({"--scenario", scenarios + "active.yaml", "--until", "inf",
                                    "--pace", "realtime", "--publish-rate", "1000", "--set",
                                    "controller.mode=external", "--paused", "--controller-timeout",
                                    "5", "--domain", std::to_string(domain)})),
        log_dir + "/watchdog_false.log");
    std::vector<std::unique_ptr<ChildProcess>> recorders;
    for (int i = 0; i < n; ++i) {
      recorders.push_back(std::make_unique<ChildProcess>(
          SUSP_PATH,
          std::vector<std::string>{"--domain", std::to_string(domain), "--timeout", "20", "record",
                                   "--out", log_dir + "/wdload" + std::to_string(i) + ".csv",
                                   "--for", std::to_string(minutes * 60.0 + 5.0)},
          log_dir + "/wdload" + std::to_string(i) + ".log"));
    }
    dds::ClientOptions o;
    o.domain = domain;
    o.client_id = "bench-watchdog";
    o.subscribe_state = false;
    dds::ServiceClient client(o);
    if (!client.wait_for_status(20s) || !client.wait_for_event_writer(10s)) {
      std::cerr << "no server\n";
      return 4;
    }
    auto start_controller = [&](int i) {
      std::vector<std::string> args{
          "--domain",   std::to_string(domain),   "control", "--level", "force",
          "--scenario", scenarios + "active.yaml"};
      // With --realtime-priority the controller runs under SCHED_FIFO too (chrt, one below
      // the daemon's loop), as a real-time deployment would run both ends of the loop.
      if (!rt_priority.empty()) {
        args.insert(args.begin(),
                    {"-f", std::to_string(std::max(1, std::stoi(rt_priority) - 1)), SUSP_PATH});
      }
      return std::make_unique<ChildProcess>(
          rt_priority.empty() ? SUSP_PATH : "/usr/bin/chrt", args,
          log_dir + "/watchdog_false_control" + std::to_string(i) + ".log");
    };
    int restarts = 0;
    auto controller = start_controller(0);
    readers_matched(client, static_cast<std::uint32_t>(n + 1), 30s);
    client.send(Resume{}, 5s);
    std::vector<std::string> trips;
    EventReport ev;
    const auto end = Clock::now() + std::chrono::duration<double>(minutes * 60.0);
    while (Clock::now() < end) {
      while (client.take_event(ev)) {
        if (ev.text.find("internal smc from") != std::string::npos) trips.push_back(ev.text);
      }
      // A controller that lost the vehicle is told so at its next answer and exits: a new one
      // takes over, and the run goes on counting.
      if (controller->wait(0ms)) controller = start_controller(++restarts);
      std::this_thread::sleep_for(50ms);
    }
    const auto status = client.poll_status();
    const std::string uptime_after = load_average();
    controller->signal(SIGTERM);
    controller->wait(10s);
    for (auto& r : recorders) r->signal(SIGTERM);
    server.signal(SIGTERM);
    server.wait(10s);
    for (auto& r : recorders) r->wait(10s);
    const std::string late = line_with(log_dir + "/watchdog_false.log", "lateness of published");
    std::printf(
        "watchdog, false trips: %.1f min of healthy realtime external control (susp control "
        "--level force, publish 1 kHz)%s%s, watchdog %s: %zu spurious fallbacks (status: %llu "
        "fallbacks, %llu watchdog trips), controller restarts %d; daemon overruns %llu, late "
        "samples %llu of %llu; load average before %s, after %s\n",
        minutes, with_load ? " with 20 reliable recorders" : "",
        rt_priority.empty() ? "" : (", daemon and controller SCHED_FIFO " + rt_priority).c_str(),
        watchdog_periods.empty() ? "default" : (watchdog_periods + " periods").c_str(),
        trips.size(), static_cast<unsigned long long>(status ? status->controller_fallbacks : 0),
        static_cast<unsigned long long>(status ? status->watchdog_trips : 0), restarts,
        static_cast<unsigned long long>(status ? status->overruns : 0),
        static_cast<unsigned long long>(status ? status->late_samples : 0),
        static_cast<unsigned long long>(status ? status->step / 10 : 0), uptime_before.c_str(),
        uptime_after.c_str());
    for (const auto& t : trips) std::printf("  %s\n", t.c_str());
    if (!late.empty())
      std::printf("  daemon-side %s\n", late.substr(late.find("lateness")).c_str());
    // The smallest watchdog setting that would have held: one more than the longest silence.
    const std::string silence = line_with(log_dir + "/watchdog_false.log", "longest silence");
    if (!silence.empty())
      std::printf("  daemon-side %s\n", silence.substr(silence.find("external control")).c_str());
  }

  // The cost of DDS Security, side by side in one run: security off, authentication and access
  // control only (governance-auth.p7s), signed (governance-sign.p7s) and encrypted
  // (governance.p7s, the default). Per setting: the join time (a new operator client's
  // construction to the ack of its first command), lockstep steps/s with a trivial controller
  // (identity controller; an operator resumes), and the period a realtime subscriber (viewer)
  // sees at 1 kHz publishing. The PKI is made in the log folder (scripts/make-pki.sh). One
  // identity per process: the operator's commands are susp processes.
  if (want("security")) {
    const int domain = 230;  // Cyclone 0.10.2's security documents take no larger id
    const std::string pki = log_dir + "/pki";
    if (std::system(("\"" SUSPFTC_SOURCE_DIR "/scripts/make-pki.sh\" " + pki + " > " + log_dir +
                     "/make-pki.log 2>&1")
                        .c_str()) != 0) {
      std::cerr << "make-pki.sh failed: see " << log_dir << "/make-pki.log\n";
      return 4;
    }
    struct Setting {
      const char* name;
      const char* governance;  // nullptr: security off
    };
    const Setting settings[] = {{"off", nullptr},
                                {"auth+access control", "governance-auth.p7s"},
                                {"signed", "governance-sign.p7s"},
                                {"encrypted", "governance.p7s"}};
    const double secs = std::min(seconds, 10.0);
    for (const Setting& set : settings) {
      auto security = [&](const char* identity) {
        dds::SecurityOptions so;
        if (set.governance) so = {pki, identity, set.governance};
        return so;
      };
      auto secure_args = [&](std::vector<std::string> args) {
        if (set.governance) {
          args.insert(args.end(),
                      {"--security", pki, "--identity", "suspd", "--governance", set.governance});
        }
        args.insert(args.end(), {"--domain", std::to_string(domain)});
        return args;
      };
      auto client_as = [&](const char* identity, const char* id, bool state) {
        dds::ClientOptions o;
        o.domain = domain;
        o.client_id = id;
        o.subscribe_state = state;
        o.security = security(identity);
        return dds::ServiceClient(o);
      };
      // susp as the operator, a process of its own (Cyclone 0.10.2 gives every participant
      // of a process the first one's permissions): exit code and wall time from its start.
      auto operator_susp = [&](std::vector<std::string> args, double& ms) {
        if (set.governance) {
          args.insert(args.end(), {"--security", pki, "--identity", "operator", "--governance",
                                   set.governance});
        }
        args.insert(args.end(), {"--domain", std::to_string(domain), "--timeout", "20"});
        const auto t0 = Clock::now();
        ChildProcess p(SUSP_PATH, args, log_dir + "/security_susp.log");
        const auto rc = p.wait(30s);
        ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        return rc && *rc == 0;
      };
      // Lockstep, and the join time of the operator that resumes it.
      double steps_per_s = 0, join_ms = 0, resume_ms = 0;
      {
        ChildProcess server(SUSPD_PATH,
                            secure_args({"--scenario", scenarios + "passive.yaml", "--until", "inf",
                                         "--pace", "lockstep", "--set", "controller.mode=external",
                                         "--paused", "--controller-timeout", "5"}),
                            log_dir + "/security_lockstep.log");
        auto ctl = client_as("controller", "bench-controller", true);
        if (!ctl.wait_for_status(20s) || !ctl.wait_for_actuator_reader(20s) ||
            !readers_matched(ctl, 1, 20s)) {
          std::cerr << "security " << set.name << ": no server\n";
          return 4;
        }
        // The join time: a new secure process's start to the ack of its first command.
        if (!operator_susp({"ftc", "off"}, join_ms) || !operator_susp({"resume"}, resume_ms)) {
          std::cerr << "security " << set.name << ": the operator got no ack\n";
          return 4;
        }
        const ExternalCommand closed;
        StateSample st;
        std::uint64_t steps = 0;
        const auto start = Clock::now();
        const auto end = start + std::chrono::duration<double>(secs);
        while (Clock::now() < end && ctl.wait_state(st, 2s)) {
          ctl.send_actuator(st.sample.step, closed);
          ++steps;
        }
        const double wall = std::chrono::duration<double>(Clock::now() - start).count();
        steps_per_s = static_cast<double>(steps) / wall;
        server.signal(SIGTERM);
        server.wait(10s);
      }
      // Realtime at 1 kHz publishing: the period a viewer sees.
      std::vector<double> gaps_us;
      {
        ChildProcess server(
            SUSPD_PATH,
            secure_args({"--scenario", scenarios + "active.yaml", "--until", "inf", "--pace",
                         "realtime", "--publish-rate", "1000", "--paused"}),
            log_dir + "/security_realtime.log");
        auto viewer = client_as("viewer", "bench-viewer", true);
        double ms = 0;
        if (!viewer.wait_for_status(20s) || !readers_matched(viewer, 1, 20s) ||
            !operator_susp({"resume"}, ms)) {
          std::cerr << "security " << set.name << ": no realtime server\n";
          return 4;
        }
        StateSample st;
        Clock::time_point last;
        bool first = true;
        const auto end = Clock::now() + std::chrono::duration<double>(secs);
        while (Clock::now() < end && viewer.wait_state(st, 2s)) {
          const auto now = Clock::now();
          if (!first)
            gaps_us.push_back(std::chrono::duration<double, std::micro>(now - last).count());
          first = false;
          last = now;
        }
        server.signal(SIGTERM);
        server.wait(10s);
      }
      std::printf(
          "security %-20s join (susp process to its first ack) %6.1f ms, a second %6.1f ms; "
          "lockstep %6.0f steps/s; realtime 1 kHz period p50 %.1f us, p99 %.1f us, max %.1f us "
          "(%zu periods)\n",
          set.name, join_ms, resume_ms, steps_per_s, percentile(gaps_us, 0.5),
          percentile(gaps_us, 0.99), percentile(gaps_us, 1.0), gaps_us.size());
    }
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
