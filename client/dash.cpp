// susp dash: a live terminal dashboard for one vehicle. ANSI escapes on the alternate screen,
// redrawn at a steady rate, sized to the terminal each frame; q quits. It survives the server
// going away and coming back ("no server" meanwhile), and shows a halted vehicle as HALTED with
// the step, time and reason until a reset.
#include <fmt/format.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <deque>
#include <iostream>
#include <map>
#include <thread>
#include <vector>

#include "susp.hpp"
#include "suspftc/cli/stop_signal.hpp"

namespace suspftc::cli {
namespace {

// Puts the terminal in non-canonical, no-echo mode and the alternate screen; restores both.
class RawTerminal {
 public:
  RawTerminal() {
    if (tcgetattr(STDIN_FILENO, &saved_) == 0) {
      termios raw = saved_;
      raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
      raw.c_cc[VMIN] = 0;
      raw.c_cc[VTIME] = 0;
      tcsetattr(STDIN_FILENO, TCSANOW, &raw);
      ok_ = true;
    }
    std::fputs("\x1b[?1049h\x1b[?25l", stdout);
  }
  ~RawTerminal() {
    std::fputs("\x1b[?25h\x1b[?1049l", stdout);
    std::fflush(stdout);
    if (ok_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  char key() const {
    char c = 0;
    return read(STDIN_FILENO, &c, 1) == 1 ? c : 0;
  }

 private:
  termios saved_{};
  bool ok_ = false;
};

std::string sparkline(const std::deque<double>& v, std::size_t width) {
  static const char* kBars[] = {"▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"};
  if (v.empty()) return std::string(width, ' ');
  double lo = v.front(), hi = v.front();
  for (double x : v) lo = std::min(lo, x), hi = std::max(hi, x);
  const double span = hi - lo > 1e-12 ? hi - lo : 1.0;
  std::string out;
  const std::size_t start = v.size() > width ? v.size() - width : 0;
  for (std::size_t i = start; i < v.size(); ++i)
    out += kBars[std::clamp(static_cast<int>((v[i] - lo) / span * 7.999), 0, 7)];
  return out;
}

struct History {
  std::array<std::deque<double>, 3> accel;
  std::array<std::deque<double>, 4> force, desired;
  void push(const Sample& s, std::size_t cap) {
    auto add = [&](std::deque<double>& d, double x) {
      d.push_back(x);
      while (d.size() > cap) d.pop_front();
    };
    add(accel[0], s.accel.heave_m_s2);
    add(accel[1], s.accel.pitch_rad_s2);
    add(accel[2], s.accel.roll_rad_s2);
    for (int i = 0; i < 4; ++i) {
      add(force[i], s.actuator_force_n[i]);
      add(desired[i], s.desired_force_n[i]);
    }
  }
};

// One vehicle's view: its own client (best-effort state: the newest sample is what counts),
// the rolling history and what it last saw.
class VehicleView {
 public:
  explicit VehicleView(const CommonOptions& o)
      : o_(o), client_(make_client(o, "dash", true, /*best_effort=*/true)) {}
  std::string frame(int cols);

 private:
  CommonOptions o_;
  dds::ServiceClient client_;
  History hist_;
  std::optional<Sample> last_;
  double last_ts_ = 0.0;           // its sample period
  std::optional<Halt> last_halt_;  // the newest halt event: the reason the status does not carry
  std::chrono::steady_clock::time_point last_seen_{};
};

std::string VehicleView::frame(int cols) {
  const std::size_t spark = static_cast<std::size_t>(std::max(10, cols - 40));
  StateSample st;
  bool fresh = false;
  while (client_.take_state(st)) {
    last_ = st.sample;
    last_ts_ = st.sample_period_s;
    fresh = true;
  }
  const auto now = std::chrono::steady_clock::now();
  if (fresh) {
    last_seen_ = now;
    hist_.push(*last_, spark);
  }
  const auto status = client_.poll_status();
  take_halt_events(client_, last_halt_);
  // Halted: the status says so (until a reset); the reason is the event's, for this halt.
  std::optional<Halt> halt;
  if (status && status->halted) {
    halt = last_halt_ && last_halt_->step == status->step ? *last_halt_ : Halt{status->step, {}};
  }
  const bool alive = last_ && now - last_seen_ < std::chrono::seconds(1);
  const auto& last = last_;
  const double last_ts = last_ts_;
  const auto& hist = hist_;
  const CommonOptions& o = o_;
  std::string screen = "\x1b[H\x1b[2J";
  screen += fmt::format("suspftc dash  vehicle {}  domain {}", o.vehicle, o.domain);
  if (!alive && !(status && (status->paused || status->halted))) {
    screen += "   \x1b[1;31mno server\x1b[0m (waiting for one to come back; q quits)\n";
  } else {
    screen +=
        fmt::format("   t = {} s  step {}{}\n", last ? sample_instant(last->step, last_ts) : "0",
                    last ? last->step : 0, halt ? "   \x1b[1;31mHALTED\x1b[0m" : "");
  }
  if (status) {
    screen += fmt::format(
        "pace {}{}  RTF {:.2f}  {}  mode {}  ftc {}: {}  overruns {}  rejected cmds {}\n",
        to_string(status->pace),
        status->rtf_target > 0 ? fmt::format(" x{}", status->rtf_target) : "", status->rtf_measured,
        status->halted ? "halted" : (status->paused ? "paused" : "running"),
        to_string(status->mode), status->ftc_enabled ? "on" : "off", to_string(status->ftc_action),
        status->overruns, status->commands_rejected);
    screen += tyres_text(*status) + "\n";
  }
  if (halt) {
    screen += fmt::format(
        "\x1b[1;31mHALTED\x1b[0m {}\n  it cannot advance again; a reset (susp reset) starts it "
        "over\n",
        halt_details(*halt, status->sample_period_s));
  }
  if (last) {
    const Sample& s = *last;
    screen += fmt::format("faults: {}\n", describe_faults(s.faults, s.actuator_faults));
    // The detector: what it holds, and each residual against its threshold (1 = at it), a
    // gauge of up to 1 and '*' for one in alarm.
    screen +=
        fmt::format("fault detector: {}   supervisor: {}\n", describe(s.fdi), describe(s.ftc));
    for (int r = 0; r < kNumResiduals; ++r) {
      const double v = s.fdi.residual[r];
      const int filled = std::isfinite(v) ? static_cast<int>(std::clamp(v, 0.0, 1.0) * 10.0) : 10;
      screen += fmt::format(" {:<9}{:>9.2g}{} [{}{}]{}", kResidualNames[r], v,
                            (s.fdi.alarms & (1u << r)) ? "*" : " ", std::string(filled, '#'),
                            std::string(10 - filled, '.'), r % 3 == 2 ? "\n" : "  ");
    }
    screen += "\n\n";
    screen += "BODY             true         measured     estimate\n";
    const char* body[] = {"z      [m]",     "dz     [m/s]", "theta  [rad]",
                          "dtheta [rad/s]", "phi    [rad]", "dphi   [rad/s]"};
    for (int i = 0; i < 6; ++i) {
      const int j = idx::kHeave + i;
      std::string est;
      if (i == 0) est = fmt::format("{:+12.5f}", s.estimate.z_m);
      if (i == 1) est = fmt::format("{:+12.5f}", s.estimate.zd_m_s);
      screen += fmt::format(" {:<15} {:+12.5f} {:+12.5f} {}\n", body[i], s.x[j], s.y[j], est);
    }
    screen +=
        "\nCORNER   z_u [m] true/meas      dz_u [m/s] true/meas    P [MPa] true/meas    z_v [mm] "
        "true/meas    wheel\n";
    for (int c = 0; c < 4; ++c) {
      // Fixed decimals, or an exponent for a value that blew up (a halted vehicle's last
      // sample), which would otherwise print hundreds of digits.
      auto num = [](double v, int decimals) {
        return std::abs(v) < 1e6 ? fmt::format("{:+.{}f}", v, decimals)
                                 : fmt::format("{:+.{}e}", v, decimals);
      };
      auto tm = [&](int j, double scale, int decimals) {
        return num(scale * s.x[j], decimals) + "/" + num(scale * s.y[j], decimals);
      };
      // The wheel in the air (a unilateral tyre's; never with the linear tyre) at this sample.
      const bool in_air = (s.airborne >> c) & 1u;
      screen += fmt::format(" {}     {}    {}    {}    {}    {}\n", kCornerNames[c],
                            tm(idx::unsprung_height(c), 1, 4), tm(idx::unsprung_velocity(c), 1, 3),
                            tm(idx::load_pressure(c), 1e-6, 3), tm(idx::spool_position(c), 1e3, 3),
                            in_air ? "\x1b[1;33min the air\x1b[0m" : "on the road");
    }
    screen += "\nACCELERATION (rolling)\n";
    const char* acc[] = {"zdd     [m/s2]", "thetadd [rad/s2]", "phidd   [rad/s2]"};
    const double now_acc[] = {s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2};
    for (int i = 0; i < 3; ++i) {
      screen +=
          fmt::format(" {:<17} {:+8.3f} {}\n", acc[i], now_acc[i], sparkline(hist.accel[i], spark));
    }
    screen += "\nACTUATOR FORCE f vs desired fd [N] (rolling)\n";
    for (int c = 0; c < 4; ++c) {
      screen += fmt::format(" {} f  {:+9.1f}        {}\n", kCornerNames[c], s.actuator_force_n[c],
                            sparkline(hist.force[c], spark));
      screen += fmt::format("    fd {:+9.1f}        {}\n", s.desired_force_n[c],
                            sparkline(hist.desired[c], spark));
    }
  }
  screen += "\nq quits\n";
  return screen;
}

// The fleet: every vehicle's status on the domain, one line each; a key focuses one.
std::string fleet_frame(const std::map<std::string, ServerStatus>& fleet, std::size_t selected,
                        const CommonOptions& o) {
  std::string screen = "\x1b[H\x1b[2J";
  screen +=
      fmt::format("suspftc dash  fleet  domain {}  {} vehicle(s)\n\n", o.domain, fleet.size());
  if (fleet.empty()) {
    screen += "no server on the domain (waiting for one; q quits)\n";
    return screen;
  }
  std::vector<ServerStatus> all;
  for (const auto& [id, st] : fleet) all.push_back(st);
  const std::vector<std::string> lines = fleet_lines(std::move(all));
  screen += "   " + lines[0] + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const bool here = i - 1 == selected;
    screen += fmt::format("{}{}{}\n", here ? "\x1b[7m > " : "   ", lines[i], here ? "\x1b[0m" : "");
  }
  screen += "\nup/down or k/j select, Enter focuses the vehicle (Esc or f comes back), q quits\n";
  return screen;
}

enum class Key { kNone, kQuit, kUp, kDown, kEnter, kBack, kOther };

Key read_key(const RawTerminal& term) {
  switch (const char c = term.key()) {
    case 0:
      return Key::kNone;
    case 'q':
    case 'Q':
      return Key::kQuit;
    case 'k':
      return Key::kUp;
    case 'j':
      return Key::kDown;
    case '\r':
    case '\n':
      return Key::kEnter;
    case 'f':
      return Key::kBack;
    case '\x1b': {
      // An arrow is ESC [ A (up) or ESC [ B (down), read at once; ESC alone goes back.
      if (term.key() != '[') return Key::kBack;
      const char a = term.key();
      return a == 'A' ? Key::kUp : a == 'B' ? Key::kDown : Key::kOther;
    }
    default:
      (void)c;
      return Key::kOther;
  }
}

}  // namespace

int run_dash(const CommonOptions& o, double refresh_hz, bool fleet_view) {
  const std::atomic<bool>& g_stop = stop_on_signals();
  RawTerminal term;
  // The fleet view reads every status on the domain; focusing a vehicle opens its own view
  // (a client of its own) and going back closes it.
  std::optional<dds::ServiceClient> fleet_client;
  if (fleet_view) fleet_client.emplace(make_client(o, "dash-fleet", false));
  std::map<std::string, ServerStatus> fleet;
  std::size_t selected = 0;
  std::optional<VehicleView> view;
  if (!fleet_view) view.emplace(o);
  const auto frame = std::chrono::duration<double>(1.0 / refresh_hz);
  auto next = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    const Key k = read_key(term);
    if (k == Key::kQuit) break;
    if (fleet_client) {
      fleet_client->poll_fleet(fleet);
      if (!fleet.empty()) selected = std::min(selected, fleet.size() - 1);
      if (view && k == Key::kBack) {
        view.reset();
      } else if (!view && k == Key::kUp && selected > 0) {
        --selected;
      } else if (!view && k == Key::kDown && selected + 1 < fleet.size()) {
        ++selected;
      } else if (!view && k == Key::kEnter && !fleet.empty()) {
        CommonOptions focus = o;
        focus.vehicle = std::next(fleet.begin(), static_cast<long>(selected))->first;
        view.emplace(focus);
      }
    }
    winsize ws{};
    ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws);
    const int cols = ws.ws_col > 20 ? ws.ws_col : 100;
    std::string screen = view ? view->frame(cols) : fleet_frame(fleet, selected, o);
    if (view && fleet_client) screen += "Esc or f: back to the fleet\n";
    std::fputs(screen.c_str(), stdout);
    std::fflush(stdout);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(frame);
    std::this_thread::sleep_until(next);
  }
  return kOk;
}

}  // namespace suspftc::cli
