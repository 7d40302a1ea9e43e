#!/usr/bin/python3
"""The Python API's figures (docs/python.md), measured side by side in one process:

  run      suspftc.run(paper active, until=4) wall time, and the scipy peer of the same closed
           loop (scripts/peer/closed_loop_scipy.py, solve_ivp LSODA) in the same run,
           alternating; the medians and their ratio; the body acceleration RMS of both.
  control  a Python controller (skyhook, force level) called every 1 ms (10 samples) over the
           4 s active car: calls per wall second.
  sweep    N runs of the active car (until=4, recorded at 10 Hz) over a sweep of the layer-1
           gain K1 on T threads (the GIL released in each run): wall time, runs per second.

    PYTHONPATH=build/python /usr/bin/python3 scripts/bench_python.py [--repeat 3]
        [--peer-repeat 1] [--sweep-runs 1000] [--threads 2] [--only run,control,sweep] [--json]

A benchmark, not a test: the figures move with the machine's load. --quick runs each part
once at a small size (the python_bench_smoke test keeps the script working).
"""
import argparse
import concurrent.futures
import importlib.util
import json
import math
import os
import statistics
import sys
import time

import numpy as np

import suspftc

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def load_peer():
    path = os.path.join(ROOT, "scripts", "peer", "closed_loop_scipy.py")
    spec = importlib.util.spec_from_file_location("closed_loop_scipy", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def bench_run(until, repeat, peer_repeat):
    sc = suspftc.scenarios.paper("active")
    peer = load_peer() if peer_repeat > 0 else None
    ours, theirs, ours_cpu, theirs_cpu = [], [], [], []
    rec = peer_result = None
    for i in range(max(repeat, peer_repeat)):
        if i < repeat:
            t0, c0 = time.perf_counter(), time.process_time()
            rec = suspftc.run(sc, until=until, rate=1000)
            ours.append(time.perf_counter() - t0)
            ours_cpu.append(time.process_time() - c0)
        if peer and i < peer_repeat:
            t0, c0 = time.perf_counter(), time.process_time()
            # The scenario's own |P_d| limit (0.9 Ps) and K1 = 7, as scripts/peer/compare.sh.
            peer_result = peer.run(until_s=until)
            theirs.append(time.perf_counter() - t0)
            theirs_cpu.append(time.process_time() - c0)
    out = {"until_s": until, "suspftc_wall_s": ours, "suspftc_median_s": statistics.median(ours),
           "suspftc_cpu_median_s": statistics.median(ours_cpu),
           "suspftc_rows": len(rec), "suspftc_rms_zdd": rec.summary["zdd_rms_m_s2"]}
    if theirs:
        out.update({"peer_wall_s": theirs, "peer_median_s": statistics.median(theirs),
                    "peer_cpu_median_s": statistics.median(theirs_cpu),
                    "peer_rms_zdd": peer_result["rms"]["heave_m_s2"],
                    "ratio": statistics.median(theirs) / statistics.median(ours)})
    return out


A, B, C, D = 1.4, 1.7, 0.75, 0.75
LX = np.array([A, A, -B, -B])
LY = np.array([-C, D, -C, D])


def bench_control(until, period_samples=10, c_sky=6000.0):
    sc = suspftc.scenarios.paper("active").with_mode("external")
    sim = suspftc.Simulation(sc)
    n = round(until / sc.sample_period_s)
    calls = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while sim.step_index < n:
        y = sim.measurements
        dzs = y[17] + LX * math.cos(y[18]) * y[19] + LY * math.cos(y[20]) * y[21]
        sim.set_input(-c_sky * dzs, level="force")
        sim.step(period_samples)
        calls += 1
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"until_s": until, "calls": calls, "wall_s": wall, "cpu_s": cpu,
            "calls_per_s": calls / wall, "calls_per_cpu_s": calls / cpu,
            "zdd_rms_m_s2": sim.summary["zdd_rms_m_s2"]}


def bench_sweep(runs, threads, until):
    path = suspftc.scenarios.path("paper/active")
    gains = np.linspace(4.0, 10.0, runs)

    def one(k1):
        sc = suspftc.load_scenario(path, set={"controller.smc.k1": [k1, k1, k1]})
        return suspftc.run(sc, until=until, rate=10).summary["zdd_rms_m_s2"]

    t0, c0 = time.perf_counter(), time.process_time()
    with concurrent.futures.ThreadPoolExecutor(max_workers=threads) as pool:
        rms = list(pool.map(one, gains))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    # CPU seconds (every thread's): what a loaded machine moves least.
    return {"runs": runs, "threads": threads, "until_s": until, "wall_s": wall, "cpu_s": cpu,
            "runs_per_s": runs / wall, "zdd_rms_min": min(rms), "zdd_rms_max": max(rms)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--until", type=float, default=4.0)
    ap.add_argument("--repeat", type=int, default=3, help="suspftc.run repetitions")
    ap.add_argument("--peer-repeat", type=int, default=1, help="scipy peer runs (7 s each)")
    ap.add_argument("--sweep-runs", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", default="run,control,sweep")
    ap.add_argument("--quick", action="store_true", help="every part once, small (a smoke test)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    if a.quick:
        a.until, a.repeat, a.peer_repeat, a.sweep_runs = 0.05, 1, 1, 4
    parts = set(a.only.split(","))
    res = {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]}
    if "run" in parts:
        res["run"] = r = bench_run(a.until, a.repeat, a.peer_repeat)
        print(f"run: suspftc.run(paper active, until={a.until:g}, rate=1000) median "
              f"{1e3 * r['suspftc_median_s']:.1f} ms wall over {a.repeat} "
              f"({', '.join(f'{1e3 * w:.1f}' for w in r['suspftc_wall_s'])} ms), {r['suspftc_rows']} "
              f"rows, {1e3 * r['suspftc_cpu_median_s']:.1f} ms CPU; zdd RMS "
              f"{r['suspftc_rms_zdd']:.4f} m/s^2")
        if "peer_median_s" in r:
            print(f"run: scipy peer (solve_ivp LSODA) median {r['peer_median_s']:.2f} s wall over "
                  f"{a.peer_repeat} ({r['peer_cpu_median_s']:.2f} s CPU); zdd RMS {r['peer_rms_zdd']:.4f} m/s^2; suspftc is "
                  f"{r['ratio']:.0f}x faster")
    if "control" in parts:
        res["control"] = c = bench_control(a.until)
        print(f"control: a Python controller every 1 ms (10 samples): {c['calls']} calls in "
              f"{c['wall_s']:.3f} s wall = {c['calls_per_s']:.0f} calls per wall second "
              f"({c['calls_per_cpu_s']:.0f} per CPU second)")
    if "sweep" in parts:
        res["sweep"] = s = bench_sweep(a.sweep_runs, a.threads, a.until)
        print(f"sweep: {s['runs']} runs of the active car (until={a.until:g}, K1 swept) on "
              f"{s['threads']} threads: {s['wall_s']:.1f} s wall ({s['cpu_s']:.1f} s CPU), "
              f"{s['runs_per_s']:.1f} runs/s")
    print(f"machine: {res['cpus']} CPUs, load average {res['load_1min']:.1f} at the start, "
          f"{os.getloadavg()[0]:.1f} at the end", flush=True)
    if a.json:
        print(json.dumps(res))


if __name__ == "__main__":
    sys.exit(main())
