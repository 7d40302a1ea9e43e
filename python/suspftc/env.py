"""A Gymnasium-style environment over suspftc.Simulation, without depending on gymnasium.

    from suspftc.env import SuspensionEnv
    env = SuspensionEnv(suspftc.scenarios.paper("active"), control_period=1e-3)
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Same method names and returns as gymnasium.Env (reset(seed=None, options=None) -> (obs, info);
step(action) -> (obs, reward, terminated, truncated, info)); when gymnasium is importable the
spaces are gymnasium.spaces.Box, else a small Box of the same fields (low, high, shape, dtype,
sample(), contains()).

The agent is an external controller: every control_period seconds (a whole number of sample
periods) it gets the measurements and sets the four corners' command (level "valve": servo
inputs [m], within the valve's +-limit; "force": desired forces [N] that the inner hydraulic
loops track). The command is held over the period (zero-order hold).

Reward (at the sample that ends each period), with weights w and scales s (constructor):
    r = -( w_zdd (zdd / s_acc)^2 + w_thetadd (thetadd / s_acc)^2 + w_phidd (phidd / s_acc)^2
           + w_travel mean_ij (travel_ij / s_travel)^2 + w_tyre mean_ij (tyre_ij / s_tyre)^2 )
    zdd [m/s^2], thetadd, phidd [rad/s^2]: the body accelerations (comfort);
    travel_ij = z_s,ij - z_u,ij [m]: suspension travel; tyre_ij = k_u (z_u,ij - z_r,ij) [N]: the
    tyre load's variation (road holding). Defaults: w = 1, 1, 1, 0.1, 0.1; s_acc = 1 m/s^2 (and
    1 rad/s^2), s_travel = 0.05 m, s_tyre = 1000 N.
Terminated: the solver failed (info["error"] says why). Truncated: t reached max_time (default
the scenario's duration_s).
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import Scenario, Simulation

try:  # the real spaces when gymnasium is there; the environment never needs it
    from gymnasium.spaces import Box as _GymBox  # type: ignore
except ImportError:  # pragma: no cover - gymnasium is not a dependency
    _GymBox = None


class Box:
    """A box of real vectors, as gymnasium.spaces.Box: low <= x <= high, elementwise."""

    def __init__(self, low: Any, high: Any, shape: Tuple[int, ...], dtype=np.float64,
                 seed: Optional[int] = None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed: Optional[int] = None) -> None:
        self._rng = np.random.default_rng(seed)

    def sample(self) -> np.ndarray:
        lo = np.where(np.isfinite(self.low), self.low, -1.0)
        hi = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(lo, hi).astype(self.dtype)

    def contains(self, x: Any) -> bool:
        a = np.asarray(x, dtype=self.dtype)
        return a.shape == self.shape and bool(np.all(a >= self.low) and np.all(a <= self.high))

    def __repr__(self) -> str:
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def _box(low, high, shape):
    if _GymBox is not None:
        return _GymBox(low=low, high=high, shape=shape, dtype=np.float64)
    return Box(low, high, shape)


DEFAULT_WEIGHTS = {"zdd": 1.0, "thetadd": 1.0, "phidd": 1.0, "travel": 0.1, "tyre_load": 0.1}
DEFAULT_SCALES = {"acceleration": 1.0, "travel_m": 0.05, "tyre_load_n": 1000.0}


class SuspensionEnv:
    """The full car as an environment: a Python agent drives the four actuators.

    scenario:       what is simulated (road, plant, faults on its timeline); its controller
                    mode is replaced by external.
    control_period: seconds between two actions, a whole number of sample periods
                    (default 1e-3 s: 10 samples at Ts = 1e-4 s).
    level:          "valve" (servo inputs [m]) or "force" (desired forces [N]).
    max_time:       the episode's length [s] (default: the scenario's duration_s).
    observation:    "measurements" (y, what the sensors report, faults included) or "state"
                    (the true x): 22 values, model/state.hpp's order.
    weights, scales: the reward's (see the module's documentation).
    faults:         faults injected at every reset, as Simulation.inject's keywords, e.g.
                    [{"sensor": "heave", "kind": "breakdown", "start": 0.5}].
    """

    metadata: Dict[str, Any] = {"render_modes": []}
    render_mode = None

    def __init__(self, scenario: Scenario, control_period: float = 1e-3, level: str = "valve",
                 max_time: Optional[float] = None, observation: str = "measurements",
                 weights: Optional[Mapping[str, float]] = None,
                 scales: Optional[Mapping[str, float]] = None,
                 faults: Optional[Sequence[Mapping[str, Any]]] = None):
        if level not in ("valve", "force"):
            raise ValueError(f"level: '{level}' is not a command level; expected one of: "
                             "valve, force")
        if observation not in ("measurements", "state"):
            raise ValueError(f"observation: '{observation}' is not one of: measurements, state")
        ts = scenario.sample_period_s
        k = round(control_period / ts)
        if k < 1 or abs(k * ts - control_period) > 1e-9 * max(control_period, ts):
            raise ValueError(f"control_period = {control_period} s: expected a whole number of "
                             f"sample periods ({ts} s)")
        self.scenario = scenario.with_mode("external")
        self.control_period = k * ts
        self.samples_per_action = k
        self.level = level
        self.max_time = scenario.duration_s if max_time is None else float(max_time)
        self.observation = observation
        self.weights = dict(DEFAULT_WEIGHTS)
        for key, w in (weights or {}).items():
            if key not in DEFAULT_WEIGHTS:
                raise ValueError(f"weights: '{key}' is not a reward term; expected one of: "
                                 f"{', '.join(DEFAULT_WEIGHTS)}")
            self.weights[key] = float(w)
        self.scales = dict(DEFAULT_SCALES)
        for key, s in (scales or {}).items():
            if key not in DEFAULT_SCALES:
                raise ValueError(f"scales: '{key}' is not a reward scale; expected one of: "
                                 f"{', '.join(DEFAULT_SCALES)}")
            self.scales[key] = float(s)
        self.faults: List[Dict[str, Any]] = [dict(f) for f in (faults or [])]
        # The action's limits: what an external command is clipped to (+-u_max, +-S Ps).
        limits = self.scenario.actuator_limits
        limit = limits["servo_input_m"] if level == "valve" else limits["force_n"]
        self.action_space = _box(-limit, limit, (4,))
        self.observation_space = _box(-np.inf, np.inf, (22,))
        self.sim: Optional[Simulation] = None

    def _obs(self) -> np.ndarray:
        return self.sim.measurements if self.observation == "measurements" else self.sim.state

    def _info(self) -> Dict[str, Any]:
        s = self.sim.sample
        return {"t": self.sim.t, "step": self.sim.step_index, "faults": s["faults"],
                "ftc": s["ftc"], "fdi": s["fdi"], "zdd": s["zdd"], "thetadd": s["thetadd"],
                "phidd": s["phidd"], "events": self.sim.events()}

    def reward(self) -> float:
        """The reward at the current sample (see the module's documentation)."""
        s = self.sim.sample
        w, sc = self.weights, self.scales
        acc = sc["acceleration"]
        travel = np.asarray(self.sim.travel) / sc["travel_m"]
        tyre = np.asarray(self.sim.tyre_load) / sc["tyre_load_n"]
        return -float(w["zdd"] * (s["zdd"] / acc) ** 2 + w["thetadd"] * (s["thetadd"] / acc) ** 2
                      + w["phidd"] * (s["phidd"] / acc) ** 2
                      + w["travel"] * np.mean(travel ** 2) + w["tyre_load"] * np.mean(tyre ** 2))

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """A new episode at t = 0; seed: the scenario seed (random faults and roads)."""
        sc = self.scenario if seed is None else self.scenario.with_seed(int(seed))
        if seed is not None and hasattr(self.action_space, "seed"):
            self.action_space.seed(int(seed))
        self.sim = Simulation(sc)
        for f in self.faults:
            self.sim.inject(**f)
        return self._obs(), self._info()

    def step(self, action: Sequence[float]):
        """Holds `action` for one control period; returns (obs, reward, terminated,
        truncated, info)."""
        if self.sim is None:
            raise RuntimeError("step() before reset()")
        self.sim.set_input(action, self.level)
        try:
            self.sim.step(self.samples_per_action)
        except RuntimeError as e:
            info = self._info()
            info["error"] = str(e)
            return self._obs(), float("-inf"), True, False, info
        truncated = self.sim.t >= self.max_time - 1e-9 * self.scenario.sample_period_s
        return self._obs(), self.reward(), False, truncated, self._info()

    def render(self):
        return None

    def close(self) -> None:
        self.sim = None
