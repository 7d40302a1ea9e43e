// suspftc._core.run: one scenario run to the end in C++ with the GIL released, its samples
// recorded into columns that become numpy arrays without a copy.
#include <fmt/format.h>

#include <chrono>
#include <optional>

#include "core.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/recorder_decorators.hpp"
#include "suspftc/io/sample_columns.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::python {
namespace {

// A recorder into memory: the columns of record_columns(), numbers as arrays of doubles,
// texts as codes into a legend (the texts change rarely). Behind a DecimatingRecorder, as
// suspd's recorders are.
class ArrayRecorder final : public Recorder {
 public:
  // `rows`: the rows expected, reserved up to a bound (a long run's columns grow as they go:
  // nothing is claimed up front for rows that a Ctrl-C or a failure never brings).
  ArrayRecorder(double sample_period_s, std::size_t expected) : instant_(sample_period_s) {
    const std::size_t rows = std::min<std::size_t>(expected, std::size_t{1} << 20);
    std::size_t numeric = 0;
    for (const auto& c : record_columns()) numeric += c.unit == "-" ? 0 : 1;
    numbers_.resize(numeric - 1);  // t is kept apart
    for (auto& c : numbers_) c.reserve(rows);
    steps_.reserve(rows);
    t_.reserve(rows);
    for (auto& c : codes_) c.reserve(rows);
  }

  void write(const Sample& s) override {
    struct Out {
      ArrayRecorder& r;
      const Sample& s;
      std::size_t j = 0;
      void step(std::uint64_t k) { r.steps_.push_back(k); }
      void time(const Sample& x) { r.t_.push_back(r.instant_(x.step)); }
      void number(double v) { r.numbers_[j++].push_back(v); }
      void text(TextColumn c) {
        const auto i = static_cast<std::size_t>(c);
        if (r.rows_ == 0 || column_text_changed(r.last_, s, c)) {
          const std::string t = column_text(s, c);
          auto& legend = r.legends_[i];
          const auto at = std::find(legend.begin(), legend.end(), t);
          r.code_[i] = static_cast<std::int32_t>(at - legend.begin());
          if (at == legend.end()) legend.push_back(t);
        }
        r.codes_[i].push_back(r.code_[i]);
      }
    } out{*this, s};
    for_each_column(s, out);
    // What the text columns are computed from, for the next row's change test.
    last_.mode = s.mode;
    last_.faults = s.faults;
    last_.actuator_faults = s.actuator_faults;
    last_.ftc = s.ftc;
    last_.saturated_sensors = s.saturated_sensors;
    last_.fdi.alarms = s.fdi.alarms;
    last_.fdi.isolated = s.fdi.isolated;
    ++rows_;
  }
  void comment(std::string_view) override {}
  void flush() override {}
  void close() override {}
  std::uint64_t rows() const override { return rows_; }
  const std::string& path() const override { return path_; }

  // The columns by name: numbers as float64 arrays (step as uint64), texts as (codes, legend).
  py::dict take() {
    py::dict numbers, texts;
    std::size_t j = 0, c = 0;
    for (const auto& col : record_columns()) {
      if (col.name == "step") {
        numbers["step"] = to_array(std::move(steps_));
      } else if (col.name == "t") {
        numbers["t"] = to_array(std::move(t_));
      } else if (col.unit == "-") {
        texts[col.name.c_str()] = py::make_tuple(to_array(std::move(codes_[c])), legends_[c]);
        ++c;
      } else {
        numbers[col.name.c_str()] = to_array(std::move(numbers_[j++]));
      }
    }
    py::dict d;
    d["numbers"] = numbers;
    d["texts"] = texts;
    return d;
  }

 private:
  Instants instant_;
  std::string path_ = "<memory>";
  std::uint64_t rows_ = 0;
  std::vector<std::uint64_t> steps_;
  std::vector<double> t_;
  std::vector<std::vector<double>> numbers_;
  std::array<std::vector<std::int32_t>, kNumTextColumns> codes_;
  std::array<std::vector<std::string>, kNumTextColumns> legends_;
  std::array<std::int32_t, kNumTextColumns> code_{};
  Sample last_;
};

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
