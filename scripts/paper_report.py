#!/usr/bin/python3
"""The paper's figures (Figs. 4-9), tables and claims, computed from the CSVs that
`susp record` wrote during scripts/paper_demo.sh. Uses the system Python's matplotlib and
numpy (Debian packages). Writes DIR/fig4.png .. fig9.png, DIR/report.md, DIR/claims.json
(the linear tyre's claims) and DIR/road-holding.json.

  paper_report.py --csv CSV_DIR --out DIR [--unilateral-csv CSV_DIR] [--require-claims]
    --unilateral-csv  the same runs on the unilateral tyre (scripts/paper_demo.sh's
                      DIR/csv-unilateral): their claims beside the linear tyre's, in
                      DIR/claims-unilateral.json and the report's "Both tyres" table
    --require-claims  exit 1 when a claim is not met with the linear tyre (the test uses it;
                      on the unilateral tyre some claims do not hold, and the report says so)

Road holding (a table per figure, DIR/road-holding.json) is suspd's own summary of each run,
read from the NAME.server.log that scripts/paper_demo.sh keeps beside each CSV.

Every bound sits at 2-3x the figure measured at the shipped settings (K1 = 7), so that a
regression of that size fails; the bounds are tests/unit/paper_claims.hpp's (the in-process
claim tests), and the report's "margin" column says how far each measured figure is from its
bound. A line says "met" only where the bound states the paper's own wording or a stronger
one; where the paper's claim does not hold on a metric, the line says "not reproduced" with
the numbers (and does not count as met).
"""
import argparse
import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

RUNS = ["passive", "active", "heave-fault", "force-fault", "observer", "heave-fault-ftc",
        "heave-fault-fdi"]
# Fig. 7's K1 sweep: the force-fault run at other layer-1 switching gains (the scenarios' is 7).
SWEEP_K1 = [4, 6, 8, 10]
# The layer-1 demand's clip, pressure_limit_fraction x Ps x S (controller.smc and the
# hydraulics of the paper scenarios: 0.9 x 10.3425 MPa x 3.35e-4 m^2): the plateau of Fig. 5.
DEMAND_LIMIT_N = 0.9 * 10342500 * 3.35e-4


TEXT_COLUMNS = {"mode", "faults", "ftc", "saturated", "fdi"}


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    numeric = [i for i, name in enumerate(header) if name not in TEXT_COLUMNS]
    data = np.genfromtxt(path, delimiter=",", skip_header=1, comments="#", dtype=float, usecols=numeric)
    return {header[i]: data[:, k] for k, i in enumerate(numeric)}


def text_column(path, name):
    """One text column of a recording as (t, text) pairs."""
    out = []
    with open(path) as f:
        header = f.readline().strip().split(",")
        kt, k = header.index("t"), header.index(name)
        for line in f:
            if line.startswith("#"):
                continue
            fields = line.rstrip("\n").split(",")
            out.append((float(fields[kt]), fields[k]))
    return out


def saturated_rows(path):
    """Rows whose `saturated` column names a sensor reading at a limit of its range."""
    with open(path) as f:
        header = f.readline().strip().split(",")
        if "saturated" not in header:
            return None
        k = header.index("saturated")
        return sum(1 for line in f if not line.startswith("#") and line.rstrip("\n").split(",")[k] != "none")


def window(run, col, t0, t1):
    t = run["t"]
    m = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    return run[col][m]


def rms(v):
    return float(np.sqrt(np.mean(np.square(v)))) if len(v) else float("nan")


def peak(v):
    return float(np.max(np.abs(v))) if len(v) else float("nan")


