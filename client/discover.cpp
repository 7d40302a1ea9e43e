// susp list and susp echo: what is on the domain, and its topics as JSON lines.
//   susp list                         the vehicles, their servers, pace, mode, state readers
//   susp echo state|status|events     one JSON object per line, until --count or Ctrl-C
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <thread>

#include "susp.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::cli {
namespace {

std::string json_number(double v) {
  return std::isfinite(v) ? fmt::format("{}", v) : std::string("null");
}

std::string json_vector(const State& v) {
  std::string out = "[";
  for (int i = 0; i < kNumStates; ++i) out += (i ? ", " : "") + json_number(v[i]);
  return out + "]";
}

}  // namespace

std::string list_text(std::vector<ServerStatus> all, bool json) {
  std::sort(all.begin(), all.end(), [](const ServerStatus& a, const ServerStatus& b) {
    return a.vehicle_id < b.vehicle_id;
  });
  if (json) {
    std::string out = "[";
    for (std::size_t i = 0; i < all.size(); ++i) {
      const ServerStatus& s = all[i];
      out += fmt::format(
          R"({}{{"vehicle": {}, "host": {}, "pid": {}, "pace": "{}", "rtf_target": {}, "mode": "{}", "sim_time_s": {}, "step": {}, "state_readers": {}, "scenario": {}, "scenario_file": {}}})",
          i ? ",\n " : "", json_string(s.vehicle_id), json_string(s.server.host), s.server.pid,
          to_string(s.pace), s.rtf_target, to_string(s.mode),
          sample_instant(s.step, s.sample_period_s), s.step, s.state_readers,
          json_string(s.scenario), json_string(s.scenario_file));
    }
    return out + "]\n";
  }
  std::vector<std::vector<std::string>> rows{
      {"vehicle", "server", "pace", "mode", "t [s]", "state readers", "scenario"}};
  for (const ServerStatus& s : all) {
    rows.push_back({s.vehicle_id, fmt::format("{} pid {}", s.server.host, s.server.pid),
                    s.rtf_target > 0 ? fmt::format("{} x{}", to_string(s.pace), s.rtf_target)
                                     : std::string(to_string(s.pace)),
                    std::string(to_string(s.mode)), sample_instant(s.step, s.sample_period_s),
                    std::to_string(s.state_readers),
                    s.scenario_file.empty() ? s.scenario
                                            : fmt::format("{} ({})", s.scenario, s.scenario_file)});
  }
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& r : rows)
    for (std::size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < r.size(); ++c)
      out += c + 1 < r.size() ? fmt::format("{:<{}}  ", r[c], width[c]) : r[c] + "\n";
  }
  return out;
}

std::string state_json(const StateSample& st) {
  const Sample& s = st.sample;
  return fmt::format(
      R"({{"vehicle": {}, "step": {}, "t_s": {}, "mode": "{}", "faults": {}, "ftc": {}, "fdi": {}, "x": {}, "y": {}}})",
      json_string(st.vehicle_id), s.step, sample_instant(s.step, st.sample_period_s),
      to_string(s.mode), json_string(describe_faults(s.faults, s.actuator_faults)),
      json_string(describe(s.ftc)), json_string(describe(s.fdi)), json_vector(s.x),
      json_vector(s.y));
}

std::string event_json(const EventReport& e, double sample_period_s) {
  return fmt::format(
      R"({{"vehicle": {}, "step": {}, "t_s": {}, "text": {}}})", json_string(e.vehicle_id), e.step,
      sample_period_s > 0 ? sample_instant(e.step, sample_period_s) : json_number(e.t_s),
      json_string(e.text));
}

int run_list(const CommonOptions& o, dds::ServiceClient& c) {
  const auto all = c.all_statuses(std::min(o.timeout(), std::chrono::milliseconds(1500)));
  if (all.empty()) {
    if (o.json) {
      std::cout << "[]\n";  // an empty domain is an answer, not a failure
    } else {
      std::cerr << no_server_message(o, true) << "\n";
    }
    return o.json ? kOk : kNoServer;
  }
  std::cout << list_text(all, o.json);
  return kOk;
}

int run_echo(const CommonOptions& o, const std::string& topic, std::optional<double> rate_hz,
             std::optional<std::uint64_t> count) {
  const std::atomic<bool>& stop = stop_on_signals();
  auto c = make_client(o, "echo", topic == "state");
  const auto status = c.wait_for_status(o.timeout());
  if (!status) {
    std::cerr << no_server_message(o) << "\n";
    return kNoServer;
  }
  const double ts = status->sample_period_s;
  // --rate: one sample every `stride` steps of the stream (the first one at once).
  std::uint64_t stride = 1;
  if (rate_hz) {
    stride = ts > 0 ? std::max<std::uint64_t>(1, std::llround(1.0 / (*rate_hz * ts))) : 1;
  }
  std::uint64_t printed = 0;
  const auto done = [&] { return stop.load() || (count && printed >= *count); };
  if (topic == "status") {
    std::cout << status_text(*status, true) << "\n" << std::flush;
    ++printed;
    const auto period = std::chrono::duration<double>(rate_hz ? 1.0 / *rate_hz : 1.0);
    while (!done()) {
      std::this_thread::sleep_for(std::chrono::duration_cast<std::chrono::milliseconds>(period));
      if (const auto s = c.poll_status()) {
        std::cout << status_text(*s, true) << "\n" << std::flush;
        ++printed;
      }
    }
    return kOk;
  }
  std::optional<std::uint64_t> next;
  while (!done()) {
    if (topic == "events") {
      EventReport e;
      bool any = false;
      while (!done() && c.take_event(e)) {
        std::cout << event_json(e, ts) << "\n";
        ++printed;
        any = true;
      }
      std::cout << std::flush;
      if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    StateSample s;
    // A bounded wait, so that Ctrl-C is noticed while the stream is quiet (a paused server).
    if (!c.wait_state(s, std::chrono::milliseconds(200))) continue;
    if (next && s.sample.step < *next) continue;
    next = (s.sample.step / stride + 1) * stride;
    std::cout << state_json(s) << "\n" << std::flush;
    ++printed;
  }
  return kOk;
}

}  // namespace suspftc::cli
