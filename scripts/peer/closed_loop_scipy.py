#!/usr/bin/python3
"""An independent peer of suspd's closed loop, in numpy + scipy (system Python, Debian's
python3-scipy): the paper-active scenario (scenarios/paper/active.yaml) integrated one sample
interval at a time with scipy.integrate.solve_ivp(method='LSODA').

Its equations are written from docs/model-reference.md (§2-5, §7); the C++ sources
(common/include/suspftc/model/parameters.hpp, control/smc_cascade.hpp, integrate/integrator.hpp,
common/src/sim/simulation.cpp) were read for their defaults and for what a sample is (filter
discretisation, clipping, the instant the accelerations are taken). Integrator, code and
arithmetic are independent of suspd's; a misreading the two share would not show. What it
simulates:
  - the 22-state full car with four electro-hydraulic actuators, corners fr, fl, rr, rl;
  - the paper's sine road (eq. 5 as printed: rear input advanced by L/v), wheels starting
    on the road;
  - the three-layer sliding-mode cascade (paper-literal layer 1, K1 = 7), sampled at
    Ts = 1e-4 s, its servo input held constant over each interval (zero-order hold);
  - at every sample instant t_k (k = 0 .. N, N = until / Ts) the body accelerations at x_k
    with the input just computed for [t_k, t_k+1), as suspd's Simulation records them.

  closed_loop_scipy.py [--until S] [--pressure-limit-fraction F] [--k1 K] [--rtol R] [--json]
                       [--trace CSV]
    --trace  also write every sample (t, zdd, thetadd, phidd, x1..x22, u_fr..u_rl) to CSV, in
             the column names of suspd's --record, to compare trajectories sample by sample

The solver's absolute tolerances are rtol times the same per-state scales suspd's solver
options use (positions 1e-2 m, velocities 1e-1 m/s, pressures 1e6 Pa, spools 1e-4 m,
angles 1e-2 rad, rates 1e-1 rad/s).
"""
import argparse
import json
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

# --- Parameters (model-reference §3 set A, §4 hydraulic set) -----------------------------
M, IYY, IXX = 1500.0, 2160.0, 460.0  # sprung mass [kg], pitch and roll inertia [kg m^2]
A_F, B_R, C_RIGHT, D_LEFT = 1.4, 1.7, 0.75, 0.75  # CG to front/rear axle, right/left wheels
KS = np.array([35000.0, 35000.0, 38000.0, 38000.0])  # suspension stiffness [N/m]
CS = np.array([1000.0, 1000.0, 1100.0, 1100.0])  # suspension damping [N s/m]
MU = np.array([59.0, 59.0, 59.0, 59.0])  # unsprung masses [kg]
KU = np.array([190000.0] * 4)  # tyre stiffness [N/m]
LX = np.array([A_F, A_F, -B_R, -B_R])  # lever arms: +a front, -b rear
LY = np.array([-C_RIGHT, D_LEFT, -C_RIGHT, D_LEFT])  # -c right, +d left

ALPHA = 4.515e13  # 4 beta_e / V_t [N/m^5]
BETA = 1.0  # leakage [1/s]
GAMMA = 1.545e9  # flow gain [N/(m^2.5 kg^0.5)]
S = 3.35e-4  # piston area [m^2]
PS = 10342500.0  # supply pressure [Pa]
TAU = 1.0 / 30.0  # spool time constant [s]
ZV_MAX = 0.01  # spool-demand clip [m]
BYPASS_TAU = 1e-3  # passive bypass: P relaxes to 0 with this constant [s]

# --- Road (paper eq. 5, model-reference §7.1) ---------------------------------------------
ROAD_AMP = np.array([0.1, 0.05, 0.1, 0.05])
ROAD_W = 9.0  # [rad/s]
ROAD_V = 20.0  # [m/s]
TAU_D = (A_F + B_R) / ROAD_V  # L / v = 0.155 s
ROAD_SHIFT = np.array([0.0, 0.0, TAU_D, TAU_D])  # "advance": rear sees sin(w (t + tau_d))


def road(t):
    ti = t + ROAD_SHIFT
    return np.where(ti < 0.0, 0.0, ROAD_AMP * np.sin(ROAD_W * ti))


# --- State layout (paper order x1..x22, zero-based) ---------------------------------------
ZU, DZU, P, ZV = slice(0, 16, 4), slice(1, 16, 4), slice(2, 16, 4), slice(3, 16, 4)
Z, DZ, TH, DTH, PH, DPH = range(16, 22)