def time_plot(path, title, ylabel, traces, ylim, xlim=(0, 4), legend_loc="best"):
    """One time-history figure as the paper draws it: traces are (run, column, style, label)
    or (run, column, style, label, alpha)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for run, col, style, label, *alpha in traces:
        ax.plot(run["t"], run[col], style, label=label, alpha=alpha[0] if alpha else 1.0)
    ax.set_xlabel("Time (s)")
    ax.set_ylabel(ylabel)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.grid(alpha=0.3)
    ax.legend(loc=legend_loc)
    ax.set_title(title)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=110)
    plt.close(fig)


# Road holding per figure: the runs each figure compares (Fig. 7 with its K1 sweep).
ROAD_HOLDING = [
    ("Fig. 4", "passive vs active", ["passive", "active"]),
    ("Fig. 5", "force tracking", ["active"]),
    ("Fig. 6", "heave sensor breakdown", ["passive", "active", "heave-fault"]),
    ("Fig. 7", "front-right load cell breakdown, and over K1",
     ["passive", "active", "force-fault"] + ["force-fault-k1-%d" % k for k in SWEEP_K1]),
    ("Fig. 8", "observer", ["observer"]),
    ("Fig. 9", "compensation (and its twin on the fault detector)",
     ["active", "heave-fault", "heave-fault-ftc", "heave-fault-fdi"]),
]
CORNERS = ["fr", "fl", "rr", "rl"]
HOLDING_CORNER = re.compile(r"(fr|fl|rr|rl) load RMS (\S+) N = (\S+) x static, travel peak (\S+) m = (\S+) x stroke, "
                            r"(airborne|tyre pulling) (\S+) %")


def road_holding(csv_dir, name):
    """suspd's own road-holding figures of a run (its summary's `road holding` line, in the
    server log that scripts/paper_demo.sh keeps beside the CSV): per corner the tyre load's RMS
    deviation from its static load over that load, the peak suspension travel over the stroke
    (vehicle.suspension_stroke_m), and the fraction of the run off the road in % (unilateral:
    airborne; linear: the tyre pulling, where a real wheel would have left the road)."""
    path = os.path.join(csv_dir, name + ".server.log")
    try:
        with open(path) as f:
            line = next((l for l in f if "road holding (tyres " in l), None)
    except OSError as e:
        sys.exit(f"paper_report: {path}: {e.strerror}; run scripts/paper_demo.sh (it keeps suspd's log there)")
    if line is None:
        sys.exit(f"paper_report: {path}: no `road holding` line (suspd's summary); rerun scripts/paper_demo.sh, "
                 "whose suspd logs its summary")
    tyre = line.split("road holding (tyres ", 1)[1].split(")", 1)[0]
    found = {m.group(1): m for m in HOLDING_CORNER.finditer(line)}
    if sorted(found) != sorted(CORNERS):
        sys.exit(f"paper_report: {path}: the `road holding` line names corners {sorted(found)}, expected {CORNERS}")
    return {"tyre": tyre,
            "load_over_static": [float(found[c].group(3)) for c in CORNERS],
            "travel_over_stroke": [float(found[c].group(5)) for c in CORNERS],
            "off_road_percent": [float(found[c].group(7)) for c in CORNERS],
            "off_road_kind": found["fr"].group(6)}


def quad(values, digits=2):
    return " / ".join(f"{v:.{digits}f}" if v < 1000 else f"{v:.0f}" for v in values)


def load_runs(csv_dir):
    """The recordings of the paper's runs (and Fig. 7's K1 sweep), refused when one is missing
    or has a gap."""
    runs, saturated = {}, {}
    for name in RUNS + ["force-fault-k1-%d" % k for k in SWEEP_K1]:
        path = os.path.join(csv_dir, name + ".csv")
        if not os.path.exists(path):
            sys.exit(f"paper_report: {path}: missing; run scripts/paper_demo.sh first")
        runs[name] = load(path)
        saturated[name] = saturated_rows(path)
        with open(path) as f:
            gap_lines = [l.strip() for l in f if l.startswith("# gap")]
        if gap_lines != ["# gaps: none"]:
            sys.exit(f"paper_report: {path}: the recording has gaps: {gap_lines}")
    return runs, saturated


def analyse(runs, saturated, csv_dir, out):
    """The claims and tables of one set of runs (one tyre); the figures into out (None: none)."""

    def fig_path(name):
        return os.path.join(out, name) if out else None

    def save(fig, name):
        if out:
            fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)

    P, A, H, F, O, C, D = (runs[n] for n in RUNS)
    sweep = {k: runs["force-fault-k1-%d" % k] for k in SWEEP_K1}
    sweep[7] = F
    for k in SWEEP_K1:  # the sweep's rows are not sensor-range claims of the paper's runs
        saturated.pop("force-fault-k1-%d" % k)
    claims, tables = [], []

    def claim(fig, text, value, bound, met, margin, reproduced=True):
        """margin: the factor by which the measured figure clears its bound (the size of
        regression that fails). reproduced=False: the paper's wording on this metric
        does not hold; the line reports it and is no claim met."""
        claims.append({"figure": fig, "claim": text, "measured": value, "bound": bound, "margin": margin,
                       "met": bool(met) and reproduced, "reproduced": reproduced})

    def upper(fig, text, value, bound, unit=""):
        claim(fig, text, value, f"< {bound:g}{unit}", value < bound, bound / value if value else float("inf"))

    # The bounds (tests/unit/paper_claims.hpp), each 2-3x the figure measured at K1 = 7.
    fig4_rms_max = {"zdd": 0.06, "thetadd": 0.10, "phidd": 0.18}  # measured 0.027, 0.044, 0.092
    fig4_peak_max = {"zdd": 0.40, "thetadd": 1.0, "phidd": 1.0}  # measured 0.185, 0.463, 0.507

    # Fig. 4: passive vs active accelerations.
    axes = [("zdd", "heave z'' (m/s²)", 40), ("thetadd", "pitch θ'' (rad/s²)", 10), ("phidd", "roll φ'' (rad/s²)", 10)]
    rows = []
    for col, label, _ in axes:
        rp, ra, pp, pa = rms(P[col]), rms(A[col]), peak(P[col]), peak(A[col])
        rows.append((label, pp, rp, pa, ra, ra / rp, pa / pp))
        upper("Fig. 4", f"active RMS {label} ÷ passive (the paper: active improves it)", ra / rp, fig4_rms_max[col])
        upper("Fig. 4", f"active peak {label} ÷ passive", pa / pp, fig4_peak_max[col])
    tables.append(("Fig. 4: passive vs active, 0-4 s",
                   ["axis", "passive peak", "passive RMS", "active peak", "active RMS", "RMS ratio", "peak ratio"], rows))
    fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for k, (col, label, lim) in enumerate(axes):
        ax[k].plot(P["t"], P[col], ":", label="Passive suspension")
        ax[k].plot(A["t"], A[col], "-", label="Active suspension")
        ax[k].set_ylabel(label)
        ax[k].set_ylim(-lim, lim)
        ax[k].grid(alpha=0.3)
    ax[0].legend(loc="upper right")
    ax[2].set_xlabel("Time (s)")
    ax[2].set_xlim(0, 4)
    fig.suptitle("Fig. 4: passive and active suspension")
    fig.tight_layout()
    save(fig, "fig4.png")

    # Fig. 5: force tracking (all corners in the table, front right in the figure). The paper's
    # runs have no engagement ramp and neither have these (a run that starts in smc starts
    # engaged), so the error is given from t = 0 and from the end of the first transient: the
    # first sample after the first clipped one at which no corner's demand sits on its
    # +-DEMAND_LIMIT_N plateau (tests/unit/paper_claims.hpp, the same definition in-process).
    corners = ["fr", "fl", "rr", "rl"]
    on_plateau = {c: np.abs(np.abs(A["fd_" + c]) - DEMAND_LIMIT_N) <= 1e-6 * DEMAND_LIMIT_N for c in corners}
    any_clip = np.logical_or.reduce([on_plateau[c] for c in corners])
    first = int(np.argmax(any_clip)) if any_clip.any() else len(A["t"])
    after = first + int(np.argmax(~any_clip[first:])) if first < len(A["t"]) and (~any_clip[first:]).any() else first
    t_transient = float(A["t"][after]) if any_clip.any() else 0.0
    rows = []
    worst0 = worst = 0.0
    for c in corners:
        f, fd = A["f_" + c], A["fd_" + c]
        late = A["t"] >= t_transient - 1e-12
        e = np.abs(f - fd)
        rel0, rel = peak(e) / peak(fd), peak(e[late]) / peak(fd)
        worst0, worst = max(worst0, rel0), max(worst, rel)
        rows.append((c, peak(fd), float(np.mean(on_plateau[c])) * 100, 100 * rel0, float(A["t"][np.argmax(e)]),
                     100 * rel))
    tables.append(("Fig. 5: force tracking, from t = 0 and from the end of the first transient (t = %.4f s)" % t_transient,
                   ["corner", "peak desired (N)", "demand on the ±0.9 Ps·S plateau (% of samples)",
                    "max error from t = 0 (% of peak)", "at t (s)", "max error after the first transient (% of peak)"],
                   rows))
    # Measured (1 kHz record): the first transient ends at 0.131 s; after it 0.41 %, from t = 0
    # 13.3 % (fr at 0.056 s, its demand stepping onto the plateau while its spool is at its
    # travel limit). The paper: "the desired force is perfectly tracked".
    upper("Fig. 5", "force tracking error after the first transient (the demand's first clipped plateau), % of the "
          "peak desired force, worst corner (the paper: \"perfectly tracked\")", 100 * worst, 1.0, " %")
    claim("Fig. 5", "the same from t = 0 (the paper's runs have no engagement ramp, nor have these): not \"perfectly "
          "tracked\" through the first transient; held < 30 % as a regression ceiling", 100 * worst0, "< 30 %",
          100 * worst0 < 30, 30 / (100 * worst0), reproduced=False)
    upper("Fig. 5", "the first transient (from t = 0 until no corner's demand is on its plateau) ends before 0.25 s",
          t_transient, 0.25, " s")
    fig, ax = plt.subplots(2, 1, figsize=(8, 7), gridspec_kw={"height_ratios": [3, 2]})
    for k, (lo, hi) in enumerate([(0, 4), (0, 0.3)]):
        x = ax[k]
        x.plot(A["t"], A["fd_fr"], "--", label="Desired force")
        x.plot(A["t"], A["f_fr"], "-", alpha=0.8, label="Generated force")
        for sign in (1, -1):
            x.axhline(sign * DEMAND_LIMIT_N, color="k", lw=0.6, ls=":",
                      label="demand clip ±0.9 Ps·S (%.0f N)" % DEMAND_LIMIT_N if sign > 0 else None)
        x.fill_between(A["t"], -4500, 4500, where=on_plateau["fr"], color="tab:red", alpha=0.12, lw=0,
                       label="fr demand on its plateau")
        x.axvline(t_transient, color="tab:green", lw=0.8, ls="--",
                  label="end of the first transient (%.3f s)" % t_transient)
        x.set_xlim(lo, hi)
        x.set_ylim(-4500, 4500)
        x.set_ylabel("Front right force f_fr (N)")
        x.grid(alpha=0.3)
    ax[0].legend(loc="lower right", fontsize=7)
    ax[0].set_title("Fig. 5: actuator force tracking (worst error %.2f %% from t = 0, %.2f %% after %.3f s)"
                    % (100 * worst0, 100 * worst, t_transient), fontsize=10)
    ax[1].set_title("the first transient", fontsize=9)
    ax[1].set_xlabel("Time (s)")
    fig.tight_layout()
    save(fig, "fig5.png")

    def fault_table(title, col, fault_name, fault_run):
        """Peak and RMS of col before and after the 0.5 s fault, passive, fault-free and faulty."""
        rows = []
        for name, run in [("passive", P), ("active, fault-free", A), (fault_name, fault_run)]:
            before, after = window(run, col, 0, 0.5), window(run, col, 0.5, 4)
            rows.append((name, peak(before), rms(before), peak(after), rms(after),
                         rms(after) / rms(window(P, col, 0.5, 4)), rms(after) / rms(window(A, col, 0.5, 4))))
        tables.append((title, ["run", "peak 0-0.5 s", "RMS 0-0.5 s", "peak 0.5-4 s", "RMS 0.5-4 s", "RMS / passive",
                               "RMS / fault-free"], rows))

    # Fig. 6: heave sensor breakdown.
    fault_table("Fig. 6: heave acceleration (m/s²), heave sensor breakdown at 0.5 s", "zdd",
                "active, heave sensor broken", H)
    r6 = rms(window(H, "zdd", 0.5, 4)) / rms(window(A, "zdd", 0.5, 4))
    claim("Fig. 6", "the heave fault at least doubles RMS heave acceleration (0.5-4 s) over fault-free (the paper: "
          "\"degraded\"; K1 = 4 gives 0.53)", r6, ">= 2", r6 >= 2, r6 / 2)
    time_plot(fig_path("fig6.png"), "Fig. 6: heave position sensor breakdown at 0.5 s",
              "Acceleration in the heave direction z'' (m/s²)",
              [(P, "zdd", "--", "Passive suspension"), (A, "zdd", "-", "Active suspension"),
               (H, "zdd", ":", "Active suspension with sensor fault")], (-25, 25), legend_loc="upper right")

    # Fig. 7: front-right force sensor breakdown.
    fault_table("Fig. 7: roll acceleration (rad/s²), front-right force sensor breakdown at 0.5 s", "phidd",
                "active, fr load cell broken", F)
    # The paper: the effect on roll "is even worse than the passive suspension". Its Fig. 7 is
    # a time history: on its amplitude (peak) the claim holds; on RMS it does not.
    p7 = peak(window(F, "phidd", 0.5, 4)) / peak(window(P, "phidd", 0.5, 4))
    r7 = rms(window(F, "phidd", 0.5, 4)) / rms(window(P, "phidd", 0.5, 4))
    claim("Fig. 7", "with the fr load cell broken, peak roll acceleration (0.5-4 s) worse than passive (the paper: "
          "\"even worse than the passive suspension\")", p7, "> 1", p7 > 1, p7)
    if r7 >= 0.8:
        claim("Fig. 7", "the same on RMS roll acceleration (0.5-4 s): worse than passive; not reproduced at the "
              "scenarios' K1 = 7 (held >= 0.8 as a regression floor; the K1 sweep below)", r7, "> 1", r7 > 1, "-",
              reproduced=r7 > 1)
    else:
        claim("Fig. 7", "RMS roll acceleration (0.5-4 s) with the fault at least 0.8x passive (regression floor)",
              r7, ">= 0.8", False, r7 / 0.8)
    # The paper's claim over K1 (tests/unit/paper_claims.hpp: the same sweep in-process). Each
    # row marks whether the reproduction meets "worse than passive" on each metric.
    rows = []
    p_peak, p_rms = peak(window(P, "phidd", 0.5, 4)), rms(window(P, "phidd", 0.5, 4))
    for k in sorted(sweep):
        pk = peak(window(sweep[k], "phidd", 0.5, 4)) / p_peak
        rm = rms(window(sweep[k], "phidd", 0.5, 4)) / p_rms
        rows.append((k, pk, "met" if pk > 1 else "not reproduced", rm, "met" if rm > 1 else "not reproduced"))
    tables.append(("Fig. 7 over K1: roll acceleration 0.5-4 s with the fr load cell broken ÷ passive; the paper: "
                   "\"even worse than the passive suspension\"",
                   ["K1", "peak ÷ passive", "peak worse than passive", "RMS ÷ passive", "RMS worse than passive"],
                   rows))
    # Measured: peak 1.16-1.22 at every K1; RMS 0.68 (K1 = 4) rising to 1.015 (K1 = 10).
    worst_peak = min(r[1] for r in rows)
    claim("Fig. 7", "peak roll worse than passive at every K1 of the sweep (%s)" % ", ".join(str(r[0]) for r in rows),
          worst_peak, "> 1", worst_peak > 1, worst_peak)
    rms_from = next((r[0] for r in rows if r[3] > 1), None)
    claim("Fig. 7", "RMS roll worse than passive: reproduced only from K1 = %s of the sweep (the scenarios' 7 gives %.3f)"
          % (rms_from, r7) if rms_from is not None else "RMS roll worse than passive at no K1 of the sweep",
          max(r[3] for r in rows), "> 1 at some K1", rms_from is not None, "-")
    # The time history as the paper draws it, and below it the paper's claim over K1: each
    # metric's ratio to passive, "worse than passive" above the line at 1.
    fig, ax = plt.subplots(2, 1, figsize=(8, 7), gridspec_kw={"height_ratios": [3, 2]})
    ax[0].plot(P["t"], P["phidd"], "--", label="Passive suspension")
    ax[0].plot(A["t"], A["phidd"], "-", label="Active suspension")
    ax[0].plot(F["t"], F["phidd"], ":", label="Active suspension with fault")
    ax[0].set_xlim(0, 4)
    ax[0].set_ylim(-20, 20)
    ax[0].set_xlabel("Time (s)")
    ax[0].set_ylabel("Acceleration in the roll direction φ'' (rad/s²)")
    ax[0].grid(alpha=0.3)
    ax[0].legend(loc="upper right")
    ax[0].set_title("Fig. 7: front right force sensor breakdown at 0.5 s (K1 = 7: peak %.2fx passive, RMS %.2fx)"
                    % (p7, r7), fontsize=10)
    ks = [r[0] for r in rows]
    ax[1].plot(ks, [r[1] for r in rows], "o-", label="peak roll ÷ passive")
    ax[1].plot(ks, [r[3] for r in rows], "s-", label="RMS roll ÷ passive")
    ax[1].axhline(1.0, color="k", lw=0.8, label="passive: the paper's \"even worse\" lies above")
    ax[1].axvline(7, color="tab:gray", lw=0.8, ls="--", label="the scenarios' K1 = 7")
    ax[1].set_xlabel("layer-1 switching gain K1")
    ax[1].set_ylabel("0.5-4 s, fault ÷ passive")
    ax[1].grid(alpha=0.3)
    ax[1].legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    save(fig, "fig7.png")

    # Fig. 8: observer convergence.
    ez, ezd = O["zhat"] - O["x17"], O["zdhat"] - O["x18"]
    late = O["t"] >= 0.5
    mz, mzd = peak(ez[late]), peak(ezd[late])
    tables.append(("Fig. 8: observer estimation error", ["quantity", "initial error", "max error after 0.5 s", "bound"],
                   [("z (m)", float(ez[0]), mz, 4e-5), ("z' (m/s)", float(ezd[0]), mzd, 6e-4)]))
    # Measured 1.5e-5 m and 2.7e-4 m/s; the paper: the errors "rapidly converge to zero".
    upper("Fig. 8", "observer converged within 0.5 s: max abs z error after 0.5 s (m)", mz, 4e-5, " m")
    upper("Fig. 8", "observer converged within 0.5 s: max abs z' error after 0.5 s (m/s)", mzd, 6e-4, " m/s")
    fig, ax = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    ax[0, 0].plot(O["t"], O["x17"], "-", label="True heave position")
    ax[0, 0].plot(O["t"], O["zhat"], "--", label="Estimated heave position")
    ax[0, 0].set_ylabel("Heave position z (m)")
    ax[0, 0].set_ylim(-0.04, 0.06)
    ax[0, 0].legend(fontsize=8)
    ax[0, 1].plot(O["t"], O["x18"], "-", label="True heave velocity")
    ax[0, 1].plot(O["t"], O["zdhat"], "--", label="Estimated heave velocity")
    ax[0, 1].set_ylabel("Heave velocity z' (m/s)")
    ax[0, 1].set_ylim(-0.6, 0.6)
    ax[0, 1].legend(fontsize=8)
    ax[1, 0].plot(O["t"], O["x17"] - O["zhat"])
    ax[1, 0].set_ylabel("Estimation error of z (m)")
    ax[1, 1].plot(O["t"], O["x18"] - O["zdhat"])
    ax[1, 1].set_ylabel("Estimation error of z' (m/s)")
    for x in ax.flat:
        x.set_xlim(0, 1)
        x.grid(alpha=0.3)
    ax[1, 0].set_xlabel("Time (s)")
    ax[1, 1].set_xlabel("Time (s)")
    fig.suptitle("Fig. 8: estimation of the heave position z and velocity z'")
    fig.tight_layout()
    save(fig, "fig8.png")

    # Fig. 9: compensation.
    rows = []
    ff = rms(window(A, "zdd", 1, 4))
    for name, run in [("fault-free active", A), ("fault, no FTC", H), ("fault, with FTC", C)]:
        rows.append((name, peak(window(run, "zdd", 1, 4)), rms(window(run, "zdd", 1, 4)), rms(window(run, "zdd", 1, 4)) / ff))
    tables.append(("Fig. 9: heave acceleration (m/s²), 1-4 s", ["run", "peak", "RMS", "RMS / fault-free"], rows))
    r9 = rms(window(C, "zdd", 1, 4)) / ff
    # Measured 1.002: the bound +-0.005 is 2.5x the deviation.
    claim("Fig. 9", "with FTC, RMS heave acceleration (1-4 s) ÷ fault-free", r9, "1 ± 0.005", abs(r9 - 1) <= 0.005,
          0.005 / max(abs(r9 - 1), 1e-12))
    time_plot(fig_path("fig9.png"), "Fig. 9: sensor fault compensation", "Heave acceleration (m/s²)",
              [(A, "zdd", "--", "Fault free active suspension"), (H, "zdd", ":", "Active suspension with fault without FTCS"),
               (C, "zdd", "-", "Active suspension with fault with FTCS", 0.8)], (-15, 15), legend_loc="upper right")

    # Fig. 9's twin: the same fault, fault tolerance acting on the fault detector alone (no
    # ground truth): when it isolated the heave sensor, what else it ever isolated, and RMS zdd.
    fdi = text_column(os.path.join(csv_dir, "heave-fault-fdi.csv"), "fdi")
    isolated_at = next((t for t, v in fdi if t >= 0.5 - 1e-9 and "heave:isolated" in v), float("nan"))
    early = [t for t, v in fdi if t < 0.5 - 1e-9 and v != "none"]
    others = sorted({e.split(":")[0] for _, v in fdi if v != "none" for e in v.split(";")} - {"heave"})
    delay_ms = 1e3 * (isolated_at - 0.5)
    # Measured 1 ms (the record's resolution): the bound is 3 rows.
    claim("Fig. 9 twin", "the detector isolates the heave breakdown within 3 ms of the onset (the 1 kHz record's "
          "first row showing it)", delay_ms, "<= 3 ms", delay_ms <= 3, 3 / delay_ms if delay_ms > 0 else float("inf"))
    claim("Fig. 9 twin", "no detector alarm before the fault, nothing but the heave sensor ever isolated",
          len(early) + len(others), "0", not early and not others, "-")
    rd = rms(window(D, "zdd", 1, 4)) / ff
    claim("Fig. 9 twin", "with FTC on the detector, RMS heave acceleration (1-4 s) ÷ fault-free", rd, "1 ± 0.005",
          abs(rd - 1) <= 0.005, 0.005 / max(abs(rd - 1), 1e-12))
    rows = [("ground truth (Fig. 9)", "-", rms(window(C, "zdd", 1, 4)), rms(window(C, "zdd", 1, 4)) / ff),
            ("fault detector", delay_ms, rms(window(D, "zdd", 1, 4)), rd)]
    tables.append(("Fig. 9's twin: the supervisor told by the fault detector instead of ground truth",
                   ["source", "isolation delay (ms, 1 kHz record)", "RMS zdd 1-4 s (m/s²)", "RMS / fault-free"], rows))
    fig, ax = plt.subplots(2, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    ax[0].plot(A["t"], A["zdd"], "--", label="Fault free active suspension")
    ax[0].plot(H["t"], H["zdd"], ":", label="With fault, without FTCS")
    ax[0].plot(D["t"], D["zdd"], "-", alpha=0.8, label="With fault, FTCS on the fault detector")
    ax[0].set_ylabel("Heave acceleration (m/s²)")
    ax[0].set_ylim(-15, 15)
    ax[0].legend(loc="upper right")
    ax[0].grid(alpha=0.3)
    ax[1].semilogy(D["t"], np.maximum(D["r_heave"], 1e-7), "-", label="heave residual / threshold")
    ax[1].axhline(1.0, color="k", lw=0.8, label="threshold")
    ax[1].axvline(isolated_at, color="r", lw=0.8, ls="--", label=f"isolated at {isolated_at:.3f} s")
    ax[1].set_ylabel("|r| / threshold")
    ax[1].set_xlabel("Time (s)")
    ax[1].set_xlim(0, 4)
    ax[1].legend(loc="lower right")
    ax[1].grid(alpha=0.3)
    fig.suptitle("Fig. 9's twin: compensation acting on the fault detector")
    fig.tight_layout()
    save(fig, "fig9-detector.png")

    # Sensor ranges: no reading of the paper's runs reaches a limit, so the clipping to the
    # ranges changes none of the figures above.
    rows = [(name, "no column" if n is None else n) for name, n in saturated.items()]
    tables.append(("Sensor ranges: samples with a reading at a limit of its sensor's range", ["run", "samples"], rows))
    worst = max((n for n in saturated.values() if n is not None), default=0)
    claim("ranges", "no sensor reading reaches a limit of its range in any run (the clipping changes no figure)",
          worst, "0", all(n == 0 for n in saturated.values()), "-")
    return claims, tables


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--require-claims", action="store_true")
    ap.add_argument("--unilateral-csv", help="the same runs with vehicle.tyre_contact=unilateral: the report "
                    "sets their claims beside the linear tyre's and adds them to the road-holding tables")
    a = ap.parse_args()
    runs, saturated = load_runs(a.csv)
    os.makedirs(a.out, exist_ok=True)
    claims, tables = analyse(runs, saturated, a.csv, a.out)
    tyres = [("linear", a.csv)]
    uclaims = None
    if a.unilateral_csv:
        uruns, usaturated = load_runs(a.unilateral_csv)
        uclaims, _ = analyse(uruns, usaturated, a.unilateral_csv, None)
        # The same code measured both: the claims pair up one to one, in order.
        if [c["figure"] for c in uclaims] != [c["figure"] for c in claims]:
            sys.exit("paper_report: the unilateral runs' claims do not pair up with the linear runs'")
        tyres.append(("unilateral", a.unilateral_csv))
    holding = {}
    for tyre, csv_dir in tyres:
        for name in RUNS + ["force-fault-k1-%d" % k for k in SWEEP_K1]:
            h = road_holding(csv_dir, name)
            if h["tyre"] != tyre:
                sys.exit(f"paper_report: {csv_dir}/{name}.server.log: suspd ran tyres {h['tyre']}, expected {tyre}")
            holding[tyre, name] = h

    # The report.
    def fmt(v):
        if isinstance(v, str):
            return v
        if v == 0 or (1e-3 <= abs(v) < 1e5):
            return f"{v:.4g}"
        return f"{v:.3e}"

    lines = ["# suspftc: the paper's experiments, reproduced", "",
             "Chamseddine, Noura, Ouladsine, *Sensor fault-tolerant control for active suspension using sliding mode "
             "techniques*. Each run below went through the real service: `suspd` on loopback DDS, recorded by "
             "`susp record` at 1 kHz, faults injected by `susp inject` at t = 0.5 s, fault tolerance switched on by "
             "`susp ftc on --source truth` (the paper's assumed FDI; Fig. 9's twin: `--source detector`). Every number is computed from those CSVs (`csv/`) by `scripts/paper_report.py`; "
             "regenerate everything with `scripts/demo.sh --out docs/paper`.", "",
             "## Claims", "",
             "Each bound sits at 2-3x the figure measured at the shipped settings (K1 = 7), so that a regression of "
             "that size fails (the margin column: the factor by which the measured figure clears its bound; the same "
             "bounds hold the in-process claim tests, `tests/unit/paper_claims.hpp`). \"met\" means the bound "
             "states the paper's wording or a stronger one; \"not reproduced\" means the paper's wording does not "
             "hold on that metric, with the numbers.", "",
             "| figure | claim | measured | bound | margin | |", "|---|---|---|---|---|---|"]
    for c in claims:
        status = "met" if c["met"] else ("not reproduced" if not c["reproduced"] else "**not met**")
        margin = c["margin"] if isinstance(c["margin"], str) else f"{c['margin']:.3g}x"
        lines.append(f"| {c['figure']} | {c['claim']} | {fmt(c['measured'])} | {c['bound']} | {margin} | {status} |")
    if uclaims is not None:
        holds = [u for u in uclaims if u["met"]]
        lost = [(c, u) for c, u in zip(claims, uclaims) if c["met"] and not u["met"]]
        lines += ["", "## Both tyres: the paper's claims on a tyre that leaves the road", "",
                  "The same runs again with `--set vehicle.tyre_contact=unilateral` (`scripts/paper_demo.sh` runs both; "
                  "`docs/tyre.md`): the tyre carries the static wheel load and pushes only, so a wheel leaves the road "
                  "where the paper's linear tyre would pull it down. The same code measures the same claims against the "
                  "same bounds. \"holds\": met on that tyre; \"does not hold\": the bound is missed on it; the "
                  "margin is the factor by which the figure clears its bound (below 1: misses it by that factor); "
                  "\"unilateral ÷ linear\" is how much the measured figure moved.", "",
                  f"{len(holds)} of {len(uclaims)} claims hold on the unilateral tyre ({sum(c['met'] for c in claims)} "
                  "on the linear tyre). "
                  + ("Lost on it: " + "; ".join(f"{c['figure']}: {c['claim']}" for c, _ in lost) + "."
                     if lost else "None is lost on it."), "",
                  "| figure | claim (the linear tyre's wording) | bound | linear: measured | margin | | "
                  "unilateral: measured | margin | | unilateral ÷ linear |",
                  "|---|---|---|---|---|---|---|---|---|---|"]

        def margin_of(c):
            return c["margin"] if isinstance(c["margin"], str) else f"{c['margin']:.3g}x"

        def verdict(c):
            return "holds" if c["met"] else ("not reproduced" if not c["reproduced"] else "**does not hold**")

        for c, u in zip(claims, uclaims):
            text = c["claim"] if u["claim"] == c["claim"] else f"{c['claim']} (unilateral: {u['claim']})"
            bound = c["bound"] if u["bound"] == c["bound"] else f"{c['bound']} (unilateral: {u['bound']})"
            moved = (fmt(u["measured"] / c["measured"])
                     if isinstance(c["measured"], (int, float)) and c["measured"] not in (0, 0.0)
                     and math.isfinite(c["measured"]) and math.isfinite(u["measured"]) else "-")
            lines.append(f"| {c['figure']} | {text} | {bound} | {fmt(c['measured'])} | {margin_of(c)} | {verdict(c)} | "
                         f"{fmt(u['measured'])} | {margin_of(u)} | {verdict(u)} | {moved} |")
    for title, header, rows in tables:
        lines += ["", f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for r in rows:
            lines.append("| " + " | ".join(fmt(x) for x in r) + " |")
    lines += ["", "## Road holding", "",
              "Beside the body accelerations, per figure and per corner (fr / fl / rr / rl), suspd's own summary of "
              "each run (its `road holding` line, `docs/tyre.md`): the tyre load's RMS deviation from its static "
              "load over that load (1 or more: the grip comes and goes), the peak suspension travel |z_s - z_u| over "
              "the stroke `vehicle.suspension_stroke_m` (reported against, not enforced: no bump stop is modelled), "
              "and the time off the road, % of the run: airborne on the unilateral tyre; on the linear tyre the time "
              "it pulled the wheel down, where a real wheel would have left the road. The paper's road is a sine "
              "that never stands still, so no run has a wheel-hop decay to measure."]
    for fig_name, what, names in ROAD_HOLDING:
        lines += ["", f"### Road holding, {fig_name}: {what}", "",
                  "| run | tyre | tyre load RMS ÷ static | peak travel ÷ stroke | off the road (%) |", "|---|---|---|---|---|"]
        for name in names:
            for tyre, _ in tyres:
                h = holding[tyre, name]
                kind = "airborne" if h["off_road_kind"] == "airborne" else "tyre pulling"
                lines.append(f"| {name} | {tyre} | {quad(h['load_over_static'])} | {quad(h['travel_over_stroke'])} | "
                             f"{kind} {quad(h['off_road_percent'], 1)} |")
    lines += ["", "## Figures", ""]
    for k in range(4, 10):
        lines += [f"![Fig. {k}](fig{k}.png)", ""]
    lines += ["![Fig. 9's twin: the fault detector](fig9-detector.png)", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(a.out, "claims.json"), "w") as f:
        json.dump(claims, f, indent=1)
    if uclaims is not None:
        with open(os.path.join(a.out, "claims-unilateral.json"), "w") as f:
            json.dump(uclaims, f, indent=1)
    elif os.path.exists(os.path.join(a.out, "claims-unilateral.json")):
        os.remove(os.path.join(a.out, "claims-unilateral.json"))  # an earlier report's: not this one's
    with open(os.path.join(a.out, "road-holding.json"), "w") as f:
        json.dump([dict(h, run=name) for (tyre, name), h in holding.items()], f, indent=1)
    met = sum(c["met"] for c in claims)
    checked = [c for c in claims if c["reproduced"]]
    print(f"paper_report: {met} of {len(checked)} claims met, {len(claims) - len(checked)} not reproduced; "
          "figures fig4.png .. fig9.png")
    if uclaims is not None:
        print(f"paper_report: on the unilateral tyre {sum(u['met'] for u in uclaims)} of {len(uclaims)} claims hold")
    if a.require_claims and met != len(checked):
        sys.exit(1)


if __name__ == "__main__":
    main()
