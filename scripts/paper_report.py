#!/usr/bin/python3
"""The paper's figures (Figs. 4-9), tables and claims, computed from the CSVs that
`susp record` wrote during scripts/paper_demo.sh. Uses the system Python's matplotlib and
numpy (Debian packages). Writes DIR/fig4.png .. fig9.png, DIR/report.md, DIR/claims.json.

  paper_report.py --csv CSV_DIR --out DIR [--require-claims]
    --require-claims  exit 1 when a claim is not met (the test uses it)
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

RUNS = ["passive", "active", "heave-fault", "force-fault", "observer", "heave-fault-ftc",
        "heave-fault-fdi"]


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
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--require-claims", action="store_true")
    a = ap.parse_args()
    runs, saturated = {}, {}
    for name in RUNS:
        path = os.path.join(a.csv, name + ".csv")
        if not os.path.exists(path):
            sys.exit(f"paper_report: {path}: missing; run scripts/paper_demo.sh first")
        runs[name] = load(path)
        saturated[name] = saturated_rows(path)
        with open(path) as f:
            gap_lines = [l.strip() for l in f if l.startswith("# gap")]
        if gap_lines != ["# gaps: none"]:
            sys.exit(f"paper_report: {path}: the recording has gaps: {gap_lines}")
    P, A, H, F, O, C, D = (runs[n] for n in RUNS)
    os.makedirs(a.out, exist_ok=True)
    claims, tables = [], []

    def claim(fig, text, value, bound, met):
        claims.append({"figure": fig, "claim": text, "measured": value, "bound": bound, "met": bool(met)})

    # Fig. 4: passive vs active accelerations.
    axes = [("zdd", "heave z'' (m/s²)", 40), ("thetadd", "pitch θ'' (rad/s²)", 10), ("phidd", "roll φ'' (rad/s²)", 10)]
    rows = []
    for col, label, _ in axes:
        rp, ra, pp, pa = rms(P[col]), rms(A[col]), peak(P[col]), peak(A[col])
        rows.append((label, pp, rp, pa, ra, ra / rp, pa / pp))
        claim("Fig. 4", f"active RMS {label} below passive", ra / rp, "< 1", ra < rp)
        claim("Fig. 4", f"active peak {label} below passive", pa / pp, "< 1", pa < pp)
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
    fig.savefig(os.path.join(a.out, "fig4.png"), dpi=110)
    plt.close(fig)

    # Fig. 5: force tracking (all corners in the table, front right in the figure).
    rows = []
    worst = 0.0
    for c in ["fr", "fl", "rr", "rl"]:
        f, fd = window(A, "f_" + c, 0.25, 4), window(A, "fd_" + c, 0.25, 4)
        err = peak(f - fd)
        rel = err / peak(fd)
        worst = max(worst, rel)
        rows.append((c, peak(fd), err, 100 * rel))
    tables.append(("Fig. 5: force tracking from 0.25 s", ["corner", "peak desired (N)", "max error (N)", "error (% of peak)"], rows))
    claim("Fig. 5", "force tracking error within 5 % of the peak desired force (every corner, from 0.25 s, the end of the engagement ramp)",
          100 * worst, "< 5 %", worst < 0.05)
    time_plot(os.path.join(a.out, "fig5.png"), "Fig. 5: actuator force tracking", "Front right force f_fr (N)",
              [(A, "fd_fr", "--", "Desired force"), (A, "f_fr", "-", "Generated force", 0.8)], (-4000, 3000))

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
    claim("Fig. 6", "the heave fault at least doubles RMS heave acceleration (0.5-4 s) over fault-free", r6, ">= 2", r6 >= 2)
    time_plot(os.path.join(a.out, "fig6.png"), "Fig. 6: heave position sensor breakdown at 0.5 s",
              "Acceleration in the heave direction z'' (m/s²)",
              [(P, "zdd", "--", "Passive suspension"), (A, "zdd", "-", "Active suspension"),
               (H, "zdd", ":", "Active suspension with sensor fault")], (-25, 25), legend_loc="upper right")

    # Fig. 7: front-right force sensor breakdown.
    fault_table("Fig. 7: roll acceleration (rad/s²), front-right force sensor breakdown at 0.5 s", "phidd",
                "active, fr load cell broken", F)
    r7 = rms(window(F, "phidd", 0.5, 4)) / rms(window(P, "phidd", 0.5, 4))
    claim("Fig. 7", "with the force fault, RMS roll acceleration (0.5-4 s) is at least 0.8x passive", r7, ">= 0.8", r7 >= 0.8)
    time_plot(os.path.join(a.out, "fig7.png"), "Fig. 7: front right force sensor breakdown at 0.5 s",
              "Acceleration in the roll direction φ'' (rad/s²)",
              [(P, "phidd", "--", "Passive suspension"), (A, "phidd", "-", "Active suspension"),
               (F, "phidd", ":", "Active suspension with fault")], (-20, 20), legend_loc="upper right")

    # Fig. 8: observer convergence.
    ez, ezd = O["zhat"] - O["x17"], O["zdhat"] - O["x18"]
    late = O["t"] >= 0.5
    mz, mzd = peak(ez[late]), peak(ezd[late])
    tables.append(("Fig. 8: observer estimation error", ["quantity", "initial error", "max error after 0.5 s", "bound"],
                   [("z (m)", float(ez[0]), mz, 1e-3), ("z' (m/s)", float(ezd[0]), mzd, 1e-2)]))
    claim("Fig. 8", "observer converged within 0.5 s: z error below 1e-3 m in magnitude after 0.5 s", mz, "< 1e-3 m", mz < 1e-3)
    claim("Fig. 8", "observer converged within 0.5 s: z' error below 1e-2 m/s in magnitude after 0.5 s", mzd, "< 1e-2 m/s", mzd < 1e-2)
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
    fig.savefig(os.path.join(a.out, "fig8.png"), dpi=110)
    plt.close(fig)

    # Fig. 9: compensation.
    rows = []
    ff = rms(window(A, "zdd", 1, 4))
    for name, run in [("fault-free active", A), ("fault, no FTC", H), ("fault, with FTC", C)]:
        rows.append((name, peak(window(run, "zdd", 1, 4)), rms(window(run, "zdd", 1, 4)), rms(window(run, "zdd", 1, 4)) / ff))
    tables.append(("Fig. 9: heave acceleration (m/s²), 1-4 s", ["run", "peak", "RMS", "RMS / fault-free"], rows))
    r9 = rms(window(C, "zdd", 1, 4)) / ff
    claim("Fig. 9", "with FTC, RMS heave acceleration (1-4 s) within 10 % of fault-free", r9, "0.9 .. 1.1", abs(r9 - 1) <= 0.1)
    time_plot(os.path.join(a.out, "fig9.png"), "Fig. 9: sensor fault compensation", "Heave acceleration (m/s²)",
              [(A, "zdd", "--", "Fault free active suspension"), (H, "zdd", ":", "Active suspension with fault without FTCS"),
               (C, "zdd", "-", "Active suspension with fault with FTCS", 0.8)], (-15, 15), legend_loc="upper right")

    # Fig. 9's twin: the same fault, fault tolerance acting on the fault detector alone (no
    # ground truth): when it isolated the heave sensor, what else it ever isolated, and RMS zdd.
    fdi = text_column(os.path.join(a.csv, "heave-fault-fdi.csv"), "fdi")
    isolated_at = next((t for t, v in fdi if t >= 0.5 - 1e-9 and "heave:isolated" in v), float("nan"))
    early = [t for t, v in fdi if t < 0.5 - 1e-9 and v != "none"]
    others = sorted({e.split(":")[0] for _, v in fdi if v != "none" for e in v.split(";")} - {"heave"})
    delay_ms = 1e3 * (isolated_at - 0.5)
    claim("Fig. 9 twin", "the detector isolates the heave breakdown within 20 ms of the onset (the 1 kHz record's "
          "first row showing it)", delay_ms, "<= 20 ms", delay_ms <= 20)
    claim("Fig. 9 twin", "no detector alarm before the fault, nothing but the heave sensor ever isolated",
          len(early) + len(others), "0", not early and not others)
    rd = rms(window(D, "zdd", 1, 4)) / ff
    claim("Fig. 9 twin", "with FTC on the detector, RMS heave acceleration (1-4 s) within 10 % of fault-free", rd,
          "0.9 .. 1.1", abs(rd - 1) <= 0.1)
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
    fig.savefig(os.path.join(a.out, "fig9-detector.png"), dpi=110)
    plt.close(fig)

    # Sensor ranges: no reading of the paper's runs reaches a limit, so the clipping to the
    # ranges changes none of the figures above.
    rows = [(name, "no column" if n is None else n) for name, n in saturated.items()]
    tables.append(("Sensor ranges: samples with a reading at a limit of its sensor's range", ["run", "samples"], rows))
    worst = max((n for n in saturated.values() if n is not None), default=0)
    claim("ranges", "no sensor reading reaches a limit of its range in any run (the clipping changes no figure)",
          worst, "0", all(n == 0 for n in saturated.values()))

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
             "## Claims", "", "| figure | claim | measured | bound | |", "|---|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {c['figure']} | {c['claim']} | {fmt(c['measured'])} | {c['bound']} | {'met' if c['met'] else '**not met**'} |")
    for title, header, rows in tables:
        lines += ["", f"## {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for r in rows:
            lines.append("| " + " | ".join(fmt(x) for x in r) + " |")
    lines += ["", "## Figures", ""]
    for k in range(4, 10):
        lines += [f"![Fig. {k}](fig{k}.png)", ""]
    lines += ["![Fig. 9's twin: the fault detector](fig9-detector.png)", ""]
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(a.out, "claims.json"), "w") as f:
        json.dump(claims, f, indent=1)
    met = sum(c["met"] for c in claims)
    print(f"paper_report: {met} of {len(claims)} claims met; figures fig4.png .. fig9.png")
    if a.require_claims and met != len(claims):
        sys.exit(1)


if __name__ == "__main__":
    main()