def signed_sqrt(a):
    return np.sign(a) * np.sqrt(np.abs(a))


def corner_motion(x):
    """Body height and velocity above each corner (model-reference §2.2)."""
    sth, cth = math.sin(x[TH]), math.cos(x[TH])
    sph, cph = math.sin(x[PH]), math.cos(x[PH])
    zs = x[Z] + LX * sth + LY * sph
    dzs = x[DZ] + LX * (cth * x[DTH]) + LY * (cph * x[DPH])
    return zs, dzs, cth, cph


def corner_forces(x, zs, dzs, engaged):
    """Upward force on the body at each corner: springs, dampers, and S P when engaged."""
    f = -KS * (zs - x[ZU]) - CS * (dzs - x[DZU])
    if engaged:
        f = f + S * x[P]
    return f


def body_accel(f, cth, cph):
    """(zdd, thetadd, phidd) from the corner forces (model-reference §2.3)."""
    return f.sum() / M, cth * LX.dot(f) / IYY, cph * LY.dot(f) / IXX


def rhs(t, x, u, engaged):
    """xdot = f(x) + G u + F d with the servo input u held and the road at t."""
    zs, dzs, cth, cph = corner_motion(x)
    f = corner_forces(x, zs, dzs, engaged)
    zu, dzu, p, zv = x[ZU], x[DZU], x[P], x[ZV]
    xd = np.empty(22)
    xd[ZU] = dzu
    xd[DZU] = (-f - KU * (zu - road(t))) / MU
    if engaged:
        # Extension (dz_s > dz_u) lowers the pressure; the orifice law is evaluated as
        # sign(arg) sqrt(|arg|) so |P| > Ps from piston pumping gives no NaN.
        xd[P] = -BETA * p - ALPHA * S * (dzs - dzu) + GAMMA * zv * signed_sqrt(PS - np.sign(zv) * p)
    else:
        xd[P] = -p / BYPASS_TAU
    xd[ZV] = (u - zv) / TAU
    xd[Z], xd[TH], xd[PH] = x[DZ], x[DTH], x[DPH]
    xd[DZ], xd[DTH], xd[DPH] = body_accel(f, cth, cph)
    return xd


# --- Controller: the three-layer sliding-mode cascade (model-reference §5) ----------------
def sat(s):
    return np.minimum(np.maximum(s, -1.0), 1.0)  # np.clip costs ~3x as much on 4 values


