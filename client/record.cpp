// susp record: every state sample at the nominal rate into a CSV with the server's columns, or
// a MAT file with the same signals (io/recorder.hpp).
// Reliable subscription with a deep history, so nothing is lost at the nominal rate; the
// file ends with "# gaps: none" or one "# gap: ..." line per gap, so a gap is never silent.
// A vehicle that halts cannot advance again before a reset: the recording ends there, with
// the line "# halted at step N (t = T s): REASON" last, and exit code kHalted. A paused one
// may advance again: the recording waits (and says so once).
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <thread>
#include <vector>

#include "susp.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/util/json.hpp"

namespace suspftc::cli {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_record_signal(int) {
  g_stop.store(true);
}
}  // namespace

int run_record(const CommonOptions& o, const std::string& out, RecordFormat format, double for_s) {
  using namespace std::chrono_literals;
  auto client = make_client(o, "record", true);
  const auto status = client.wait_for_status(o.timeout());
  if (!status) {
    std::cerr << fmt::format("susp: no server answered for vehicle '{}' on domain {} within {} s\n",
                             o.vehicle, o.domain, o.timeout_s);
    return kNoServer;
  }
  // Both topics are volatile: what the server writes before these readers match its writers
  // never reaches them. A server that is up has both writers, so the waits are short.
  client.wait_for_state_writer(o.timeout());
  client.wait_for_event_writer(o.timeout());
  std::signal(SIGINT, on_record_signal);
  std::signal(SIGTERM, on_record_signal);
  RecordingInfo info;
  info.source = "susp record";
  info.vehicle_id = o.vehicle;
  info.sample_period_s = status->sample_period_s;
  info.scenario = status->scenario;  // the server's, from its status
  info.scenario_file = status->scenario_file;
  info.seed = status->scenario_seed;
  const std::unique_ptr<Recorder> recorder = make_recorder(out, format, info);
  Recorder& rec = *recorder;
  std::cerr << fmt::format("susp record: recording vehicle '{}' to {}\n", o.vehicle, out);
  double ts = status->sample_period_s;
  std::uint64_t rows = 0, prev = 0, increment = 0;
  double end_t = 0.0;
  std::vector<std::string> gaps;
  bool write_failed = false;
  // Writes one sample; false: --for is reached, the recording is complete without it, or the
  // file failed (write_failed).
  auto add = [&](const StateSample& in) {
    const Sample& st = in.sample;
    if (rows == 0) end_t = st.t_s + for_s;
    if (for_s > 0 && st.t_s >= end_t - 1e-9 * in.sample_period_s) return false;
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
    ts = in.sample_period_s;
    try {
      rec.write(st);
    } catch (const std::runtime_error&) {
      write_failed = true;  // the file stopped the recording: close() below says why
      return false;
    }
    ++rows;
    return true;
  };
  // The halt: its event (seen even when a reset followed at once), or the status.
  auto halted = [&]() -> std::optional<Halt> {
    std::optional<Halt> h;
    take_halt_events(client, h);
    if (h) return h;
    if (const auto s = client.poll_status(); s && s->halted) return Halt{s->step, {}};
    return std::nullopt;
  };
  // Halted before this recorder came: there is nothing to record, nor any event to wait for.
  std::optional<Halt> halt;
  if (status->halted) halt = Halt{status->step, {}};
  const bool halted_before = halt.has_value();

  bool said_paused = false;
  StateSample st;
  while (!halt && !g_stop.load()) {
    if (!client.wait_state(st, 200ms)) {
      // Nothing for a while. A halted vehicle never advances again: the recording ends. A
      // paused one may, and its status says it is there: keep waiting. A server that is gone
      // ends the recording after the timeout.
      if ((halt = halted())) break;
      if (const auto s = client.poll_status()) {
        if (s->paused && !said_paused) {
          std::cerr << fmt::format("susp record: vehicle '{}' is paused at step {}; waiting\n",
                                   o.vehicle, s->step);
          said_paused = true;
        }
        continue;
      }
      if (!client.wait_for_status(o.timeout())) break;
      continue;
    }
    said_paused = false;
    // The steps start again: after a halt, a reset's new stream (the recording ended at the
    // halt); otherwise a new server, followed.
    if (rows >= 1 && st.sample.step <= prev && (halt = halted())) break;
    if (!add(st)) break;
  }

  if (halt && !halted_before) {
    // The status and the event are written by the server's loop, the states by its writer
    // thread: they may overtake the last states. Every state up to the halt comes first: the
    // last published one is the halt's sample or the stride's multiple before it.
    const std::uint64_t last = increment > 0 ? halt->step - halt->step % increment : halt->step;
    while (!g_stop.load() && (rows == 0 || prev < last)) {
      if (!client.wait_state(st, o.timeout())) break;
      if (rows >= 1 && st.sample.step <= prev)
        break;  // a reset's new stream: the halted one is whole
      if (!add(st)) {
        if (!write_failed) halt.reset();  // --for was reached before the halt: complete
        break;
      }
    }
    if (halt && increment > 0 && rows > 0 && prev < last) {
      gaps.push_back(
          fmt::format("gap: after step {} none came up to the halt at step {}", prev, halt->step));
      std::cerr << "susp record: " << gaps.back() << "\n";
    }
    // Its reason is in the event, another writer's: it may come after the status.
    for (auto give_up = std::chrono::steady_clock::now() + 1s;
         halt && halt->reason.empty() && std::chrono::steady_clock::now() < give_up;) {
      std::optional<Halt> h;
      take_halt_events(client, h);
      if (h) {
        halt->reason = h->reason;
      } else {
        std::this_thread::sleep_for(10ms);
      }
    }
  }

  // A sample that could not be read (an unknown enumeration value) is skipped, and its step
  // shows as a gap; the reason is said once.
  if (const dds::MalformedCount& bad = client.malformed(); bad.count > 0) {
    rec.comment(fmt::format("malformed: {} message(s) skipped, the first: {}", bad.count,
                            bad.first_reason));
    std::cerr << "susp record: " << bad.count
              << " malformed message(s) skipped: " << bad.first_reason << "\n";
  }
  if (gaps.empty()) {
    rec.comment("gaps: none");
  } else {
    for (const auto& g : gaps) rec.comment(g);
  }
  if (halt) rec.comment(halt_text(*halt, ts));
  try {
    rec.close();
  } catch (const std::runtime_error& e) {
    std::cerr << fmt::format("susp record: {}\n", e.what());
    std::cerr << fmt::format(
        "susp record: the recording of vehicle '{}' stopped early; {} holds "
        "{} rows, readable\n",
        o.vehicle, out, rec.rows());
    return kRecordingFailed;
  }
  if (halt)
    std::cerr << fmt::format("susp record: vehicle '{}' {}\n", o.vehicle, halt_text(*halt, ts));
  std::cerr << fmt::format("susp record: {} rows to {}, {} gap(s)\n", rows, out, gaps.size());
  if (o.json) {
    std::cout << fmt::format(
        R"({{"vehicle": "{}", "out": "{}", "format": "{}", "rows": {}, "gaps": {}, "halted": {}}})"
        "\n",
        json_escape(o.vehicle), json_escape(out), to_string(format), rows, gaps.size(),
        halt ? "true" : "false");
  }
  return halt ? kHalted : kOk;
}

