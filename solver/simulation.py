"""The Simulation: owns the clock, the stop criteria and the callbacks of a run.

After Oceananigans.jl: a ``Simulation`` wraps a ``Model`` and advances it to ``end_time_s``
with the adaptive step of ``model.stable_dt``; callbacks (monitors, writers, checkpoints)
run on schedules, and a step is shortened so that every ``TimeInterval`` output time and
the end time are hit exactly. The model and the simulation open no file: writers are
callbacks supplied by the design layer.

Schedules:

* ``IterationInterval(n)``: after every n-th step (``model.step_count % n == 0``);
* ``TimeInterval(T)``: at t = T, 2T, 3T, ... (absolute multiples, so a resumed run keeps
  the same output times), exactly: the step before is shortened to land on them;
* ``WallTimeInterval(s)``: when s wall-clock seconds have passed since it last fired.

Stops: end time reached, wall-time limit, ``stop()`` called (by a callback, a signal
handler...). A step the model's guards refuse (``model.check_step``, ``solver.guards``: a
non-finite value, a parcel moving more than a cell, overpacking) raises
:class:`SimulationFailure` (step, time, what, and the guard's kind, phase, field, cell and
values); with ``max_retries > 0`` the state before each step is kept in memory and a refused
step is retried with half the time step first (a host copy of the whole state per step:
about as dear as a small scene's step, so the design layer retries from its checkpoints
instead, ``reactor_designer.recovery``). ``limit_dt(cap, until)`` holds the step at or
below ``cap`` until the clock passes ``until`` (such a retry's smaller dt).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

#: what can set a step's dt: the model's own limits (``Model.stable_dt``: ``dt_initial``, the
#: ramp's ``growth`` of 1.2 x a step, ``dt_max``, ``gas_cfl``, ``parcel_travel``, ``dt_min``) and
#: the simulation's (``landing`` on an output or the end time, ``dt_cap`` of ``limit_dt``,
#: ``guard_retry``: a refused step's dt halved); each step's is ``StepReport.dt_limit``
DT_LIMITS = ("dt_initial", "growth", "dt_max", "gas_cfl", "parcel_travel", "dt_min", "landing", "dt_cap", "guard_retry")

__all__ = ["Simulation", "SimulationFailure", "Callback", "IterationInterval", "TimeInterval",
           "WallTimeInterval"]

_EPS = 1e-12  # relative tolerance on times (output time reached)


class SimulationFailure(RuntimeError):
    """A guard stopped the run: ``step``, ``time_s``, ``what`` (and ``values``, a dict)."""

    def __init__(self, step: int, time_s: float, what: str, values: dict | None = None, trip=None,
                 dt_s: float | None = None):
        self.step, self.time_s, self.what, self.values = int(step), float(time_s), what, dict(values or {})
        self.trip = trip                # solver.guards.GuardTrip, when a guard refused the step
        self.dt_s = dt_s                # the refused step's dt
        super().__init__(f"step {self.step}, t = {self.time_s:.6g} s: {what}")

    def as_dict(self) -> dict:
        out = {"step": self.step, "time_s": self.time_s, "what": self.what, "values": dict(self.values),
               "kind": None, "phase": None, "field": None, "cell": None, "dt_s": self.dt_s}
        if self.trip is not None:
            t = self.trip.as_dict()
            out["values"].update(t.pop("values"))
            t.pop("what")
            out.update(t)
        return out


def _guard(model, report):
    """The model's guards on the step (``solver.guards``); a model without them: finiteness."""
    check = getattr(model, "check_step", None)
    if check is not None:
        return check(report)
    from .guards import GuardTrip
    vals = (report.max_gas_speed_m_s, report.max_parcel_speed_m_s, report.gas_inflow_kg,
            report.gas_outflow_kg, report.gas_accumulation_kg, report.solids_out_kg)
    if bool(report.finite) and all(math.isfinite(float(v)) for v in vals):
        return None
    return GuardTrip("nonfinite", f"non-finite step (dt {report.dt_s:.3g} s)")


# --------------------------------------------------------------------------- schedules
class IterationInterval:
    def __init__(self, n: int):
        if int(n) < 1:
            raise ValueError(f"IterationInterval: {n!r} must be >= 1")
        self.n = int(n)

    def due(self, sim: "Simulation") -> bool:
        return sim.model.step_count % self.n == 0

    def next_time(self, t: float) -> float:
        return math.inf

    def fired(self, sim):
        pass