class SmcCascade:
    """Layer 1: body (z, theta, phi) -> P_d; layer 2: P_d -> z_v,d; layer 3: z_v,d -> u.
    Defaults are those of SmcGains (control/smc_cascade.hpp)."""

    def __init__(self, k1=7.0, pressure_limit_fraction=0.9, ts=1e-4):
        self.lam = np.array([5.0, 5.0, 5.0])
        self.k1 = np.array([k1, k1, k1])
        self.sigma1 = np.array([0.05, 0.05, 0.05])
        self.p_limit = pressure_limit_fraction * PS
        self.k2, self.sigma2 = 5e8, 2e5
        self.tau_p, self.tau_s = 2e-3, 1e-3  # dynamic-surface filters for dP_d, dz_v,d
        self.sqrt_floor = 1e3
        self.k3, self.sigma3 = 2.0, 2e-4
        self.engage_delay, self.engage_ramp = 0.05, 0.2
        self.ts = ts
        # Exact first-order-lag weights over one sample period.
        self.w_p = -math.expm1(-ts / self.tau_p)
        self.w_s = -math.expm1(-ts / self.tau_s)
        self.pf = np.zeros(4)  # filtered P_d
        self.sf = np.zeros(4)  # filtered z_v,d
        self.sequencing, self.elapsed = False, 0.0
        self.clip_samples = 0  # samples where some |P_d| hit the limit
        self.spool_clip_samples = 0

    def desired_pressures(self, y):
        """Paper eq. 3: A_d = G1+ [-K1 sat(s1 / sigma1)], P_d = 0 reference; then |P_d| clip."""
        e1 = y[Z:PH + 1:2]  # (z, theta, phi)
        de1 = y[DZ:DPH + 1:2]  # their rates
        s1 = de1 + self.lam * e1
        demand = -self.k1 * sat(s1 / self.sigma1)
        g1 = np.vstack([np.full(4, S / M), (S * math.cos(y[TH]) / IYY) * LX,
                        (S * math.cos(y[PH]) / IXX) * LY])
        pd = g1.T @ np.linalg.solve(g1 @ g1.T, demand)  # minimum-norm right inverse
        clipped = bool(np.any(np.abs(pd) > self.p_limit))
        return np.minimum(np.maximum(pd, -self.p_limit), self.p_limit), clipped

    def spool_demand(self, y, pd, dpd):
        """Layer 2: dP = dP_d - k2 sat((P - P_d)/sigma2) through the valve law, solved for z_v."""
        _, dzs, _, _ = corner_motion(y)
        p = y[P]
        n = BETA * p + ALPHA * S * (dzs - y[DZU]) + dpd - self.k2 * sat((p - pd) / self.sigma2)
        arg = np.maximum(PS - np.copysign(1.0, n) * p, self.sqrt_floor)
        zvd = n / (GAMMA * np.sqrt(arg))
        clipped = bool(np.any(np.abs(zvd) > ZV_MAX))
        return np.minimum(np.maximum(zvd, -ZV_MAX), ZV_MAX), clipped

    def activate(self, y, engaged):
        """Starts the filters on the present demand (zero derivative estimates). From a
        bypassed (passive) plant it sequences: bypass open for engage_delay, then P_d ramps in."""
        self.sequencing, self.elapsed = not engaged, 0.0
        self.pf = np.zeros(4) if self.sequencing else self.desired_pressures(y)[0]
        self.sf = self.spool_demand(y, self.pf, np.zeros(4))[0]

    def step(self, y):
        """Servo input u for [t_k, t_k+1) and whether the actuators are engaged."""
        scale, engaged = 1.0, True
        if self.sequencing:
            t = self.elapsed
            engaged = t >= self.engage_delay
            scale = min(max((t - self.engage_delay) / self.engage_ramp, 0.0), 1.0)
            self.elapsed += self.ts
            self.sequencing = t < self.engage_delay + self.engage_ramp
        pd, clipped = self.desired_pressures(y)
        pd = scale * pd
        self.clip_samples += clipped
        dpd = (pd - self.pf) / self.tau_p
        self.pf += self.w_p * (pd - self.pf)
        zvd, sclip = self.spool_demand(y, pd, dpd)
        self.spool_clip_samples += sclip
        dzvd = (zvd - self.sf) / self.tau_s
        self.sf += self.w_s * (zvd - self.sf)
        zv = y[ZV]
        u = zv + TAU * (dzvd - self.k3 * sat((zv - zvd) / self.sigma3))
        return u, engaged


# --- The sampled loop ---------------------------------------------------------------------
def atol_vector(rtol):
    """rtol times suspd's per-state nominal scales (SolverOptions, integrate/integrator.hpp)."""
    a = np.empty(22)
    a[ZU], a[DZU], a[P], a[ZV] = 1e-2, 1e-1, 1e6, 1e-4
    a[[Z, DZ, TH, DTH, PH, DPH]] = [1e-2, 1e-1, 1e-2, 1e-1, 1e-2, 1e-1]
    return rtol * a


