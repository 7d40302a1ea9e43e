// Work-precision study of the plant integrators on the closed loop (figures in docs/performance.md,
// plot in docs/work-precision.png):
//   ./build/tests/bench/work_precision [--reps N] [--out FILE.csv] [--quick] [--only SCENARIO]
//   python3 scripts/work_precision.py FILE.csv docs/work-precision.png
//
// For each scenario (the paper's active and heave-fault-ftc runs, active with the reference's
// K1 = 4, active with the demand allowed up to Ps, the stiff edge of the valve, and the passive car
// on the unilateral tyre, whose front wheels leave the road: a kink in f at every contact change)
// and each method
// and setting, it runs the 4 s scenario in-process (no DDS: the simulation alone), keeps the
// fastest of N runs' wall time, and measures the error of twelve well-conditioned statistics
// against CVODE at rtol 1e-10: RMS and peak of z'', theta'' and phi'' over 0-4 s and over 0.25-4 s
// (after the engagement ramp, where the initial condition no longer sets the peaks). The error of a
// run is the largest relative error of the twelve. Comparing trajectories point by point would
// measure the sensitivity of the saturated switching loop, not the integrator. A thirteenth column,
// err_airborne, is the largest error of the four wheels' airborne fractions (0-4 s): relative where
// the reference's is above 0, absolute where it is 0 (always 0 with the linear tyre).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {
namespace {

constexpr double kWindowStart_s = 0.25;

struct Statistics {
  std::array<double, 12> value{};  // {rms, peak} x {zdd, thetadd, phidd} x {whole, window}
  std::array<double, kNumCorners> airborne{};  // each wheel's fraction of 0-4 s in the air
};

struct Run {
  Statistics stats;
  double wall_s = 0.0;
  bool ok = true;
  std::int64_t rhs_evals = 0;
};

Run run_once(const Scenario& s) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulation sim(s);
  const std::uint64_t n = sim.steps_for(s.duration_s);
  std::array<double, 3> sum_sq_all{}, peak_all{}, sum_sq_win{}, peak_win{};
  std::uint64_t n_all = 0, n_win = 0;
  Run r;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& smp = sim.begin_step();
    const std::array<double, 3> a{smp.accel.heave_m_s2, smp.accel.pitch_rad_s2,
                                  smp.accel.roll_rad_s2};
    const bool in_window = smp.t_s >= kWindowStart_s - 1e-12;
    for (int i = 0; i < 3; ++i) {
      sum_sq_all[i] += a[i] * a[i];
      peak_all[i] = std::max(peak_all[i], std::abs(a[i]));
      if (in_window) {
        sum_sq_win[i] += a[i] * a[i];
        peak_win[i] = std::max(peak_win[i], std::abs(a[i]));
      }
    }
    ++n_all;
    n_win += in_window ? 1 : 0;
    if (k < n && !sim.finish_step().ok) {
      r.ok = false;
      break;
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (int i = 0; i < 3; ++i) {
    r.stats.value[i] = std::sqrt(sum_sq_all[i] / static_cast<double>(n_all));
    r.stats.value[3 + i] = peak_all[i];
    r.stats.value[6 + i] = std::sqrt(sum_sq_win[i] / static_cast<double>(n_win));
    r.stats.value[9 + i] = peak_win[i];
  }
  for (int c = 0; c < kNumCorners; ++c) r.stats.airborne[c] = sim.run_stats().airborne_fraction(c);
  r.rhs_evals = sim.integrator_stats().rhs_evals;
  return r;
}

double max_relative_error(const Statistics& a, const Statistics& ref) {
  double e = 0.0;
  for (std::size_t i = 0; i < a.value.size(); ++i)
    e = std::max(e, std::abs(a.value[i] - ref.value[i]) / std::abs(ref.value[i]));
  return e;
}

double airborne_error(const Statistics& a, const Statistics& ref) {
  double e = 0.0;
  for (int c = 0; c < kNumCorners; ++c) {
    const double d = std::abs(a.airborne[c] - ref.airborne[c]);
    e = std::max(e, ref.airborne[c] > 0.0 ? d / ref.airborne[c] : d);
  }
  return e;
}

struct Setting {
  std::string method;
  IntegratorKind kind;
  double value;  // rtol, or the RK4 step [s]
};

}  // namespace
}  // namespace suspftc

