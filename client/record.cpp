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
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <thread>
#include <vector>

#include "susp.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/util/json.hpp"

namespace suspftc::cli {
namespace {

using namespace std::chrono_literals;

// One recording as it goes: what was written, the gaps seen, and how it ends (--for or
// --max-size reached, --rate refused, the vehicle halted, the run's end, the server lost).
struct Recording {
  Recording(const CommonOptions& options, dds::ServiceClient& c, Recorder& r,
            const RecordChoice& asked, const ServerStatus& status, std::uint64_t stride)
      : o(options),
        client(c),
        rec(r),
        choice(asked),
        for_s(asked.for_s),
        every_steps(stride),
        ts(status.sample_period_s),
        seen_step(status.step) {
    // Halted before this recorder came: there is nothing to record, nor any event to wait for.
    if (status.halted) halt = Halt{status.step, {}};
    halted_before = halt.has_value();
  }

  // Writes one sample; false: the recording is complete (--for reached without it, or
  // --max-size reached with it) or refused.
  bool add(const StateSample& in) {
    const Sample& st = in.sample;
    if (rows == 0) end_t = st.t_s + for_s;
    if (std::isfinite(for_s) && st.t_s >= end_t - 1e-9 * in.sample_period_s) {
      reached = true;
      return false;
    }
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
    if (rows == 1) {
      increment = st.step - prev;
      if (choice.rate_hz && increment > 0) {
        try {
          if (decimation_steps(*choice.rate_hz, in.sample_period_s, increment, "--rate") !=
              every_steps)
            throw std::invalid_argument(
                fmt::format("--rate {}: not reachable from this stream of one sample in {}",
                            *choice.rate_hz, increment));
        } catch (const std::invalid_argument& e) {
          refused = e.what();
          return false;
        }
      }
    }
    prev = st.step;
    seen_step = st.step;
    ts = in.sample_period_s;
    rec.write(st);  // throws once the file has stopped the recording: kWriteFailed below
    ++rows;
    reached = rec.full();
    return !reached;
  }

  // The halt: its event (seen even when a reset followed at once), or the status. The run's
  // end event, when it comes, is kept in `ended`.
  std::optional<Halt> halted() {
    std::optional<Halt> h;
    take_halt_events(client, h, &ended);
    if (h) return h;
    if (const auto s = client.poll_status(); s && s->halted) return Halt{s->step, {}};
    return std::nullopt;
  }

  // The stream, sample by sample, until the recording is complete, the vehicle halts, the run
  // ends, the server is lost or a signal stops it.
  void follow(const std::atomic<bool>& g_stop) {
    while (!halt && !ended && !g_stop.load()) {
      if (!client.wait_state(arrived, 200ms)) {
        // Nothing for a while. A halted vehicle never advances again: the recording ends, as
        // it does at the run's end. A paused one may advance, and its status says it is
        // there: keep waiting. A server silent for the timeout is lost.
        if ((halt = halted()) || ended) break;
        if (const auto s = client.poll_status()) {
          if (rows == 0) seen_step = std::max(seen_step, s->step);  // else: the last row's
          if (s->paused && !said_paused) {
            std::cerr << fmt::format("susp record: vehicle '{}' is paused at step {}; waiting\n",
                                     o.vehicle, s->step);
            said_paused = true;
          }
          continue;
        }
        if (!client.wait_for_status(o.timeout())) {
          // Its end event, if it said goodbye, has long arrived by now.
          halt = halted();
          lost = !halt && !ended;
          break;
        }
        continue;
      }
      said_paused = false;
      // The steps start again: after a halt or the run's end, a reset's or a new server's
      // stream (the recording ended there); otherwise a new server, followed.
      if (rows >= 1 && arrived.sample.step <= prev && ((halt = halted()) || ended)) break;
      if (!add(arrived)) break;
    }
  }

