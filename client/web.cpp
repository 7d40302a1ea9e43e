// susp web: a browser dashboard for the vehicles of one domain. A separate process, like susp
// dash: it subscribes to the vehicle as any client does (best-effort state, so it never
// slows the server, keeping every sample between two frames: make_feed), and serves one
// embedded page (client/web/index.html) over civetweb, which is the HTTP
// server: no HTTP parsing here. The page gets its data as Server-Sent Events, one frame per
// 1 / rate_hz (a browser draws at 60 Hz at most; 1 kHz of samples would only cost it).
// Each frame carries, per plotted signal, the min / max / last of EVERY sample since the last
// frame (so a one-sample peak of the stream is in the page's envelope), and the step range it
// covers. The page draws with uPlot, embedded with it at build time (client/web/vendor): the
// machine it runs on may have no internet.
//
// Threads: one pump thread owns every DDS client (ServiceClient is not shared between
// threads) and turns the samples, status and events of each watched vehicle into a JSON
// frame (the newest few kept, so a stream that falls a little behind skips none); civetweb's worker
// threads serve the page and one event stream each, waiting for the pump's next frame. Commands
// (only with --allow-commands) go through the checks of susp inject / clear / mode / ftc
// (commands.cpp) and a client of their own per vehicle, and the page shows the server's
// acknowledgement.
//
// Security (docs/web.md): a page that the operator's browser opens on another site must not be
// able to command the vehicle, nor read it. So every request must name this server in its Host
// (DNS rebinding gives another name) and, when the browser says where it comes from (Origin),
// come from this server's own page; a command must carry the page's token, a random secret that
// only the page this server served holds (a page of another origin cannot read it). No CORS
// header is ever sent: civetweb's defaults ("*") would let any site send and read.
#include <arpa/inet.h>
#include <civetweb.h>
#include <fmt/format.h>
#include <ifaddrs.h>
#include <sys/random.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <deque>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "susp.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/util/json.hpp"
#include "suspftc/util/names.hpp"
#include "web_hub.hpp"

namespace suspftc::cli {

extern const char* const kWebPage;  // client/web/index.html, embedded at build time

namespace {
using web::Batch;
using web::Clock;
using web::Hub;
using web::str;

std::atomic<bool>& g_stop = stop_flag();  // also set by the server's own failure below

// The page's token: 32 bytes (256 bits) from the kernel's CSPRNG, as 64 hex digits, made once
// per susp web. Not derived from anything a page of another site could know or guess.
std::string make_token() {
  std::array<unsigned char, 32> bytes{};
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(fmt::format("web: cannot draw the page's token from getrandom: {}",
                                           std::strerror(errno)));
    }
    got += static_cast<std::size_t>(n);
  }
  std::string hex;
  for (const unsigned char b : bytes) hex += fmt::format("{:02x}", b);
  return hex;
}

// Whether `given` is `secret`, in a time that does not depend on where they first differ (so
// that timing does not reveal the token a digit at a time). The length is not a secret.
bool same_secret(std::string_view given, std::string_view secret) {
  if (given.size() != secret.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < secret.size(); ++i)
    diff |= static_cast<unsigned char>(given[i] ^ secret[i]);
  return diff == 0;
}

bool is_loopback(in_addr a) {
  return (ntohl(a.s_addr) >> 24) == 127;  // 127.0.0.0/8
}

// Whether `a` is an IPv4 address of one of this machine's interfaces now (for --bind 0.0.0.0,
// which serves every one of them; read per request, as interfaces come and go).
bool is_own_address(in_addr a) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool found = false;
  for (const ifaddrs* i = list; i && !found; i = i->ifa_next) {
    if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET)
      found = reinterpret_cast<const sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == a.s_addr;
  }
  freeifaddrs(list);
  return found;
}

// A Host header's or an origin's "name[:port]", the name lower case; the port is 80 when absent
// (browsers leave out the default port).
struct Authority {
  std::string name;
  int port = 80;
  bool operator==(const Authority&) const = default;
};
std::optional<Authority> parse_authority(std::string_view s) {
  Authority a;
  const auto colon = s.rfind(':');
  if (colon != std::string_view::npos) {
    const std::string_view p = s.substr(colon + 1);
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), a.port);
    if (p.empty() || ec != std::errc() || end != p.data() + p.size() || a.port <= 0 ||
        a.port > 65535)
      return std::nullopt;
    s = s.substr(0, colon);
  }
  if (s.empty()) return std::nullopt;
  for (const char c : s) a.name += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return a;
}

