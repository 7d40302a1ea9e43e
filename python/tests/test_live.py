"""The live service: suspftc.Client against a real suspd process over Cyclone DDS (loopback,
in the test's own network namespace when ctest runs under unshare -n)."""
import os
import signal
import subprocess

import pytest

import suspftc


@pytest.fixture
def server(tmp_path, suspd):
    """A realtime suspd serving the paper's active car as a vehicle of its own."""
    from conftest import SUSPD
    vehicle = f"py{os.getpid()}"
    log = open(tmp_path / "suspd.log", "w")
    env = dict(os.environ)
    p = subprocess.Popen([SUSPD, "--scenario", suspftc.scenarios.path("paper/active"),
                          "--vehicle", vehicle, "--pace", "realtime", "--until", "inf"],
                         stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        yield vehicle
    finally:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        log.close()


def test_client_commands_and_record(server):
    # status() waits for the server's (transient-local) status: the readiness of the server.
    c = suspftc.Client(vehicle=server, timeout=20.0)
    st = c.status()
    assert st["scenario"] == "paper-active" and st["pace"] == "realtime"
    rec = c.record(1.0, rate=1000)
    assert len(rec) == 1001 and rec.meta["gaps"] == []
    assert all(int(b) - int(a) == 10 for a, b in zip(rec.step[:-1], rec.step[1:]))
    assert rec.columns == suspftc.columns() and rec["mode"][0] == "smc"
    # A value the server refuses: its reason, the same words as the offline Simulation's
    # (one World checks both).
    with pytest.raises(ValueError) as live:
        c.inject(sensor="heave", kind="noise", sigma=-1.0)
    offline = suspftc.Simulation(suspftc.scenarios.paper("active"))
    with pytest.raises(ValueError) as local:
        offline.inject(sensor="heave", kind="noise", sigma=-1.0)
    assert str(live.value) == str(local.value)
    with pytest.raises(ValueError, match="is not a sensor"):
        c.inject(sensor="hieve", kind="breakdown")
    ack = c.inject(sensor="heave", kind="breakdown")
    assert "heave" in ack["reason"]
    seen = next(s for s in c.states(timeout=20.0) if s["faults"] == "heave:breakdown")
    assert seen["step"] >= ack["effect_step"]
    c.clear()
    c.mode("passive")
    c.pause()
    assert c.status()["paused"]
    c.step(5)
    c.resume()
    c.ftc(True, delay=0.0)


def test_no_server_is_a_timeout():
    c = suspftc.Client(vehicle="nobody-here", timeout=0.5)
    with pytest.raises(TimeoutError, match="no server answered for vehicle 'nobody-here'"):
        c.status()