  // The status and the events are written by the server's loop, the states by its writer
  // thread: they may overtake the last states. Every state up to the halt (or the run's end)
  // comes first: the last published one is its sample or the stride's multiple before it.
  void take_the_last_states(const std::atomic<bool>& g_stop) {
    std::optional<std::uint64_t> final_step;
    if (halt && !halted_before) final_step = halt->step;
    if (!halt && ended) final_step = ended->step;
    if (final_step && !refused && !reached) {
      const std::uint64_t last =
          increment > 0 ? *final_step - *final_step % increment : *final_step;
      while (!g_stop.load() && rows > 0 && prev < last) {
        if (!client.wait_state(arrived, o.timeout())) break;
        if (arrived.sample.step <= prev) break;  // a reset's new stream: the ended one is whole
        if (!add(arrived)) break;
      }
      if (reached && halt) halt.reset();  // the recording was complete before the halt
      if (!reached && !refused && rows > 0 && prev < last) {
        gaps.push_back(fmt::format("gap: after step {} none came up to the {} at step {}", prev,
                                   halt ? "halt" : "run's end", *final_step));
        std::cerr << "susp record: " << gaps.back() << "\n";
      }
    }
    // Its reason is in the event, another writer's: it may come after the status.
    for (auto give_up = std::chrono::steady_clock::now() + 1s;
         halt && !halted_before && halt->reason.empty() &&
         std::chrono::steady_clock::now() < give_up;) {
      std::optional<Halt> h;
      take_halt_events(client, h);
      if (h) {
        halt->reason = h->reason;
      } else {
        std::this_thread::sleep_for(10ms);
      }
    }
  }

  // Ends the file with what the recording saw; false: --rate was refused (said on stderr).
  bool close_file() {
    if (refused) {
      rec.comment("refused: " + *refused);
      rec.close();
      std::cerr << "susp: " << *refused << "\n";
      return false;
    }
    // A sample that could not be read (an unknown enumeration value) is skipped, and its step
    // shows as a gap; the reason is said once.
    if (const dds::MalformedCount& bad = client.malformed(); bad.count > 0) {
      rec.comment(fmt::format("malformed: {} message(s) skipped, the first: {}", bad.count,
                              bad.first_reason));
      std::cerr << "susp record: " << bad.count
                << " malformed message(s) skipped: " << bad.first_reason << "\n";
    }
    if (ended && ended->stopped) rec.comment(ended->text);
    // "gaps: none" only for a recording seen to its end (the run's, --for's, --max-size's or
    // the user's Ctrl-C): a lost server may have sent what never came.
    for (const auto& g : gaps) rec.comment(g);
    if (gaps.empty() && !lost) rec.comment("gaps: none");
    if (halt) rec.comment(halt_text(*halt, ts));
    if (lost) {
      rec.comment(fmt::format(
          "server lost at step {} (t = {} s): no state and no status for {} s; what it sent "
          "after that step is not known",
          seen_step, sample_instant(seen_step, ts), o.timeout_s));
    }
    rec.close();
    return true;
  }

  // What happened, on stderr (and stdout with --json), and the exit code that says it.
  int report(const std::string& out, RecordFormat format) const {
    if (halt)
      std::cerr << fmt::format("susp record: vehicle '{}' {}\n", o.vehicle, halt_text(*halt, ts));
    if (lost) {
      std::cerr << fmt::format(
          "susp record: the server of vehicle '{}' was lost at step {} (no state and no status "
          "for {} s)\n",
          o.vehicle, seen_step, o.timeout_s);
    }
    std::cerr << fmt::format("susp record: {} rows to {}, {} gap(s)\n", rec.rows(), out,
                             gaps.size());
    if (o.json) {
      std::cout << fmt::format(
          R"({{"vehicle": "{}", "out": "{}", "format": "{}", "rows": {}, "gaps": {}, "halted": {}, "lost": {}}})"
          "\n",
          json_escape(o.vehicle), json_escape(out), to_string(format), rec.rows(), gaps.size(),
          halt ? "true" : "false", lost ? "true" : "false");
    }
    if (lost) return kServerLost;
    return halt ? kHalted : kOk;
  }

