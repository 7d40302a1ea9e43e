#include "web_hub.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <iostream>
#include <memory>
#include <thread>

#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc::cli::web {

std::string str(std::string_view s) {
  return fmt::format("\"{}\"", json_escape(s));
}

namespace {

std::atomic<bool>& g_stop = stop_flag();  // also set by the web server's own failure (web.cpp)

// A number as JSON: a non-finite value (a halted vehicle's last sample) is null, which
// JSON.parse accepts and the page draws as a gap.
std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{}", v) : "null";
}
template <typename V>
std::string nums(const V& v, int n) {
  std::string out = "[";
  for (int i = 0; i < n; ++i) {
    if (i) out += ',';
    out += num(v[i]);
  }
  out += ']';
  return out;
}

// The detector's residuals against their thresholds, as the page shows them:
// ["heave 1.2e-05", ..., "spool_rr 1.7e+02*"] ('*': in alarm).
std::string residuals(const FdiStatus& f) {
  std::string out = "[";
  for (int r = 0; r < kNumResiduals; ++r) {
    if (r) out += ',';
    out += str(describe_residual(f, r));
  }
  return out + "]";
}

// The signals a frame carries envelopes of, in this order (the frame names them): the body
// accelerations, per corner the force and its demand, the paper's heave picture (true z, the
// heave sensor's reading, the observer's estimate) and the detector's residuals against their
// thresholds (|r| / threshold, no unit: 1 is the threshold). The names carry the units.
constexpr int kNumSignals = 3 + 2 * kNumCorners + 3 + kNumResiduals;
const std::array<std::string, kNumSignals>& signal_names() {
  static const auto names = [] {
    std::array<std::string, kNumSignals> n{};
    int i = 0;
    for (const char* a : {"accel_heave_m_s2", "accel_pitch_rad_s2", "accel_roll_rad_s2"})
      n[i++] = a;
    for (const char* what : {"force", "demand"})
      for (const auto c : kCornerNames) n[i++] = fmt::format("{}_{}_n", what, c);
    for (const char* z : {"z_true_m", "z_measured_m", "z_estimate_m"}) n[i++] = z;
    for (const auto r : kResidualNames) n[i++] = fmt::format("residual_{}", r);
    return n;
  }();
  return names;
}
std::array<double, kNumSignals> signal_values(const Sample& s) {
  std::array<double, kNumSignals> v{};
  int i = 0;
  v[i++] = s.accel.heave_m_s2;
  v[i++] = s.accel.pitch_rad_s2;
  v[i++] = s.accel.roll_rad_s2;
  for (int c = 0; c < kNumCorners; ++c) v[i++] = s.actuator_force_n[c];
  for (int c = 0; c < kNumCorners; ++c) v[i++] = s.desired_force_n[c];
  v[i++] = s.x[idx::kHeave];
  v[i++] = s.y[idx::kHeave];
  v[i++] = s.estimate.z_m;
  for (int r = 0; r < kNumResiduals; ++r) v[i++] = s.fdi.residual[r];
  return v;
}

// A vehicle's state reader for the envelopes: best effort (it never holds the server's writer
// back, whatever this process does), keeping every sample between two frames: 16384 samples
// is 1.6 s of the 10 kHz stream, 16 s of 1 kHz, against a frame every 33 ms. Otherwise the
// options make_client gives.
dds::ServiceClient make_feed(const CommonOptions& o) {
  dds::ClientOptions c;
  c.domain = o.domain;
  c.vehicle_id = o.vehicle;
  c.client_id = fmt::format("susp-web-{}", getpid());
  c.subscribe_state = true;
  c.best_effort_state = true;
  c.best_effort_depth = 16384;
  c.security = o.security;
  return dds::ServiceClient(c);
}

// A frame's "state": the newest sample.
std::string state_json(const StateSample& sample) {
  const Sample& s = sample.sample;
  const double ts = sample.sample_period_s;
  return fmt::format(
      R"(, "state": {{"step": {}, "t": {}, "ts": {}, "mode": {}, "accel": [{},{},{}], )"
      R"("force": {}, "demand": {}, "faults": {}, "ftc": {}, "heave_substituted": {}, )"
      R"("estimate": [{},{}], "fdi": {}, "fdi_alarms": {}, "residuals": {}, )"
      R"("alarm_bits": {}, "isolated": {}, "airborne": [{},{},{},{}]}})",
      s.step, str(sample_instant(s.step, ts)), num(ts), str(to_string(s.mode)),
      num(s.accel.heave_m_s2), num(s.accel.pitch_rad_s2), num(s.accel.roll_rad_s2),
      nums(s.actuator_force_n, 4), nums(s.desired_force_n, 4),
      str(describe_faults(s.faults, s.actuator_faults)), str(describe(s.ftc)),
      s.ftc.heave_substituted, num(s.estimate.z_m), num(s.estimate.zd_m_s), str(describe(s.fdi)),
      s.fdi.alarms != 0, residuals(s.fdi), s.fdi.alarms, str(describe_isolated(s.fdi.isolated)),
      (s.airborne & 1u) != 0, (s.airborne & 2u) != 0, (s.airborne & 4u) != 0,
      (s.airborne & 8u) != 0);
}

