// The paper's claims (Figs. 4-9) as numbers: the metrics computed in-process from the paper's
// scenarios, and the bounds the claim tests hold them to. One table for test_smc,
// test_observer_ftc and test_integrators, so that the three cannot drift apart, and so that
// scripts/paper_report.py (which states the same bounds for the service's recordings) has one
// place to be checked against.
//
// WHY the bounds sit where they do: each is 2-3x the figure measured at the shipped settings
// (K1 = 7, bs32), so that a regression of that size fails. The measured figure is in the
// comment beside each bound; re-measure with
//   build/tests/unit/test_integrators --gtest_filter='PaperClaims.*'
// which prints every metric under each integrator. A deliberately worsened controller (the
// reference's K1 = 4) fails Figs. 4, 5, 6, 7 and 8.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc::paper_claims {

// Fig. 4: active / passive over 0-4 s, heave, pitch, roll.
// RMS measured 0.0268, 0.0429, 0.0913 (K1 = 4: 0.185, 0.203, 0.187).
constexpr double kFig4RmsRatioMax[3] = {0.06, 0.10, 0.18};
// Peak measured 0.185, 0.463, 0.507 (pitch and roll peaks are the first 0.1 s, before the
// engagement ramp ends, so K1 does not move them; the paper's "below passive" is ~2x there).
constexpr double kFig4PeakRatioMax[3] = {0.40, 1.0, 1.0};
// Fig. 5: worst corner's max |f - f_d|, % of its peak f_d. The paper: "perfectly tracked".
// Its runs have no engagement ramp, and neither have these (a run that starts in smc starts
// engaged), so the figure is given from t = 0 and from the end of the first transient: the
// first instant after the first clipped sample at which no corner's demand is clipped to
// +-0.9 Ps S (the plateau on the figure). Measured: the first transient ends at 0.1308 s
// (the fr demand on its plateau from 0.056 s, its spool at its travel limit 0.050-0.073 s);
// from there 0.42 % (rr) [K1 = 4: 1.9 %], bound 1 %; from t = 0 13.3 % (fr at 0.056 s,
// where its demand steps onto the plateau: NOT "perfectly tracked"), held below 30 % as a
// regression ceiling; the transient's end held before 0.25 s.
constexpr double kFig5TrackingPctMax = 1.0;
constexpr double kFig5FromStartPctMax = 30.0;
constexpr double kFig5FirstTransientEndMax_s = 0.25;
// Fig. 6: RMS zdd 0.5-4 s, heave sensor broken / fault-free. Measured 3.38 (K1 = 4: 0.53,
// the fault *improves* heave). The paper: the fault-free output "is degraded".
constexpr double kFig6RatioMin = 2.0;
// Fig. 7, the paper: with the fr load cell broken, roll acceleration is "even worse than the
// passive suspension". On the figure's metric, the time history's amplitude (peak |phidd|
// 0.5-4 s), measured 1.216x passive: asserted > 1 as the paper says it (K1 = 4 still gives
// 1.16x: the peak alone does not tell the worse controller). On RMS it is NOT reproduced:
// 0.836x passive; held at >= 0.8, which K1 = 4 (0.679x) fails.
constexpr double kFig7PeakRatioMin = 1.0;
constexpr double kFig7RmsRatioMin = 0.8;
constexpr double kFig7VsFaultFreeMin = 5.0;  // measured 10.3: "hardly damaged"
// Fig. 7 over K1 (the layer-1 switching gain, all three axes), the paper's wording on each
// metric. Measured (bs32, in-process), peak / RMS roll 0.5-4 s over passive:
//   K1 =  4: 1.158 / 0.679    K1 = 6: 1.209 / 0.758    K1 = 7: 1.216 / 0.836
//   K1 =  8: 1.166 / 0.900    K1 = 10: 1.224 / 1.015
// So the peak is worse than passive at every K1 (asserted > 1: smallest margin 16 %); the RMS
// is not, up to K1 = 8 (asserted < 1, margin 10 %), and is from K1 = 10 (asserted > 1; the
// margin is 1.5 %, which holds because the run is deterministic: a change of model or
// controller that moves it is one the report must say).
constexpr double kFig7SweepK1[] = {4, 6, 7, 8, 10};
constexpr double kFig7RmsWorseFromK1 = 10;
// Fig. 8: max |estimate - truth| after 0.5 s. Measured 1.48e-5 m, 2.74e-4 m/s
// (K1 = 4: 1.1e-4 m, 2.0e-3 m/s).
constexpr double kFig8ZErrorMax_m = 4e-5;
constexpr double kFig8ZdErrorMax_m_s = 6e-4;
// Fig. 9: RMS zdd 1-4 s, compensated / fault-free. Measured 1.0015 (service: 1.002).
constexpr double kFig9RatioTolerance = 0.005;

struct Trace {
  std::vector<double> t, zdd, thdd, phdd, z, zd, zhat, zdhat;
  std::vector<Vector4> force, desired;
  bool ok = true;
};

inline Trace run(const Scenario& s) {
  Simulation sim(s);
  Trace tr;
  const std::uint64_t n = sim.steps_for(s.duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& x = sim.begin_step();
    tr.t.push_back(x.t_s);
    tr.zdd.push_back(x.accel.heave_m_s2);
    tr.thdd.push_back(x.accel.pitch_rad_s2);
    tr.phdd.push_back(x.accel.roll_rad_s2);
    tr.z.push_back(x.x[idx::kHeave]);
    tr.zd.push_back(x.x[idx::kHeaveVelocity]);
    tr.zhat.push_back(x.estimate.z_m);
    tr.zdhat.push_back(x.estimate.zd_m_s);
    tr.force.push_back(x.actuator_force_n);
    tr.desired.push_back(x.desired_force_n);
    if (k < n && !sim.finish_step().ok) {
      tr.ok = false;
      break;
    }
  }
  return tr;
}

