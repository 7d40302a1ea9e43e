// suspftc._core: scenarios, the recording's columns and the error mapping; runs, step-wise
// simulations and campaigns are bound in run.cpp, simulation.cpp and campaign.cpp.
#include <fmt/format.h>

#include <stdexcept>

#include "core.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/sample_columns.hpp"
#include "suspftc/service/commands.hpp"

namespace suspftc::python {
namespace {

std::vector<Override> parse_sets(const std::vector<std::string>& sets) {
  std::vector<Override> out;
  for (const auto& s : sets) out.push_back(parse_override(s));  // suspd --set's own parser
  return out;
}

}  // namespace

}  // namespace suspftc::python

PYBIND11_MODULE(_core, m) {
  using namespace suspftc;
  using namespace suspftc::python;
  m.doc() = "The compiled core of suspftc (pybind11); use the package suspftc, not this module.";

  // The loader's and the engine's messages, unchanged, as the exceptions Python code expects
  // for bad input.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ScenarioError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const campaign::CampaignError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  py::class_<PyScenario>(m, "Scenario", "A validated scenario (see suspftc.load_scenario).")
      .def_property_readonly(
          "name", [](const PyScenario& s) { return s.scenario.name; },
          "Its name (the file's name: key).")
      .def_property_readonly(
          "description", [](const PyScenario& s) { return s.scenario.description; },
          "Its description.")
      .def_property_readonly(
          "file", [](const PyScenario& s) { return s.file; },
          "The file it was loaded from (\"\" from text).")
      .def_property_readonly(
          "overrides", [](const PyScenario& s) { return s.overrides; },
          "Its overrides, \"key=value\" in order (set=, with_seed, with_mode).")
      .def_property_readonly(
          "sample_period_s", [](const PyScenario& s) { return s.scenario.sample_period_s; },
          "Ts [s].")
      .def_property_readonly(
          "duration_s", [](const PyScenario& s) { return s.scenario.duration_s; },
          "Its duration [s].")
      .def_property_readonly(
          "record_every", [](const PyScenario& s) { return s.scenario.record_every; },
          "A recording's default decimation: one sample in this many.")
      .def_property_readonly(
          "seed", [](const PyScenario& s) { return s.scenario.seed; },
          "Its seed (random faults, rough roads).")
      .def_property_readonly(
          "initial_mode",
          [](const PyScenario& s) { return std::string(to_string(s.scenario.initial_mode)); })
      .def_property_readonly(
          "actuator_limits",
          [](const PyScenario& s) {
            // What an external command is clipped to (control/external.hpp).
            const HydraulicParams& h = s.scenario.plant.hydraulic;
            py::dict d;
            d["servo_input_m"] = h.servo_input_limit_m;
            d["force_n"] = h.piston_area_m2 * h.supply_pressure_pa;
            return d;
          },
          "The largest command an actuator takes: servo input [m] and force [N] (S Ps).")
      .def(
          "with_seed",
          [](const PyScenario& s, std::uint64_t seed) {
            PyScenario c = s;
            c.scenario.seed = seed;
            c.overrides.push_back(fmt::format("seed={}", seed));
            return c;
          },
          py::arg("seed"), "The same scenario with another seed (its random faults and roads).")
      .def(
          "with_mode",
          [](const PyScenario& s, const std::string& mode) {
            const auto parsed = mode_from_string(mode);
            if (!parsed) throw std::invalid_argument("mode: " + not_a_mode(mode));
            PyScenario c = s;
            c.scenario.initial_mode = *parsed;
            c.overrides.push_back("controller.mode=" + mode);
            return c;
          },
          py::arg("mode"), "The same scenario starting in another controller mode.")
      .def("__repr__", [](const PyScenario& s) {
        return fmt::format(
            "<suspftc.Scenario '{}' ({}{}), Ts = {} s, {} s>", s.scenario.name,
            s.file.empty() ? "from text" : s.file,
            s.overrides.empty() ? "" : fmt::format(", {} overrides", s.overrides.size()),
            s.scenario.sample_period_s, s.scenario.duration_s);
      });

  m.def(
      "load_scenario",
      [](const std::string& path, const std::vector<std::string>& sets) {
        return PyScenario{load_scenario(path, parse_sets(sets)), path, sets};
      },
      py::arg("path"), py::arg("sets") = std::vector<std::string>{},
      py::call_guard<py::gil_scoped_release>());  // C++ alone: a sweep's threads load in parallel
  m.def(
      "parse_scenario",
      [](const std::string& text, const std::string& origin, const std::vector<std::string>& sets,
         const std::string& base_dir) {
        return PyScenario{parse_scenario(text, origin, parse_sets(sets), base_dir), "", sets};
      },
      py::arg("text"), py::arg("origin"), py::arg("sets") = std::vector<std::string>{},
      py::arg("base_dir") = ".", py::call_guard<py::gil_scoped_release>());
  m.def("record_columns", [] {
    std::vector<std::pair<std::string, std::string>> c;
    for (const auto& col : record_columns()) c.emplace_back(col.name, col.unit);
    return c;
  });
  m.def("code_version", [] { return campaign::code_version(); });

  bind_run(m);
  bind_simulation(m);
  bind_campaign(m);
}