// A frame's "status": the server's newest, and why it halted if it did.
std::string status_json(const ServerStatus& s, const Feed& f) {
  std::string j = fmt::format(
      R"(, "status": {{"pace": {}, "rtf_target": {}, "rtf_measured": {}, "paused": {}, )"
      R"("halted": {}, "step": {}, "mode": {}, "ftc_enabled": {}, "detection_delay_s": {}, )"
      R"("ftc": {}, "faults": {}, "overruns": {}, "late_samples": {}, )"
      R"("commands_accepted": {}, "commands_rejected": {}, "external_controller": {}, )"
      R"("state_readers": {}, "tyre_contact": {}, "airborne_fraction": {}, )"
      R"("tyre_load_rms_over_static": {}, "travel_peak_over_stroke": {}, "tyres": {}}})",
      str(to_string(s.pace)), num(s.rtf_target), num(s.rtf_measured), s.paused, s.halted, s.step,
      str(to_string(s.mode)), s.ftc_enabled, num(s.detection_delay_s), str(to_string(s.ftc_action)),
      str(describe_faults(s.faults, s.actuator_faults)), s.overruns, s.late_samples,
      s.commands_accepted, s.commands_rejected, str(s.external_controller), s.state_readers,
      str(to_string(s.tyre_contact)), nums(s.airborne_fraction, kNumCorners),
      nums(s.tyre_load_rms_over_static, kNumCorners), nums(s.travel_peak_over_stroke, kNumCorners),
      str(tyres_text(s)));
  if (s.halted) {
    const Halt h = f.last_halt && f.last_halt->step == s.step ? *f.last_halt : Halt{s.step, {}};
    j += fmt::format(R"(, "halt": {})", str(halt_text(h, s.sample_period_s)));
  }
  return j;
}

}  // namespace

bool Hub::want(const std::string& vehicle) {
  std::lock_guard lock(mutex_);
  if (wanted_.size() >= kMaxVehicles && !wanted_.count(vehicle)) return false;
  wanted_.insert(vehicle);
  return true;
}

Batch Hub::next_frames(const std::string& vehicle, std::uint64_t& seq,
                       std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] {
    const auto it = published_.find(vehicle);
    return g_stop.load() || (it != published_.end() && it->second.seq != seq);
  });
  Batch b;
  const auto it = published_.find(vehicle);
  if (it == published_.end() || it->second.seq == seq) return b;
  const Published& p = it->second;
  if (seq == 0 || p.seq < seq) {  // a new stream (or the pump's feed made anew): the newest
    b.frames.push_back(p.frames.back().second);
  } else {
    if (p.frames.front().first > seq + 1) b.missed = p.frames.front().first - seq - 1;
    for (const auto& [n, frame] : p.frames)
      if (n > seq) b.frames.push_back(frame);
  }
  seq = p.seq;
  return b;
}

std::string Hub::vehicles_json(std::uint64_t& version) {
  std::lock_guard lock(mutex_);
  version = vehicles_version_;
  return vehicles_json_;
}

std::uint64_t Hub::vehicles_version() {
  std::lock_guard lock(mutex_);
  return vehicles_version_;
}

std::string Hub::fleet_json(std::uint64_t& version) {
  std::lock_guard lock(mutex_);
  version = fleet_version_;
  return fleet_json_;
}

std::uint64_t Hub::fleet_version() {
  std::lock_guard lock(mutex_);
  return fleet_version_;
}

double Hub::sample_period(const std::string& vehicle) {
  std::lock_guard lock(mutex_);
  const auto it = published_.find(vehicle);
  return it == published_.end() ? 0.0 : it->second.sample_period_s;
}

