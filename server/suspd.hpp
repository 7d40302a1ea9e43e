#pragma once
// What suspd's sources share: its exit codes, its command line's options, the stop flag and
// its waker, and the pieces every vehicle's node is made from. suspd_main.cpp runs one vehicle
// (or a campaign, for a release), suspd_fleet.cpp several in one process, suspd_options.cpp
// reads the command line and suspd_log.cpp sets up the log.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds_vehicle_node.hpp"
#include "suspftc/cli/command_line.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/config/scenario_loader.hpp"

namespace suspd {

// Exit codes (docs/suspd.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput =
    2;  // command line, scenario, --set, --record path: nothing ran
inline constexpr int kExitRuntimeFailure = 3;  // DDS or the file system failed, or an unexpected
                                               // error halted the vehicle of a batch run (--until)
inline constexpr int kExitVehicleTaken = 4;    // another live server serves this vehicle id on the
                                             // domain at the start (a running server keeps its own)
inline constexpr int kExitSolverFailure = 5;  // the integrator failed in a batch run (--until)

inline std::atomic<bool>& g_stop = suspftc::cli::stop_flag();  // set by SIGINT, SIGTERM
// The signal handler's self-pipe (cli::stop_wake_fd): a byte per signal, read by StopWaker's
// thread, which wakes the vehicles' waits.
inline int g_stop_pipe[2] = {-1, -1};

// While it lives, a signal wakes every wait of the vehicles' loops at once (their paced
// waits last a sample's wall period, 0.1 s at 1e-3 real time; the waits for commands 50 ms),
// instead of their noticing g_stop when the wait ends.
class StopWaker {
 public:
  explicit StopWaker(std::function<void()> wake_all) {
    if (g_stop_pipe[0] < 0) return;
    thread_ = std::thread([wake_all = std::move(wake_all)] {
      for (char c = 0; read(g_stop_pipe[0], &c, 1) == 1 && c == 1;) wake_all();
    });
  }
  ~StopWaker() {
    if (!thread_.joinable()) return;
    const char zero = 0;  // ends the thread
    (void)!write(g_stop_pipe[1], &zero, 1);
    thread_.join();
  }
  StopWaker(const StopWaker&) = delete;
  StopWaker& operator=(const StopWaker&) = delete;

 private:
  std::thread thread_;
};

struct Options {
  std::string scenario;
  std::string pace = "realtime";
  double rtf = 1.0;
  int domain = 0;
  std::string vehicle = "car1";
  bool vehicle_given = false;             // --vehicle was on the command line
  std::string vehicles;                   // --vehicles N | ID,ID,...: several in one process
  std::vector<std::string> vehicle_sets;  // --vehicle-set ID:key=value
  std::optional<double> publish_rate_hz;
  std::optional<std::string> until;  // --until SECONDS | inf, as given
  std::optional<double> until_s;     // ... read: infinity for inf
  std::string record;
  std::optional<std::string> record_format;  // --format; default: by the --record extension
  std::optional<double> record_rate_hz;      // --record-rate
  std::optional<std::string> record_max_size, record_split_size;  // "10M", "2G", ...
  std::optional<double> record_split_duration_s;
  std::vector<std::string> sets;
  bool quiet = false;
  bool paused = false;
  double controller_timeout_s = 1.0;
  int realtime_priority = 0;   // SCHED_FIFO priority of the paced loop; 0: the default scheduler
  double claim_wait_s = 0.25;  // listen for another server of the vehicle id before claiming it
  suspftc::SecuritySettings security;  // --security DIR --identity NAME: DDS Security
  // Campaigns.
  std::string campaign;
  std::vector<std::string> merge;
  std::string out;
  int jobs = 0;
  std::string shard;
  bool resume = false;
  bool no_plot = false;
};

// The command line's options into `opt` (suspd_options.cpp).
void add_options(CLI::App& app, Options& opt);
// After parsing: the checks CLI11 cannot make (--until's text, options that do not go
// together); an exit code when the command line is refused, with the reason on stderr.
std::optional<int> check_options(const CLI::App& app, Options& opt);

// With no scenario file: the paper's active car (K1 = 7) on the paper's endless sine road.
suspftc::Scenario built_in_scenario(const std::vector<suspftc::Override>& overrides);

// What every vehicle's node takes from the command line, whether one runs or several.
suspftc::DdsNodeOptions node_options(const Options& opt, const std::string& vehicle);

// Where a served run ends (docs/recording.md, "Run length"): --until, else the scenario's
// duration_s; without end only when asked (--until inf) or when the scenario has no duration
// (the built-in endless road). `text` is the start line's words for it.
struct RunEnd {
  std::optional<double> until_s;  // the sim time of the last sample; none: without end
  std::string text;
};
RunEnd run_end(const Options& opt, const suspftc::Scenario& scenario);

// Several vehicles in one process: --vehicles, or a fleet file's list (`listed`)
// (suspd_fleet.cpp).
int run_fleet(const Options& opt, const std::vector<std::string>& listed);

// The daemon's log on stderr, with journald's priorities under systemd, and Cyclone's log
// through it (suspd_log.cpp).
void set_up_logging(bool quiet);

}  // namespace suspd
