// The campaign engine: worker threads, the journal, resume, shards and their merge.
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "internal.hpp"
#include "suspftc/campaign/campaign.hpp"
#include "suspftc/util/json.hpp"
// Generated at build time (cmake/version.cmake); a build outside CMake (scripts/fuzz.sh) has
// no version to say.
#if __has_include("suspftc_version.hpp")
#include "suspftc_version.hpp"
#else
#define SUSPFTC_CODE_VERSION "unknown"
#endif

namespace suspftc::campaign {

std::string code_version() {
  return SUSPFTC_CODE_VERSION;
}

namespace {

namespace fs = std::filesystem;
using detail::differences;
using detail::joined;
using detail::Outcome;
using Clock = std::chrono::steady_clock;

constexpr const char* kRunsCsv = "runs.csv";
constexpr const char* kJournal = "runs.partial.csv";
constexpr const char* kJson = "campaign.json";
constexpr const char* kTimingsKey = "\"timings\": ";
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw CampaignError(fmt::format("{}: cannot open", p.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> read_lines(const fs::path& p) {
  std::vector<std::string> lines;
  std::stringstream ss(read_text(p));
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  return lines;
}

void write_text(const fs::path& p, const std::string& text) {
  // Written beside and renamed: a reader never sees half a file.
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw CampaignError(fmt::format("{}: cannot write", tmp.string()));
    out << text;
    if (!out.flush()) throw CampaignError(fmt::format("{}: write failed", tmp.string()));
  }
  fs::rename(tmp, p);
}

std::string json_list(const std::vector<std::string>& items, const char* indent) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i)
    out += fmt::format("{}\n{}{}", i ? "," : "", indent, json_string(items[i]));
  return out + (items.empty() ? "]" : fmt::format("\n{}]", std::string(indent).substr(2)));
}

// FNV-1a over everything the rows are made from: the code version, the columns, the expanded
// spec (its axes, window, degradation and verdict settings) and the resolved base scenario.
// Two campaigns with the same fingerprint make the same rows and the same summary.
std::string fingerprint(const Plan& plan, const std::string& version) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  const auto feed = [&h](const std::string& s) {
    for (const char c : s) {
      h ^= static_cast<unsigned char>(c);
      h *= 0x100000001b3ULL;
    }
    h ^= '\n';
    h *= 0x100000001b3ULL;
  };
  feed(version);
  feed(detail::csv_header(plan));
  feed(plan.expanded_json);
  for (const std::string& l : plan.resolved_base) feed(l);
  return fmt::format("{:016x}", h);
}

// campaign.json up to its timings: the same for every shard of a campaign and for the
// unsharded run, so that a merge can check the shards belong together and write it back.
std::string json_head(const Plan& plan, bool complete, const std::string& version) {
  return fmt::format(
      "{{\n  \"format\": \"suspftc campaign 2\",\n  \"code_version\": \"{}\",\n"
      "  \"complete\": {},\n  \"runs\": {},\n  \"fingerprint\": \"{}\",\n  \"expanded\": {},\n"
      "  \"base_resolved\": {},\n  {}",
      version, complete ? "true" : "false", plan.size(), fingerprint(plan, version),
      plan.expanded_json, json_list(plan.resolved_base, "    "), kTimingsKey);
}

std::string json_timings(const std::vector<std::string>& shard_entries) {
  std::string s = "{\n    \"shards\": [\n";
  for (std::size_t i = 0; i < shard_entries.size(); ++i)
    s += "      " + shard_entries[i] + (i + 1 < shard_entries.size() ? ",\n" : "\n");
  return s + "    ]\n  }\n}\n";
}

std::vector<std::string> shard_entries_of(const std::string& json_text) {
  std::vector<std::string> out;
  const auto open = json_text.find("\"shards\": [\n");
  if (open == std::string::npos) return out;
  std::stringstream ss(json_text.substr(open + 12));
  for (std::string l; std::getline(ss, l);) {
    const auto b = l.find('{');
    if (b == std::string::npos) break;
    l = l.substr(b);
    if (!l.empty() && l.back() == ',') l.pop_back();
    out.push_back(l);
  }
  return out;
}

void write_outputs(const fs::path& dir, const std::string& header,
                   const std::map<std::size_t, std::string>& lines, const std::string& json_text,
                   bool with_summary) {
  std::string csv = header + "\n";
  for (const auto& [i, l] : lines) csv += l + "\n";
  write_text(dir / kRunsCsv, csv);
  write_text(dir / kJson, json_text);
  if (!with_summary) return;
  const std::vector<std::string> head = detail::csv_split(header);
  std::vector<std::vector<std::string>> fields;
  fields.reserve(lines.size());
  for (const auto& [i, l] : lines) fields.push_back(detail::csv_split(l));
  detail::write_summary(detail::summary_config(json_text, head), detail::parse_rows(head, fields),
                        dir.string());
}

