// suspftc._core.Campaign: a campaign spec expanded into its plan and run by the campaign
// engine (campaign/campaign.hpp) on worker threads, with the GIL released: the same runs.csv,
// summary.md, criticality.csv and campaign.json as suspd --campaign.
#include "suspftc/campaign/campaign.hpp"

#include <atomic>

#include "core.hpp"

namespace suspftc::python {
namespace {

struct PyCampaign {
  campaign::Plan plan;
};

py::dict report_dict(const campaign::Report& r) {
  py::dict d;
  d["complete"] = r.complete;
  d["rows"] = r.rows;
  d["resumed"] = r.resumed;
  d["computed"] = r.computed;
  d["failed"] = r.failed;
  d["wall_s"] = r.wall_s;
  d["sim_s"] = r.sim_s;
  d["summary"] = r.summary;
  return d;
}

}  // namespace

void bind_campaign(py::module_& m) {
  py::class_<PyCampaign>(m, "Campaign")
      .def(py::init(
               [](const std::string& path) { return PyCampaign{campaign::load_campaign(path)}; }),
           py::arg("spec_path"))
      .def_property_readonly("name", [](const PyCampaign& c) { return c.plan.name; })
      .def_property_readonly("description", [](const PyCampaign& c) { return c.plan.description; })
      .def_property_readonly("spec_path", [](const PyCampaign& c) { return c.plan.spec_path; })
      .def_property_readonly("runs", [](const PyCampaign& c) { return c.plan.size(); })
      .def_property_readonly("fault_runs", [](const PyCampaign& c) { return c.plan.fault_runs(); })
      .def_property_readonly("parameter_keys",
                             [](const PyCampaign& c) { return c.plan.parameter_keys; })
      .def(
          "run",
          [](const PyCampaign& c, const std::string& out, int jobs, bool resume) {
            if (jobs < 0)
              throw std::invalid_argument(
                  "jobs: expected a number of threads >= 1, or 0 for one "
                  "per core");
            std::atomic<bool> stop{false};
            campaign::Options o;
            o.out_dir = out;
            o.jobs = jobs;
            o.resume = resume;
            o.stop = &stop;
            o.progress_period_s = 0.2;
            bool interrupted = false;
            // Called on this thread: Ctrl-C stops the campaign at the next run boundary, its
            // finished rows kept (resume=True finishes it).
            o.on_progress = [&](const campaign::Progress&) {
              py::gil_scoped_acquire acquire;
              if (PyErr_CheckSignals() != 0) {
                PyErr_Clear();
                interrupted = true;
                stop = true;
              }
            };
            campaign::Report r;
            {
              py::gil_scoped_release release;
              r = campaign::run_campaign(c.plan, o);
            }
            if (interrupted) {
              PyErr_SetNone(PyExc_KeyboardInterrupt);
              throw py::error_already_set();
            }
            return report_dict(r);
          },
          py::arg("out"), py::arg("jobs") = 0, py::arg("resume") = false);
}

}  // namespace suspftc::python
