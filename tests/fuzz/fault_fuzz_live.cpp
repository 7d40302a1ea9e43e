// The fault campaign through the live service: the real suspd (paper active car, fast
// pacing, recording) and the real `susp` client for every command:
//   ./build/tests/fuzz/fault_fuzz_live [--sequences 1000] [--seed 1] [--duration 0.5]
//       [--domain 170] [--record-every 10] [--pressure-bound 1.7] [--spool-bound 1.201] [--keep]
// Each sequence (fault_campaign.hpp): `susp reset --seed`, `susp ftc on|off`, one
// `susp inject ... --at T` per fault (--at now for onset 0), `susp run-until` half the run,
// `susp inject ... --at now` for some of the later faults (they take effect there), then
// `susp run-until` the end. A halt is read from the status. When the daemon has exited, its
// --record CSV is checked row by row (every record_every-th sample): non-finite values in any
// numeric column, |P|/Ps and |z_v|/travel of the true state; and each sequence's rows are
// compared with an in-process replay of the same faults, so the figures are those of the
// runs the service made. Exits 1 on a refused command, a halt, a non-finite value, a bound
// exceeded, a replay mismatch or a daemon that did not exit cleanly.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fault_campaign.hpp"
#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/client.hpp"

using namespace suspftc;
using namespace std::chrono_literals;
using suspftc::testing::ChildProcess;

namespace {

struct Campaign {
  std::filesystem::path dir;
  int domain = 170;
  int commands = 0;
  std::vector<std::string> refused;  // "command: output"

  // Runs the real susp on the campaign's domain; a non-zero exit is a finding.
  bool susp(std::vector<std::string> args) {
    args.insert(args.end(), {"--domain", std::to_string(domain), "--timeout", "10"});
    const auto log = dir / "susp.log";
    ChildProcess p(SUSP_PATH, args, log.string());
    const auto rc = p.wait(30s);
    ++commands;
    if (rc && *rc == 0) return true;
    std::string line;
    for (const auto& a : args) line += a + " ";
    refused.push_back(line + "-> " + (rc ? "exit " + std::to_string(*rc) : "timeout") + ": " +
                      suspftc::testing::slurp(log));
    return false;
  }