// Rows whose status is error (a road or a label may be called "error": the column decides).
std::size_t failed_rows(const std::string& header,
                        const std::map<std::size_t, std::string>& lines) {
  const auto cols = detail::csv_split(header);
  const auto status =
      static_cast<std::size_t>(std::find(cols.begin(), cols.end(), "status") - cols.begin());
  std::size_t n = 0;
  for (const auto& [i, l] : lines) {
    const auto f = detail::csv_split(l);
    n += status < f.size() && f[status] == "error" ? 1 : 0;
  }
  return n;
}

bool incomplete_campaign_in(const fs::path& dir) {
  if (fs::exists(dir / kJournal)) return true;
  if (!fs::exists(dir / kJson)) return false;
  return read_text(dir / kJson).find("\"complete\": false") != std::string::npos;
}

void check_options(const Options& opt) {
  if (opt.shard_count < 1 || opt.shard_index < 0 || opt.shard_index >= opt.shard_count) {
    throw CampaignError(
        fmt::format("shard {}/{}: expected I/N with 0 <= I < N", opt.shard_index, opt.shard_count));
  }
  if (opt.jobs < 0) throw CampaignError(fmt::format("jobs = {}: expected >= 1", opt.jobs));
  if (opt.out_dir.empty()) throw CampaignError("no output folder: expected --out DIR");
}

// Whether row i belongs to this invocation's shard.
bool owned(const Options& opt, std::size_t i) {
  return i % static_cast<std::size_t>(opt.shard_count) == static_cast<std::size_t>(opt.shard_index);
}

// The rows of this shard that the folder already holds (with --resume), by index. Without
// --resume the folder must hold no unfinished campaign, and a finished one's files go.
std::map<std::size_t, std::string> prepare_folder(const Plan& plan, const Options& opt,
                                                  const fs::path& dir, const std::string& header,
                                                  const std::string& head_now) {
  std::map<std::size_t, std::string> done;
  if (opt.resume && fs::exists(dir / kJson)) {
    // The folder's campaign.json is written before the first run, so that a resume after a
    // SIGKILL is checked too: another resolved campaign would mix two campaigns' rows.
    const auto diff =
        differences(head_now + "{}\n}\n", read_text(dir / kJson), "this campaign", "the folder");
    if (!diff.empty()) {
      throw CampaignError(fmt::format(
          "{}: --resume refused: the folder was made by another spec, base scenario or build ({}); "
          "expected the same resolved campaign, or another --out",
          dir.string(), joined(diff)));
    }
  }
  if (!opt.resume) {
    if (incomplete_campaign_in(dir)) {
      throw CampaignError(fmt::format(
          "{} holds an unfinished campaign: add --resume to finish it, or choose another --out",
          dir.string()));
    }
    for (const char* name : {kRunsCsv, kJson, "summary.md", "criticality.csv", "criticality.png"})
      fs::remove(dir / name);
    return done;
  }
  const std::size_t num_cols = detail::csv_split(header).size();
  for (const char* name : {kRunsCsv, kJournal}) {
    const fs::path p = dir / name;
    if (!fs::exists(p)) continue;
    const auto lines = read_lines(p);
    if (lines.empty()) continue;
    if (lines[0] != header) {
      throw CampaignError(fmt::format(
          "{}: its columns are not this campaign's: it was made by another spec; expected a "
          "folder of {} (or another --out)",
          p.string(), plan.spec_path));
    }
    for (std::size_t l = 1; l < lines.size(); ++l) {
      const auto fields = detail::csv_split(lines[l]);
      // A last line cut short by a kill is not a row: that run is simply done again.
      if (fields.size() != num_cols) continue;
      std::size_t i = 0;
      try {
        i = std::stoull(fields[0]);
      } catch (const std::exception&) {
        continue;
      }
      if (i >= plan.size() || !owned(opt, i) ||
          lines[l].rfind(detail::csv_prefix(plan, plan.run(i)) + ",", 0) != 0) {
        throw CampaignError(fmt::format(
            "{} line {}: row {} is not this campaign's run {} (shard {}/{}): the folder was made "
            "by another spec or shard",
            p.string(), l + 1, fields[0], fields[0], opt.shard_index, opt.shard_count));
      }
      done.emplace(i, lines[l]);
    }
  }
  return done;
}

