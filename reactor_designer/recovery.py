"""Bounded retries of a run that a guard stopped: back to the last good checkpoint, on with a
smaller time step.

When the solver refuses a step (``solver.guards``: a non-finite value, a parcel moving more
than a cell, overpacking) the ``Simulation`` raises ``SimulationFailure``. The run then goes
back to its last checkpoint (``DIR/checkpoint.h5``, written at the start of a run, at the
checkpoint interval and every 10 wall minutes, never after a refused step), so model, clock,
random state, ledgers and the rows of ``results.h5`` are those of that moment, and goes on
with every step held at half the refused step's dt until the clock has passed the refusal
by ``HOLD_STEPS`` such steps; then dt grows back (x1.2 a step) to what the flow allows.
A refusal inside that stretch is the same episode: the cap halves again from the step
refused then. After ``numerics.guard_retries`` retries in one episode (default 3), or when
the cap would fall below ``numerics.dt_min``, the run stops cleanly: the summary gets
``failure`` (step, time, kind, phase, field, cell, values, retries, the last good
checkpoint), which ``run --resume`` continues from.

A checkpoint is the state of a finished step, so going back to it repeats exactly what was
computed from it (the same steps, if the cap were not there). Each retry and the stop are
logged to ``DIR/run.log`` and printed, and the retries are listed in ``summary.json`` under
``guard_retries``. The wall time of the repeated stretch counts in ``wall_time_s``.

Per step this costs nothing: no state is copied in memory (a host copy of the state costs
about as much as a step of a small scene; ``Simulation(max_retries=...)`` does it for whoever
wants a step retried in place).
"""
from __future__ import annotations

import datetime
import json
import math
from pathlib import Path

__all__ = ["Recovery", "HOLD_STEPS", "RUN_LOG"]

HOLD_STEPS = 50          # the cap holds for this many capped steps past the refused one
RUN_LOG = "run.log"


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


class Recovery:
    """The retry decisions and the log of one run folder."""

    def __init__(self, out: Path, retries: int, dt_min_s: float, warn):
        self.out = Path(out)
        self.retries = int(retries)
        self.dt_min_s = float(dt_min_s)
        self.warn = warn
        self.in_episode = 0           # retries in the current episode
        self.events = []              # every retry: dicts for summary.json

    def log(self, line: str):
        with open(self.out / RUN_LOG, "a", encoding="utf-8") as fh:
            fh.write(f"{_now()} {line}\n")
        self.warn(line)

    def next_cap(self, exc, sim) -> tuple[float, float] | None:
        """(dt cap, until time) for a retry of the refusal ``exc``, or None when spent."""
        dt_fail = float(exc.dt_s if exc.dt_s is not None else sim.model.dt_s)
        same = sim.dt_cap_s is not None and exc.time_s < sim.dt_cap_until_s
        self.in_episode = self.in_episode + 1 if same else 1
        if self.in_episode > self.retries:
            self.stop_reason = (f"{self.retries} retries with smaller steps did not get past it" if self.retries
                                else "numerics.guard_retries is 0")
            return None
        cap = 0.5 * dt_fail
        if cap < self.dt_min_s:
            self.stop_reason = (f"a smaller step ({cap:.3g} s) would fall below numerics.dt_min "
                                f"({self.dt_min_s:.3g} s)")
            return None
        return cap, exc.time_s + dt_fail + HOLD_STEPS * cap

    def record_retry(self, exc, back_to_s: float, cap: float, until: float):
        d = exc.as_dict()
        ev = {"time_s": exc.time_s, "step": exc.step, "kind": d.get("kind"), "what": exc.what,
              "field": d.get("field"), "cell": d.get("cell"), "back_to_time_s": back_to_s,
              "dt_cap_s": cap, "cap_until_s": until, "retry_in_episode": self.in_episode}
        self.events.append(ev)
        self.log(f"guard: step {exc.step} at t = {exc.time_s:.6g} s refused: {exc.what}. "
                 f"Retry {self.in_episode}/{self.retries}: back to the checkpoint at t = {back_to_s:.6g} s, "
                 f"dt <= {cap:.3g} s until t = {until:.6g} s")

    def failure(self, exc, ck_path: Path) -> dict:
        """The ``failure`` entry of the summary for a refusal that ends the run."""
        f = exc.as_dict()
        # (the Simulation's own in-memory retries, none here, would read as a second count)
        f["values"] = {k: _jsonable(v) for k, v in f.get("values", {}).items() if k != "retries"}
        f["retries"] = self.in_episode - 1 if self.in_episode else 0
        f["stopped_because"] = getattr(self, "stop_reason", "no checkpoint to go back to")
        f["last_good_checkpoint"] = str(ck_path) if ck_path.exists() else None
        f["log"] = str(self.out / RUN_LOG)
        self.log(f"guard: step {exc.step} at t = {exc.time_s:.6g} s refused: {exc.what}; the run stops "
                 f"({f['stopped_because']}). Field {f.get('field')}, cell {f.get('cell')}, values "
                 f"{json.dumps(f['values'], default=str)}. Last good checkpoint: {f['last_good_checkpoint']}")
        return f


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return repr(v)
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v
