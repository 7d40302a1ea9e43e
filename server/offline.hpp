#pragma once
// What the daemon and the offline program (suspsim) both do without DDS: fault campaigns and
// their merge, the criticality plot, and the summary a finished run prints. The daemon keeps
// `suspd --campaign` and `--merge` for one release; suspsim is their home
// (docs/suspsim.md).
#include <atomic>
#include <string>
#include <vector>

#include "suspftc/sim/simulation.hpp"

namespace suspftc::offline {

inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;        // options, spec, scenario: nothing ran
inline constexpr int kExitRuntimeFailure = 3;  // the file system failed, or an unexpected error
inline constexpr int kExitSolverFailure = 5;   // the integrator failed (suspsim run)
inline constexpr int kExitStopped = 130;       // a signal stopped it; what is done is kept

struct CampaignArgs {
  std::string spec;
  std::string out;
  int jobs = 0;
  std::string shard;  // "I/N" or empty
  bool resume = false;
  bool no_plot = false;
  bool dry_run = false;      // make the plan, say its count and first and last run, run nothing
  std::size_t max_runs = 0;  // refuse a plan of more runs; 0: campaign::PlanLimits' default
  std::string program = "suspsim";  // for the messages that say what to run next
};

// The campaign of args.spec into args.out (summary, criticality.csv and, unless no_plot, the
// plot). Returns an exit code; throws campaign::CampaignError and std::invalid_argument for
// bad specs and folders (the caller reports them as bad input).
int run_campaign(const CampaignArgs& args, const std::atomic<bool>* stop);
// The shards' folders combined into out (and the plot unless no_plot).
int run_merge(const std::vector<std::string>& shard_dirs, const std::string& out, bool no_plot);

// criticality.png of a campaign folder: campaign_plot.py under Debian's Python (matplotlib).
// The script is found next to the running program (the build tree's copy) or in the install's
// share/suspftc/; a missing script or matplotlib is a warning that says how to make the plot.
// Returns whether the plot was made.
bool plot_campaign(const std::string& dir);
// Where an installed data file of the project is: next to the running program, else
// ../share/suspftc/ from it. Empty when neither holds it.
std::string find_data_file(const std::string& name);

// The run's summary lines as suspd prints them at its end: solver, peaks and saturation,
// limits, the detector's margins, the body accelerations.
void log_run_summary(const Simulation& sim);

}  // namespace suspftc::offline
