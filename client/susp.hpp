#pragma once
// Shared pieces of the susp subcommands.
#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "suspftc/dds/client.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/util/decoded.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::cli {

// Exit codes, documented in the README.
inline constexpr int kOk = 0;
inline constexpr int kUsage = 2;
inline constexpr int kRejected = 3;
inline constexpr int kNoServer = 4;
inline constexpr int kHalted = 5;  // record: the vehicle halted; it cannot advance before a reset
// record: the server went away (no state and no status for --timeout) before the run's end,
// the recording's --for or its --max-size; the file ends with "# server lost at step N ...".
inline constexpr int kServerLost = 6;
// record: the file could not be opened or refused a write (a full disk, an I/O error); the
// recording stopped there, the reason is on stderr, and what the file holds stays readable
// (docs/formats.md).
inline constexpr int kWriteFailed = 7;

struct CommonOptions {
  int domain = 0;
  bool domain_given = false;  // --domain was on the command line (else the default, 0)
  std::string vehicle = "car1";
  double timeout_s = 5.0;  // how long to wait for a server
  bool json = false;
  dds::SecurityOptions security;  // --security DIR --identity NAME (off: dir empty)
  std::chrono::milliseconds timeout() const {
    return std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0));
  }
};

// "susp: no server answered for vehicle 'car1' on domain 0 within 5 s", then where to look:
// the domain and where it came from, the DDS configuration in use (CYCLONEDDS_URI or
// Cyclone's default), `susp list`. `any_vehicle`: the wait was for any vehicle (--all).
std::string no_server_message(const CommonOptions& o, bool any_vehicle = false);

// A halted vehicle: the sample it stopped at (the status' and the event's step) and why (the
// text of its event "halted: REASON"; empty when this client did not see that event: the
// vehicle halted before the client subscribed, and only the status says so).
struct Halt {
  std::uint64_t step = 0;
  std::string reason;
};
// "halted at step N (t = T s): REASON", and its part after "halted ".
std::string halt_text(const Halt& h, double sample_period_s);
std::string halt_details(const Halt& h, double sample_period_s);
// The end of a served run, as its server's last event says: "ended: ..." (it reached its
// --until or duration_s) or "stopped: ..." (a signal). A server that dies says nothing.
struct RunEnd {
  std::uint64_t step = 0;  // the run's last sample
  std::string text;        // the event's text
  bool stopped = false;    // "stopped: ", not "ended: "
};
// Takes the events waiting for this client; `last` becomes the newest halt among them, and
// `end` (when given) the run's end if its event is among them.
void take_halt_events(dds::ServiceClient& client, std::optional<Halt>& last,
                      std::optional<RunEnd>* end = nullptr);

// The arguments of susp inject and susp clear, as the command line (or susp web's page) gives
// them: names and texts, checked by the functions below.
struct FaultArgs {
  std::string sensor, actuator, kind;
  std::string at = "now";  // a sim time [s] or "now"
  std::optional<double> value, duration;
  double sigma = 0, rate = 0, amplitude = 0;
  std::optional<std::uint64_t> seed;
};
struct ClearArgs {
  std::string sensor, actuator;
  bool all = false;
};
// The command each asks for, or the usage error (the text after "susp: "): the one check of
// susp's fault, mode and ftc arguments before they travel.
Decoded<Command> inject_command(const FaultArgs& args);
Decoded<Command> clear_command(const ClearArgs& args);
Decoded<Command> mode_command(std::string_view mode);
// ftc on|off [--delay S] [--source truth|detector] ("" keeps the current source).
Decoded<Command> ftc_command(std::string_view state, std::optional<double> delay_s,
                             std::string_view source = "");
// A server's answer as JSON (susp --json, susp web): accepted, reason, effect step and time.
std::string ack_json(const CommandResult& r, double sample_period_s);

dds::ServiceClient make_client(const CommonOptions& o, const std::string& role,
                               bool subscribe_state, bool best_effort_state = false,
                               double controller_lease_s = 0.25);

// One vehicle's status as text (several lines), or as one JSON object.
std::string status_text(const ServerStatus& s, bool json);
// The tyres and the fraction of the run each wheel spent in the air, as the status has them:
// "tyres unilateral; airborne fr 36.4 %, fl 41.4 %, rr 0.7 %, rl 0 %" (linear: no wheel leaves).
std::string tyres_text(const ServerStatus& s);
// susp list: the vehicles on the domain, their servers (host, pid), pace, mode, time, state
// readers and scenario; a table, or a JSON array.
std::string list_text(std::vector<ServerStatus> all, bool json);
// susp echo: one state sample or event as a JSON object on one line.
std::string state_json(const StateSample& s);
std::string event_json(const EventReport& e, double sample_period_s);
int run_list(const CommonOptions& o, dds::ServiceClient& c);
// topic: state, status or events; rate_hz thins state samples (and paces status polls);
// count ends it after that many lines (else Ctrl-C does).
int run_echo(const CommonOptions& o, const std::string& topic, std::optional<double> rate_hz,
             std::optional<std::uint64_t> count);
// The fleet, one aligned line per vehicle sorted by id, the column names first.
std::vector<std::string> fleet_lines(std::vector<ServerStatus> all);
// susp status --all: fleet_lines, or a JSON array of status_text objects.
std::string status_table(std::vector<ServerStatus> all, bool json);

int run_dash(const CommonOptions& o, double refresh_hz, bool fleet);
int run_control(const CommonOptions& o, const std::string& law, const std::string& level,
                const std::string& scenario, double skyhook_n_s_m, double lease_s,
                int fifo_priority = 0);
// What susp record was asked for beside its file (docs/recording.md).
struct RecordChoice {
  double for_s = std::numeric_limits<double>::infinity();  // --for; inf: until the run ends
  std::optional<double> rate_hz;                           // --rate
  SplitOptions split;  // --max-size, --split-size, --split-duration
};
int run_record(const CommonOptions& o, const std::string& out, RecordFormat format,
               const RecordChoice& choice);
// record --all: every vehicle on the domain when it starts, each into DIR/<id>.csv (.mat with
// --format mat), side by side; the exit code is the first vehicle's failure, if any.
int run_record_all(const CommonOptions& o, const std::string& dir,
                   const std::optional<std::string>& format, const RecordChoice& choice);

// susp web: the browser dashboard (client/web.cpp).
struct WebOptions {
  int port = 8080;  // 0: any free port (the one taken is printed)
  std::string bind = "127.0.0.1";
  double rate_hz = 30;          // frames per second sent to each page
  bool allow_commands = false;  // the page may inject, clear, switch mode and ftc
  bool allow_remote = false;    // --bind may name a non-loopback address (docs/web.md)
};
int run_web(const CommonOptions& o, const WebOptions& w);

}  // namespace suspftc::cli