// Which names a request may give for this server (its Host header, its page's origin): the
// address it listens on, as an IPv4 literal; localhost and 127.0.0.1 too when that is loopback;
// with --bind 0.0.0.0 (--allow-remote) any address of this machine. Never another name: a page
// of another site that rebinds its own name to this machine's address still sends its name.
struct HostPolicy {
  in_addr bind{};

  bool any() const { return bind.s_addr == htonl(INADDR_ANY); }
  bool accepts(const Authority& a, int port) const {
    if (a.port != port) return false;
    if (a.name == "localhost") return any() || is_loopback(bind);
    in_addr named{};
    if (inet_pton(AF_INET, a.name.c_str(), &named) != 1) return false;
    if (named.s_addr == bind.s_addr) return true;
    if (is_loopback(bind)) return named.s_addr == htonl(INADDR_LOOPBACK);
    return any() && is_own_address(named);
  }
  std::string expected(int port) const {
    std::array<char, INET_ADDRSTRLEN> text{};
    inet_ntop(AF_INET, &bind, text.data(), text.size());
    if (any())
      return fmt::format("an IPv4 address of this machine with port {}, or localhost:{}", port,
                         port);
    if (bind.s_addr == htonl(INADDR_LOOPBACK))
      return fmt::format("{}:{} (or localhost:{})", text.data(), port, port);
    if (is_loopback(bind))
      return fmt::format("{}:{} (or localhost:{}, 127.0.0.1:{})", text.data(), port, port, port);
    return fmt::format("{}:{}", text.data(), port);
  }
};

struct Server {
  Hub& hub;
  const WebOptions& web;
  const CommonOptions& common;
  std::string token;  // the page's secret: a command must carry it (X-Susp-Token)
  std::string page;   // the page with its token in it
  HostPolicy hosts;
  std::atomic<int> port{0};  // the port listened on, set once civetweb listens (--port 0: any)
};

// A query or form field, or nullopt when absent.
std::optional<std::string> field(const char* data, std::size_t size, const char* name) {
  if (!data) return std::nullopt;
  std::array<char, 512> buf{};
  const int n = mg_get_var(data, size, name, buf.data(), buf.size());
  if (n < 0) return std::nullopt;
  return std::string(buf.data(), static_cast<std::size_t>(n));
}

// Headers on every answer: no caching (the page holds the token), no framing by another site
// (a framed page would send its token for the clicks a hidden overlay steals), no reading of
// the answer by a page of another origin through an embedding tag. No Access-Control-* header.
constexpr const char* kSecurityHeaders =
    "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nX-Frame-Options: DENY\r\n"
    "Content-Security-Policy: frame-ancestors 'none'\r\n"
    "Cross-Origin-Resource-Policy: same-origin\r\nReferrer-Policy: no-referrer\r\n";

void send_text(mg_connection* conn, int code, const char* type, const std::string& body) {
  mg_printf(conn,
            "HTTP/1.1 %d %s\r\nContent-Type: %s\r\nContent-Length: %zu\r\n%s"
            "Connection: close\r\n\r\n",
            code, mg_get_response_code_text(conn, code), type, body.size(), kSecurityHeaders);
  mg_write(conn, body.data(), body.size());
}
void send_error(mg_connection* conn, int code, const std::string& error) {
  send_text(conn, code, "application/json",
            fmt::format(R"({{"sent": false, "error": {}}})", str(error)));
}

// Before any handler, for every request (civetweb calls it before its own CORS answer to a
// preflight): the Host must name this server (else 421) and the Origin, when the browser sends
// one, must be this server's own page's (else 403). Returns the status sent, or 0 to go on.
int check_request(mg_connection* conn) {
  const auto& server = *static_cast<const Server*>(mg_get_user_data(mg_get_context(conn)));
  const char* host = mg_get_header(conn, "Host");
  const auto authority = parse_authority(host ? host : "");
  const int port = server.port.load();
  if (!authority || !server.hosts.accepts(*authority, port)) {
    send_error(conn, 421,
               fmt::format("Host '{}': expected {}, the address this susp web listens on (a "
                           "page that reaches it under another name is refused)",
                           host ? host : "", server.hosts.expected(port)));
    return 421;
  }
  if (const char* origin = mg_get_header(conn, "Origin")) {
    constexpr std::string_view kHttp = "http://";
    const std::string_view o = origin;
    const auto from =
        o.substr(0, kHttp.size()) == kHttp ? parse_authority(o.substr(kHttp.size())) : std::nullopt;
    if (!from || !(*from == *authority)) {
      send_error(conn, 403,
                 fmt::format("Origin '{}': expected this page's own origin http://{} (requests "
                             "from a page of another site are refused)",
                             o, host));
      return 403;
    }
  }
  return 0;
}

