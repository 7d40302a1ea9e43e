#!/usr/bin/python3
"""Every format, from both record paths, loaded by the readers users have: pandas (CSV), scipy
and Octave (MAT 5), h5py (MAT 7.3); each checked against the simulation (the daemon's own RMS of
zdd, the scenario it ran) and against the others value by value.

  recording_readers.py --suspd SUSPD --susp SUSP --scenario YAML --domain N --octave OCTAVE

Exit 0 when every check holds, 1 with what differed. Every process is bounded by a timeout.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import shutil

try:
    import h5py
    import numpy as np
    import pandas as pd
    import scipy.io
except ImportError as e:  # the readers are the test: scripts/setup.sh installs them
    sys.exit(f"recording_readers: {e}; scripts/setup.sh installs python3-h5py, -pandas, -scipy")

problems = []


def check(ok, what):
    if not ok:
        problems.append(what)
        print("FAIL:", what)
    return ok


def run(cmd, timeout=60, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)


def octave_load(octave, path):
    """What Octave's load reads from a MAT 5 file: rows, t(end), x(end,17), meta, a unit."""
    script = (
        f"s = load('{path}'); "
        "printf('rows=%d\\n', size(s.x, 1)); "
        "printf('t_end=%.17g\\n', s.t(end)); "
        "printf('x17_end=%.17g\\n', s.x(end, 17)); "
        "printf('zdd_rms=%.17g\\n', sqrt(mean(s.zdd .^ 2))); "
        "printf('scenario=%s\\n', s.meta.scenario); "
        "printf('seed=%d\\n', s.meta.seed); "
        "printf('column19=%s\\n', s.columns{19}); "
        "printf('unit19=%s\\n', s.units{19}); "
        "printf('faults_end=%s\\n', s.faults_legend{s.faults(end)});"
    )
    r = run([octave, "--no-gui", "--no-window-system", "--norc", "--eval", script], timeout=120)
    out = dict(line.split("=", 1) for line in r.stdout.splitlines() if "=" in line)
    if not check("rows" in out, f"octave could not load {path}: {r.stderr.strip()[:400]}"):
        return None
    return out


def cellstr(v):
    return [str(np.asarray(c).item()) if np.asarray(c).size else "" for c in np.asarray(v).ravel()]


def scipy_text(meta, key):
    v = np.asarray(meta[key][0, 0])
    return str(v.item()) if v.size else ""


