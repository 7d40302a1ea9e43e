// susp record: every state sample at the nominal rate into a CSV with the server's columns.
// Reliable subscription with a deep history, so nothing is lost at the nominal rate; the
// file ends with "# gaps: none" or one "# gap: ..." line per gap, so a gap is never silent.
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <vector>

#include "susp.hpp"
#include "suspftc/io/csv_recorder.hpp"

namespace suspftc::cli {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_record_signal(int) {
  g_stop.store(true);
}
}  // namespace

int run_record(const CommonOptions& o, const std::string& out, double for_s) {
  auto client = make_client(o, "record", true);
  const auto status = client.wait_for_status(o.timeout());
  if (!status) {
    std::cerr << fmt::format("susp: no server answered for vehicle '{}' on domain {} within {} s\n",
                             o.vehicle, o.domain, o.timeout_s);
    return kNoServer;
  }
  std::signal(SIGINT, on_record_signal);
  std::signal(SIGTERM, on_record_signal);
  CsvRecorder rec(out);
  std::uint64_t rows = 0, prev = 0, increment = 0;
  double end_t = 0.0;
  std::vector<std::string> gaps;
  suspftc_msg_VehicleState st;
  while (!g_stop.load()) {
    if (!client.wait_state(st, std::chrono::milliseconds(200))) {
      // Nothing for a while: a paused server is still there (its status says so); a server
      // that is gone ends the recording after the timeout.
      if (client.poll_status()) continue;
      if (!client.wait_for_status(o.timeout())) break;
      continue;
    }
    if (rows == 0) end_t = st.sim_time_s + for_s;
    if (for_s > 0 && st.sim_time_s >= end_t - 1e-9 * st.sample_period_s) break;
    if (rows >= 1 && st.step <= prev) {
      // A new server (its steps start again): not a loss inside one stream, but marked.
      gaps.push_back(fmt::format(
          "gap: server restarted after step {}; recording resumed at its step {}", prev, st.step));
      std::cerr << "susp record: " << gaps.back() << "\n";
    } else if (rows >= 2 && increment > 0 && st.step != prev + increment) {
      gaps.push_back(fmt::format("gap: after step {} came step {} (expected {})", prev, st.step,
                                 prev + increment));
      std::cerr << "susp record: " << gaps.back() << "\n";
    }
    if (rows == 1) increment = st.step - prev;
    prev = st.step;
    rec.write(dds::from_msg(st));
    ++rows;
  }
  if (gaps.empty()) {
    rec.comment("gaps: none");
  } else {
    for (const auto& g : gaps) rec.comment(g);
  }
  rec.flush();
  std::cerr << fmt::format("susp record: {} rows to {}, {} gap(s)\n", rows, out, gaps.size());
  return kOk;
}

}  // namespace suspftc::cli
