"""Step-wise control: the same loop as run(), faults and modes through the world's checks, a
Python controller through the external-controller path, and the Gymnasium-style env."""
import math

import numpy as np
import pytest

import suspftc
from suspftc.env import SuspensionEnv


def test_stepping_is_the_same_loop_as_run():
    sc = suspftc.scenarios.paper("heave-fault-ftc")
    rec = suspftc.run(sc, until=0.6)
    sim = suspftc.Simulation(sc)
    assert sim.step_index == 0 and sim.t == 0.0
    sim.step(3000)
    sim.step(1)
    sim.run_until(0.6)
    assert sim.step_index == 6000
    s = sim.sample
    for name in ("zdd", "x5", "y21", "zhat", "faults", "ftc", "mode"):
        assert s[name] == rec[name][6000], name
    assert np.array_equal(sim.state, np.array([rec[f"x{i}"][6000] for i in range(1, 23)]))
    assert np.array_equal(sim.measurements, np.array([rec[f"y{i}"][6000] for i in range(1, 23)]))
    assert any(e["type"] == "fault_started" for e in sim.events())
    assert sim.events() == []


def test_commands_are_checked_as_suspd_checks_them():
    sim = suspftc.Simulation(suspftc.scenarios.paper("active"))
    with pytest.raises(ValueError, match="'hieve' is not a sensor"):
        sim.inject(sensor="hieve", kind="breakdown")
    with pytest.raises(ValueError, match="is not a fault kind"):
        sim.inject(sensor="heave", kind="broken")
    with pytest.raises(ValueError, match="sigma"):
        sim.inject(sensor="heave", kind="noise", sigma=-1.0)
    with pytest.raises(ValueError, match="is not a controller mode"):
        sim.set_mode("turbo")
    with pytest.raises(ValueError, match="external"):
        sim.set_input([0, 0, 0, 0])
    assert "heave" in sim.inject(sensor="heave", kind="breakdown")
    sim.step(1)
    assert sim.sample["faults"] == "heave:breakdown"
    # z and dz are what the heave sensor provides (model/state.hpp: x17, x18).
    assert sim.measurements[16] == 0.0 and sim.measurements[17] == 0.0
    sim.clear("heave")
    sim.step(1)
    assert sim.sample["faults"] == "none"
    sim.inject(actuator="rr", kind="bypass")
    sim.step(1)
    assert sim.sample["faults"] == "actuator_rr:bypass"
    sim.clear()
    sim.set_mode("passive")
    sim.ftc(False)
    sim.step(1)
    assert sim.mode == "passive" and sim.sample["ftc"] == "off"
    sim.reset(seed=5)
    assert sim.step_index == 0


def test_python_controller_drives_the_valves():
    sc = suspftc.scenarios.paper("active")
    sim = suspftc.Simulation(sc.with_mode("external"))
    limit = sc.actuator_limits["servo_input_m"]
    sim.set_input([1e-4, -1e-4, 0.0, 2e-4])
    sim.step(1)
    assert sim.sample["u_fr"] == 1e-4 and sim.sample["u_rl"] == 2e-4
    sim.step(5)  # held
    assert sim.sample["u_fl"] == -1e-4
    sim.set_input([10 * limit, 0, 0, 0])  # beyond the valve: clipped, an event
    sim.step(1)
    assert sim.sample["u_fr"] == limit
    assert any(e["type"] == "external_clipped" for e in sim.events())
    with pytest.raises(ValueError, match="finite"):
        sim.set_input([math.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="level"):
        sim.set_input([0, 0, 0, 0], level="torque")
    # Forces, tracked by the inner hydraulic loops.
    sim.set_input([500.0, 500.0, 500.0, 500.0], level="force")
    sim.step(2000)
    assert abs(sim.sample["f_fr"] - 500.0) < 100.0


def test_env_follows_gymnasiums_api():
    sc = suspftc.scenarios.paper("active", set={"duration_s": 0.05})
    env = SuspensionEnv(sc, control_period=1e-3,
                        faults=[{"sensor": "heave", "kind": "breakdown", "start": 0.02}])
    obs, info = env.reset(seed=3)
    assert obs.shape == (22,) and info["t"] == 0.0
    assert env.action_space.shape == (4,) and env.observation_space.shape == (22,)
    steps, total = 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(4))
        steps += 1
        assert math.isfinite(reward) and reward <= 0.0 and not terminated
        total += reward
        if truncated:
            break
    assert steps == 50 and info["step"] == 500
    assert info["faults"] == "heave:breakdown"
    obs2, _ = env.reset(seed=3)
    assert np.array_equal(obs, obs) and np.array_equal(obs2, env.reset(seed=3)[0])
    with pytest.raises(ValueError, match="whole number"):
        SuspensionEnv(sc, control_period=1.5e-4)
    with pytest.raises(ValueError, match="reward term"):
        SuspensionEnv(sc, weights={"comfort": 1.0})


def test_a_simulation_refuses_a_second_thread_while_it_steps():
    import threading
    sim = suspftc.Simulation(suspftc.scenarios.paper("active"))
    refused = []

    def work():
        sim.step(400000)  # 40 s of simulated time, the GIL released

    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        try:
            sim.inject(sensor="heave", kind="breakdown")
        except RuntimeError as e:
            refused.append(str(e))
    t.join()
    assert refused and "another thread" in refused[0]
    assert sim.step_index == 400000
