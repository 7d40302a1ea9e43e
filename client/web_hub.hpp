#pragma once
// susp web's hub (web_hub.cpp): the pump thread that owns every DDS client and turns each
// watched vehicle's samples, status and events into JSON frames, and what civetweb's threads
// ask of it (the frames, the vehicle and fleet lists, a command). web.cpp serves them.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "susp.hpp"

namespace suspftc::cli::web {

using Clock = std::chrono::steady_clock;

// A text as a JSON string.
std::string str(std::string_view s);

// One signal over the samples of one frame. A non-finite sample (a halted vehicle's) is in
// `last` (null in JSON) but not in the extremes.
struct Envelope {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  double last = std::numeric_limits<double>::quiet_NaN();
  void add(double v) {
    last = v;
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// What the pump publishes for one vehicle: its newest frames, numbered from 1.
struct Published {
  // The newest kKeep frames (JSON, one SSE message each), oldest first, with their numbers: a
  // stream that fell behind by less than that sends each one it missed.
  static constexpr std::size_t kKeep = 90;  // 3 s at 30 frames/s
  std::deque<std::pair<std::uint64_t, std::string>> frames;
  std::uint64_t seq = 0;       // the newest frame's number; 0: none yet
  double sample_period_s = 0;  // for the acknowledgements' sim times
};

// A frame for one stream: the frames newer than the stream's, or the newest one alone for a
// stream that has none yet; `missed` counts those it fell too far behind to get.
struct Batch {
  std::vector<std::string> frames;
  std::uint64_t missed = 0;
};

// One watched vehicle, owned by the pump thread.
struct Feed {
  explicit Feed(dds::ServiceClient c) : client(std::move(c)) {}
  dds::ServiceClient client;
  std::optional<StateSample> last;
  Clock::time_point last_seen{};
  std::optional<Halt> last_halt;
  std::string fdi_alarms;  // the newest "fdi: residuals in alarm -> ..." event, or ""
  struct Event {
    std::uint64_t step;
    std::string text;
  };
  std::deque<Event> events;  // the newest few, oldest first
  // The step ranges frames covered: a frame starts where the one before it ended. A step
  // further on than the stream's stride from the sample before counts the samples between as
  // lost (best effort: a busy machine may drop some; the page says how many).
  std::optional<std::uint64_t> last_step;  // the previous frame's last sample's
  std::uint64_t stride = 0;                // steps between published samples (0: not yet seen)
  std::uint64_t lost = 0;                  // samples missed since susp web started watching
};

class Hub {
 public:
  Hub(const CommonOptions& o, const WebOptions& w) : o_(o), w_(w) { want(o.vehicle); }

  // A page asks for a vehicle: the pump subscribes to it (once). Each costs a DDS
  // participant, so a page cannot ask for more than kMaxVehicles names: false then.
  static constexpr std::size_t kMaxVehicles = 16;
  bool want(const std::string& vehicle);
  // Waits until `vehicle` has a frame newer than `seq` (or the timeout); returns the frames
  // after `seq` (none at the timeout) and moves `seq` to the newest.
  Batch next_frames(const std::string& vehicle, std::uint64_t& seq,
                    std::chrono::milliseconds timeout);
  std::string vehicles_json(std::uint64_t& version);
  std::uint64_t vehicles_version();
  std::string fleet_json(std::uint64_t& version);
  std::uint64_t fleet_version();
  double sample_period(const std::string& vehicle);
  void wake_all() { cv_.notify_all(); }

  // A command from the page, for `vehicle`: sent on a client of its own (the pump's are the
  // pump's), the answer as JSON.
  std::string command(const std::string& vehicle, const Decoded<Command>& command);

  // The pump: every 1 / rate_hz, every watched vehicle's newest state into a frame.
  // `discovery` lists the vehicles (its status reader takes every vehicle's status).
  void pump(dds::ServiceClient discovery);

 private:
  std::string update(Feed& f, const std::string& vehicle);

  CommonOptions o_;
  WebOptions w_;
  std::mutex mutex_;  // everything below up to command_mutex_
  std::condition_variable cv_;
  std::set<std::string> wanted_;
  std::map<std::string, Published> published_;
  std::string vehicles_json_ = "[]";
  std::uint64_t vehicles_version_ = 0;
  std::string fleet_json_ = "[]";  // changes at every discovery (the RTFs): no version check
  std::uint64_t fleet_version_ = 0;
  std::mutex command_mutex_;  // the command clients, one command at a time
  std::map<std::string, dds::ServiceClient> commanders_;
};

}  // namespace suspftc::cli::web
