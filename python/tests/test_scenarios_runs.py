"""Scenarios as values and runs into numpy arrays: the same loader, overrides, columns and
numbers as suspd."""
import csv
import math
import os
import threading

import numpy as np
import pytest

import suspftc


def read_csv(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].startswith("#")]
    return rows[0], rows[1:]


def test_columns_are_the_recorders(suspd, tmp_path):
    out = tmp_path / "r.csv"
    p = suspd("--scenario", suspftc.scenarios.path("paper/active"), "--pace", "fast",
              "--until", "0.001", "--record", str(out))
    assert p.returncode == 0, p.stderr
    with open(out) as f:
        header = f.readline().strip().split(",")
        units = f.readline().strip()[len("# units: "):].split(",")
    assert suspftc.columns() == header
    assert list(suspftc.units().values()) == units
    rec = suspftc.run(suspftc.scenarios.paper("active"), until=0.001)
    assert rec.columns == header
    assert list(rec.units.values()) == units


def test_run_matches_suspd_record_sample_for_sample(suspd, tmp_path):
    # A fault at 0.5 s with the supervisor on: every text column changes during the run.
    out = tmp_path / "r.csv"
    path = suspftc.scenarios.path("paper/heave-fault-ftc")
    p = suspd("--scenario", path, "--pace", "fast", "--until", "0.8", "--record", str(out),
              "--record-rate", "1000", "--set", "controller.smc.k1=[6.5, 7, 7]")
    assert p.returncode == 0, p.stderr
    header, rows = read_csv(out)
    rec = suspftc.run(suspftc.load_scenario(path, set={"controller.smc.k1": [6.5, 7, 7]}),
                      until=0.8, rate=1000)
    assert len(rec) == len(rows) == 801
    for j, name in enumerate(header):
        col = [r[j] for r in rows]
        got = rec[name]
        if rec.units[name] == "-" and name != "step":
            assert list(got) == col, name
        else:
            # The CSV holds every double in shortest round-trip form: equal, bit for bit.
            assert np.array_equal(got, np.array([float(v) for v in col])), name
    assert set(rec["faults"]) == {"none", "heave:breakdown"}
    assert rec.events and any(e["type"] == "fault_started" for e in rec.events)


def test_summary_is_what_suspd_prints(suspd):
    path = suspftc.scenarios.path("paper/active")
    p = suspd("--scenario", path, "--pace", "fast", "--until", "1.0")
    assert p.returncode == 0, p.stderr
    line = next(l for l in p.stderr.splitlines() + p.stdout.splitlines()
                if "body accelerations: RMS" in l)
    s = suspftc.run(suspftc.load_scenario(path), until=1.0, rate=100).summary
    expected = (f"RMS zdd {s['zdd_rms_m_s2']:.3f} m/s^2, thetadd {s['thetadd_rms_rad_s2']:.3f} "
                f"rad/s^2, phidd {s['phidd_rms_rad_s2']:.3f} rad/s^2; peaks "
                f"{s['zdd_peak_m_s2']:.3f}, {s['thetadd_peak_rad_s2']:.3f}, "
                f"{s['phidd_peak_rad_s2']:.3f}")
    assert expected in line
    assert s["samples"] == 10001  # every sample, not only the recorded ones


def test_bad_override_is_the_loaders_message(suspd):
    path = suspftc.scenarios.path("paper/active")
    p = suspd("--scenario", path, "--pace", "fast", "--until", "0.1",
              "--set", "controller.smc.k1=[7, 7]")
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        suspftc.load_scenario(path, set={"controller.smc.k1": [7, 7]})
    assert str(e.value) and str(e.value) in p.stderr
    with pytest.raises(ValueError, match="controller.smc.k9"):
        suspftc.load_scenario(path, set={"controller.smc.k9": 1})
    with pytest.raises(ValueError, match="expected key=value"):
        suspftc.load_scenario(path, set=["controller.mode"])
    with pytest.raises(ValueError):
        suspftc.load_scenario(os.path.join(os.path.dirname(path), "no-such-file.yaml"))


