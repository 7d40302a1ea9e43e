#!/usr/bin/python3
"""The performance table of docs/performance.md, measured now, on this machine.

  perf_report.py [--build DIR] [--repeat N] [--out FILE] [--print]

Runs each measurement N times (default 5), the lines of one comparison interleaved so that
each sees the same machine load, and takes medians. Writes the table between the markers
`<!-- perf_report: begin -->` and `<!-- perf_report: end -->` of FILE (default
docs/performance.md), with the machine it ran on and the command of every line; --print
prints it instead. About 2 minutes on 2 cores.

Each figure is a ratio against a peer measured in the same minutes, where one exists (a
noisy machine moves absolute figures by 20 %; ratios of interleaved runs hold better).
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN, END = "<!-- perf_report: begin -->", "<!-- perf_report: end -->"


def run(cmd, env=None):
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    wall = time.monotonic() - t0
    if r.returncode != 0:
        sys.exit(f"perf_report: {' '.join(cmd)} exited {r.returncode}:\n{r.stderr[-2000:]}")
    return wall, r.stdout + r.stderr


def figure(pattern, text, what):
    m = re.search(pattern, text)
    if not m:
        sys.exit(f"perf_report: no {what} in:\n{text[-2000:]}")
    return float(m.group(1))


def machine():
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0]
    return f"{os.cpu_count()} cores, {cpu}; load average {load:.1f} at the start"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(root, "build"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(root, "docs", "performance.md"))
    ap.add_argument("--print", action="store_true")
    a = ap.parse_args()
    suspsim = os.path.join(a.build, "server", "suspsim")
    suspd = os.path.join(a.build, "server", "suspd")
    paper = os.path.join(root, "scenarios", "paper")
    env = dict(os.environ)
    env.setdefault("CYCLONEDDS_URI", "file://" + os.path.join(root, "scripts", "dds-loopback.xml"))
    started = machine()
    tmp = tempfile.mkdtemp(prefix="suspftc_perf_")
    rows = []

    # 1. The core, offline: each scenario's real-time factor (suspsim's own loop), and the
    # CVODE peer of the default integrator in the same minutes.
    core = {"active": [], "heave-fault-ftc": [], "passive": [], "active, CVODE": []}
    for _ in range(a.repeat):
        for name in core:
            scen = os.path.join(paper, name.split(",")[0] + ".yaml")
            extra = ["--set", "solver.kind=cvode"] if "CVODE" in name else []
            _, out = run([suspsim, "run", scen, "--quiet", "--until", "4"] + extra)
            core[name].append(figure(r"real-time factor ([0-9.]+)", out, "real-time factor"))
    med = {k: statistics.median(v) for k, v in core.items()}
    rows.append(("the paper's active car, 4 s, offline (bs32, the default)",
                 f"**{med['active']:.0f}×** real time", "`suspsim run scenarios/paper/active.yaml --until 4`"))
    rows.append(("... heave breakdown with fault tolerance (heave-fault-ftc)",
                 f"{med['heave-fault-ftc']:.0f}× ({med['heave-fault-ftc'] / med['active']:.2f} of active)",
                 "`suspsim run scenarios/paper/heave-fault-ftc.yaml`"))
    rows.append(("... the passive car", f"{med['passive']:.0f}×", "`suspsim run scenarios/paper/passive.yaml`"))
    rows.append(("... with CVODE (BDF, rtol 1e-6), the peer integrator",
                 f"{med['active, CVODE']:.1f}× (bs32 is {med['active'] / med['active, CVODE']:.0f}× faster)",
                 "`suspsim run ... --set solver.kind=cvode`"))

    # 2. The service: the same car served over DDS, fast pacing, against the offline run.
    svc = {"offline": [], "suspd 1 Hz": [], "suspd 1 kHz": []}
    for i in range(a.repeat):
        _, out = run([suspsim, "run", os.path.join(paper, "active.yaml"), "--quiet", "--until", "4"])
        svc["offline"].append(figure(r"real-time factor ([0-9.]+)", out, "real-time factor"))
        for key, rate in (("suspd 1 Hz", "1"), ("suspd 1 kHz", "1000")):
            _, out = run([suspd, "--scenario", os.path.join(paper, "active.yaml"), "--pace", "fast",
                          "--until", "4", "--publish-rate", rate, "--domain", "123"], env=env)
            svc[key].append(figure(r"real-time factor ([0-9.]+) while running", out, "real-time factor"))
    m = {k: statistics.median(v) for k, v in svc.items()}
    rows.append(("served by suspd, fast pacing, 1 state a second published",
                 f"{m['suspd 1 Hz']:.0f}× ({m['suspd 1 Hz'] / m['offline']:.2f} of offline)",
                 "`suspd --scenario scenarios/paper/active.yaml --pace fast --until 4 --publish-rate 1`"))
    rows.append(("... publishing 1000 states a second",
                 f"{m['suspd 1 kHz']:.0f}× ({m['suspd 1 kHz'] / m['offline']:.2f} of offline)",
                 "the same with `--publish-rate 1000`"))

    # 3. Recording every sample, offline: whole-process wall time against the unrecorded run.
    rec = {"none": [], "csv": [], "mat": [], "mat5": []}
    for _ in range(a.repeat):
        for f in rec:
            extra = {"none": [], "csv": ["--record", os.path.join(tmp, "r.csv")],
                     "mat": ["--record", os.path.join(tmp, "r.mat")],
                     "mat5": ["--record", os.path.join(tmp, "r5.mat"), "--format", "mat5"]}[f]
            wall, _ = run([suspsim, "run", os.path.join(paper, "active.yaml"), "--quiet", "--until", "4"] + extra)
            rec[f].append(wall)
            for p in extra[1:2]:
                os.remove(p)
    w = {k: statistics.median(v) for k, v in rec.items()}
    for f, label in (("mat", "MAT 7.3"), ("csv", "CSV"), ("mat5", "MAT 5")):
        rows.append((f"recording every sample (10 kHz) to {label}, offline, whole process",
                     f"{4 / w[f]:.0f}× real time ({w['none'] / w[f]:.2f} of the unrecorded {4 / w['none']:.0f}×)",
                     f"`suspsim run scenarios/paper/active.yaml --record r.{'mat' if f != 'csv' else 'csv'}`"
                     + (" `--format mat5`" if f == "mat5" else "")))

    # 4. Campaign throughput on every core.
    _, out = run([suspsim, "campaign", os.path.join(root, "scenarios", "campaigns", "sensor-faults.yaml"),
                  "--out", os.path.join(tmp, "sf"), "--no-plot"])
    rate = figure(r"wall: ([0-9.]+) simulated s per wall s", out, "campaign rate")
    rows.append((f"a fault campaign (212 runs of 4 s) on all {os.cpu_count()} cores",
                 f"{rate:.0f} simulated s per wall s", "`suspsim campaign scenarios/campaigns/sensor-faults.yaml --out DIR`"))

    lines = [BEGIN, "",
             f"Measured by `scripts/perf_report.py` (median of {a.repeat} interleaved runs per line) on "
             f"{started}; load average {os.getloadavg()[0]:.1f} at the end.", "",
             "| what | figure | command |", "|---|---|---|"]
    lines += [f"| {w_} | {f_} | {c_} |" for w_, f_, c_ in rows]
    lines += ["", END]
    block = "\n".join(lines)
    if a.print:
        print(block)
        return
    text = open(a.out, encoding="utf-8").read() if os.path.exists(a.out) else ""
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    with open(a.out, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"perf_report: wrote the table into {a.out}")


if __name__ == "__main__":
    main()