def rms(a):
    return math.sqrt(float(np.mean(np.asarray(a, dtype=float) ** 2)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--suspd", required=True)
    ap.add_argument("--susp", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--domain", required=True)
    ap.add_argument("--octave", default="octave-cli")
    args = ap.parse_args()
    if shutil.which(args.octave) is None:
        sys.exit(f"recording_readers: no {args.octave}; scripts/setup.sh installs octave")
    out = tempfile.mkdtemp(prefix="suspftc_readers.")
    try:
        return check_all(args, out)
    finally:
        shutil.rmtree(out, ignore_errors=True)  # every file this test made


def check_all(args, out):
    scenario = os.path.abspath(args.scenario)

    # suspd --record: one run per format, the same run (the simulation is deterministic).
    rms_logged = None
    for name, extra in [("run.csv", []), ("run.mat", []), ("run5.mat", ["--format", "mat5"])]:
        r = run([args.suspd, "--scenario", scenario, "--pace", "fast", "--until", "1",
                 "--publish-rate", "1", "--domain", args.domain, "--record",
                 os.path.join(out, name)] + extra)
        check(r.returncode == 0, f"suspd --record {name}: exit {r.returncode}: {r.stderr[-400:]}")
        m = re.search(r"RMS zdd ([0-9.]+) m/s\^2", r.stdout + r.stderr)
        if check(m is not None, "suspd printed no RMS zdd"):
            rms_logged = float(m.group(1))

    csv = pd.read_csv(os.path.join(out, "run.csv"), comment="#", float_precision="round_trip")
    mat5 = scipy.io.loadmat(os.path.join(out, "run5.mat"))
    mat73 = h5py.File(os.path.join(out, "run.mat"), "r")
    x73 = np.asarray(mat73["x"]).T  # HDF5 holds MATLAB's arrays transposed
    n = len(csv)
    check(n == 10001, f"pandas: {n} rows, expected 10001 (steps 0..10000)")
    check(mat5["x"].shape == (n, 22), f"scipy: x is {mat5['x'].shape}")
    check(x73.shape == (n, 22), f"h5py: x is {x73.shape}")
    check(str(csv["t"].iloc[-1]) == "1.0" and float(mat5["t"][-1, 0]) == 1.0,
          f"t at the end: pandas {csv['t'].iloc[-1]!r}, scipy {mat5['t'][-1, 0]!r}")
    check(np.array_equal(csv["x17"].to_numpy(), mat5["x"][:, 16]), "x17: pandas != scipy")
    check(np.array_equal(csv["x17"].to_numpy(), x73[:, 16]), "x17: pandas != h5py")
    check(np.array_equal(csv["t"].to_numpy(), mat5["t"][:, 0]), "t: pandas != scipy")
    # Against the simulation: the daemon's own RMS of the body's heave acceleration (printed
    # to 3 decimals).
    if rms_logged is not None:
        for who, a in [("pandas", csv["zdd"]), ("scipy", mat5["zdd"][:, 0]),
                       ("h5py", np.asarray(mat73["zdd"]).ravel())]:
            check(abs(rms(a) - rms_logged) <= 0.0005 + 1e-9,
                  f"{who}: RMS zdd {rms(a)}, suspd said {rms_logged}")
    check(cellstr(mat5["columns"]) == list(csv.columns), "scipy: columns != the CSV's header")
    check(cellstr(mat5["units"])[18] == "m", f"scipy: unit of x17 {cellstr(mat5['units'])[18]!r}")
    meta = mat5["meta"]
    check(scipy_text(meta, "scenario") == "paper-active", "scipy: meta.scenario")
    check(scipy_text(meta, "scenario_file") == scenario, "scipy: meta.scenario_file")
    check(int(meta["seed"][0, 0].item()) == 1, "scipy: meta.seed")

    o = octave_load(args.octave, os.path.join(out, "run5.mat"))
    if o:
        check(int(o["rows"]) == n, f"octave: {o['rows']} rows")
        check(float(o["t_end"]) == 1.0, f"octave: t(end) {o['t_end']}")
        check(float(o["x17_end"]) == float(csv["x17"].iloc[-1]),
              f"octave: x(end,17) {o['x17_end']}, pandas {csv['x17'].iloc[-1]!r}")
        if rms_logged is not None:
            check(abs(float(o["zdd_rms"]) - rms_logged) <= 0.0005 + 1e-9,
                  f"octave: RMS zdd {o['zdd_rms']}, suspd said {rms_logged}")
        check(o["scenario"] == "paper-active" and o["seed"] == "1", f"octave: meta {o}")
        check(o["column19"] == "x17" and o["unit19"] == "m", f"octave: columns/units {o}")
        check(o["faults_end"] == csv["faults"].iloc[-1], f"octave: faults {o['faults_end']}")

    # susp record: a paused server, two recorders (CSV and MAT 5) matched, then the run.
    server = subprocess.Popen(
        [args.suspd, "--scenario", scenario, "--pace", "fast", "--until", "1", "--paused",
         "--publish-rate", "1000", "--domain", args.domain, "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    recorders = [
        subprocess.Popen([args.susp, "--domain", args.domain, "--timeout", "20", "record",
                          "--out", os.path.join(out, f), "--for", "0.5"] + extra,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for f, extra in [("rec.csv", []), ("rec5.mat", ["--format", "mat5"])]]
    try:
        # Readiness: the server counts both recorders' readers on its state topic.
        deadline = time.monotonic() + 30
        readers = 0
        while readers < 2 and time.monotonic() < deadline:
            r = run([args.susp, "--domain", args.domain, "--timeout", "10", "--json", "status"])
            if r.returncode == 0 and r.stdout.strip():
                readers = json.loads(r.stdout.strip().splitlines()[-1]).get("state_readers", 0)
        if check(readers >= 2, f"the recorders never matched ({readers} readers)"):
            r = run([args.susp, "--domain", args.domain, "--timeout", "10", "resume"])
            check(r.returncode == 0, f"susp resume: {r.returncode} {r.stderr}")
        for rec in recorders:
            _, err = rec.communicate(timeout=60)
            check(rec.returncode == 0, f"susp record: exit {rec.returncode}: {err[-400:]}")
        server.communicate(timeout=60)
    finally:
        for p in recorders + [server]:
            if p.poll() is None:
                p.kill()
                p.wait()

    rc = pd.read_csv(os.path.join(out, "rec.csv"), comment="#", float_precision="round_trip")
    r5 = scipy.io.loadmat(os.path.join(out, "rec5.mat"))
    check(len(rc) == 5000 // 10, f"susp record CSV: {len(rc)} rows, expected 500")
    check(r5["x"].shape == (len(rc), 22), f"susp record MAT 5: x is {r5['x'].shape}")
    check(np.array_equal(rc["x17"].to_numpy(), r5["x"][:, 16]), "susp record: CSV x17 != MAT 5")
    # The same samples as the batch run's: step 10 k is row 10 k there.
    batch = csv.set_index("step")
    same = all(batch.at[int(s), "x17"] == v for s, v in zip(rc["step"], rc["x17"]))
    check(same, "susp record's x17 differ from suspd --record's at the same steps")
    meta = r5["meta"]
    check(scipy_text(meta, "source") == "susp record", "susp record: meta.source")
    check(scipy_text(meta, "scenario") == "paper-active",
          f"susp record: meta.scenario {scipy_text(meta, 'scenario')!r}")
    check(scipy_text(meta, "scenario_file") == scenario, "susp record: meta.scenario_file")
    check(meta["seed"][0, 0].size == 1 and int(meta["seed"][0, 0].item()) == 1,
          "susp record: meta.seed")
    o = octave_load(args.octave, os.path.join(out, "rec5.mat"))
    if o:
        check(int(o["rows"]) == len(rc) and o["scenario"] == "paper-active",
              f"octave on susp record's file: {o}")

    if problems:
        print(f"{len(problems)} problem(s)")
        return 1
    print(f"recording_readers: pandas, scipy, h5py and Octave read both record paths' files "
          f"({n} and {len(rc)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