std::string Hub::command(const std::string& vehicle, const Decoded<Command>& command) {
  if (!command) return fmt::format(R"({{"sent": false, "error": {}}})", str(command.error()));
  {
    // Only a vehicle a page shows (which bounds the command clients as it bounds the feeds).
    std::lock_guard lock(mutex_);
    if (!wanted_.count(vehicle)) {
      return fmt::format(R"({{"sent": false, "error": {}}})",
                         str(fmt::format("vehicle '{}': not one this susp web shows", vehicle)));
    }
  }
  std::lock_guard lock(command_mutex_);
  auto it = commanders_.find(vehicle);
  if (it == commanders_.end()) {
    CommonOptions c = o_;
    c.vehicle = vehicle;
    it = commanders_.emplace(vehicle, make_client(c, "web", false)).first;
  }
  try {
    const auto r = it->second.send(*command, o_.timeout());
    if (!r) {
      return fmt::format(R"({{"sent": false, "error": {}}})",
                         str(fmt::format("no server answered for vehicle '{}' within {} s", vehicle,
                                         o_.timeout_s)));
    }
    return ack_json(*r, sample_period(vehicle));
  } catch (const dds::NotPermitted& e) {
    return fmt::format(R"({{"sent": false, "error": {}}})",
                       str(std::string("refused: ") + e.what()));
  }
}

void Hub::pump(dds::ServiceClient discovery) {
  std::map<std::string, Clock::time_point> seen;  // vehicle -> its last status
  std::map<std::string, ServerStatus> statuses;   // vehicle -> that status
  std::map<std::string, std::unique_ptr<Feed>> feeds;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / w_.rate_hz));
  auto next = Clock::now();
  auto next_discovery = next;
  while (!g_stop.load()) {
    const auto now = Clock::now();
    if (now >= next_discovery) {
      // Statuses arrive at 10 Hz from every server: whoever sent none for 3 s is gone.
      for (auto& s : discovery.all_statuses(std::chrono::milliseconds(5))) {
        seen[s.vehicle_id] = now;
        statuses[s.vehicle_id] = std::move(s);
      }
      std::erase_if(statuses, [&](const auto& v) { return !seen.count(v.first); });
      std::erase_if(seen, [&](const auto& v) { return now - v.second > std::chrono::seconds(3); });
      std::erase_if(statuses, [&](const auto& v) { return !seen.count(v.first); });
      // The fleet overview: one row per vehicle, from its status (no state reader each).
      std::string fleet = "[";
      for (const auto& [v, s] : statuses) {
        if (fleet.size() > 1) fleet += ',';
        fleet += fmt::format(
            R"({{"vehicle": {}, "step": {}, "t": {}, "rtf": {}, "mode": {}, "faults": {}, )"
            R"("ftc": {}, "paused": {}, "halted": {}}})",
            str(v), s.step, num(static_cast<double>(s.step) * s.sample_period_s),
            num(s.rtf_measured), str(to_string(s.mode)),
            str(describe_faults(s.faults, s.actuator_faults)), str(to_string(s.ftc_action)),
            s.paused, s.halted);
      }
      fleet += ']';
      std::string list = "[";
      for (const auto& [v, t] : seen) {
        if (list.size() > 1) list += ',';
        list += str(v);
      }
      list += ']';
      std::lock_guard lock(mutex_);
      if (list != vehicles_json_) {
        vehicles_json_ = list;
        ++vehicles_version_;
      }
      fleet_json_ = std::move(fleet);
      ++fleet_version_;
      next_discovery = now + std::chrono::milliseconds(500);
    }
    std::set<std::string> wanted;
    {
      std::lock_guard lock(mutex_);
      wanted = wanted_;
    }
    for (const auto& v : wanted) {
      if (!feeds.count(v)) {
        CommonOptions c = o_;
        c.vehicle = v;
        try {
          feeds.emplace(v, std::make_unique<Feed>(make_feed(c)));
        } catch (const std::exception& e) {
          // The vehicle a page named cannot be watched: that page gets no frame (it stays
          // "connecting") and susp web goes on. Its own vehicle failing ends it (run_web).
          if (v == o_.vehicle) throw;
          std::cerr << fmt::format("susp web: cannot watch vehicle '{}': {}\n", v, e.what());
          std::lock_guard lock(mutex_);
          wanted_.erase(v);
        }
      }
    }
    for (auto& [v, feed] : feeds) {
      std::string frame = update(*feed, v);
      std::lock_guard lock(mutex_);
      Published& p = published_[v];
      p.frames.emplace_back(++p.seq, std::move(frame));
      while (p.frames.size() > Published::kKeep) p.frames.pop_front();
      if (feed->last) p.sample_period_s = feed->last->sample_period_s;
    }
    cv_.notify_all();
    next += period;
    if (next < Clock::now()) next = Clock::now();  // behind (a busy machine): no burst
    std::this_thread::sleep_until(next);
  }
  cv_.notify_all();
}

