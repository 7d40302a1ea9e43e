"""suspftc from Python: scenarios, runs, step-wise control and campaigns of the full-car
active suspension simulator, at the speed of its C++ core (docs/python.md).

    import suspftc
    sc = suspftc.scenarios.paper("active")
    rec = suspftc.run(sc, until=4.0, rate=1000)
    rec["zdd"], rec.t, rec.units["zdd"], rec.summary["zdd_rms_m_s2"]

What is here:
    load_scenario, parse_scenario   a scenario file (YAML) and --set overrides, as suspd reads them
    scenarios                       the shipped scenarios: scenarios.paper("active"), ...
    run                             a run to its end, recorded into numpy arrays (a Recording)
    Simulation                      a run stepped from Python: faults, modes, a Python controller
    env.SuspensionEnv               a Gymnasium-style environment over Simulation
    Campaign                        a fault campaign (suspd --campaign) into arrays or a DataFrame
    Client                          a running suspd (the live service, over DDS)
"""
from __future__ import annotations

import math
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import Scenario

__all__ = [
    "Scenario",
    "Recording",
    "SimulationError",
    "Simulation",
    "Campaign",
    "CampaignResult",
    "Client",
    "load_scenario",
    "parse_scenario",
    "run",
    "columns",
    "units",
    "scenarios",
    "env",
]

SetValue = Union[str, float, int, bool, Sequence[Any], Mapping[str, Any], None]
Sets = Union[Mapping[str, SetValue], Iterable[str], None]


def _yaml(value: Any) -> str:
    """A Python value as the YAML text of a --set override's value."""
    if isinstance(value, str):
        return value
    if value is None:
        return "null"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return ".nan"
        if math.isinf(v):
            return ".inf" if v > 0 else "-.inf"
        return repr(v)  # shortest round trip: the double itself
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    raise TypeError(f"set: a {type(value).__name__} cannot be a scenario value; expected a "
                    "number, a text, a bool, a list or a dict")


def _set_list(sets: Sets) -> List[str]:
    if sets is None:
        return []
    if isinstance(sets, Mapping):
        return [f"{k}={_yaml(v)}" for k, v in sets.items()]
    if isinstance(sets, str):
        return [sets]
    return [str(s) for s in sets]


def load_scenario(path: Union[str, os.PathLike], set: Sets = None) -> Scenario:
    """Loads a scenario file (YAML), with overrides applied before it is checked.

    path: the scenario file; relative paths inside it (road.path) resolve against its folder.
    set:  overrides, as suspd's --set: a dict {"controller.smc.k1": [7, 7, 7]} (values are
          written as YAML: numbers, texts, bools, lists, dicts) or a list of "key=value"
          strings (the value is YAML text).

    Raises ValueError with the loader's message (file, line, key, value, what is allowed)
    for an unknown key, a wrong type or an out-of-range value.
    """
    return _core.load_scenario(os.fspath(path), _set_list(set))


def parse_scenario(text: str, origin: str = "<text>", set: Sets = None,
                   base_dir: Union[str, os.PathLike] = ".") -> Scenario:
    """A scenario from YAML text; `origin` names it in messages, `base_dir` resolves paths.
    Same checks, overrides and errors as load_scenario."""
    return _core.parse_scenario(text, origin, _set_list(set), os.fspath(base_dir))


def columns() -> List[str]:
    """The recorded columns, in the order of suspd --record's CSV (docs/formats.md)."""
    return [c for c, _ in _core.record_columns()]


def units() -> Dict[str, str]:
    """Each recorded column's unit ("1" a ratio, "-" a count or a text)."""
    return dict(_core.record_columns())


