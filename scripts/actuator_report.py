#!/usr/bin/python3
"""Actuator faults: for each kind of scenarios/faults/actuator-<kind>.yaml, the RMS
body accelerations over 1-4 s of the passive car, the active fault-free car, the fault without
reallocation (ftc off) and the fault with reallocation (the scenario as shipped), each run by
`suspd --scenario ... --pace fast --until 4 --record` on loopback DDS; a table (markdown) and
one figure per kind in the paper's style (body accelerations, the four runs). Uses the system
Python's matplotlib and numpy (Debian packages).

  actuator_report.py [--build build] [--out docs/actuator] [--domain 229] [--kinds k1,k2]
"""
import argparse
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KINDS = ["bypass", "stuck_spool", "leakage", "supply_loss", "gain_loss"]
TEXT_COLUMNS = {"mode", "faults", "ftc", "saturated"}
AXES = [("zdd", "heave z'' (m/s²)"), ("thetadd", "pitch θ'' (rad/s²)"), ("phidd", "roll φ'' (rad/s²)")]


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    numeric = [i for i, name in enumerate(header) if name not in TEXT_COLUMNS]
    data = np.genfromtxt(path, delimiter=",", skip_header=1, comments="#", dtype=float, usecols=numeric)
    return {header[i]: data[:, k] for k, i in enumerate(numeric)}


def rms(run, col, t0=1.0, t1=4.0):
    t = run["t"]
    m = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    return float(np.sqrt(np.mean(np.square(run[col][m]))))


# Parameter set A and the hydraulics (model-reference §3-4; the scenarios keep the defaults).
A_M, B_M, C_M, D_M = 1.4, 1.7, 0.75, 0.75
KS = np.array([35000.0, 35000.0, 38000.0, 38000.0])
CS = np.array([1000.0, 1000.0, 1100.0, 1100.0])
FORCE_LIMIT_N = 0.9 * 10342500 * 3.35e-4  # 0.9 Ps S, the layer-1 limit of a healthy corner
LX = np.array([A_M, A_M, -B_M, -B_M])
LY = np.array([-C_M, D_M, -C_M, D_M])


def holding_forces(run, lost=2):
    """What it takes to hold the body still along a run: at each sample, the actuator forces of
    the three corners left that cancel the four springs' and dampers' heave force and pitch and
    roll moments (H f = -H F_susp, exact with three corners). Returns (peak |f| per corner,
    fraction of samples in which some corner would exceed the 0.9 Ps S limit)."""
    x = {i: run[f"x{i}"] for i in range(1, 23)}
    z, dz, th, dth, ph, dph = x[17], x[18], x[19], x[20], x[21], x[22]
    fs = []
    for c in range(4):
        zs = z + LX[c] * np.sin(th) + LY[c] * np.sin(ph)
        vs = dz + LX[c] * np.cos(th) * dth + LY[c] * np.cos(ph) * dph
        fs.append(-KS[c] * (zs - x[1 + 4 * c]) - CS[c] * (vs - x[2 + 4 * c]))
    fs = np.array(fs)  # 4 x N
    h = np.vstack([np.ones(4), LX, LY])
    keep = [c for c in range(4) if c != lost]
    f = np.linalg.solve(h[:, keep], -h @ fs)  # 3 x N
    m = (run["t"] >= 1.0 - 1e-12) & (run["t"] <= 4.0 + 1e-12)
    f = f[:, m]
    return np.max(np.abs(f), axis=1), float(np.mean(np.any(np.abs(f) > FORCE_LIMIT_N, axis=0)))


def suspd(args, build, domain, csv):
    cmd = [os.path.join(build, "server", "suspd"), *args, "--pace", "fast", "--until", "4",
           "--record", csv, "--domain", str(domain), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"actuator_report: {' '.join(cmd)} exited {r.returncode}:\n{r.stderr}")
    return r.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "actuator"))
    ap.add_argument("--domain", type=int, default=229)
    ap.add_argument("--kinds", default=",".join(KINDS))
    a = ap.parse_args()
    os.environ.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(ROOT, "scripts", "dds-loopback.xml"))
    csv_dir = os.path.join(a.out, "csv")
    os.makedirs(csv_dir, exist_ok=True)

    def run(name, args):
        path = os.path.join(csv_dir, name + ".csv")
        suspd(args, a.build, a.domain, path)
        return load(path)

    paper = os.path.join(ROOT, "scenarios", "paper")
    passive = run("passive", ["--scenario", os.path.join(paper, "passive.yaml")])
    active = run("active", ["--scenario", os.path.join(paper, "active.yaml")])
    lines = ["| kind (rr, at 0.5 s) | run | RMS z̈ [m/s²] | RMS θ̈ [rad/s²] | RMS φ̈ [rad/s²] | "
             "÷ passive (z̈, θ̈, φ̈) | peak \\|f_d\\| healthy corners [N] |",
             "|---|---|---|---|---|---|---|"]

    def row(kind, label, r):
        v = [rms(r, c) for c, _ in AXES]
        ratio = ", ".join(f"{x / rms(passive, c):.3f}" for x, (c, _) in zip(v, AXES))
        fd = max(float(np.max(np.abs(r["fd_" + c]))) for c in ["fr", "fl", "rl"])
        lines.append(f"| {kind} | {label} | {v[0]:.3f} | {v[1]:.3f} | {v[2]:.3f} | {ratio} | {fd:.0f} |")
        return v

    row("-", "passive", passive)
    row("-", "active, fault-free", active)
    for kind in a.kinds.split(","):
        scenario = os.path.join(ROOT, "scenarios", "faults", f"actuator-{kind}.yaml")
        off = run(f"{kind}-no-realloc", ["--scenario", scenario, "--set", "ftc.enabled=false"])
        on = run(f"{kind}-realloc", ["--scenario", scenario])
        v_off = row(kind, "fault, no reallocation", off)
        v_on = row(kind, "fault, reallocation", on)
        better = all(x < y for x, y in zip(v_on, v_off))
        half = all(x <= 0.5 * rms(passive, c) for x, (c, _) in zip(v_on, AXES))
        print(f"{kind}: reallocation below no reallocation on every axis: {better}; "
              f"<= 0.5x passive on every axis: {half}")
        if kind == "bypass":
            peaks, over = holding_forces(on)
            print("bypass rr: holding the body still along the reallocated run (1-4 s) takes "
                  f"peak |f| fr {peaks[0]:.0f} N, fl {peaks[1]:.0f} N, rl {peaks[2]:.0f} N "
                  f"against the {FORCE_LIMIT_N:.0f} N limit; some corner beyond it in "
                  f"{100 * over:.1f} % of samples")

        fig, ax = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
        for k, (col, label) in enumerate(AXES):
            ax[k].plot(passive["t"], passive[col], ":", label="Passive suspension")
            ax[k].plot(active["t"], active[col], "-", label="Active, fault-free", alpha=0.8)
            ax[k].plot(off["t"], off[col], "--", label="Fault, no reallocation", alpha=0.8)
            ax[k].plot(on["t"], on[col], "-", label="Fault, reallocation", alpha=0.9)
            ax[k].axvline(0.5, color="grey", lw=0.8)
            ax[k].set_ylabel(label)
            ax[k].grid(alpha=0.3)
        ax[0].legend(loc="upper right", fontsize=8)
        ax[2].set_xlabel("Time (s)")
        ax[2].set_xlim(0, 4)
        fig.suptitle(f"Rear-right actuator {kind} at 0.5 s")
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, f"actuator-{kind}.png"), dpi=110)
        plt.close(fig)
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
