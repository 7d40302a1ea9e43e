// suspftc._live: a running suspd from Python, through the client library susp uses
// (dds/client.hpp): the same commands, acknowledgements and state stream. The only part of
// the package that links DDS; the offline parts (_core) do not.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "array_recorder.hpp"
#include "commands.hpp"
#include "core.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::python {
namespace {

using std::chrono::milliseconds;

class PyClient {
 public:
  PyClient(int domain, const std::string& vehicle, const std::optional<std::string>& security,
           const std::optional<std::string>& identity, double timeout_s)
      : timeout_(milliseconds(std::llround(1e3 * timeout_s))) {
    if (!(timeout_s > 0.0) || !std::isfinite(timeout_s))
      throw std::invalid_argument(
          fmt::format("timeout = {}: expected a positive number of seconds", timeout_s));
    dds::ClientOptions o;
    o.domain = domain;
    o.vehicle_id = vehicle;
    o.client_id = fmt::format("python-{}", ::getpid());
    if (security) {
      o.security.dir = *security;
      o.security.identity = identity.value_or("");
    }
    py::gil_scoped_release release;
    client_.emplace(o);
  }

  ServerStatus status() {
    std::optional<ServerStatus> st;
    {
      py::gil_scoped_release release;
      st = client_->wait_for_status(timeout_);
    }
    if (!st) throw_timeout();
    return *st;
  }

  py::dict send(const Command& c) {
    std::optional<CommandResult> r;
    {
      py::gil_scoped_release release;
      r = client_->send(c, timeout_);
    }
    if (!r) throw_timeout();
    if (!r->accepted) throw std::invalid_argument(r->reason);  // susp: "rejected: REASON"
    py::dict d;
    d["reason"] = r->reason;
    d["effect_step"] = r->effect_step;
    d["effect_time_s"] = r->effect_time_s;
    return d;
  }

  // The state samples of `seconds` of sim time from the next one whose step is a multiple of
  // the stride (rate), with the gaps named as susp record names them.
  py::dict record(double seconds, std::optional<double> rate_hz) {
    const ServerStatus st = status();
    const double ts = st.sample_period_s;
    if (!(seconds >= 0.0) || !std::isfinite(seconds))
      throw std::invalid_argument(
          fmt::format("seconds = {}: expected a finite sim time >= 0", seconds));
    const std::uint64_t every = rate_hz ? decimation_steps(*rate_hz, ts, 1, "rate") : 1;
    const auto span = static_cast<std::uint64_t>(std::llround(seconds / ts));
    auto owned = std::make_unique<ArrayRecorder>(ts, span / every + 1);
    ArrayRecorder* rows = owned.get();
    DecimatingRecorder recorder(std::move(owned), every);
    std::vector<std::string> gaps;
    std::optional<std::string> ended;
    std::optional<std::uint64_t> first, prev;
    {
      py::gil_scoped_release release;
      client_->wait_for_state_writer(timeout_);
      StateSample s;
      for (;;) {
        if (!client_->wait_state(s, timeout_)) {
          ended = fmt::format("no state sample within {} s{}",
                              std::chrono::duration<double>(timeout_).count(),
                              prev ? fmt::format(" after step {}", *prev) : "");
          break;
        }
        const std::uint64_t k = s.sample.step;
        if (k % every != 0) continue;
        if (prev && k <= *prev) {
          gaps.push_back(fmt::format(
              "gap: server restarted after step {}; recording resumed at its step {}", *prev, k));
          first = k;
        } else if (prev && k != *prev + every) {
          gaps.push_back(fmt::format("gap: after step {} came step {} (expected {})", *prev, k,
                                     *prev + every));
        }
        if (!first) first = k;
        recorder.write(s.sample);
        prev = k;
        if (k >= *first + span) break;
        // Ctrl-C ends a long recording with what it has.
        if ((k / every) % 256 == 0) {
          py::gil_scoped_acquire acquire;
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
      }
    }
    py::dict d = rows->take();
    d["events"] = py::list();
    d["summary"] = py::dict();
    py::dict meta;
    meta["source"] = "suspftc.Client (Python)";
    meta["vehicle"] = client_->options().vehicle_id;
    meta["scenario"] = st.scenario;
    meta["scenario_file"] = st.scenario_file;
    meta["seed"] = st.scenario_seed;
    meta["sample_period_s"] = ts;
    meta["every_steps"] = every;
    meta["rate_hz"] = 1.0 / (ts * static_cast<double>(every));
    meta["until_s"] = prev ? Instants(ts)(*prev) : 0.0;
    meta["gaps"] = gaps;
    meta["ended"] = ended ? py::object(py::str(*ended)) : py::object(py::none());
    d["meta"] = meta;
    d["failure"] = py::none();
    return d;
  }

  py::object next_state(double timeout_s) {
    StateSample s;
    bool got = false;
    {
      py::gil_scoped_release release;
      client_->wait_for_state_writer(timeout_);
      got = client_->wait_state(s, milliseconds(std::llround(1e3 * timeout_s)));
    }
    if (!got) return py::none();
    return sample_dict(s.sample, s.sample_period_s);
  }

 private:
  [[noreturn]] void throw_timeout() const {
    const auto& o = client_->options();
    PyErr_SetString(
        PyExc_TimeoutError,
        fmt::format("no server answered for vehicle '{}' on domain {} within {} s", o.vehicle_id,
                    o.domain, std::chrono::duration<double>(timeout_).count())
            .c_str());
    throw py::error_already_set();
  }

  milliseconds timeout_;
  std::optional<dds::ServiceClient> client_;
};

py::dict status_dict(const ServerStatus& s) {
  py::dict d;
  d["vehicle"] = s.vehicle_id;
  d["pace"] = std::string(to_string(s.pace));
  d["rtf_target"] = s.rtf_target;
  d["rtf_measured"] = s.rtf_measured;
  d["paused"] = s.paused;
  d["halted"] = s.halted;
  d["step"] = s.step;
  d["t"] = Instants(s.sample_period_s)(s.step);
  d["sample_period_s"] = s.sample_period_s;
  d["mode"] = std::string(to_string(s.mode));
  d["ftc_enabled"] = s.ftc_enabled;
  d["detection_delay_s"] = s.detection_delay_s;
  d["faults"] = describe_faults(s.faults, s.actuator_faults);
  d["fdi"] = describe(s.fdi);
  d["commands_accepted"] = s.commands_accepted;
  d["commands_rejected"] = s.commands_rejected;
  d["solver_failures"] = s.solver_failures;
  d["scenario"] = s.scenario;
  d["scenario_file"] = s.scenario_file;
  d["seed"] = s.scenario_seed;
  d["server"] = describe(s.server);
  return d;
}

}  // namespace
}  // namespace suspftc::python

