#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "suspd.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspd {
namespace {

// --vehicles: N (ids car1..carN) or a comma-separated list of ids.
std::vector<std::string> fleet_ids(const std::string& spec) {
  std::vector<std::string> ids;
  if (!spec.empty() && spec.find_first_not_of("0123456789") == std::string::npos) {
    const long n = std::stol(spec.substr(0, 6));
    if (n < 1 || n > 1000 || spec.size() > 6) {
      throw std::invalid_argument(
          fmt::format("--vehicles {}: expected 1 to 1000 vehicles, or a list of ids", spec));
    }
    for (long i = 1; i <= n; ++i) ids.push_back(fmt::format("car{}", i));
    return ids;
  }
  std::stringstream in(spec);
  for (std::string id; std::getline(in, id, ',');) ids.push_back(id);
  if (!spec.empty() && spec.back() == ',') ids.emplace_back();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const std::string& id = ids[i];
    if (std::find(ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(i), id) !=
        ids.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: vehicle id '{}' is given twice; expected distinct ids", spec, id));
    }
    if (id.empty() || id.find_first_of(" \t") != std::string::npos) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: an empty id or one with a space; expected a number of vehicles or "
          "ids separated by commas, e.g. --vehicles car1,car2,truck",
          spec));
    }
  }
  return ids;
}

// The --record file of one vehicle of a fleet: run.csv -> run_car2.csv.
std::string fleet_record_path(const std::string& path, const std::string& id) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "_" + id + p.extension().string())).string();
}

// The vehicles of a fleet file (the scenario's `vehicles:` list): all of them, or the ones
// --vehicles picks (several processes, on several hosts, may share one file).
std::vector<std::string> file_fleet_ids(const Options& opt,
                                        const std::vector<std::string>& listed) {
  if (opt.vehicles.empty()) return listed;
  if (opt.vehicles.find_first_not_of("0123456789") == std::string::npos) {
    throw std::invalid_argument(
        fmt::format("--vehicles {}: {} lists its vehicles ({}); expected ids from it, or no "
                    "--vehicles to serve them all",
                    opt.vehicles, opt.scenario, fmt::join(listed, ", ")));
  }
  const std::vector<std::string> ids = fleet_ids(opt.vehicles);
  for (const auto& id : ids) {
    if (std::find(listed.begin(), listed.end(), id) == listed.end()) {
      throw std::invalid_argument(fmt::format(
          "--vehicles {}: vehicle '{}' is not in {}'s vehicles list ({}); expected ids from it, "
          "or no --vehicles to serve them all",
          opt.vehicles, id, opt.scenario, fmt::join(listed, ", ")));
    }
  }
  return ids;
}

// Every vehicle's scenario, and the --set overrides it was loaded with (those of all, then
// its own --vehicle-set).
struct FleetScenarios {
  std::vector<suspftc::Scenario> scenarios;
  std::vector<std::vector<std::string>> sets_of;
};
FleetScenarios fleet_scenarios(const Options& opt, const std::vector<std::string>& ids,
                               const std::vector<std::string>& listed) {
  using namespace suspftc;
  // Every vehicle's scenario first: bad input is refused before anything joins the domain.
  std::map<std::string, std::vector<std::string>> own_sets;
  for (const auto& vs : opt.vehicle_sets) {
    const auto colon = vs.find(':');
    const std::string id = colon == std::string::npos ? "" : vs.substr(0, colon);
    if (colon == std::string::npos || std::find(ids.begin(), ids.end(), id) == ids.end()) {
      throw std::invalid_argument(
          fmt::format("--vehicle-set {}: expected ID:key=value with ID one of --vehicles ({})", vs,
                      fmt::join(ids, ", ")));
    }
    own_sets[id].push_back(vs.substr(colon + 1));
  }
  std::vector<Scenario> scenarios;
  std::vector<std::vector<std::string>> sets_of;
  for (const auto& id : ids) {
    std::vector<std::string> sets = opt.sets;
    for (const auto& s : own_sets[id]) sets.push_back(s);
    try {
      std::vector<Override> overrides;
      for (const auto& s : sets) overrides.push_back(parse_override(s));
      scenarios.push_back(opt.scenario.empty() ? built_in_scenario(overrides)
                          : listed.empty()     ? load_scenario(opt.scenario, overrides)
                                               : load_fleet_vehicle(opt.scenario, id, overrides));
    } catch (const ScenarioError& e) {
      throw ScenarioError(fmt::format("vehicle '{}': {}", id, e.what()));
    }
    sets_of.push_back(std::move(sets));
  }
  return {std::move(scenarios), std::move(sets_of)};
}

