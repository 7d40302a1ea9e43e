// suspftc._core.Simulation: one vehicle stepped from Python, through the same World (commands
// checked and answered as suspd answers them) and the same external-controller path
// (Simulation::apply_external) as a controller over DDS.
//
// Between calls the sample of the current instant t_k is taken (begin_step: measured, the
// timeline applied, the internal controller run) and its input for [t_k, t_k+1) is still
// open: set_input answers it, as an external controller answers the published sample k.
// Commands (inject, clear, set_mode, ftc) act from the next sample on; the sample taken is
// what was measured at t_k.
#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "commands.hpp"
#include "core.hpp"
#include "suspftc/service/world.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::python {
namespace {

py::array_t<double> state_array(const State& x) {
  py::array_t<double> a(kNumStates);
  auto w = a.mutable_unchecked<1>();
  for (int i = 0; i < kNumStates; ++i) w(i) = x[i];
  return a;
}

class PySimulation {
 public:
  explicit PySimulation(const PyScenario& sc) : sc_(sc), world_(sc.scenario, Pace::kFast, 1.0) {
    take_sample();
  }

  // Advances n samples: closes the open input, integrates to the next instant and takes its
  // sample, n times. Returns the step index reached.
  std::uint64_t step(std::uint64_t n) {
    idle();
    if (world_.halted()) throw std::runtime_error(world_.halt_reason() + "; reset() starts again");
    // Set and cleared with the GIL held: every other entry point sees it.
    struct Busy {
      bool& flag;
      explicit Busy(bool& f) : flag(f) { flag = true; }
      ~Busy() { flag = false; }
    } busy{busy_};
    std::optional<py::gil_scoped_release> release;
    if (n >= 64) release.emplace();  // a long stretch: other threads run meanwhile
    for (std::uint64_t i = 0; i < n; ++i) {
      close_input();
      if (!world_.finish_step().ok) {
        release.reset();
        throw std::runtime_error(world_.halt_reason() + "; reset() starts again");
      }
      take_sample();
    }
    return world_.sim().step_index();
  }

  // A Python controller's command for the open sample (external mode), held from then on.
  void set_input(const std::array<double, kNumCorners>& u, const std::string& level) {
    idle();
    ExternalCommand c;
    if (level == "valve") {
      c.level = CommandLevel::kValve;
    } else if (level == "force") {
      c.level = CommandLevel::kForce;
    } else {
      throw std::invalid_argument(
          fmt::format("level: '{}' is not a command level; expected one of: valve, force", level));
    }
    for (int i = 0; i < kNumCorners; ++i) {
      if (!std::isfinite(u[static_cast<std::size_t>(i)]))
        throw std::invalid_argument(fmt::format(
            "u[{}] = {}: expected a finite {} for corner {}", i, u[static_cast<std::size_t>(i)],
            level == "valve" ? "servo input [m]" : "force [N]", kCornerNames[i]));
      c.value[i] = u[static_cast<std::size_t>(i)];
    }
    if (world_.sim().mode() != ControllerMode::kExternal && !external_requested_) {
      throw std::invalid_argument(fmt::format(
          "set_input: the vehicle is in mode {}; set_mode('external') first (the input then "
          "acts from the first external sample)",
          to_string(world_.sim().mode())));
    }
    if (world_.sim().external_pending()) {
      world_.sim().apply_external(c);  // finite: never refused
      collect_events();
    } else {
      next_command_ = c;  // for the first external sample
    }
  }

  std::string command(const Command& c) {
    idle();
    const CommandResult r = world_.apply(c);
    if (!r.accepted) throw std::invalid_argument(r.reason);
    if (const auto* m = std::get_if<SetMode>(&c))
      external_requested_ = m->mode == ControllerMode::kExternal;
    if (std::holds_alternative<Reset>(c)) {
      next_command_.reset();
      external_requested_ = false;
      events_.clear();
      take_sample();
    }
    return r.reason;
  }

  const Sample& sample() const {
    idle();
    return world_.sim().last_sample();
  }
  const Simulation& sim() const {
    idle();
    return world_.sim();
  }
  const PyScenario& scenario() const { return sc_; }
  py::list take_events() {
    idle();
    py::list l;
    for (const SimEvent& e : events_) l.append(event_dict(e, sc_.scenario.sample_period_s));
    events_.clear();
    return l;
  }

 private:
  void take_sample() {
    world_.begin_step();
    world_events_seen_ = 0;
    collect_events();
  }
  // The sample's events not collected yet: those of begin_step, then those of its answer (a
  // clipped command, a held input), which the simulation adds to the same sample's list.
  void collect_events() {
    const auto ev = world_.sim().events();
    for (std::size_t i = world_events_seen_; i < ev.size(); ++i) {
      if (events_.size() < kMaxEvents) events_.push_back(ev[i]);
    }
    world_events_seen_ = ev.size();
  }
  void close_input() {
    Simulation& sim = world_.sim();
    if (sim.external_pending()) {
      if (next_command_) {
        sim.apply_external(*next_command_);
        next_command_.reset();
      } else {
        sim.hold_external();  // the last command acts on (a zero-order hold)
      }
    }
    collect_events();
  }