class TimeInterval:
    def __init__(self, interval_s: float):
        if not interval_s > 0:
            raise ValueError(f"TimeInterval: {interval_s!r} must be positive")
        self.interval_s = float(interval_s)

    def _tol(self, t):
        return _EPS * max(1.0, abs(t), self.interval_s) + 1e-15

    def next_time(self, t: float) -> float:
        """The first output time strictly after t."""
        k = math.floor(t / self.interval_s + 1e-9)
        nt = (k + 1) * self.interval_s
        while nt <= t + self._tol(t):
            k += 1
            nt = (k + 1) * self.interval_s
        return nt

    def due(self, sim: "Simulation") -> bool:
        t = sim.model.time_s
        k = round(t / self.interval_s)
        return k >= 1 and abs(t - k * self.interval_s) <= self._tol(t)

    def fired(self, sim):
        pass


class WallTimeInterval:
    def __init__(self, interval_s: float):
        if not interval_s > 0:
            raise ValueError(f"WallTimeInterval: {interval_s!r} must be positive")
        self.interval_s = float(interval_s)
        self._last = None

    def due(self, sim: "Simulation") -> bool:
        now = time.perf_counter()
        if self._last is None:
            self._last = now
        return now - self._last >= self.interval_s

    def next_time(self, t: float) -> float:
        return math.inf

    def fired(self, sim):
        self._last = time.perf_counter()


@dataclass
class Callback:
    """``func(sim)`` on ``schedule``; ``at_start``/``at_end``: also before the first and
    after the last step (once, even if the schedule is due then too)."""

    func: Callable
    schedule: object
    at_start: bool = False
    at_end: bool = False
    name: str = ""


