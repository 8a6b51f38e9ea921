"""Wall time of each phase of a step, for benchmarks (``reactor-designer bench``).

Off by default: ``Model.phase_timer`` is None and a phase costs one test of it. When a
``PhaseTimer`` is set, each phase is bracketed by ``ti.sync()``, so that asynchronous GPU
launches are charged to the phase that issued them (CPU launches are synchronous); the
bench therefore times its headline figure without the timer and the shares in a pass of
their own.

Phases, in the order of a step (``solver.model``): ``deposit`` (parcels to the grid),
``gas_predictor`` (momentum with implicit drag), ``pressure_solve`` (pressure correction,
velocity and density update), ``stress`` (solid stress and face data), ``parcel_push``
(drag, damping, move, walls), ``collisions`` (DEM: the push with its sub-cycled collision
steps, gas forces included), ``packing_solve`` (predicted-state deposit and the implicit
packing solve), ``packing_correct`` (the parcels' packing correction), ``packing_project`` (the close-pack
projection of what the correction left overpacked), ``solids_flow`` (solids inlets,
withdrawals, cyclone return), ``effects``,
``sort`` (compaction and the counting sort), ``other`` (ledgers, dt).
"""
import time
from contextlib import contextmanager, nullcontext

import taichi as ti

PHASES = ("deposit", "gas_predictor", "pressure_solve", "stress", "parcel_push", "collisions", "packing_solve",
          "packing_correct", "packing_project", "solids_flow", "effects", "sort", "other")

_OFF = nullcontext()


def phase(timer, name: str):
    """``with phase(timer, name):`` times the block into ``timer`` (nothing when None)."""
    return _OFF if timer is None else timer.phase(name)


class PhaseTimer:
    def __init__(self):
        self.seconds = dict.fromkeys(PHASES, 0.0)
        self.total_s = 0.0

    @contextmanager
    def phase(self, name: str):
        if name not in self.seconds:
            raise ValueError(f"phase {name!r} is not one of {', '.join(PHASES)}")
        ti.sync()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            ti.sync()
            self.seconds[name] += time.perf_counter() - t0

    @contextmanager
    def step(self):
        """The whole step: what no phase claims is charged to ``other``."""
        ti.sync()
        t0 = time.perf_counter()
        before = sum(self.seconds.values())
        try:
            yield
        finally:
            ti.sync()
            dt = time.perf_counter() - t0
            self.total_s += dt
            self.seconds["other"] += max(dt - (sum(self.seconds.values()) - before), 0.0)

    def shares(self) -> dict:
        """Fraction of the timed wall time per phase (sums to 1)."""
        tot = sum(self.seconds.values())
        return {k: (v / tot if tot > 0 else 0.0) for k, v in self.seconds.items()}