int page_handler(mg_connection* conn, void* data) {
  const auto& server = *static_cast<const Server*>(data);
  if (std::string_view(mg_get_request_info(conn)->request_method) != "GET") {
    send_error(conn, 405, "expected a GET");
    return 405;
  }
  send_text(conn, 200, "text/html; charset=utf-8", server.page);
  return 200;
}

// GET /events?vehicle=ID: the vehicle's frames as Server-Sent Events ("vehicles" events when
// the list of visible vehicles changes), until the page goes away or susp web stops.
int events_handler(mg_connection* conn, void* data) {
  auto& server = *static_cast<Server*>(data);
  const mg_request_info* ri = mg_get_request_info(conn);
  if (std::string_view(ri->request_method) != "GET") {
    send_error(conn, 405, "expected a GET");
    return 405;
  }
  const char* q = ri->query_string;
  std::string vehicle = field(q, q ? std::strlen(q) : 0, "vehicle").value_or(server.common.vehicle);
  if (vehicle.empty()) vehicle = server.common.vehicle;
  if (vehicle.size() > 64) {  // the topics' vehicle_id is a string<64>
    send_text(conn, 400, "text/plain", "vehicle: expected a vehicle id of at most 64 characters\n");
    return 400;
  }
  if (!server.hub.want(vehicle)) {
    send_text(conn, 503, "text/plain",
              fmt::format("vehicle '{}': this susp web already watches {} vehicles, the most it "
                          "takes\n",
                          vehicle, Hub::kMaxVehicles));
    return 503;
  }
  mg_printf(conn,
            "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\n%s"
            "Connection: close\r\n\r\nretry: 1000\n\n",
            kSecurityHeaders);
  std::uint64_t seq = 0, vehicles_version = ~0ull, fleet_version = ~0ull;
  while (!g_stop.load()) {
    std::string out;
    if (server.hub.vehicles_version() != vehicles_version)
      out = "event: vehicles\ndata: " + server.hub.vehicles_json(vehicles_version) + "\n\n";
    if (server.hub.fleet_version() != fleet_version)
      out += "event: fleet\ndata: " + server.hub.fleet_json(fleet_version) + "\n\n";
    const Batch b = server.hub.next_frames(vehicle, seq, std::chrono::seconds(1));
    // Frames this stream fell too far behind for: said, so the page counts the gap.
    if (b.missed) out += fmt::format("event: missed\ndata: {}\n\n", b.missed);
    for (const auto& frame : b.frames) out += "data: " + frame + "\n\n";
    // A comment line when there is nothing new: a page that went away makes the write fail.
    if (b.frames.empty()) out += ": idle\n\n";
    if (mg_write(conn, out.data(), out.size()) <= 0) break;
  }
  return 200;
}