int main(int argc, char** argv) {
  using namespace suspftc;
  int reps = 3;
  bool quick = false;
  std::string out = "work-precision.csv";
  std::string only;  // one scenario by name
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--reps" && i + 1 < argc) {
      reps = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--only" && i + 1 < argc) {
      only = argv[++i];
    } else {
      std::fprintf(
          stderr,
          "usage: work_precision [--reps N] [--out FILE.csv] [--quick] [--only SCENARIO]\n");
      return 2;
    }
  }
  const std::string dir = std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/";
  struct Case {
    std::string name;
    Scenario scenario;
  };
  std::vector<Case> cases = {
      {"active", load_scenario(dir + "active.yaml")},
      {"heave-fault-ftc", load_scenario(dir + "heave-fault-ftc.yaml")},
      {"active-k1-4", load_scenario(dir + "active.yaml")},
      {"active-at-ps", load_scenario(dir + "active.yaml")},
      {"passive-unilateral",
       load_scenario(dir + "passive.yaml", {{"vehicle.tyre_contact", "unilateral"}})}};
  cases[2].scenario.smc.k1 = Vector3(4, 4, 4);
  // The demand allowed up to Ps, the valve's singular edge: the stiff case, where the error
  // control has to work (and a fixed step does not converge).
  cases[3].scenario.smc.pressure_limit_fraction = 1.0;

  std::vector<Setting> settings;
  for (double rtol : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    settings.push_back({"dopri5", IntegratorKind::kDopri5, rtol});
    settings.push_back({"bs32", IntegratorKind::kBs32, rtol});
  }
  for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8}) {
    if (!quick || rtol == 1e-6) settings.push_back({"cvode", IntegratorKind::kCvode, rtol});
  }
  for (double h : {1e-4, 5e-5, 2.5e-5, 1e-5}) settings.push_back({"rk4", IntegratorKind::kRk4, h});

  std::ofstream csv(out);
  csv << "scenario,method,setting,wall_s,rtf,rhs_evals,max_rel_error,ok,"
         "err_rms_zdd,err_rms_thetadd,err_rms_phidd,err_peak_zdd,err_peak_thetadd,"
         "err_peak_phidd,err_rms_zdd_win,err_rms_thetadd_win,err_rms_phidd_win,"
         "err_peak_zdd_win,err_peak_thetadd_win,err_peak_phidd_win,err_airborne\n";
  std::printf("%-16s %-7s %-9s %9s %8s %12s\n", "scenario", "method", "setting", "wall_s", "rtf",
              "max_rel_err");
  for (const Case& c : cases) {
    if (!only.empty() && c.name != only) continue;
    Scenario ref_s = c.scenario;
    ref_s.solver.kind = IntegratorKind::kCvode;
    ref_s.solver.relative_tolerance = 1e-10;
    const Run ref = run_once(ref_s);
    if (!ref.ok) {
      std::fprintf(stderr, "%s: the reference run failed\n", c.name.c_str());
      return 1;
    }
    std::printf("%-16s %-7s %-9s %9.3f %8.2f %12s\n", c.name.c_str(), "cvode", "1e-10", ref.wall_s,
                c.scenario.duration_s / ref.wall_s, "(reference)");
    for (const Setting& st : settings) {
      Scenario s = c.scenario;
      s.solver.kind = st.kind;
      if (st.kind == IntegratorKind::kRk4) {
        s.solver.rk4_step_s = st.value;
      } else {
        s.solver.relative_tolerance = st.value;
      }
      // CVODE costs ~1 s a run: one repetition is enough to see where it lies.
      const int n = st.kind == IntegratorKind::kCvode ? 1 : reps;
      Run best;
      for (int i = 0; i < n; ++i) {
        const Run r = run_once(s);
        if (i == 0 || r.wall_s < best.wall_s) best = r;
      }
      const double err = best.ok ? max_relative_error(best.stats, ref.stats) : NAN;
      const std::string setting = fmt::format("{:g}", st.value);
      std::printf("%-16s %-7s %-9s %9.4f %8.1f %12.3e\n", c.name.c_str(), st.method.c_str(),
                  setting.c_str(), best.wall_s, c.scenario.duration_s / best.wall_s, err);
      csv << fmt::format("{},{},{},{:.6f},{:.3f},{},{:.6e},{}", c.name, st.method, setting,
                         best.wall_s, c.scenario.duration_s / best.wall_s, best.rhs_evals, err,
                         best.ok ? 1 : 0);
      for (std::size_t i = 0; i < best.stats.value.size(); ++i) {
        csv << fmt::format(",{:.6e}",
                           std::abs(best.stats.value[i] - ref.stats.value[i]) / ref.stats.value[i]);
      }
      csv << fmt::format(",{:.6e}\n", best.ok ? airborne_error(best.stats, ref.stats) : NAN);
    }
  }
  std::printf("work_precision: wrote %s\n", out.c_str());
  return 0;
}
