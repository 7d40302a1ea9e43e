"""The live service: a running suspd from Python, through the same client library as susp (the
same commands, acknowledgements and state stream over DDS).

    c = suspftc.Client(domain=0, vehicle="car1")
    c.status()["t"], c.inject(sensor="heave", kind="breakdown"), c.mode("passive")
    rec = c.record(1.0, rate=1000)          # a Recording of the next second of sim time
    for sample in c.states(): ...           # every state sample, as a dict of the columns

A rejected command raises ValueError with the server's reason (what susp prints after
"rejected:"); no server within `timeout` raises TimeoutError with susp's words. The DDS
configuration is Cyclone's own (CYCLONEDDS_URI).
"""
from __future__ import annotations

from typing import Any, Dict, Iterator, Optional

from . import Recording


class Client:
    """One vehicle of a running suspd.

    domain, vehicle: the DDS domain and the vehicle id (suspd --domain, --vehicle).
    security, identity: DDS Security's PKI folder and this client's identity in it (as susp
        --security DIR --identity NAME); None: security off.
    timeout: how long every call waits for the server [s].
    """

    def __init__(self, domain: int = 0, vehicle: str = "car1", security: Optional[str] = None,
                 identity: Optional[str] = None, timeout: float = 5.0):
        from . import _live  # DDS is loaded only by those who use the live service
        self._c = _live.Client(domain, vehicle, security, identity, timeout)

    def status(self) -> Dict[str, Any]:
        """The vehicle's status: step, t, pace, paused, halted, mode, ftc_enabled, faults, fdi,
        command counters, scenario, seed, server."""
        return self._c.status()

    def inject(self, **fault: Any) -> Dict[str, Any]:
        """A fault, with Simulation.inject's keywords (sensor= or actuator=, kind=, value=,
        sigma=, amplitude=, rate_hz=, duration=, start=, seed=). Returns the acknowledgement
        (reason, effect_step, effect_time_s)."""
        return self._c.inject(**fault)

    def clear(self, sensor: Optional[str] = None, *, actuator: Optional[str] = None):
        """Ends the faults of a sensor, of an actuator, or every fault (no argument)."""
        return self._c.clear(sensor, actuator=actuator)

    def mode(self, mode: str):
        """Switches the controller: passive, smc or external."""
        return self._c.mode(mode)

    def ftc(self, enabled: bool = True, *, delay: Optional[float] = None,
            source: Optional[str] = None):
        """Fault tolerance on or off, its detection delay [s] and source (detector, truth)."""
        return self._c.ftc(enabled, delay=delay, source=source)

    def pause(self):
        return self._c.pause()

    def resume(self):
        return self._c.resume()

    def step(self, n: int = 1):
        """Advances n samples, then pauses."""
        return self._c.step(n)

    def reset(self, seed: Optional[int] = None):
        return self._c.reset(seed)

    def record(self, seconds: float, rate: Optional[float] = None) -> Recording:
        """The state samples of the next `seconds` of sim time (both ends included: 1 s at
        1 kHz is 1 001 rows), one in k for `rate` [Hz] as susp record --rate. Gaps (a sample
        that did not come) are named in rec.meta["gaps"], as susp record names them; a stream
        that stops (a paused or halted vehicle) ends the recording, said in rec.meta["ended"].
        The summary is left empty: the server's run statistics are not on the stream."""
        return Recording(self._c.record(seconds, rate))

    def states(self, timeout: float = 1.0) -> Iterator[Dict[str, Any]]:
        """Every state sample from now on, as a dict of the recorded columns; ends when none
        comes within `timeout` [s]."""
        while True:
            s = self._c.next_state(timeout)
            if s is None:
                return
            yield s