# --------------------------------------------------------------------------- simulation
@dataclass
class Simulation:
    model: object
    end_time_s: float
    wall_time_limit_s: float | None = None
    max_retries: int = 0
    callbacks: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.end_time_s > 0:
            raise ValueError(f"end_time_s: {self.end_time_s!r} must be positive")
        self.next_dt_s = None          # the dt the next step will try (before landing on outputs)
        self.next_dt_limit = None      # what set it (DT_LIMITS)
        self.last_report = None
        self._loaded = False
        self.stop_reason = None
        self._stop = False
        self.wall_time_s = 0.0         # wall time spent in run() (this process)
        self._t_wall0 = None
        self.steps_taken = 0           # steps in this process
        self.retries_total = 0         # refused steps retried in memory (max_retries)
        self.dt_cap_s = None           # limit_dt: the step at most this ...
        self.dt_cap_until_s = None     # ... until the clock passes this

    # ---------------------------------------------------------------- callbacks
    def add_callback(self, name: str, func: Callable, schedule, at_start: bool = False, at_end: bool = False):
        self.callbacks[name] = Callback(func, schedule, at_start, at_end, name)
        return self.callbacks[name]

    def stop(self, reason: str = "stop requested"):
        self._stop = True
        self.stop_reason = reason

    @property
    def time_s(self) -> float:
        return self.model.time_s

    @property
    def elapsed_wall_s(self) -> float:
        if self._t_wall0 is None:
            return self.wall_time_s
        return time.perf_counter() - self._t_wall0

    def limit_dt(self, cap_s: float | None, until_s: float | None = None):
        """Hold every step at or below ``cap_s`` until the clock passes ``until_s`` (None: lift it)."""
        self.dt_cap_s = None if cap_s is None else float(cap_s)
        self.dt_cap_until_s = None if cap_s is None else float(until_s if until_s is not None else math.inf)

    def state(self) -> dict:
        """Simulation-level state for checkpoints (the model's clock is in ``model.state()``)."""
        st = {"sim/next_dt_s": float(self.next_dt_s if self.next_dt_s is not None else self.model.dt_s)}
        if self.next_dt_limit in DT_LIMITS:
            st["sim/next_dt_limit"] = DT_LIMITS.index(self.next_dt_limit)
        if self.dt_cap_s is not None:
            st["sim/dt_cap_s"] = self.dt_cap_s
            st["sim/dt_cap_until_s"] = self.dt_cap_until_s
        return st

    @property
    def resumed_start(self) -> bool:
        """True from ``load_state`` until the next step: the state is one a writer has
        already recorded (a checkpoint), so start-of-run samples must not be taken again."""
        return self._loaded and self.last_report is None

    def load_state(self, st: dict):
        self._loaded = True
        self.last_report = None
        if "sim/next_dt_s" in st:
            self.next_dt_s = float(st["sim/next_dt_s"])
        if "sim/next_dt_limit" in st:       # absent from a checkpoint of an earlier version
            self.next_dt_limit = DT_LIMITS[int(st["sim/next_dt_limit"])]
        if "sim/dt_cap_s" in st:
            self.limit_dt(float(st["sim/dt_cap_s"]), float(st["sim/dt_cap_until_s"]))

    # ---------------------------------------------------------------- stepping
    def _landing_dt(self, dt: float) -> tuple[float, float | None]:
        """Shorten dt so that the step ends on the next output time or the end time."""
        t = self.model.time_s
        targets = [self.end_time_s]
        for cb in self.callbacks.values():
            targets.append(cb.schedule.next_time(t))
        target = min(x for x in targets if x > t)
        remaining = target - t
        if remaining <= dt * (1 + 1e-9):
            return remaining, target
        if remaining < 1.5 * dt:  # avoid a sliver of a step before the target
            return 0.5 * remaining, None
        return dt, None

    def _step_once(self) -> None:
        m = self.model
        if self.next_dt_s is None:
            self.next_dt_s = m.dt_s
        want = self.next_dt_s
        limit = self.next_dt_limit or getattr(m, "dt_limit", "dt_initial")
        if self.dt_cap_s is not None:
            if m.time_s >= self.dt_cap_until_s:
                self.limit_dt(None)
            elif self.dt_cap_s < want:
                want, limit = self.dt_cap_s, "dt_cap"
        dt, target = self._landing_dt(want)
        if dt < want * (1 - 1e-9):       # shortened to land on a time (not the round-off of one)
            limit = "landing"
        attempt = 0
        snapshot = m.state() if self.max_retries > 0 else None
        t0, step0 = m.time_s, m.step_count + 1
        while True:
            report = m.step(dt)
            trip = _guard(m, report)
            if trip is None:
                break
            if attempt >= self.max_retries or snapshot is None:
                raise SimulationFailure(step0, t0, trip.what,
                                        {"dt_s": dt, "max_gas_speed_m_s": report.max_gas_speed_m_s,
                                         "max_parcel_speed_m_s": report.max_parcel_speed_m_s,
                                         "retries": attempt}, trip=trip, dt_s=dt)
            attempt += 1
            self.retries_total += 1
            m.load_state(snapshot)
            dt, target = 0.5 * dt, None
            limit = "guard_retry"
        if target is not None:
            m.time_s = target       # land exactly (no round-off drift on output times)
        report.dt_limit = limit             # what set this step's dt (DT_LIMITS)
        self.last_report = report
        if self.dt_cap_s is not None:
            m.dt_s = min(m.dt_s, dt)       # after a capped stretch dt grows back from the cap (x1.2 a step)
        self.next_dt_s = m.stable_dt(report)
        self.next_dt_limit = getattr(m, "dt_limit", None)
        self.steps_taken += 1

    def _fire(self, when: str):
        step = self.model.step_count
        for cb in list(self.callbacks.values()):
            if when == "end" and cb.at_end and getattr(cb, "_fired_at", None) == (step, self.steps_taken):
                continue  # already ran after this very step
            if (when == "start" and cb.at_start) or (when == "end" and cb.at_end) or \
                    (when == "step" and cb.schedule.due(self)):
                cb.func(self)
                cb.schedule.fired(self)
                cb._fired_at = (step, self.steps_taken)

    def run(self):
        """Advance to ``end_time_s`` (or a stop); returns ``self``. Raises SimulationFailure."""
        m = self.model
        if not getattr(m, "_initialized", True):
            m.initialize()
        self._t_wall0 = time.perf_counter()
        try:
            self._fire("start")
            while True:
                if m.time_s >= self.end_time_s * (1 - _EPS):
                    self.stop_reason = self.stop_reason or "end time"
                    break
                if self._stop:
                    break
                if self.wall_time_limit_s is not None and self.elapsed_wall_s >= self.wall_time_limit_s:
                    self.stop_reason = "wall-time limit"
                    break
                self._step_once()
                self._fire("step")
            self._fire("end")
        finally:
            self.wall_time_s = time.perf_counter() - self._t_wall0
            self._t_wall0 = None
        return self
