#!/usr/bin/python3
"""A skyhook controller written in Python, in the loop every 1 ms (10 samples), against the
project's sliding-mode cascade and the passive car on the paper's road.

Skyhook: each actuator pushes against the body's vertical velocity above its corner,
F_ij = -c_sky * dz_s,ij, with dz_s,ij = dz + l_x,ij cos(theta) dtheta + l_y,ij cos(phi) dphi
(model-reference §2.2), as desired forces that the inner hydraulic loops track.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/skyhook_vs_cascade.py [--out DIR]
"""
import argparse
import math
import os
import time

import numpy as np

import suspftc

A, B, C, D = 1.4, 1.7, 0.75, 0.75  # CG to the front and rear axles, the right and left wheels
LX = np.array([A, A, -B, -B])  # corners fr, fl, rr, rl
LY = np.array([-C, D, -C, D])
Z, DZ, TH, DTH, PH, DPH = range(16, 22)  # the body's states in y (model/state.hpp)


def skyhook(y, c_sky):
    dzs = y[DZ] + LX * math.cos(y[TH]) * y[DTH] + LY * math.cos(y[PH]) * y[DPH]
    return -c_sky * dzs


def run_skyhook(scenario, until, c_sky, period_samples=10):
    sim = suspftc.Simulation(scenario.with_mode("external"))
    n = round(until / scenario.sample_period_s)
    calls, t0 = 0, time.perf_counter()
    while sim.step_index < n:
        sim.set_input(skyhook(sim.measurements, c_sky), level="force")
        sim.step(min(period_samples, n - sim.step_index))
        calls += 1
    wall = time.perf_counter() - t0
    return sim.summary, calls / wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=".", help="folder of skyhook.txt (default: here)")
    ap.add_argument("--until", type=float, default=4.0)
    ap.add_argument("--c-sky", type=float, default=6000.0, help="skyhook damping [N s/m]")
    a = ap.parse_args()
    sc = suspftc.scenarios.paper("active")
    rows = []
    for name, scen in (("passive", suspftc.scenarios.paper("passive")), ("cascade (smc)", sc)):
        s = suspftc.run(scen, until=a.until, rate=100).summary
        rows.append((name, s))
    s, rate = run_skyhook(sc, a.until, a.c_sky)
    rows.append((f"skyhook, Python, {a.c_sky:g} N s/m", s))
    lines = [f"{'controller':32s} {'zdd RMS':>9s} {'thetadd RMS':>12s} {'phidd RMS':>10s}"]
    for name, s in rows:
        lines.append(f"{name:32s} {s['zdd_rms_m_s2']:9.3f} {s['thetadd_rms_rad_s2']:12.3f} "
                     f"{s['phidd_rms_rad_s2']:10.3f}")
    lines.append(f"the Python controller: {rate:.0f} calls per wall second (every 1 ms of "
                 "simulated time)")
    print("\n".join(lines))
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "skyhook.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")
    passive, sky = rows[0][1], rows[2][1]
    if not sky["zdd_rms_m_s2"] < passive["zdd_rms_m_s2"]:
        raise SystemExit("the skyhook car is not more comfortable than the passive one")


if __name__ == "__main__":
    main()