// What this invocation computes: its unfinished rows, and the baselines they compare with.
// The fault runs are not listed: the workers take this shard's indices in order, skipping
// the rows resumed, and make each run from its index when it starts.
struct WorkList {
  std::set<std::size_t> resumed;            // the row indices the folder held
  std::size_t first_fault = 0;              // this shard's first fault run
  std::size_t phase2_runs = 0;              // its fault runs to compute
  std::vector<std::size_t> phase1;          // the baselines to compute first
  std::map<std::size_t, Outcome> baseline;  // the baselines known, by row index
};

WorkList work_list(const Plan& plan, const Options& opt, const std::string& header,
                   const std::map<std::size_t, std::string>& done) {
  WorkList w;
  const std::size_t n_runs = plan.size(), n_base = plan.baseline_runs();
  const auto shards = static_cast<std::size_t>(opt.shard_count);
  const auto shard = static_cast<std::size_t>(opt.shard_index);
  for (const auto& [i, line] : done) w.resumed.insert(i);
  w.first_fault = n_base + (shard + shards - n_base % shards) % shards;
  std::set<std::size_t> needed;
  for (std::size_t i = shard; i < n_base; i += shards)
    if (!w.resumed.count(i)) needed.insert(i);
  for (std::size_t i = w.first_fault; i < n_runs; i += shards) {
    if (w.resumed.count(i)) continue;
    ++w.phase2_runs;
    const auto [ref, pas] = plan.baselines_of(i);
    needed.insert(ref);
    needed.insert(pas);
  }
  const std::vector<std::string> head_fields = detail::csv_split(header);
  for (std::size_t i : needed) {
    if (const auto it = done.find(i); it != done.end()) {
      w.baseline[i] = detail::outcome_of_row(head_fields, detail::csv_split(it->second));
    } else {
      w.phase1.push_back(i);
    }
  }
  return w;
}

// The runs of one invocation on the worker threads, and the rows they make, each written to
// the journal at once, so a kill loses only the runs in progress.
class Execution {
 public:
  Execution(const Plan& plan, const Options& opt, Clock::time_point t_start,
            std::map<std::size_t, std::string>& done, WorkList& work)
      : plan_(plan), opt_(opt), t_start_(t_start), done_(done), work_(work) {}

  // Opens the journal (when there is anything to compute) and says how many runs there are.
  void start(const fs::path& dir, const std::string& header) {
    if (!work_.phase1.empty() || work_.phase2_runs > 0) {
      const bool fresh = !fs::exists(dir / kJournal);
      journal_.open(dir / kJournal, std::ios::app);
      if (!journal_)
        throw CampaignError(fmt::format("{}: cannot write", (dir / kJournal).string()));
      if (fresh) journal_ << header << "\n" << std::flush;
    }
    prog_.total = work_.phase1.size() + work_.phase2_runs;
  }

  // The baselines first, then this shard's fault runs in index order; a resumed row is skipped
  // (its worker takes the next index), so a k past the last owned index ends the worker.
  void run() {
    const std::vector<std::size_t>& phase1 = work_.phase1;
    run_all(phase1.size(), [&](std::size_t k) { return k < phase1.size() ? phase1[k] : kNone; });
    if (!stopping()) {
      for (const std::size_t i : phase1) {
        if (owned(opt_, i) && work_.baseline.count(i))
          write_row(plan_.run(i), work_.baseline.at(i));
      }
    }
    const std::size_t n_runs = plan_.size();
    const auto shards = static_cast<std::size_t>(opt_.shard_count);
    std::mutex next_mu;
    std::size_t cursor = work_.first_fault;
    run_all(work_.phase2_runs, [&](std::size_t) {
      std::lock_guard lock(next_mu);
      while (cursor < n_runs && work_.resumed.count(cursor)) cursor += shards;
      if (cursor >= n_runs) return kNone;
      const std::size_t i = cursor;
      cursor += shards;
      return i;
    });
    report_progress();
    if (journal_.is_open()) journal_.close();
    if (failure_) std::rethrow_exception(failure_);
  }

  const Progress& progress() const { return prog_; }
  int jobs() const { return jobs_; }

 private:
  bool stopping() const { return failed_.load() || (opt_.stop && opt_.stop->load()); }

  void report_progress() {
    if (!opt_.on_progress) return;
    Progress p;
    {
      std::lock_guard lock(mu_);
      p = prog_;
    }
    p.wall_s = std::chrono::duration<double>(Clock::now() - t_start_).count();
    opt_.on_progress(p);
  }

