// suspftc._core.run: one scenario run to the end in C++ with the GIL released, its samples
// recorded into columns that become numpy arrays without a copy.
#include <fmt/format.h>

#include <chrono>
#include <optional>

#include "array_recorder.hpp"
#include "core.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/io/sample_columns.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::python {
namespace {

py::dict run(const PyScenario& sc, std::optional<double> until_s, std::optional<double> rate_hz) {
  const Scenario& scenario = sc.scenario;
  const double ts = scenario.sample_period_s;
  const double until = until_s.value_or(scenario.duration_s);
  std::optional<Simulation> sim;
  std::optional<DecimatingRecorder> recorder;
  ArrayRecorder* rows = nullptr;  // recorder's, until it goes
  std::uint64_t every = 1;
  std::vector<SimEvent> events;
  std::optional<std::string> failure;
  const auto start = std::chrono::steady_clock::now();
  {
    // Everything from here to the arrays is C++ alone: other threads run meanwhile.
    py::gil_scoped_release release;
    sim.emplace(scenario);
    const std::uint64_t n = sim->steps_for(until);
    // The scenario's record_every, or the stride of `rate` (as suspd --record-rate).
    every = rate_hz ? decimation_steps(*rate_hz, ts, 1, "rate")
                    : static_cast<std::uint64_t>(scenario.record_every);
    auto owned = std::make_unique<ArrayRecorder>(ts, static_cast<std::size_t>(n / every + 1));
    rows = owned.get();
    recorder.emplace(std::move(owned), every);
    for (std::uint64_t k = 0; k <= n; ++k) {
      const Sample& s = sim->begin_step();
      for (const SimEvent& e : sim->events()) events.push_back(e);
      recorder->write(s);
      if (k == n) break;
      const AdvanceResult r = sim->finish_step();
      if (!r.ok) {
        failure =
            fmt::format("solver failure at t = {} s (step {}): {}",
                        sample_instant(sim->step_index(), ts), sim->step_index(), r.message.data());
        break;
      }
      // Ctrl-C ends a long run (the interpreter's signal handlers run with the GIL).
      if ((k & 16383) == 16383) {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      }
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  py::dict d = rows->take();
  py::list ev;
  for (const SimEvent& e : events) ev.append(event_dict(e, ts));
  d["events"] = ev;
  d["summary"] = run_stats_dict(sim->run_stats());
  py::dict meta;
  meta["source"] = "suspftc (Python)";
  meta["scenario"] = scenario.name;
  meta["scenario_file"] = sc.file;
  meta["overrides"] = sc.overrides;
  meta["seed"] = scenario.seed;
  meta["sample_period_s"] = ts;
  meta["every_steps"] = every;
  meta["rate_hz"] = 1.0 / (ts * static_cast<double>(every));
  meta["until_s"] = until;
  meta["wall_s"] = wall_s;
  meta["code_version"] = py::module_::import("suspftc._core").attr("code_version")();
  const IntegratorStats is = sim->integrator_stats();
  py::dict solver;
  solver["steps"] = is.steps;
  solver["rhs_evals"] = is.rhs_evals;
  solver["jacobian_evals"] = is.jacobian_evals;
  solver["error_test_failures"] = is.error_test_failures;
  meta["solver"] = solver;
  d["meta"] = meta;
  d["failure"] = failure ? py::object(py::str(*failure)) : py::object(py::none());
  return d;
}

}  // namespace

void bind_run(py::module_& m) {
  m.def("run", &run, py::arg("scenario"), py::arg("until") = py::none(),
        py::arg("rate") = py::none());
}

}  // namespace suspftc::python