  const CommonOptions& o;
  dds::ServiceClient& client;
  Recorder& rec;
  const RecordChoice& choice;
  const double for_s;
  const std::uint64_t every_steps;
  double ts;
  std::uint64_t rows = 0, prev = 0, increment = 0;
  std::uint64_t seen_step;  // the newest step a state or a status showed
  double end_t = 0.0;
  std::vector<std::string> gaps;
  std::optional<std::string> refused;  // --rate not reachable from this stream
  bool reached = false;                // --for or --max-size: the recording is complete
  std::optional<RunEnd> ended;
  std::optional<Halt> halt;
  bool halted_before = false;
  bool said_paused = false, lost = false;
  StateSample arrived;  // the last sample taken from the stream
};

}  // namespace

int run_record(const CommonOptions& o, const std::string& out, RecordFormat format,
               const RecordChoice& choice) {
  auto client = make_client(o, "record", true);
  const auto status = client.wait_for_status(o.timeout());
  if (!status) {
    std::cerr << no_server_message(o) << "\n";
    return kNoServer;
  }
  // --rate: a stride in steps, checked against the sample rate now and against the stream's
  // own stride once two samples have told it (the status does not say the publish rate).
  std::uint64_t every_steps = 1;
  if (choice.rate_hz)
    every_steps = decimation_steps(*choice.rate_hz, status->sample_period_s, 1, "--rate");
  // Both topics are volatile: what the server writes before these readers match its writers
  // never reaches them. A server that is up has both writers, so the waits are short.
  client.wait_for_state_writer(o.timeout());
  client.wait_for_event_writer(o.timeout());
  const std::atomic<bool>& g_stop = stop_on_signals();
  RecordingInfo info;
  info.source = "susp record";
  info.vehicle_id = o.vehicle;
  info.sample_period_s = status->sample_period_s;
  info.scenario = status->scenario;  // the server's, from its status
  info.scenario_file = status->scenario_file;
  info.seed = status->scenario_seed;
  std::unique_ptr<Recorder> recorder;
  try {
    recorder = make_recorder(out, format, info, every_steps, choice.split);
  } catch (const std::runtime_error& e) {
    std::cerr << "susp record: " << e.what() << "\n";
    return kWriteFailed;
  }
  Recorder& rec = *recorder;
  std::cerr << fmt::format("susp record: recording vehicle '{}' to {}\n", o.vehicle, out);
  Recording r(o, client, rec, choice, *status, every_steps);
  try {
    r.follow(g_stop);
    r.take_the_last_states(g_stop);
    if (!r.close_file()) return kUsage;
  } catch (const std::runtime_error& e) {
    // The file cannot be written (a full disk): no comment can be added to it either.
    std::cerr << fmt::format("susp record: {}; the recording stops after {} rows\n", e.what(),
                             rec.rows());
    return kWriteFailed;
  }
  return r.report(out, format);
}

int run_record_all(const CommonOptions& o, const std::string& dir,
                   const std::optional<std::string>& format_name, const RecordChoice& choice) {
  // The vehicles on the domain now (their statuses are transient-local: they arrive at once).
  auto lister = make_client(o, "record-list", false);
  const auto fleet = lister.all_statuses(std::min(o.timeout(), std::chrono::milliseconds(1500)));
  if (fleet.empty()) {
    std::cerr << no_server_message(o, true) << "\n";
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
    recorders.emplace_back([&codes, i, one, path, format, choice] {
      try {
        codes[i] = run_record(one, path, format, choice);
      } catch (const std::invalid_argument& e) {  // a --rate out of reach: a usage error
        std::cerr << fmt::format("susp record: vehicle '{}': {}\n", one.vehicle, e.what());
        codes[i] = kUsage;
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