// POST /command (form fields: vehicle, verb = inject | clear | mode | ftc, and the fields of
// the susp subcommand of that name): the server's acknowledgement as JSON.
int command_handler(mg_connection* conn, void* data) {
  auto& server = *static_cast<Server*>(data);
  const mg_request_info* ri = mg_get_request_info(conn);
  if (std::string_view(ri->request_method) != "POST") {
    send_text(conn, 405, "application/json", R"({"sent": false, "error": "expected a POST"})");
    return 405;
  }
  if (!server.web.allow_commands) {
    send_text(
        conn, 403, "application/json",
        R"({"sent": false, "error": "read-only: susp web was started without --allow-commands"})");
    return 403;
  }
  // The page's token: only the page this susp web served has it (a page of another origin can
  // neither read that page nor guess 256 bits).
  const char* token = mg_get_header(conn, "X-Susp-Token");
  if (!token || !same_secret(token, server.token)) {
    send_error(conn, 403,
               fmt::format("{} X-Susp-Token: expected this susp web's token, which its page "
                           "sends with each command (reload the page if susp web was restarted)",
                           token ? "wrong" : "no"));
    return 403;
  }
  std::array<char, 4096> body{};
  std::size_t size = 0;
  for (int n;
       size < body.size() && (n = mg_read(conn, body.data() + size, body.size() - size)) > 0;)
    size += static_cast<std::size_t>(n);
  const auto get = [&](const char* name) { return field(body.data(), size, name); };
  std::string error;
  // An optional number: absent or empty is none; anything else must be a whole number.
  const auto number = [&](const char* name) -> std::optional<double> {
    const auto v = get(name);
    if (!v || v->empty()) return std::nullopt;
    double d = 0;
    const auto [end, ec] = std::from_chars(v->data(), v->data() + v->size(), d);
    if (ec != std::errc() || end != v->data() + v->size() || !std::isfinite(d)) {
      if (error.empty()) error = fmt::format("{} = '{}': expected a number", name, *v);
      return std::nullopt;
    }
    return d;
  };
  const std::string verb = get("verb").value_or("");
  const std::string vehicle = get("vehicle").value_or(server.common.vehicle);
  Decoded<Command> command =
      Malformed{fmt::format("verb = '{}': expected one of: inject, clear, mode, ftc", verb)};
  if (verb == "inject") {
    FaultArgs a;
    a.sensor = get("sensor").value_or("");
    a.actuator = get("actuator").value_or("");
    a.kind = get("kind").value_or("");
    a.at = get("at").value_or("now");
    if (a.at.empty()) a.at = "now";
    a.value = number("value");
    a.duration = number("for");
    a.sigma = number("sigma").value_or(0);
    a.rate = number("rate").value_or(0);
    a.amplitude = number("amplitude").value_or(0);
    if (const auto seed = number("seed")) {
      if (*seed >= 0 && *seed == std::floor(*seed) && *seed < 1.8e19) {
        a.seed = static_cast<std::uint64_t>(*seed);
      } else if (error.empty()) {
        error = fmt::format("seed = {}: expected a whole number >= 0", *seed);
      }
    }
    command = inject_command(a);
  } else if (verb == "clear") {
    ClearArgs a;
    a.sensor = get("sensor").value_or("");
    a.actuator = get("actuator").value_or("");
    a.all = get("all").value_or("") == "1";
    command = clear_command(a);
  } else if (verb == "mode") {
    command = mode_command(get("mode").value_or(""));
  } else if (verb == "ftc") {
    command = ftc_command(get("state").value_or(""), number("delay"), get("source").value_or(""));
  }
  if (!error.empty()) command = Malformed{error};
  const std::string answer = server.hub.command(vehicle, command);
  send_text(conn, 200, "application/json", answer);
  return 200;
}

// civetweb's own words for what went wrong: while it starts, the first one is kept for the
// error message (mg_start2 itself only says "Failed to setup server ports"); later, logged.
std::mutex g_log_mutex;
bool g_starting = true;
std::string g_start_error;
int on_log(const mg_connection*, const char* message) {
  std::lock_guard lock(g_log_mutex);
  if (!g_starting) {
    std::cerr << "susp web: civetweb: " << message << "\n";
  } else if (g_start_error.empty()) {
    g_start_error = message;
  }
  return 1;
}

}  // namespace