  // A row compares with its baselines, so it is written once they are known: a fault run at
  // once (the baselines ran first), a baseline once all of them have run (the fault-free
  // row's own ratios need the passive run, which may finish after it).
  void write_row(const Run& run, const Outcome& out) {
    const auto& baseline = work_.baseline;
    const auto ref = baseline.find(run.reference);
    const auto pas = baseline.find(run.passive);
    const std::string line =
        detail::csv_row(plan_, run, out, ref == baseline.end() ? nullptr : &ref->second,
                        pas == baseline.end() ? nullptr : &pas->second);
    journal_ << line << "\n" << std::flush;
    done_.emplace(run.index, line);
  }

  void record(const Run& run, const Outcome& out) {
    std::lock_guard lock(mu_);
    ++prog_.done;
    prog_.sim_s += out.sim_s;
    if (out.status == Outcome::Status::kError) ++prog_.failed;
    if (run.role != Role::kFault) {
      work_.baseline[run.index] = out;
      return;
    }
    if (owned(opt_, run.index)) write_row(run, out);
  }

  // Runs the items next(0), next(1), ... (until next says none) on the workers; the calling
  // thread reports progress meanwhile. A run whose point the base refuses (checked only as it
  // is made, in a large plan) stops the campaign: its error is rethrown once the workers have
  // ended.
  void run_all(std::size_t count, const std::function<std::size_t(std::size_t)>& next_index) {
    std::atomic<std::size_t> next{0};
    std::atomic<int> running{0};
    const int n = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(jobs_), count));
    std::vector<std::thread> workers;
    running = n;
    for (int w = 0; w < n; ++w) {
      workers.emplace_back([&] {
        for (;;) {
          const std::size_t k = next.fetch_add(1);
          if (stopping()) break;
          const std::size_t i = next_index(k);
          if (i == kNone) break;
          try {
            const Run run = plan_.run(i);
            const Outcome out = detail::simulate(plan_, run, opt_.stop);
            if (out.status == Outcome::Status::kStopped) break;
            record(run, out);
          } catch (...) {
            std::lock_guard lock(mu_);
            if (!failure_) failure_ = std::current_exception();
            failed_ = true;
            break;
          }
        }
        --running;
      });
    }
    auto last = Clock::now();
    while (running.load() > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (Clock::now() - last >= std::chrono::duration<double>(opt_.progress_period_s)) {
        last = Clock::now();
        report_progress();
      }
    }
    for (auto& t : workers) t.join();
  }

  const Plan& plan_;
  const Options& opt_;
  const Clock::time_point t_start_;
  const int jobs_ = opt_.jobs > 0
                        ? opt_.jobs
                        : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::map<std::size_t, std::string>& done_;  // finished rows of this shard, by index
  WorkList& work_;
  std::mutex mu_;
  std::ofstream journal_;
  Progress prog_;
  std::atomic<bool> failed_{false};
  std::exception_ptr failure_;
};

}  // namespace

Report run_campaign(const Plan& plan, const Options& opt) {
  check_options(opt);
  const auto t_start = Clock::now();
  const fs::path dir(opt.out_dir);
  fs::create_directories(dir);
  const std::string header = detail::csv_header(plan);
  const std::string version = opt.code_version.empty() ? code_version() : opt.code_version;
  const std::string head_now = json_head(plan, false, version);

  Report rep;
  std::map<std::size_t, std::string> done = prepare_folder(plan, opt, dir, header, head_now);
  rep.resumed = done.size();
  // The campaign's identity, in the folder before any row: an unfinished campaign (even a
  // killed one) says what it was, and a resume compares with it.
  write_text(dir / kJson, head_now + json_timings({}));

  WorkList work = work_list(plan, opt, header, done);
  Execution execution(plan, opt, t_start, done, work);
  execution.start(dir, header);
  execution.run();

  const Progress& prog = execution.progress();
  rep.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  rep.sim_s = prog.sim_s;
  rep.computed = prog.done;
  const auto shards = static_cast<std::size_t>(opt.shard_count);
  const auto shard = static_cast<std::size_t>(opt.shard_index);
  const std::size_t n_owned = plan.size() > shard ? (plan.size() - shard + shards - 1) / shards : 0;
  rep.complete = done.size() == n_owned;
  rep.rows = done.size();
  rep.failed = failed_rows(header, done);

  const std::string entry = fmt::format(
      "{{\"shard\": \"{}/{}\", \"jobs\": {}, \"wall_s\": {:.3f}, \"runs_computed\": {}, "
      "\"rows_resumed\": {}, \"rows\": {}, \"failed\": {}, \"sim_s\": {:.3f}, "
      "\"sim_s_per_wall_s\": {:.1f}}}",
      opt.shard_index, opt.shard_count, execution.jobs(), rep.wall_s, rep.computed, rep.resumed,
      rep.rows, rep.failed, rep.sim_s, rep.wall_s > 0 ? rep.sim_s / rep.wall_s : 0.0);
  const std::string json = json_head(plan, rep.complete, version) + json_timings({entry});
  rep.summary = rep.complete && opt.shard_count == 1;
  write_outputs(dir, header, done, json, rep.summary);
  fs::remove(dir / kJournal);
  return rep;
}