PYBIND11_MODULE(_live, m) {
  using namespace suspftc;
  using namespace suspftc::python;
  m.doc() = "suspftc's live client (DDS); use suspftc.Client, not this module.";
  py::class_<PyClient>(m, "Client")
      .def(py::init<int, const std::string&, const std::optional<std::string>&,
                    const std::optional<std::string>&, double>(),
           py::arg("domain") = 0, py::arg("vehicle") = "car1", py::arg("security") = py::none(),
           py::arg("identity") = py::none(), py::arg("timeout") = 5.0)
      .def("status", [](PyClient& c) { return status_dict(c.status()); })
      .def(
          "inject",
          [](PyClient& c, std::optional<std::string> sensor, std::optional<std::string> actuator,
             const std::string& kind, std::optional<double> value, std::optional<double> sigma,
             std::optional<double> amplitude, std::optional<double> rate_hz,
             std::optional<double> duration, std::optional<double> start,
             std::optional<std::uint64_t> seed) {
            return c.send(inject_command(
                {sensor, actuator, kind, value, sigma, amplitude, rate_hz, duration, start, seed}));
          },
          py::kw_only(), py::arg("sensor") = py::none(), py::arg("actuator") = py::none(),
          py::arg("kind"), py::arg("value") = py::none(), py::arg("sigma") = py::none(),
          py::arg("amplitude") = py::none(), py::arg("rate_hz") = py::none(),
          py::arg("duration") = py::none(), py::arg("start") = py::none(),
          py::arg("seed") = py::none())
      .def(
          "clear",
          [](PyClient& c, std::optional<std::string> sensor, std::optional<std::string> actuator) {
            return c.send(clear_command(sensor, actuator));
          },
          py::arg("sensor") = py::none(), py::kw_only(), py::arg("actuator") = py::none())
      .def(
          "mode", [](PyClient& c, const std::string& mode) { return c.send(mode_command(mode)); },
          py::arg("mode"))
      .def(
          "ftc",
          [](PyClient& c, bool enabled, std::optional<double> delay,
             std::optional<std::string> source) {
            return c.send(ftc_command(enabled, delay, source));
          },
          py::arg("enabled") = true, py::kw_only(), py::arg("delay") = py::none(),
          py::arg("source") = py::none())
      .def("pause", [](PyClient& c) { return c.send(Pause{}); })
      .def("resume", [](PyClient& c) { return c.send(Resume{}); })
      .def(
          "step", [](PyClient& c, std::uint64_t n) { return c.send(StepN{n}); }, py::arg("n") = 1)
      .def(
          "reset",
          [](PyClient& c, std::optional<std::uint64_t> seed) { return c.send(Reset{seed}); },
          py::arg("seed") = py::none())
      .def("record", &PyClient::record, py::arg("seconds"), py::arg("rate") = py::none())
      .def("next_state", &PyClient::next_state, py::arg("timeout") = 1.0);
}