std::string Hub::update(Feed& f, const std::string& vehicle) {
  // Every sample since the last frame (best effort, the reader keeps enough of them:
  // make_feed) into the envelopes; the newest one is the frame's state.
  std::array<Envelope, kNumSignals> env{};
  std::optional<std::uint64_t> first_step;
  std::uint64_t samples = 0;
  const std::optional<std::uint64_t> previous_last = f.last_step;
  StateSample st;
  while (f.client.take_state(st)) {
    const std::uint64_t step = st.sample.step;
    if (f.last_step && step <= *f.last_step) {
      // Back in time: the server was reset (or restarted). A new run starts here.
      f.stride = 0;
    } else if (f.last_step) {
      const std::uint64_t d = step - *f.last_step;
      if (f.stride == 0 || d < f.stride) f.stride = d;
      if (d > f.stride) f.lost += d / f.stride - 1;
    }
    f.last_step = step;
    if (!first_step) first_step = step;
    ++samples;
    const auto v = signal_values(st.sample);
    for (int i = 0; i < kNumSignals; ++i) env[i].add(v[i]);
    f.last = std::move(st);
    f.last_seen = Clock::now();
  }
  const auto now = Clock::now();
  const auto status = f.client.poll_status();
  EventReport e;
  while (f.client.take_event(e)) {
    static constexpr std::string_view kHalted = "halted: ", kFdi = "fdi: residuals in alarm -> ";
    const std::string_view text = e.text;
    if (text.substr(0, kHalted.size()) == kHalted)
      f.last_halt = Halt{e.step, std::string(text.substr(kHalted.size()))};
    if (text.substr(0, kFdi.size()) == kFdi) f.fdi_alarms = std::string(text.substr(kFdi.size()));
    f.events.push_back({e.step, e.text});
    while (f.events.size() > 64) f.events.pop_front();
  }
  const bool alive = f.last && now - f.last_seen < std::chrono::seconds(1);
  std::string j = fmt::format(R"({{"vehicle": {}, "domain": {}, "commands": {}, "alive": {})",
                              str(vehicle), o_.domain, w_.allow_commands, alive);
  if (f.last) {
    j += state_json(*f.last);
  } else {
    j += R"(, "state": null)";
  }
  if (status) {
    j += status_json(*status, f);
  } else {
    j += R"(, "status": null)";
  }
  j += fmt::format(R"(, "fdi_alarms": {})", f.fdi_alarms.empty() ? "null" : str(f.fdi_alarms));
  // The newest 8 events as text, and the newest 64 with their steps (the page's timeline).
  const double ts = f.last ? f.last->sample_period_s : 0.0;
  j += R"(, "events": [)";
  const std::size_t from = f.events.size() > 8 ? f.events.size() - 8 : 0;
  for (std::size_t i = from; i < f.events.size(); ++i) {
    if (i > from) j += ',';
    j += str(fmt::format("t = {} s: {}", sample_instant(f.events[i].step, ts), f.events[i].text));
  }
  j += R"(], "timeline": [)";
  for (std::size_t i = 0; i < f.events.size(); ++i) {
    if (i) j += ',';
    j += fmt::format(R"({{"step": {}, "text": {}}})", f.events[i].step, str(f.events[i].text));
  }
  j += ']';
  // The samples of this frame: the step range (prev: the last step of the frame before,
  // null for the first; the page checks that no range is skipped), and per signal
  // [min, max, last] over them. null when no sample came (a paused or halted server).
  if (samples > 0) {
    j += fmt::format(R"(, "span": {{"first": {}, "last": {}, "samples": {}, "stride": {}, )"
                     R"("prev": {}, "lost": {}}}, "env": [)",
                     *first_step, *f.last_step, samples, f.stride,
                     previous_last ? fmt::format("{}", *previous_last) : "null", f.lost);
    for (int i = 0; i < kNumSignals; ++i) {
      if (i) j += ',';
      const Envelope& en = env[i];
      j += std::isfinite(en.lo) ? fmt::format("[{},{},{}]", en.lo, en.hi, num(en.last))
                                : fmt::format("[null,null,{}]", num(en.last));
    }
    j += ']';
  } else {
    j += R"(, "span": null, "env": null)";
  }
  j += R"(, "signals": [)";
  for (int i = 0; i < kNumSignals; ++i) {
    if (i) j += ',';
    j += str(signal_names()[i]);
  }
  j += "]}";
  return j;
}

}  // namespace suspftc::cli::web