def test_overrides_change_the_run():
    a = suspftc.scenarios.paper("active", set={"controller.smc.k1": [7, 7, 7]})
    b = suspftc.scenarios.paper("active", set={"controller.smc.k1": [4, 4, 4]})
    ra, rb = suspftc.run(a, until=0.5, rate=100), suspftc.run(b, until=0.5, rate=100)
    assert ra.meta["overrides"] == ["controller.smc.k1=[7, 7, 7]"]
    assert not np.array_equal(ra["zdd"], rb["zdd"])
    # The same overrides as YAML text: the same scenario, the same numbers.
    c = suspftc.scenarios.paper("active", set=["controller.smc.k1=[7, 7, 7]"])
    assert np.array_equal(suspftc.run(c, until=0.5, rate=100)["zdd"], ra["zdd"])
    t = suspftc.parse_scenario("duration_s: 0.5\nname: text\n", set={"seed": 3})
    assert (t.name, t.duration_s, t.seed, t.file) == ("text", 0.5, 3, "")


def test_decimation_keeps_steps_and_instants():
    sc = suspftc.scenarios.paper("active")
    rec = suspftc.run(sc, until=0.1, rate=1000)
    assert len(rec) == 101
    assert np.array_equal(rec.step, np.arange(0, 1001, 10, dtype=np.uint64))
    # t is the instant as the project prints it, read back (the CSV's and the MAT file's t).
    assert np.array_equal(rec.t, np.array([float(f"{int(k) * 1e-4:.4f}") for k in rec.step]))
    assert rec.t[1] == 0.001
    full = suspftc.run(sc, until=0.1)
    assert len(full) == 1001
    assert np.array_equal(full["zdd"][::10], rec["zdd"])
    with pytest.raises(ValueError, match="rate"):
        suspftc.run(sc, until=0.1, rate=3000)
    with pytest.raises(ValueError):
        suspftc.run(sc, until=-1.0)


def test_to_pandas():
    pd = pytest.importorskip("pandas")
    rec = suspftc.run(suspftc.scenarios.paper("active"), until=0.01)
    df = rec.to_pandas()
    assert list(df.columns) == rec.columns and len(df) == 101
    assert df.attrs["units"]["zdd"] == "m/s^2"
    assert isinstance(df, pd.DataFrame)


def test_runs_release_the_gil():
    # While one thread runs a scenario, this thread keeps running Python: with the GIL held
    # through the loop it would not get a single turn until the run returned.
    sc = suspftc.scenarios.paper("active")
    started, polls = threading.Event(), [0]
    result = {}

    def work():
        started.set()
        result["rec"] = suspftc.run(sc, until=4.0, rate=10)

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    while t.is_alive():
        polls[0] += 1
    t.join()
    assert len(result["rec"]) == 41
    assert polls[0] > 1000


def test_help_explains_itself():
    doc = suspftc.run.__doc__
    for word in ("until", "rate", "GIL", "Recording", "record-rate"):
        assert word in doc
    assert "numpy" in suspftc.Recording.__doc__
    stubs = os.path.join(os.path.dirname(suspftc.__file__), "_core.pyi")
    assert os.path.exists(stubs)


def test_ctrl_c_stops_a_long_run():
    import signal
    import subprocess
    import sys
    # 20 000 s of simulated time is minutes of CPU: only the loop's own check of the
    # interpreter's signals ends it within the bound.
    code = ("import suspftc, sys\n"
            "sc = suspftc.scenarios.paper('active')\n"
            "print('started', flush=True)\n"
            "suspftc.run(sc, until=20000.0, rate=1)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "started"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode != 0 and "KeyboardInterrupt" in err


def test_the_offline_parts_load_no_dds():
    import subprocess
    import sys
    code = ("import suspftc\n"
            "suspftc.run(suspftc.scenarios.paper('active'), until=0.01)\n"
            "suspftc.Simulation(suspftc.scenarios.paper('active')).step(10)\n"
            "print('ddsc' in open('/proc/self/maps').read())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