int run_web(const CommonOptions& o, const WebOptions& w) {
  in_addr addr{};
  if (inet_pton(AF_INET, w.bind.c_str(), &addr) != 1) {
    std::cerr << fmt::format(
        "susp: web --bind '{}': expected an IPv4 address of this machine, such as 127.0.0.1 "
        "(this machine only) or 0.0.0.0 (every interface, with --allow-remote)\n",
        w.bind);
    return kUsage;
  }
  // Beyond this machine the page is plain HTTP with no login: whoever reaches the port sees the
  // vehicle, and whoever loads the page gets its token. So only when asked for, with a warning.
  if (!is_loopback(addr) && !w.allow_remote) {
    std::cerr << fmt::format(
        "susp: web --bind {}: not a loopback address (127.x.x.x); serving the page beyond this "
        "machine needs --allow-remote (plain HTTP, no login: anyone who reaches it sees the "
        "vehicle)\n",
        w.bind);
    return kUsage;
  }
  // Made here, before the page is served: a security file or identity that cannot work fails
  // susp web at once, through main's catch, as it fails every subcommand.
  auto discovery = make_client(o, "web-list", false);
  Hub hub(o, w);
  Server server{hub, w, o, make_token(), kWebPage, HostPolicy{addr}};
  {
    // The page's one placeholder for the token (client/web/index.html).
    static constexpr std::string_view kPlaceholder = "SUSP_WEB_TOKEN";
    const auto at = server.page.find(kPlaceholder);
    if (at == std::string::npos || server.page.find(kPlaceholder, at + 1) != std::string::npos)
      throw std::logic_error("susp web's page: expected one SUSP_WEB_TOKEN placeholder");
    server.page.replace(at, kPlaceholder.size(), server.token);
  }
  mg_init_library(0);
  const std::string ports = fmt::format("{}:{}", w.bind, w.port);
  // Threads: one per open page (its event stream) and one per command in flight. CORS off:
  // civetweb's defaults ("*") answer any site's preflight with leave to send anything.
  const char* options[] = {"listening_ports",
                           ports.c_str(),
                           "num_threads",
                           "16",
                           "enable_directory_listing",
                           "no",
                           "access_control_allow_origin",
                           "",
                           "access_control_allow_methods",
                           "",
                           "access_control_allow_headers",
                           "",
                           nullptr};
  mg_callbacks callbacks{};
  callbacks.log_message = on_log;
  callbacks.begin_request = check_request;
  mg_init_data init{&callbacks, &server, options};
  std::array<char, 256> error_text{};
  unsigned error_code = 0;
  mg_error_data error{&error_code, error_text.data(), error_text.size()};
  mg_context* ctx = mg_start2(&init, &error);
  {
    std::lock_guard lock(g_log_mutex);
    g_starting = false;
  }
  if (!ctx) {
    std::cerr << fmt::format(
        "susp: web: cannot listen on {} ({}): expected a free port (--port) on an address of "
        "this machine (--bind)\n",
        ports, g_start_error.empty() ? error_text.data() : g_start_error.c_str());
    mg_exit_library();
    return kUsage;
  }
  mg_set_request_handler(ctx, "/$", page_handler, &server);
  mg_set_request_handler(ctx, "/events$", events_handler, &server);
  mg_set_request_handler(ctx, "/command$", command_handler, &server);
  std::array<mg_server_port, 4> bound{};
  const int n = mg_get_server_ports(ctx, static_cast<int>(bound.size()), bound.data());
  const int port = n > 0 ? bound[0].port : w.port;
  // Until here a request is refused (port 0 matches no Host): none is expected before the
  // serving line below.
  server.port.store(port);
  if (!is_loopback(addr)) {
    std::cerr << fmt::format(
        "susp web: warning: --allow-remote: serving on {}:{} over plain HTTP (no TLS, no login): "
        "anyone who reaches it can watch the vehicle{}\n",
        w.bind, port,
        w.allow_commands
            ? fmt::format(", and whoever loads the page gets its token and commands "
                          "the vehicle as this susp web ({})",
                          o.security.enabled() ? "identity '" + o.security.identity + "'"
                                               : "no DDS Security")
            : "");
  }
  stop_on_signals();
  // The pump's failure (a DDS client that cannot be made: a bad security identity, say) ends
  // susp web as main's catch would: the message, exit code 2.
  std::atomic<bool> failed{false};
  std::thread pump([&] {
    try {
      hub.pump(std::move(discovery));
    } catch (const std::exception& e) {
      std::cerr << "susp: " << e.what() << "\n";
      failed.store(true);
      g_stop.store(true);
    }
  });
  // The line a script (or the test) waits for: the page is served from here on.
  std::cout << fmt::format(
                   "susp web: serving vehicle '{}' of domain {} on http://{}:{}/ ({}, "
                   "{} frames/s; Ctrl-C stops)\n",
                   o.vehicle, o.domain, w.bind, port,
                   w.allow_commands ? "commands allowed" : "read-only", w.rate_hz)
            << std::flush;
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  hub.wake_all();
  pump.join();
  mg_stop(ctx);
  mg_exit_library();
  return failed.load() ? kUsage : kOk;
}

}  // namespace suspftc::cli