inline double rms(const std::vector<double>& v, const std::vector<double>& t, double t0,
                  double t1) {
  double s = 0;
  int n = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (t[i] >= t0 - 1e-12 && t[i] <= t1 + 1e-12) {
      s += v[i] * v[i];
      ++n;
    }
  }
  return std::sqrt(s / n);
}

inline double peak(const std::vector<double>& v, const std::vector<double>& t, double t0,
                   double t1) {
  double p = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (t[i] >= t0 - 1e-12 && t[i] <= t1 + 1e-12) p = std::max(p, std::abs(v[i]));
  }
  return p;
}

// Fig. 5 from one run: the worst corner's tracking error from t = 0 and from the end of the
// first transient (above), both in % of that corner's peak demand. limit_n: the demand's
// clip, pressure_limit_fraction * Ps * S.
struct Tracking {
  double from_start_pct = 0, after_transient_pct = 0, transient_end_s = 0;
};
inline Tracking tracking(const Trace& a, double limit_n) {
  auto clipped = [&](std::size_t i) {
    for (int c = 0; c < 4; ++c)
      if (std::abs(a.desired[i][c]) >= limit_n * (1 - 1e-9)) return true;
    return false;
  };
  Tracking r;
  std::size_t i = 0;
  while (i < a.t.size() && !clipped(i)) ++i;
  while (i < a.t.size() && clipped(i)) ++i;
  r.transient_end_s = i < a.t.size() ? a.t[i] : 0.0;
  for (int corner = 0; corner < 4; ++corner) {
    double err0 = 0, err = 0, fd = 0;
    for (std::size_t k = 0; k < a.t.size(); ++k) {
      const double e = std::abs(a.force[k][corner] - a.desired[k][corner]);
      err0 = std::max(err0, e);
      if (a.t[k] >= r.transient_end_s) err = std::max(err, e);
      fd = std::max(fd, std::abs(a.desired[k][corner]));
    }
    r.from_start_pct = std::max(r.from_start_pct, 100 * err0 / fd);
    r.after_transient_pct = std::max(r.after_transient_pct, 100 * err / fd);
  }
  return r;
}
inline double demand_limit_n(const Scenario& s) {
  return s.smc.pressure_limit_fraction * s.plant.hydraulic.supply_pressure_pa *
         s.plant.hydraulic.piston_area_m2;
}

struct Metrics {
  double fig4_rms_ratio[3] = {}, fig4_peak_ratio[3] = {};
  double fig5_tracking_pct = 0, fig5_from_start_pct = 0, fig5_transient_end_s = 0;
  double fig6_ratio = 0;
  double fig7_peak_ratio = 0, fig7_rms_ratio = 0, fig7_vs_fault_free = 0;
  double fig8_z_error_m = 0, fig8_zd_error_m_s = 0;
  double fig9_ratio = 0;
  bool ok = true;
};

inline Scenario paper(const std::string& name) {
  return load_scenario(std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + name);
}

// Every metric, each paper scenario run under `kind` at the scenarios' own K1 = 7.
inline Metrics measure(IntegratorKind kind) {
  auto load = [&](const char* name) {
    Scenario s = paper(name);
    s.solver.kind = kind;
    return run(s);
  };
  const Trace p = load("passive.yaml"), a = load("active.yaml"), h = load("heave-fault.yaml"),
              f = load("force-fault.yaml"), o = load("observer.yaml"),
              c = load("heave-fault-ftc.yaml");
  Metrics m;
  m.ok = p.ok && a.ok && h.ok && f.ok && o.ok && c.ok;
  const std::vector<double>* pa[3][2] = {{&p.zdd, &a.zdd}, {&p.thdd, &a.thdd}, {&p.phdd, &a.phdd}};
  for (int ax = 0; ax < 3; ++ax) {
    m.fig4_rms_ratio[ax] = rms(*pa[ax][1], a.t, 0, 4) / rms(*pa[ax][0], p.t, 0, 4);
    m.fig4_peak_ratio[ax] = peak(*pa[ax][1], a.t, 0, 4) / peak(*pa[ax][0], p.t, 0, 4);
  }
  const Tracking tk = tracking(a, demand_limit_n(paper("active.yaml")));
  m.fig5_tracking_pct = tk.after_transient_pct;
  m.fig5_from_start_pct = tk.from_start_pct;
  m.fig5_transient_end_s = tk.transient_end_s;
  m.fig6_ratio = rms(h.zdd, h.t, 0.5, 4) / rms(a.zdd, a.t, 0.5, 4);
  m.fig7_peak_ratio = peak(f.phdd, f.t, 0.5, 4) / peak(p.phdd, p.t, 0.5, 4);
  m.fig7_rms_ratio = rms(f.phdd, f.t, 0.5, 4) / rms(p.phdd, p.t, 0.5, 4);
  m.fig7_vs_fault_free = rms(f.phdd, f.t, 0.5, 4) / rms(a.phdd, a.t, 0.5, 4);
  for (std::size_t i = 0; i < o.t.size(); ++i) {
    if (o.t[i] < 0.5) continue;  // "after 0.5 s, and staying there"
    m.fig8_z_error_m = std::max(m.fig8_z_error_m, std::abs(o.zhat[i] - o.z[i]));
    m.fig8_zd_error_m_s = std::max(m.fig8_zd_error_m_s, std::abs(o.zdhat[i] - o.zd[i]));
  }
  m.fig9_ratio = rms(c.zdd, c.t, 1, 4) / rms(a.zdd, a.t, 1, 4);
  return m;
}

}  // namespace suspftc::paper_claims