def run(until_s=4.0, ts=1e-4, k1=7.0, pressure_limit_fraction=0.9, rtol=1e-6, trace=None):
    n_steps = int(round(until_s / ts))
    atol = atol_vector(rtol)
    x = np.zeros(22)
    x[ZU] = road(0.0)  # wheels on the road: no tyre step at t = 0
    ctrl = SmcCascade(k1=k1, pressure_limit_fraction=pressure_limit_fraction, ts=ts)
    ctrl.activate(x, engaged=True)  # the scenario starts in smc with the actuators engaged

    acc = np.empty((n_steps + 1, 3))
    rows = np.empty((n_steps + 1, 22 + 4)) if trace else None
    max_p = max_zv = max_u = 0.0
    nfev = njev = 0
    t_wall0 = time.perf_counter()
    for k in range(n_steps + 1):
        t0 = k * ts  # from k, never accumulated
        u, engaged = ctrl.step(x)  # y = x: every sensor healthy
        zs, dzs, cth, cph = corner_motion(x)
        acc[k] = body_accel(corner_forces(x, zs, dzs, engaged), cth, cph)
        max_p = max(max_p, float(np.max(np.abs(x[P]))))
        max_zv = max(max_zv, float(np.max(np.abs(x[ZV]))))
        max_u = max(max_u, float(np.max(np.abs(u))))
        if rows is not None:
            rows[k, :22], rows[k, 22:] = x, u
        if k == n_steps:
            break
        sol = solve_ivp(rhs, (t0, (k + 1) * ts), x, method="LSODA", rtol=rtol, atol=atol,
                        args=(u, engaged))
        if not sol.success:
            raise RuntimeError(f"LSODA failed at t = {t0:.6g} s: {sol.message}")
        nfev += int(sol.nfev)
        njev += int(sol.njev)
        x = sol.y[:, -1]
    wall = time.perf_counter() - t_wall0

    if trace:
        t = (np.arange(n_steps + 1) * ts)[:, None]
        header = ",".join(["t", "zdd", "thetadd", "phidd"] + [f"x{i}" for i in range(1, 23)]
                          + [f"u_{c}" for c in ("fr", "fl", "rr", "rl")])
        np.savetxt(trace, np.hstack([t, acc, rows]), delimiter=",", header=header, comments="",
                   fmt="%.17g")

    rms = np.sqrt(np.mean(acc**2, axis=0))
    peak = np.max(np.abs(acc), axis=0)
    axes = ("heave_m_s2", "pitch_rad_s2", "roll_rad_s2")
    return {
        "implementation": "scipy solve_ivp LSODA, one call per sample",
        "until_s": n_steps * ts,
        "sample_period_s": ts,
        "samples": n_steps + 1,
        "k1": k1,
        "pressure_limit_fraction": pressure_limit_fraction,
        "rtol": rtol,
        "wall_s": wall,
        "real_time_factor": (n_steps * ts) / wall if wall > 0 else None,
        "rms": dict(zip(axes, rms.tolist())),
        "peak": dict(zip(axes, peak.tolist())),
        "max_abs_pressure_pa": max_p,
        "max_abs_spool_m": max_zv,
        "max_abs_servo_input_m": max_u,
        "pressure_clip_samples": ctrl.clip_samples,
        "spool_clip_samples": ctrl.spool_clip_samples,
        "rhs_evals": nfev,  # LSODA counts its difference-quotient Jacobians' evals in nfev
        "jacobian_evals": njev,
        "versions": {"python": sys.version.split()[0], "numpy": np.__version__,
                     "scipy": __import__("scipy").__version__},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--until", type=float, default=4.0, help="simulated seconds (default 4)")
    ap.add_argument("--pressure-limit-fraction", type=float, default=0.9,
                    help="|P_d| <= F * Ps (default 0.9; suspd before the change used 1.0)")
    ap.add_argument("--k1", type=float, default=7.0, help="layer-1 switching gain, all axes")
    ap.add_argument("--rtol", type=float, default=1e-6, help="LSODA rtol (default 1e-6)")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    ap.add_argument("--trace", metavar="CSV", help="write every sample to this CSV file")
    a = ap.parse_args()
    if not 0.0 < a.pressure_limit_fraction <= 1.0:
        ap.error("--pressure-limit-fraction must be in (0, 1]")
    r = run(until_s=a.until, k1=a.k1, pressure_limit_fraction=a.pressure_limit_fraction, rtol=a.rtol,
            trace=a.trace)
    if a.json:
        print(json.dumps(r))
        return
    print(f"scipy peer: t = {r['until_s']:g} s in {r['wall_s']:.3f} s wall, "
          f"real-time factor {r['real_time_factor']:.3f}, {r['rhs_evals']} rhs evals")
    print(f"peaks: |P| {r['max_abs_pressure_pa']:.3g} Pa ({100 * r['max_abs_pressure_pa'] / PS:.0f}% of Ps), "
          f"|z_v| {r['max_abs_spool_m']:.3g} m, |u| {r['max_abs_servo_input_m']:.3g} m; "
          f"P_d clipped in {r['pressure_clip_samples']} samples, z_v,d in {r['spool_clip_samples']}")
    rm, pk = r["rms"], r["peak"]
    print(f"body accelerations: RMS zdd {rm['heave_m_s2']:.3f} m/s^2, thetadd {rm['pitch_rad_s2']:.3f} "
          f"rad/s^2, phidd {rm['roll_rad_s2']:.3f} rad/s^2; peaks {pk['heave_m_s2']:.3f}, "
          f"{pk['pitch_rad_s2']:.3f}, {pk['roll_rad_s2']:.3f}")


if __name__ == "__main__":
    main()
