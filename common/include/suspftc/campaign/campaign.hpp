#pragma once
// The campaign engine: runs a plan's runs on worker threads in-process (one Simulation per
// run, no DDS), and writes runs.csv, summary.md, criticality.csv and campaign.json to a folder.
//
// Determinism: a row depends only on its run's parameters (each run builds its own scenario
// and simulation; random faults are seeded from the scenario seed and the fault's ordinal),
// and rows are written in run-index order, so the outputs are the same whatever the number of
// jobs, the shard or the order the runs finished in. A shard (--shard I/N) runs the rows whose
// index mod N == I (computing the baselines its rows need, whoever owns them); merge() combines
// shards into the outputs of an unsharded run, byte for byte but for campaign.json's timings.
//
// Interruption: rows are journalled to runs.partial.csv as they finish; a stop request ends
// the campaign at the next run boundary (a run in progress is dropped within ~0.1 s of
// simulated time), writes the finished rows to runs.csv and marks campaign.json incomplete.
// `resume` keeps every row already written and runs only the others.
#include <atomic>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "suspftc/campaign/spec.hpp"

namespace suspftc::campaign {

// Bad options, unreadable or mismatched outputs (a resume of another spec, shards of different
// campaigns, a missing shard).
class CampaignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Progress {
  std::size_t done = 0;   // runs finished by this invocation (rows and the baselines it needed)
  std::size_t total = 0;  // runs this invocation has to do
  std::size_t failed = 0;
  double wall_s = 0.0;
  double sim_s = 0.0;  // simulated seconds of the finished runs
};

struct Options {
  std::string out_dir;
  int jobs = 0;  // worker threads; 0: one per core
  int shard_index = 0;
  int shard_count = 1;
  bool resume = false;
  const std::atomic<bool>* stop = nullptr;           // set it (e.g. on SIGINT) to stop cleanly
  std::function<void(const Progress&)> on_progress;  // called from the calling thread
  double progress_period_s = 1.0;
  std::string code_version;  // for campaign.json; empty: the build's own
};

struct Report {
  bool complete = false;     // every row of the shard is in runs.csv
  std::size_t rows = 0;      // rows in runs.csv
  std::size_t resumed = 0;   // rows kept from an earlier invocation
  std::size_t computed = 0;  // runs simulated by this invocation (baselines included)
  std::size_t failed = 0;    // error rows in runs.csv
  double wall_s = 0.0;
  double sim_s = 0.0;
  bool summary = false;  // summary.md and criticality.csv were written (a complete campaign)
};

Report run_campaign(const Plan& plan, const Options& options);

// Combines the folders of shards 0..N-1 of one campaign into out_dir.
Report merge_campaigns(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

// The build's version: `git describe` when it was built, else the project version.
std::string code_version();

}  // namespace suspftc::campaign