// Each vehicle's line and the fleet's; the exit code: the first vehicle's failure, if any.
int report_fleet(const std::vector<std::string>& ids,
                 const std::vector<suspftc::Scenario>& scenarios,
                 const std::vector<suspftc::NodeSummary>& sums,
                 const std::vector<std::string>& errors) {
  using namespace suspftc;
  const std::size_t n = ids.size();
  int code = kExitOk;
  double worst_rtf = std::numeric_limits<double>::infinity();
  std::uint64_t overruns = 0, published = 0, failures = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const NodeSummary& sum = sums[i];
    const double running_s = sum.wall_s - sum.paused_wall_s;
    const double rtf = running_s > 0 ? sum.sim_time_s / running_s : 0.0;
    if (running_s > 0) worst_rtf = std::min(worst_rtf, rtf);
    overruns += sum.overruns;
    published += sum.published;
    failures += sum.publish_failures + sum.write_failures;
    spdlog::info(
        "vehicle '{}': t = {} s, real-time factor {:.2f} while running, overruns {}, {} states "
        "published ({} failed writes), {} failed ack, event and status writes{}{}",
        ids[i], sample_instant(sum.steps, scenarios[i].sample_period_s), rtf, sum.overruns,
        sum.published, sum.publish_failures, sum.write_failures,
        sum.halt_reason.empty() ? "" : "; halted: " + sum.halt_reason,
        errors[i].empty() ? "" : "; error: " + errors[i]);
    if (code == kExitOk && sum.solver_failed) code = kExitSolverFailure;
    if (code == kExitOk && sum.runtime_failed) code = kExitRuntimeFailure;
  }
  spdlog::info(
      "fleet: {} vehicles, worst real-time factor {:.2f}, overruns {}, {} states published, {} "
      "failed writes",
      n, std::isfinite(worst_rtf) ? worst_rtf : 0.0, overruns, published, failures);
  return code;
}

}  // namespace

int run_fleet(const Options& opt, const std::vector<std::string>& listed) {
  using namespace suspftc;
  const std::vector<std::string> ids =
      listed.empty() ? fleet_ids(opt.vehicles) : file_fleet_ids(opt, listed);
  const std::size_t n = ids.size();
  // Every vehicle's scenario first: bad input is refused before anything joins the domain.
  FleetScenarios loaded = fleet_scenarios(opt, ids, listed);
  const std::vector<Scenario>& scenarios = loaded.scenarios;
  const std::vector<std::vector<std::string>>& sets_of = loaded.sets_of;
  // One participant and one set of endpoints for all. Each vehicle's state history takes a
  // share of 20 000 samples (~34 MB at ~1.7 KB a sample, whatever N), at least 100 and at most
  // the single vehicle's 5000: a reliable reader further behind loses the oldest samples of
  // that vehicle (its recorder marks the gap).
  const int state_writer_depth = static_cast<int>(std::clamp<std::size_t>(20000 / n, 100, 5000));
  std::vector<DdsNodeOptions> node_opts;  // before the domain: bad input joins nothing
  for (std::size_t i = 0; i < n; ++i) {
    DdsNodeOptions no = node_options(opt, ids[i]);
    no.until_s = run_end(opt, scenarios[i]).until_s;
    if (!opt.record.empty()) no.record_path = fleet_record_path(opt.record, ids[i]);
    no.overrides = sets_of[i];
    no.state_writer_depth = state_writer_depth;
    // A fleet writes its states on each vehicle's own loop thread (StatePublisher's inline
    // mode): a hand-off per sample would be two context switches per sample and vehicle.
    no.state_queue_depth = n > 1 ? 0 : 4096;
    no.sleep_every_sample = n == 1;
    node_opts.push_back(std::move(no));
  }
  dds::DomainOptions dopt;
  dopt.domain = opt.domain;
  dopt.vehicle_ids = ids;
  dopt.state_writer_depth = state_writer_depth;
  dopt.security = node_opts[0].security;
  dopt.claim_window = node_opts[0].claim_window;
  auto shared = std::make_shared<dds::ServerDomain>(dopt);

  std::vector<std::unique_ptr<DdsVehicleNode>> nodes;
  for (std::size_t i = 0; i < n; ++i) {
    node_opts[i].shared_domain = shared;
    nodes.push_back(std::make_unique<DdsVehicleNode>(scenarios[i], node_opts[i]));
  }
  std::string shown;
  for (std::size_t i = 0; i < n && i < 8; ++i) shown += (i ? ", " : "") + ids[i];
  if (n > 8) shown += ", ...";
  std::string end_text = run_end(opt, scenarios[0]).text;
  for (std::size_t i = 1; i < n; ++i) {
    if (node_opts[i].until_s != node_opts[0].until_s) {
      end_text = "each vehicle running until its own scenario's duration_s";
      break;
    }
  }
  spdlog::info(
      "{} vehicles ({}) on domain {} in one process: scenario '{}', Ts = {} s, pace {}{}, {}", n,
      shown, opt.domain, scenarios[0].name, scenarios[0].sample_period_s, opt.pace,
      opt.pace == "realtime" ? fmt::format(" x{}", opt.rtf) : "", end_text);
  for (std::size_t i = 0; i < n; ++i) {
    if (const std::string model = describe_model(scenarios[i]); !model.empty())
      spdlog::info("vehicle '{}': {}", ids[i], model);
  }

  // A thread per vehicle: each paces itself (it sleeps between its samples), pauses and halts
  // on its own; a solver failure or an error halts only its vehicle (the vehicle node's error
  // edge).
  std::vector<NodeSummary> sums(n);
  std::vector<std::string> errors(n);
  {
    const StopWaker waker([&] {
      for (auto& node : nodes) node->wake();
    });
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < n; ++i) {
      threads.emplace_back([&, i] {
        try {
          sums[i] = nodes[i]->run(g_stop);
        } catch (const std::exception& e) {
          errors[i] = e.what();
          sums[i].runtime_failed = true;
        }
      });
    }
    for (auto& t : threads) t.join();
  }
  if (g_stop.load()) spdlog::warn("signal received: every vehicle stopped cleanly");
  return report_fleet(ids, scenarios, sums, errors);
}

}  // namespace suspd