int run_record_all(const CommonOptions& o, const std::string& dir,
                   const std::optional<std::string>& format_name, double for_s) {
  // The vehicles on the domain now (their statuses are transient-local: they arrive at once).
  auto lister = make_client(o, "record-list", false);
  const auto fleet = lister.all_statuses(std::min(o.timeout(), std::chrono::milliseconds(1500)));
  if (fleet.empty()) {
    std::cerr << fmt::format("susp: no server answered on domain {} within {} s\n", o.domain,
                             o.timeout_s);
    return kNoServer;
  }
  const RecordFormat format = format_name ? record_format_for("", format_name) : RecordFormat::kCsv;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(
        fmt::format("--out {}: cannot make the folder: {}", dir, ec.message()));
  // One recording per vehicle, each with its own client and thread, as `record --vehicle ID`
  // would do; a vehicle id that is no file name ('/' in it) is written with '_' instead.
  std::vector<int> codes(fleet.size(), kOk);
  std::vector<std::thread> recorders;
  for (std::size_t i = 0; i < fleet.size(); ++i) {
    CommonOptions one = o;
    one.vehicle = fleet[i].vehicle_id;
    std::string file = one.vehicle;
    std::replace(file.begin(), file.end(), '/', '_');
    const std::string path =
        (std::filesystem::path(dir) / (file + (format == RecordFormat::kCsv ? ".csv" : ".mat")))
            .string();
    recorders.emplace_back([&codes, i, one, path, format, for_s] {
      try {
        codes[i] = run_record(one, path, format, for_s);
      } catch (const std::exception& e) {
        std::cerr << fmt::format("susp record: vehicle '{}': {}\n", one.vehicle, e.what());
        codes[i] = kRejected;
      }
    });
  }
  for (auto& t : recorders) t.join();
  // The first vehicle's failure, if any (they are listed by id).
  for (const int c : codes)
    if (c != kOk) return c;
  return kOk;
}

}  // namespace suspftc::cli