Report merge_campaigns(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  if (shard_dirs.empty()) throw CampaignError("--merge: expected the folders of the shards");
  if (out_dir.empty()) throw CampaignError("no output folder: expected --out DIR");
  const auto t_start = Clock::now();
  std::string head, header;
  std::size_t runs = 0;
  int count = 0;
  std::set<int> seen;
  std::vector<std::string> entries;
  std::map<std::size_t, std::string> lines;
  for (const std::string& d : shard_dirs) {
    const fs::path dir(d);
    const std::string text = read_text(dir / kJson);
    const auto cut = text.find(kTimingsKey);
    if (cut == std::string::npos)
      throw CampaignError(fmt::format("{}: not a campaign.json of suspd --campaign", d));
    const std::string h = text.substr(0, cut + std::string(kTimingsKey).size());
    YAML::Node j;
    try {
      j = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw CampaignError(fmt::format("{}/{}: not valid JSON: {}", d, kJson, e.msg));
    }
    if (!j["complete"] || !j["complete"].as<bool>()) {
      throw CampaignError(fmt::format(
          "{}: the shard is unfinished: finish it with suspd --campaign ... --resume first", d));
    }
    if (head.empty()) {
      head = h;
      runs = j["runs"].as<std::size_t>();
    } else if (h != head) {
      const auto diff = differences(head + "{}\n}\n", text, shard_dirs[0], d);
      throw CampaignError(fmt::format("{}: not a shard of the same campaign as {} ({})", d,
                                      shard_dirs[0],
                                      diff.empty() ? "its campaign.json differs" : joined(diff)));
    }
    std::vector<std::pair<int, int>> own;
    for (const std::string& e : shard_entries_of(text)) {
      int i = 0, n = 0;
      if (std::sscanf(e.c_str(), "{\"shard\": \"%d/%d\"", &i, &n) != 2 || n < 1 || i < 0 || i >= n)
        throw CampaignError(fmt::format("{}: its timings do not say which shard it is", d));
      if (count == 0) count = n;
      if (n != count)
        throw CampaignError(fmt::format("{}: shard {}/{} of a campaign cut in {}", d, i, n, count));
      if (!seen.insert(i).second)
        throw CampaignError(fmt::format("{}: shard {}/{} is given twice", d, i, n));
      own.emplace_back(i, n);
      entries.push_back(e);
    }
    const auto csv = read_lines(dir / kRunsCsv);
    if (csv.empty()) throw CampaignError(fmt::format("{}/{}: empty", d, kRunsCsv));
    if (header.empty()) header = csv[0];
    if (csv[0] != header)
      throw CampaignError(
          fmt::format("{}/{}: its columns differ from the other shards'", d, kRunsCsv));
    for (std::size_t l = 1; l < csv.size(); ++l) {
      const std::size_t i = std::stoull(csv[l].substr(0, csv[l].find(',')));
      const bool mine = std::any_of(own.begin(), own.end(), [&](const auto& s) {
        return i % static_cast<std::size_t>(s.second) == static_cast<std::size_t>(s.first);
      });
      if (!mine || !lines.emplace(i, csv[l]).second)
        throw CampaignError(
            fmt::format("{}/{} line {}: row {} is not this shard's", d, kRunsCsv, l + 1, i));
    }
  }
  for (int i = 0; i < count; ++i) {
    if (!seen.count(i))
      throw CampaignError(fmt::format(
          "shard {}/{} is missing: expected the folders of all {} shards", i, count, count));
  }
  if (lines.size() != runs)
    throw CampaignError(
        fmt::format("the shards hold {} rows of the campaign's {}", lines.size(), runs));
  const fs::path out(out_dir);
  fs::create_directories(out);
  for (const char* name : {kJournal, "summary.md", "criticality.csv", "criticality.png"})
    fs::remove(out / name);
  write_outputs(out, header, lines, head + json_timings(entries), true);
  Report rep;
  rep.complete = true;
  rep.rows = lines.size();
  rep.summary = true;
  rep.failed = failed_rows(header, lines);
  rep.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return rep;
}

}  // namespace suspftc::campaign