  // A long step() runs without the GIL: another thread's call meanwhile would race with it.
  void idle() const {
    if (busy_)
      throw std::runtime_error(
          "Simulation: a step() is running on another thread; use one thread per Simulation");
  }

  static constexpr std::size_t kMaxEvents = 100000;  // until take_events(): bounded memory
  PyScenario sc_;
  World world_;
  std::optional<ExternalCommand> next_command_;
  bool external_requested_ = false;
  bool busy_ = false;  // a step() in progress (its GIL released)
  std::vector<SimEvent> events_;
  std::size_t world_events_seen_ = 0;
};

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<PySimulation>(m, "Simulation")
      .def(py::init<const PyScenario&>(), py::arg("scenario"))
      .def("step", &PySimulation::step, py::arg("n") = 1)
      .def("set_input", &PySimulation::set_input, py::arg("u"), py::arg("level") = "valve")
      .def_property_readonly("step_index", [](const PySimulation& s) { return s.sample().step; })
      .def_property_readonly(
          "t",
          [](const PySimulation& s) {
            return Instants(s.scenario().scenario.sample_period_s)(s.sample().step);
          })
      .def_property_readonly("state",
                             [](const PySimulation& s) { return state_array(s.sample().x); })
      .def_property_readonly("measurements",
                             [](const PySimulation& s) { return state_array(s.sample().y); })
      .def_property_readonly("controller_measurements",
                             [](const PySimulation& s) { return state_array(s.sample().y_ctrl); })
      .def_property_readonly("sample",
                             [](const PySimulation& s) {
                               return sample_dict(s.sample(),
                                                  s.scenario().scenario.sample_period_s);
                             })
      .def_property_readonly("travel",
                             [](const PySimulation& s) {
                               // z_s - z_u per corner [m], as the campaign's travel metric.
                               const Sample& x = s.sample();
                               const CornerKinematics kin =
                                   s.sim().plant().corner_kinematics(BodyPose::from_state(x.x));
                               std::array<double, kNumCorners> t{};
                               for (int i = 0; i < kNumCorners; ++i)
                                 t[static_cast<std::size_t>(i)] =
                                     kin.body_height_m[i] - x.x[idx::unsprung_height(i)];
                               return t;
                             })
      .def_property_readonly("tyre_load",
                             [](const PySimulation& s) {
                               // k_u (z_u - z_r) per corner [N]: the tyre load's variation.
                               const Sample& x = s.sample();
                               const CornerArray& ku =
                                   s.sim().plant().params().vehicle.tyre_stiffness_n_m;
                               std::array<double, kNumCorners> f{};
                               for (int i = 0; i < kNumCorners; ++i) {
                                 const auto c = static_cast<std::size_t>(i);
                                 f[c] = ku[c] * (x.x[idx::unsprung_height(i)] - x.road_height_m[i]);
                               }
                               return f;
                             })
      .def_property_readonly(
          "mode", [](const PySimulation& s) { return std::string(to_string(s.sim().mode())); })
      .def_property_readonly("ftc_enabled",
                             [](const PySimulation& s) { return s.sim().ftc_enabled(); })
      .def_property_readonly(
          "summary", [](const PySimulation& s) { return run_stats_dict(s.sim().run_stats()); })
      .def_property_readonly("scenario", &PySimulation::scenario)
      .def("take_events", &PySimulation::take_events)
      .def(
          "inject",
          [](PySimulation& s, std::optional<std::string> sensor,
             std::optional<std::string> actuator, const std::string& kind,
             std::optional<double> value, std::optional<double> sigma,
             std::optional<double> amplitude, std::optional<double> rate_hz,
             std::optional<double> duration, std::optional<double> start,
             std::optional<std::uint64_t> seed) {
            return s.command(inject_command(
                {sensor, actuator, kind, value, sigma, amplitude, rate_hz, duration, start, seed}));
          },
          py::kw_only(), py::arg("sensor") = py::none(), py::arg("actuator") = py::none(),
          py::arg("kind"), py::arg("value") = py::none(), py::arg("sigma") = py::none(),
          py::arg("amplitude") = py::none(), py::arg("rate_hz") = py::none(),
          py::arg("duration") = py::none(), py::arg("start") = py::none(),
          py::arg("seed") = py::none())
      .def(
          "clear",
          [](PySimulation& s, std::optional<std::string> sensor,
             std::optional<std::string> actuator) {
            return s.command(clear_command(sensor, actuator));
          },
          py::arg("sensor") = py::none(), py::kw_only(), py::arg("actuator") = py::none())
      .def(
          "set_mode",
          [](PySimulation& s, const std::string& mode) { return s.command(mode_command(mode)); },
          py::arg("mode"))
      .def(
          "ftc",
          [](PySimulation& s, bool enabled, std::optional<double> delay,
             std::optional<std::string> source) {
            return s.command(ftc_command(enabled, delay, source));
          },
          py::arg("enabled") = true, py::kw_only(), py::arg("delay") = py::none(),
          py::arg("source") = py::none())
      .def(
          "reset",
          [](PySimulation& s, std::optional<std::uint64_t> seed) { return s.command(Reset{seed}); },
          py::arg("seed") = py::none());
}

}  // namespace suspftc::python