  bool inject(const FaultSpec& f, bool now) {
    std::vector<std::string> a{"inject", "--sensor", std::string(to_string(f.sensor)), "--kind",
                               std::string(to_string(f.kind))};
    // Shortest round-trip text: the daemon gets the very doubles that were drawn.
    if (f.value) a.insert(a.end(), {"--value", fmt::format("{}", *f.value)});
    if (f.kind == FaultKind::kNoise) a.insert(a.end(), {"--sigma", fmt::format("{}", f.sigma)});
    if (f.kind == FaultKind::kOutliers) {
      a.insert(a.end(), {"--amplitude", fmt::format("{}", f.amplitude), "--rate",
                         fmt::format("{}", f.rate_hz)});
    }
    a.insert(a.end(), {"--at", now ? std::string("now") : fmt::format("{}", f.start_s)});
    if (f.duration_s) a.insert(a.end(), {"--for", fmt::format("{}", *f.duration_s)});
    if (f.seed) a.insert(a.end(), {"--seed", fmt::format("{}", *f.seed)});
    return susp(a);
  }
};

// The sequence as the daemon ran it: the faults in the order injected, with their onsets.
struct Played {
  campaign::Sequence seq;
  std::uint64_t reset_seed = 0;
  bool halted = false;
};

// One recorded CSV row's numeric columns, by name.
struct Csv {
  std::vector<std::string> header;
  std::vector<int> numeric;  // indices of the numeric columns
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"fault_fuzz_live: sequences of sensor faults through suspd and susp inject"};
  std::uint64_t sequences = 1000, seed = 1;
  double run_s = 0.5, pressure_bound = 1.7, spool_bound = 1.201;  // as fault_fuzz's
  int record_every = 10;
  bool keep = false;
  Campaign c;
  app.add_option("--sequences", sequences, "number of sequences")->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "campaign seed");
  app.add_option("--duration", run_s, "simulated seconds per sequence")
      ->check(CLI::Range(1e-2, 100.0));
  app.add_option("--domain", c.domain, "DDS domain")->check(CLI::Range(0, 232));
  app.add_option("--record-every", record_every, "record one sample in N")
      ->check(CLI::Range(1, 1000));
  app.add_option("--pressure-bound", pressure_bound, "largest |P|/Ps allowed")
      ->check(CLI::PositiveNumber);
  app.add_option("--spool-bound", spool_bound, "largest |z_v|/travel allowed")
      ->check(CLI::PositiveNumber);
  app.add_flag("--keep", keep, "keep the record and the logs");
  CLI11_PARSE(app, argc, argv);

  const std::string scenario_path =
      std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/active.yaml";
  Scenario base = load_scenario(scenario_path);
  base.record_every = record_every;
  c.dir = suspftc::testing::temp_dir("suspftc_fault_fuzz_live", std::to_string(c.domain));
  const auto csv_path = c.dir / "record.csv";
  const auto wall0 = std::chrono::steady_clock::now();
  std::optional<int> server_rc;
  std::vector<Played> played;
  {
    ChildProcess server(SUSPD_PATH,
                        {"--scenario", scenario_path, "--until", "inf", "--domain",
                         std::to_string(c.domain), "--pace", "fast", "--paused", "--record",
                         csv_path.string(), "--set", fmt::format("record_every={}", record_every)},
                        (c.dir / "suspd.log").string());
    dds::ClientOptions o;
    o.domain = c.domain;
    o.client_id = "fault_fuzz_live";
    o.subscribe_state = false;
    dds::ServiceClient watcher(o);
    if (!watcher.wait_for_status(20s)) {
      std::fprintf(stderr, "fault_fuzz_live: no server on domain %d (log: %s)\n", c.domain,
                   (c.dir / "suspd.log").c_str());
      return 1;
    }
    Simulation probe(base);
    const std::uint64_t mid = probe.steps_for(run_s / 2), end = probe.steps_for(run_s);
    const double ts = base.sample_period_s;
    // Until step `target` is reached and the vehicle paused there, or it halts.
    auto run_until = [&](std::uint64_t target, bool& halted) {
      if (!c.susp({"run-until", fmt::format("{}", static_cast<double>(target) * ts)})) return false;
      const auto st = suspftc::testing::status_until(
          watcher,
          [&](const suspftc::ServerStatus& s) {
            return s.halted || (s.paused && s.step == target);
          },
          60s);
      if (!st) {
        c.refused.push_back(fmt::format("run-until step {}: no status there within 60 s", target));
        return false;
      }
      halted = st->halted;
      return true;
    };
    for (std::uint64_t i = 0; i < sequences; ++i) {
      auto rng = campaign::generator(seed, i);
      const campaign::Sequence drawn = campaign::draw_sequence(rng, run_s);
      Played p;
      p.seq.ftc = drawn.ftc;
      p.reset_seed = i + 1;
      if (!c.susp({"reset", "--seed", std::to_string(p.reset_seed)})) break;
      if (!c.susp({"ftc", drawn.ftc ? "on" : "off"})) break;
      // Faults after half the run are injected there, "now", one time in two.
      std::vector<FaultSpec> later;
      for (FaultSpec f : drawn.faults) {
        if (f.start_s >= run_s / 2 && (rng() & 1u)) {
          f.start_s = static_cast<double>(mid) * ts;  // what "now" is at the pause
          later.push_back(f);
          continue;
        }
        if (!c.inject(f, f.start_s == 0.0)) break;
        p.seq.faults.push_back(f);
      }
      if (!run_until(mid, p.halted)) break;
      if (!p.halted) {
        for (const FaultSpec& f : later) {
          if (!c.inject(f, true)) break;
          p.seq.faults.push_back(f);
        }
        if (!run_until(end, p.halted)) break;
      }
      played.push_back(p);
      if (!c.refused.empty()) break;
      if ((i + 1) % 100 == 0) {
        std::printf("fault_fuzz_live: %llu sequences\n", static_cast<unsigned long long>(i + 1));
        std::fflush(stdout);
      }
    }
    server.signal(SIGINT);
    server_rc = server.wait(60s);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  // The record: sequences follow each other, each starting again at step 0.
  std::ifstream in(csv_path);
  Csv csv;
  std::string line;
  std::getline(in, line);
  csv.header = split(line);
  for (std::size_t i = 0; i < csv.header.size(); ++i) {
    const std::string& h = csv.header[i];
    if (h != "mode" && h != "faults" && h != "ftc" && h != "saturated")
      csv.numeric.push_back(static_cast<int>(i));
  }
  const double ps = base.plant.hydraulic.supply_pressure_pa;
  const double travel = base.plant.hydraulic.spool_travel_limit_m;
  campaign::Findings all;
  std::uint64_t rows = 0, mismatched = 0, halts = 0, sequences_seen = 0;
  std::vector<std::uint64_t> mismatch_at;
  std::optional<Simulation> replay;
  std::size_t seq_index = 0;
  bool first_row = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split(line);
    if (f.size() != csv.header.size()) {
      ++all.non_finite_samples;  // a torn row counts against the run
      continue;
    }
    const std::uint64_t step = std::stoull(f[0]);
    if (step == 0) {
      if (!first_row) ++seq_index;
      first_row = false;
      ++sequences_seen;
      if (seq_index < played.size()) {
        Scenario s = base;
        s.seed = played[seq_index].reset_seed;
        s.ftc.enabled = played[seq_index].seq.ftc;
        replay.emplace(s);
        for (const FaultSpec& fs : played[seq_index].seq.faults) replay->add_fault(fs);
      } else {
        replay.reset();
      }
    }
    ++rows;
    // The checks, on the recorded numbers.
    bool finite = true;
    for (int k : csv.numeric) finite = finite && std::isfinite(std::strtod(f[k].c_str(), nullptr));
    if (!finite) {
      ++all.non_finite_samples;
      if (all.first_non_finite.empty())
        all.first_non_finite = fmt::format("sequence {} step {}", seq_index, step);
    }
    for (int i = 0; i < kNumCorners; ++i) {
      const double p = std::strtod(f[csv.col(fmt::format("x{}", 4 * i + 3))].c_str(), nullptr);
      const double zv = std::strtod(f[csv.col(fmt::format("x{}", 4 * i + 4))].c_str(), nullptr);
      const double u =
          std::strtod(f[csv.col(fmt::format("u_{}", kCornerNames[i]))].c_str(), nullptr);
      all.max_pressure_over_supply = std::max(all.max_pressure_over_supply, std::abs(p) / ps);
      all.max_spool_over_travel = std::max(all.max_spool_over_travel, std::abs(zv) / travel);
      all.max_abs_servo_input_m = std::max(all.max_abs_servo_input_m, std::abs(u));
    }
    all.saturated_samples += f[csv.col("saturated")] != "none" ? 1 : 0;
    ++all.samples;
    // The replay: advance to this row's step and compare the true and measured states.
    if (replay) {
      bool same = false;
      while (replay->step_index() <= step) {
        const Sample& r = replay->begin_step();
        if (r.step == step) {
          same = true;
          for (int i = 0; i < kNumStates && same; ++i) {
            same = std::strtod(f[csv.col(fmt::format("x{}", i + 1))].c_str(), nullptr) == r.x[i] &&
                   std::strtod(f[csv.col(fmt::format("y{}", i + 1))].c_str(), nullptr) == r.y[i];
          }
        }
        if (!replay->finish_step().ok) break;
      }
      if (!same) {
        ++mismatched;
        if (mismatch_at.size() < 5) mismatch_at.push_back(seq_index);
        replay.reset();
      }
    }
  }
  for (const Played& p : played) halts += p.halted ? 1 : 0;

  const bool ok = c.refused.empty() && halts == 0 && all.non_finite_samples == 0 &&
                  all.max_pressure_over_supply <= pressure_bound &&
                  all.max_spool_over_travel <= spool_bound && mismatched == 0 &&
                  sequences_seen == played.size() && played.size() == sequences && server_rc &&
                  *server_rc == 0;
  std::printf(
      "fault_fuzz_live: %zu sequences (seed %llu, %g s each) through suspd and %d susp commands, "
      "%.1f s wall\n",
      played.size(), static_cast<unsigned long long>(seed), run_s, c.commands, wall);
  for (const auto& r : c.refused) std::printf("  REFUSED %s\n", r.c_str());
  std::printf("  halts (status halted)           %llu\n", static_cast<unsigned long long>(halts));
  std::printf("  recorded rows (one in %d)       %llu in %llu sequences\n", record_every,
              static_cast<unsigned long long>(rows),
              static_cast<unsigned long long>(sequences_seen));
  std::printf("  rows with a non-finite value    %llu%s%s\n",
              static_cast<unsigned long long>(all.non_finite_samples),
              all.first_non_finite.empty() ? "" : ", first at ", all.first_non_finite.c_str());
  std::printf("  max |P|/Ps                      %.6f (bound %g)\n", all.max_pressure_over_supply,
              pressure_bound);
  std::printf("  max |z_v|/travel                %.6f (bound %g)\n", all.max_spool_over_travel,
              spool_bound);
  std::printf("  max |u|                         %.4g m\n", all.max_abs_servo_input_m);
  std::printf("  rows with a reading at its range limit %llu\n",
              static_cast<unsigned long long>(all.saturated_samples));
  std::printf("  sequences whose rows differ from an in-process replay %llu",
              static_cast<unsigned long long>(mismatched));
  for (auto m : mismatch_at) std::printf(" #%llu", static_cast<unsigned long long>(m));
  std::printf("\n  daemon exit code                %s\n",
              server_rc ? std::to_string(*server_rc).c_str() : "none (did not exit)");
  std::printf("fault_fuzz_live: %s (files in %s)\n", ok ? "every sequence passed" : "FAILED",
              c.dir.c_str());
  if (ok && !keep) std::filesystem::remove_all(c.dir);
  return ok ? 0 : 1;
}
