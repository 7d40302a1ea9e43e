// susp dash: a live terminal dashboard for one vehicle. ANSI escapes on the alternate screen,
// redrawn at a steady rate, sized to the terminal each frame; q quits. It survives the server
// going away and coming back ("no server" meanwhile), and shows a halted vehicle as HALTED with
// the step, time and reason until a reset.
#include <fmt/format.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <deque>
#include <iostream>
#include <thread>

#include "susp.hpp"

namespace suspftc::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_dash_signal(int) {
  g_stop.store(true);
}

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

}  // namespace

int run_dash(const CommonOptions& o, double refresh_hz) {
  auto client = make_client(o, "dash", true, /*best_effort=*/true);
  std::signal(SIGINT, on_dash_signal);
  std::signal(SIGTERM, on_dash_signal);
  RawTerminal term;
  History hist;
  std::optional<Sample> last;
  double last_ts = 0.0;           // its sample period
  std::optional<Halt> last_halt;  // the newest halt event: the reason the status does not carry
  auto last_seen = std::chrono::steady_clock::time_point{};
  const auto frame = std::chrono::duration<double>(1.0 / refresh_hz);
  auto next = std::chrono::steady_clock::now();
  while (!g_stop.load()) {
    if (const char k = term.key(); k == 'q' || k == 'Q') break;
    winsize ws{};
    ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws);
    const int cols = ws.ws_col > 20 ? ws.ws_col : 100;
    const std::size_t spark = static_cast<std::size_t>(std::max(10, cols - 40));
    StateSample st;
    bool fresh = false;
    while (client.take_state(st)) {
      last = st.sample;
      last_ts = st.sample_period_s;
      fresh = true;
    }
    const auto now = std::chrono::steady_clock::now();
    if (fresh) {
      last_seen = now;
      hist.push(*last, spark);
    }
    const auto status = client.poll_status();
    take_halt_events(client, last_halt);
    // Halted: the status says so (until a reset); the reason is the event's, for this halt.
    std::optional<Halt> halt;
    if (status && status->halted) {
      halt = last_halt && last_halt->step == status->step ? *last_halt : Halt{status->step, {}};
    }
    const bool alive = last && now - last_seen < std::chrono::seconds(1);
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
          status->rtf_target > 0 ? fmt::format(" x{}", status->rtf_target) : "",
          status->rtf_measured, status->halted ? "halted" : (status->paused ? "paused" : "running"),
          to_string(status->mode), status->ftc_enabled ? "on" : "off",
          to_string(status->ftc_action), status->overruns, status->commands_rejected);
    }
    if (halt) {
      screen += fmt::format(
          "\x1b[1;31mHALTED\x1b[0m {}\n  it cannot advance again; a reset (susp reset) starts it "
          "over\n",
          halt_details(*halt, status->sample_period_s));
    }
    if (last) {
      const Sample& s = *last;
      screen += fmt::format("faults: {}\n\n", describe_faults(s.faults, s.actuator_faults));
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
          "true/meas\n";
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
        screen +=
            fmt::format(" {}     {}    {}    {}    {}\n", kCornerNames[c],
                        tm(idx::unsprung_height(c), 1, 4), tm(idx::unsprung_velocity(c), 1, 3),
                        tm(idx::load_pressure(c), 1e-6, 3), tm(idx::spool_position(c), 1e3, 3));
      }
      screen += "\nACCELERATION (rolling)\n";
      const char* acc[] = {"zdd     [m/s2]", "thetadd [rad/s2]", "phidd   [rad/s2]"};
      const double now_acc[] = {s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2};
      for (int i = 0; i < 3; ++i) {
        screen += fmt::format(" {:<17} {:+8.3f} {}\n", acc[i], now_acc[i],
                              sparkline(hist.accel[i], spark));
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
    std::fputs(screen.c_str(), stdout);
    std::fflush(stdout);
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(frame);
    std::this_thread::sleep_until(next);
  }
  return kOk;
}

}  // namespace suspftc::cli