class Recording:
    """The recorded samples of a run: one numpy array per column of suspd's recordings.

    rec["zdd"], rec.zdd     a column (float64; step: uint64; the text columns mode, faults,
                            ftc, saturated, fdi: arrays of str)
    rec.t, rec.step         the sample instants [s] and their step numbers (kept under
                            decimation: a 1 kHz recording of a 10 kHz loop has steps 0, 10, ...)
    rec.columns, rec.units  the column names in order, and {name: unit}
    rec.meta                the scenario, its file, overrides and seed, the rate, the wall time
    rec.events              what changed during the run (mode, faults, supervisor, detector):
                            dicts with step, t, type and description
    rec.summary             the RMS and peaks of the body accelerations and the saturation
                            counters over every sample of the run (what suspd prints)
    rec.to_pandas()         a DataFrame of the columns (needs pandas)
    """

    def __init__(self, raw: Dict[str, Any]):
        cols = _core.record_columns()
        self.columns: List[str] = [c for c, _ in cols]
        self.units: Dict[str, str] = dict(cols)
        self._data: Dict[str, np.ndarray] = {}
        numbers, texts = raw["numbers"], raw["texts"]
        for name in self.columns:
            if name in numbers:
                self._data[name] = numbers[name]
            else:
                codes, legend = texts[name]
                self._data[name] = np.array(legend, dtype=object)[codes] if len(legend) else \
                    np.array([], dtype=object)
        self.meta: Dict[str, Any] = raw["meta"]
        self.events: List[Dict[str, Any]] = raw["events"]
        self.summary: Dict[str, Any] = raw["summary"]

    @property
    def t(self) -> np.ndarray:
        return self._data["t"]

    @property
    def step(self) -> np.ndarray:
        return self._data["step"]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._data[name]
        except KeyError:
            raise KeyError(f"'{name}' is not a recorded column; expected one of: "
                           f"{', '.join(self.columns)}") from None

    def __getattr__(self, name: str) -> np.ndarray:
        data = self.__dict__.get("_data")
        if data is not None and name in data:
            return data[name]
        raise AttributeError(name)

    def __contains__(self, name: str) -> bool:
        return name in self._data

    def __len__(self) -> int:
        return len(self._data["step"])

    def __repr__(self) -> str:
        return (f"<suspftc.Recording of '{self.meta['scenario']}': {len(self)} samples at "
                f"{self.meta['rate_hz']:g} Hz, t = 0 .. {self.meta['until_s']:g} s>")

    def to_pandas(self):
        """The columns as a pandas DataFrame (column order as suspd's CSV; its units in
        df.attrs["units"], the meta in df.attrs["meta"]). Raises ImportError without pandas
        (Debian: apt-get install python3-pandas)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Recording.to_pandas needs pandas (Debian: apt-get install "
                              "python3-pandas)") from e
        df = pd.DataFrame({c: self._data[c] for c in self.columns}, columns=self.columns)
        df.attrs["units"] = dict(self.units)
        df.attrs["meta"] = dict(self.meta)
        return df


class SimulationError(RuntimeError):
    """The solver failed during a run; .recording holds the samples up to the failure."""

    def __init__(self, message: str, recording: Recording):
        super().__init__(message)
        self.recording = recording


def run(scenario: Scenario, until: Optional[float] = None,
        rate: Optional[float] = None) -> Recording:
    """Runs a scenario from t = 0 to `until` in the C++ core and returns a Recording.

    scenario: from load_scenario, parse_scenario or suspftc.scenarios.
    until:    the end [s] (default: the scenario's duration_s); samples k = 0 .. until / Ts
              are taken, both ends included (4 s at Ts = 1e-4 s: 40 001 samples).
    rate:     the recording's rate [Hz]: one sample in k = round(1 / (Ts * rate)), their step
              numbers and instants kept (as suspd --record-rate, with the same check: the
              sample rate divided by a whole number, within 1 %). Default: the scenario's
              record_every.

    The GIL is released while the loop runs, so threads run scenarios side by side; Ctrl-C
    stops a long run. Raises ValueError for a bad until or rate, SimulationError when the
    solver fails (with the recording so far).
    """
    raw = _core.run(scenario, until, rate)
    rec = Recording(raw)
    if raw["failure"] is not None:
        raise SimulationError(raw["failure"], rec)
    return rec


class Simulation:
    """A run stepped from Python: the vehicle at sample instant t, its sample taken.

    sim = suspftc.Simulation(scenario)
    sim.t, sim.step_index        the current sample instant [s] and its step number
    sim.state, sim.measurements  the true state x and the measured outputs y at t (numpy, 22:
                                 per corner z_u, dz_u, P, z_v; then z, dz, theta, dtheta, phi,
                                 dphi: model/state.hpp)
    sim.sample                   every recorded column at t, as a dict
    sim.step(n)                  advances n samples (the GIL released for long stretches)
    sim.inject(sensor="heave", kind="breakdown")   faults, checked as suspd checks them
    sim.clear("heave"), sim.set_mode("passive"), sim.ftc(True, delay=0.0)
    sim.set_mode("external"); sim.set_input(u, level="valve")   a controller in Python

    Commands act from the next sample (the current one was measured already); a bad one
    raises ValueError with suspd's message and changes nothing. set_input answers the
    current sample in external mode (its input for [t, t + Ts)); the command is held until
    the next set_input (a zero-order hold), valve inputs [m] or forces [N] tracked by the
    inner hydraulic loops. Values beyond the actuator are clipped to it (an event).
    """

    def __init__(self, scenario: Scenario):
        self._sim = _core.Simulation(scenario)

    @property
    def scenario(self) -> Scenario:
        return self._sim.scenario

    @property
    def t(self) -> float:
        """The current sample instant [s]."""
        return self._sim.t

    @property
    def step_index(self) -> int:
        """The current sample's step number (t = step_index * Ts)."""
        return self._sim.step_index

    @property
    def state(self) -> np.ndarray:
        """The true state x at t (22 values, model/state.hpp's order)."""
        return self._sim.state

    @property
    def measurements(self) -> np.ndarray:
        """The measured outputs y at t: faults applied, clipped to the sensors' ranges."""
        return self._sim.measurements

    @property
    def controller_measurements(self) -> np.ndarray:
        """What the internal controller reads at t: y with the sensors the supervisor
        substitutes replaced by their estimates."""
        return self._sim.controller_measurements

    @property
    def sample(self) -> Dict[str, Any]:
        """Every recorded column at t ({"zdd": ..., "mode": "smc", ...})."""
        return self._sim.sample

    @property
    def mode(self) -> str:
        """The controller mode acting now: passive, smc or external."""
        return self._sim.mode

    @property
    def travel(self) -> np.ndarray:
        """The suspension travel z_s - z_u at each corner (fr, fl, rr, rl) at t [m]."""
        return np.asarray(self._sim.travel)

    @property
    def tyre_load(self) -> np.ndarray:
        """The tyre load's variation k_u (z_u - z_r) at each corner at t [N]."""
        return np.asarray(self._sim.tyre_load)

    @property
    def summary(self) -> Dict[str, Any]:
        """RMS and peaks of the body accelerations and the counters, over the samples so far."""
        return self._sim.summary

    def events(self) -> List[Dict[str, Any]]:
        """The events since the last call (step, t, type, description)."""
        return self._sim.take_events()

    def step(self, n: int = 1) -> int:
        """Advances n samples; returns the step index reached. Raises RuntimeError when the
        solver fails (the vehicle is halted until reset())."""
        return self._sim.step(n)

    def run_until(self, t: float) -> int:
        """Advances to the first sample instant at or after t [s]."""
        ts = self.scenario.sample_period_s
        target = math.ceil(t / ts - 1e-9)
        return self._sim.step(max(0, target - self._sim.step_index))

    def set_input(self, u: Sequence[float], level: str = "valve") -> None:
        """A Python controller's command: four values, corners fr, fl, rr, rl; level "valve"
        (servo inputs u [m]) or "force" (desired actuator forces [N]). Needs external mode
        (set_mode("external") or a scenario that starts in it)."""
        self._sim.set_input([float(v) for v in u], level)

    def inject(self, *, sensor: Optional[str] = None, actuator: Optional[str] = None,
               kind: str, value: Optional[float] = None, sigma: Optional[float] = None,
               amplitude: Optional[float] = None, rate_hz: Optional[float] = None,
               duration: Optional[float] = None, start: Optional[float] = None,
               seed: Optional[int] = None) -> str:
        """Starts a fault, now (or at `start` [s]), for `duration` [s] or until cleared.
        sensor= one of the sensors (heave, pitch, roll, force_fr, ...) with kind breakdown,
        stuck, offset, gain, drift (value), noise (sigma), outliers (amplitude, rate_hz); or
        actuator= a corner (fr, fl, rr, rl) with kind stuck_spool, leakage, supply_loss,
        gain_loss, bypass (value per kind). Returns what was done; ValueError when refused."""
        return self._sim.inject(sensor=sensor, actuator=actuator, kind=kind, value=value,
                                sigma=sigma, amplitude=amplitude, rate_hz=rate_hz,
                                duration=duration, start=start, seed=seed)

    def clear(self, sensor: Optional[str] = None, *, actuator: Optional[str] = None) -> str:
        """Ends the faults of one sensor, of one actuator, or every fault (no argument)."""
        return self._sim.clear(sensor, actuator=actuator)

    def set_mode(self, mode: str) -> str:
        """Switches the controller (from the next sample): passive, smc, or external (a
        Python controller through set_input)."""
        return self._sim.set_mode(mode)

    def ftc(self, enabled: bool = True, *, delay: Optional[float] = None,
            source: Optional[str] = None) -> str:
        """Fault tolerance on or off; delay: the detection delay [s]; source: "detector"
        (the fault detector's isolations) or "truth" (the injected faults)."""
        return self._sim.ftc(enabled, delay=delay, source=source)

    def reset(self, seed: Optional[int] = None) -> str:
        """Back to t = 0 (a new seed for the random faults and roads if given); the fault
        tolerance settings are kept, as suspd's reset keeps them."""
        return self._sim.reset(seed)

    def __repr__(self) -> str:
        return (f"<suspftc.Simulation of '{self.scenario.name}' at t = {self.t:g} s, "
                f"mode {self.mode}>")


class CampaignResult:
    """A finished (or stopped) campaign: its folder, the engine's report and runs.csv.

    res.out      the folder: runs.csv, summary.md, criticality.csv, campaign.json
    res.report   complete, rows, resumed, computed, failed, wall_s, sim_s, summary
    res.rows     runs.csv as {column: numpy array} (numbers float64, the rest str)
    res.to_pandas()   runs.csv as a DataFrame
    """

    def __init__(self, out: str, report: Dict[str, Any]):
        self.out = out
        self.report = report
        self.rows = _read_rows(os.path.join(out, "runs.csv"))

    def to_pandas(self):
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("CampaignResult.to_pandas needs pandas (Debian: apt-get install "
                              "python3-pandas)") from e
        return pd.DataFrame(self.rows)

    def __repr__(self) -> str:
        return (f"<suspftc.CampaignResult: {self.report['rows']} rows in {self.out}, "
                f"{'complete' if self.report['complete'] else 'incomplete'}>")


def _read_rows(path: str) -> Dict[str, np.ndarray]:
    import csv
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        cells: List[List[str]] = [[] for _ in header]
        for row in reader:
            for i, v in enumerate(row):
                cells[i].append(v)
    out: Dict[str, np.ndarray] = {}
    for name, values in zip(header, cells):
        try:
            out[name] = np.array([float(v) if v != "" else math.nan for v in values])
        except ValueError:
            out[name] = np.array(values, dtype=object)
    return out


class Campaign:
    """A fault campaign spec (scenarios/campaigns/*.yaml) expanded into its runs.

    c = suspftc.Campaign("scenarios/campaigns/sensor-faults.yaml")
    c.runs, c.fault_runs, c.name
    res = c.run(jobs=2, out="out/sensor-faults")
    res.rows["zdd_rms_m_s2"], res.to_pandas()

    Raises ValueError with the spec loader's message for a bad spec.
    """

    def __init__(self, spec_path: Union[str, os.PathLike]):
        self._c = _core.Campaign(os.fspath(spec_path))

    @property
    def name(self) -> str:
        return self._c.name

    @property
    def runs(self) -> int:
        """Runs in the plan, baselines included."""
        return self._c.runs

    @property
    def fault_runs(self) -> int:
        return self._c.fault_runs

    @property
    def parameter_keys(self) -> List[str]:
        return self._c.parameter_keys

    def run(self, jobs: int = 0, out: Optional[Union[str, os.PathLike]] = None,
            resume: bool = False) -> CampaignResult:
        """Runs the campaign on `jobs` threads (0: one per core) with the GIL released, into
        the folder `out` (default: a new temporary folder): the same runs.csv, summary.md,
        criticality.csv and campaign.json as suspd --campaign (no criticality.png: plot
        with scripts/campaign_plot.py). resume=True keeps the rows already in `out`. Ctrl-C
        stops it at the next run boundary (KeyboardInterrupt), the finished rows kept."""
        if out is None:
            import tempfile
            out = tempfile.mkdtemp(prefix="suspftc-campaign-")
        out = os.fspath(out)
        report = self._c.run(out, jobs, resume)
        return CampaignResult(out, report)

    def __repr__(self) -> str:
        return f"<suspftc.Campaign '{self.name}': {self.runs} runs ({self.fault_runs} fault runs)>"


from . import scenarios  # noqa: E402  (they use load_scenario)
from . import env  # noqa: E402
from .live import Client  # noqa: E402  (DDS is loaded at its first use only)
