#pragma once
// The compiled core of the Python package (suspftc._core): what its sources share. The
// pure-Python modules (python/suspftc/) build the user's objects on top of it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "suspftc/config/scenario.hpp"
#include "suspftc/sim/simulation.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc::python {

namespace py = pybind11;

// A scenario as Python holds it: the validated value and where it came from (a file and its
// overrides, for a recording's meta).
struct PyScenario {
  Scenario scenario;
  std::string file;                    // "" for a scenario from text
  std::vector<std::string> overrides;  // "key=value", in order
};

// The sample instants as the recordings hold them: step * Ts as the project prints it
// ("10.0964", util/sample_time.hpp), read back: the double nearest to that decimal, as the
// CSV's text and a MAT file's t give it (0.001, not 0.0010000000000000002).
class Instants {
 public:
  explicit Instants(double sample_period_s) : ts_(sample_period_s) {
    if (std::isfinite(ts_) && ts_ > 0.0) {
      const std::string one = sample_instant(1, ts_);
      const auto dot = one.find('.');
      decimals_ = dot == std::string::npos ? 0 : static_cast<int>(one.size() - dot - 1);
    }
  }
  double operator()(std::uint64_t step) const {
    const double t = static_cast<double>(step) * ts_;
    if (decimals_ < 0) return t;
    char text[64];
    const auto printed =
        std::to_chars(text, text + sizeof text, t, std::chars_format::fixed, decimals_);
    double back = t;
    std::from_chars(text, printed.ptr, back);
    return back;
  }

 private:
  double ts_;
  int decimals_ = -1;
};

// The sample's columns (record_columns()' names) as a dict of floats and texts.
py::dict sample_dict(const Sample& s, double sample_period_s);
// What a run measured so far (RunStats): the body accelerations' RMS and peaks, the peaks
// and saturation counters, named with their units.
py::dict run_stats_dict(const RunStats& st);
// One event: step, t, type ("mode_changed", ...) and its text (describe()).
py::dict event_dict(const SimEvent& e, double sample_period_s);
// A std::vector handed to numpy without a copy (the array owns it).
template <typename T>
py::array_t<T> to_array(std::vector<T>&& v) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free_it(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({static_cast<py::ssize_t>(owned->size())}, {sizeof(T)}, owned->data(),
                        free_it);
}

void bind_run(py::module_& m);
void bind_simulation(py::module_& m);
void bind_campaign(py::module_& m);

}  // namespace suspftc::python
