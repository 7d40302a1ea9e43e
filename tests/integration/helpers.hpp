#pragma once
// Shared helpers of the integration tests: scratch folders, file reading, status polling.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "suspftc/dds/client.hpp"

namespace suspftc::testing {

inline const std::string kScenarios = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";

// A fresh scratch folder per test and process.
inline std::filesystem::path temp_dir(const std::string& prefix, const std::string& name) {
  auto p = std::filesystem::temp_directory_path() /
           (prefix + "_" + name + "_" + std::to_string(getpid()));
  std::filesystem::create_directories(p);
  return p;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A file's lines. A recording's second line, "# units: ..." (the header's units,
// docs/formats.md), is left out: line 0 is the header and line k the k-th row, as the
// recordings' tests count them.
inline std::vector<std::string> lines_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) {
    if (out.size() == 1 && l.rfind("# units: ", 0) == 0) continue;
    out.push_back(l);
  }
  return out;
}

// A vehicle that halts by itself, at the same sample every run, with no bad input and no
// sensor fault: suspd arguments on the passive car. Fixed-step RK4 at h = 1e-4 s (one step
// per sample) and a bypass pressure relaxation of 1e-5 s: the eigenvalue -1e5/s puts h*lambda
// = -10 outside RK4's stability interval (-2.79, 0), and the load pressure grows 291-fold a
// step. It needs a seed, 1 Pa in the front-right chamber (x3): an exact 0 stays 0 (-0/tau).
// The bypassed pressure does not act on the body, so only x3 shows it; it overflows, and the
// solver fails integrating from sample kHaltStep (t = 0.0123 s). Why 123: RK4's amplification
// at h*lambda = -10 is 1 - 10 + 50 - 1000/6 + 10^4/24 = 291 a step, so x3 = 291^n Pa at
// sample n; the second stage, lambda (x + h/2 k1) = -4 lambda x = 4e5 x per second, passes
// DBL_MAX (1.8e308) once x > 4.5e302 Pa, and 291^122 = 4.0e300 < 4.5e302 < 291^123 = 1.1e303.
inline constexpr std::uint64_t kHaltStep = 123;
inline std::vector<std::string> halting_vehicle(std::vector<std::string> extra) {
  std::vector<std::string> args{
      "--scenario", kScenarios + "passive.yaml", "--set", "solver.kind=rk4",
      "--set",      "solver.rk4_step_s=1e-4",    "--set", "hydraulics.bypass_time_constant_s=1e-5",
      "--set",      "initial_state.x3=1"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// Polls a file (a process's log) until it contains `text` or the timeout passes.
inline bool wait_for_text(const std::filesystem::path& p, const std::string& text,
                          std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (slurp(p).find(text) != std::string::npos) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// How many times `text` occurs in `s`.
// The scheduling policy of each of a process's threads, with the thread's name: the name is
// /proc/PID/task/TID/comm, the policy field 41 of its stat (0 SCHED_OTHER, 1 SCHED_FIFO),
// counted after the ')' that ends the name (which may hold spaces).
struct ThreadPolicy {
  std::string name;
  int policy = -1;
};
inline std::vector<ThreadPolicy> thread_policies(pid_t pid) {
  std::vector<ThreadPolicy> out;
  const auto dir = std::filesystem::path("/proc") / std::to_string(pid) / "task";
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator(dir, ec)) {
    ThreadPolicy t;
    std::getline(std::ifstream(task.path() / "comm"), t.name);
    const std::string stat = slurp(task.path() / "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream fields(stat.substr(close + 1));
    std::string f;
    for (int field = 3; field <= 41 && fields >> f; ++field) {
      if (field == 41) t.policy = std::atoi(f.c_str());
    }
    out.push_back(std::move(t));
  }
  return out;
}

// How many of a process's threads run under SCHED_FIFO (those named `name` only, if given).
inline int fifo_threads(pid_t pid, const std::string& name = {}) {
  int n = 0;
  for (const ThreadPolicy& t : thread_policies(pid))
    n += t.policy == 1 && (name.empty() || t.name == name);
  return n;
}

inline bool may_use_fifo() {
  return std::system("chrt -f 1 true >/dev/null 2>&1") == 0;
}

inline std::size_t count_of(const std::string& s, const std::string& text) {
  std::size_t n = 0;
  for (auto at = s.find(text); at != std::string::npos; at = s.find(text, at + text.size())) ++n;
  return n;
}

// Polls the status until pred holds or the timeout passes.
template <typename Pred>
std::optional<ServerStatus> status_until(dds::ServiceClient& c, Pred pred,
                                         std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto st = c.poll_status(); st && pred(*st)) return st;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return std::nullopt;
}

// Readiness: the server's state writer has matched at least n readers (its status says so).
// A volatile state sample written before a reader matched never reaches it, so a test starts
// a run only after its recorders and controllers subscribed.
inline bool state_readers_at_least(dds::ServiceClient& c, std::uint32_t n,
                                   std::chrono::milliseconds timeout) {
  return status_until(
             c, [n](const ServerStatus& s) { return s.state_readers >= n; }, timeout)
      .has_value();
}

// Readiness of an external controller: its vehicle's server is up (a status arrived), and the
// server's actuator reader and state writer have matched this client's writer and reader.
inline ::testing::AssertionResult controller_matched(dds::ServiceClient& c,
                                                     std::chrono::milliseconds timeout) {
  if (!c.wait_for_status(timeout)) return ::testing::AssertionFailure() << "no status";
  if (!c.wait_for_actuator_reader(timeout))
    return ::testing::AssertionFailure() << "no actuator reader matched";
  if (!c.wait_for_state_writer(timeout))
    return ::testing::AssertionFailure() << "no state writer matched";
  return ::testing::AssertionSuccess();
}

// A terminal program (susp dash) in a detached tmux session: what a user would see, read
// with capture-pane. The destructor kills the session if the program did not end.
class TmuxSession {
 public:
  TmuxSession(const std::string& name, const std::string& command,
              const std::filesystem::path& scratch)
      : name_(name + std::to_string(getpid())), screen_file_(scratch / (name + "_screen.txt")) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    const std::string cmd = tmux() + " new-session -d -s " + name_ + " -x 150 -y 60 '" +
                            (uri ? "CYCLONEDDS_URI=" + std::string(uri) + " " : "") + command + "'";
    started_ = std::system(cmd.c_str()) == 0;
  }
  ~TmuxSession() {
    if (running()) std::system((tmux() + " kill-server 2>/dev/null").c_str());
  }
  TmuxSession(const TmuxSession&) = delete;
  TmuxSession& operator=(const TmuxSession&) = delete;

  bool started() const { return started_; }
  bool running() const {
    return std::system((tmux() + " has-session -t " + name_ + " 2>/dev/null").c_str()) == 0;
  }
  std::string screen() const {
    std::system((tmux() + " capture-pane -p -t " + name_ + " > " + screen_file_.string()).c_str());
    return slurp(screen_file_);
  }
  // Polls the screen until pred(screen) holds or the timeout passes; returns the last screen.
  template <typename Pred>
  std::string wait_for(Pred pred, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::string s = screen();
    while (!pred(s) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      s = screen();
    }
    return s;
  }
  void send_keys(const std::string& keys) const {
    std::system((tmux() + " send-keys -t " + name_ + " " + keys).c_str());
  }

 private:
  // A tmux server of its own (-L: its own socket): two sessions started at once by tests side
  // by side raced to start the one default server, and one of them failed to start.
  std::string tmux() const { return "tmux -L " + name_; }
  std::string name_;
  std::filesystem::path screen_file_;
  bool started_ = false;
};

// An accepted heave offset of offset_m: the acknowledgement ("... step K)") names the sample
// it takes effect in, and the stream must show it from there on and in no sample before.
// What the state stream promises is checked, not more: it is reliable but keep-last on the
// writer (state_writer_depth, 0.5 s at 10 kHz), so a reader that falls behind on a loaded
// machine loses samples, and samples K - 1 and K themselves may be missing. Each sample that
// arrives carries its own step and fault bits: every one before K must be fault-free, every one
// from K on must carry the offset, and there must be some of each.
inline void expect_heave_offset_from_acked_step(dds::ServiceClient& watcher,
                                                const std::string& ack_text, double offset_m) {
  const auto at = ack_text.find("step ");
  ASSERT_NE(at, std::string::npos) << ack_text;
  const std::uint64_t k = std::stoull(ack_text.substr(at + 5));
  StateSample in;
  const Sample& st = in.sample;
  std::uint64_t before = 0, after = 0, acted_early = 0, missing_after = 0;
  std::optional<std::uint64_t> last_before, first_after;
  while (watcher.wait_state(in, std::chrono::seconds(5))) {
    const bool acting = st.faults[0] != 0 && std::abs(st.y[16] - st.x[16] - offset_m) < 1e-12;
    const bool clean = st.faults[0] == 0 && st.y[16] == st.x[16];
    if (st.step < k) {
      ++before;
      last_before = st.step;
      acted_early += !clean;
    } else {
      ++after;
      if (!first_after) first_after = st.step;
      missing_after += !acting;
      if (after >= 5) break;
    }
  }
  EXPECT_GT(before, 0u) << "no sample before the acknowledged step " << k << " arrived";
  EXPECT_EQ(acted_early, 0u) << "the fault acted before its acknowledged step " << k;
  ASSERT_GT(after, 0u) << "no sample at or after the acknowledged step " << k << " arrived";
  EXPECT_EQ(missing_after, 0u) << "the fault was not in the stream from the acknowledged step " << k
                               << " (first sample seen from there: " << *first_after << ")";
  if (last_before && *last_before + 1 < *first_after)
    std::printf("the stream lost samples %llu..%llu around the acknowledged step (keep-last)\n",
                static_cast<unsigned long long>(*last_before + 1),
                static_cast<unsigned long long>(*first_after - 1));
}

}  // namespace suspftc::testing
