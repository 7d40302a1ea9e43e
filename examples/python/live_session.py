#!/usr/bin/python3
"""A live session against a running suspd: its status, a second of its state stream at 1 kHz
as numpy arrays, a heave sensor breakdown injected and seen in the stream, fault tolerance on.

    build/server/suspd --scenario scenarios/paper/active.yaml --pace realtime --until inf &
    PYTHONPATH=build/python /usr/bin/python3 examples/python/live_session.py [--vehicle car1]

--start-suspd PATH starts that suspd itself (on a vehicle id of its own) and stops it at the end.
"""
import argparse
import os
import signal
import subprocess

import suspftc

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--vehicle", default="car1")
ap.add_argument("--domain", type=int, default=0)
ap.add_argument("--start-suspd", metavar="PATH", help="start this suspd for the session")
ap.add_argument("--out", help="unused (the examples' common option)")
a = ap.parse_args()
server = None
if a.start_suspd:
    a.vehicle = f"live{os.getpid()}"
    server = subprocess.Popen([a.start_suspd, "--scenario", suspftc.scenarios.path("paper/active"),
                               "--vehicle", a.vehicle, "--domain", str(a.domain), "--pace",
                               "realtime", "--until", "inf", "--quiet"])
try:
    c = suspftc.Client(domain=a.domain, vehicle=a.vehicle, timeout=20.0)
    st = c.status()
    print(f"{a.vehicle}: '{st['scenario']}' at t = {st['t']:.3f} s, mode {st['mode']}, {st['pace']}")
    rec = c.record(1.0, rate=1000)
    print(f"recorded {len(rec)} samples, t = {rec.t[0]:.3f} .. {rec.t[-1]:.3f} s, gaps: "
          f"{rec.meta['gaps'] or 'none'}; zdd RMS {(rec['zdd'] ** 2).mean() ** 0.5:.3f} m/s^2")
    print("inject:", c.inject(sensor="heave", kind="breakdown")["reason"])
    s = next(s for s in c.states(timeout=20.0) if s["faults"] == "heave:breakdown")
    print(f"seen at t = {s['t']:.4f} s: faults {s['faults']}, ftc {s['ftc']}")
    print("ftc:", c.ftc(True, delay=0.0)["reason"])
    print("clear:", c.clear()["reason"])
finally:
    if server:
        server.send_signal(signal.SIGINT)
        server.wait(timeout=30)
