"""Probes of ``monitors.probes``: the cells each reads, its values, its rows in ``results.h5``.

A probe reads the gas cell holding its point, or the mean over the gas cells whose
centres lie on its plane's layer of cells (the layer holding ``position``) or inside its
box. Values per quantity: ``solids_fraction`` (-), ``bulk_density`` (kg/m^3, solids
fraction times the material density), ``pressure`` (Pa, absolute), ``gas_velocity`` (m/s,
three components at cell centres), ``gas_temperature`` (K, with ``heat_transfer``).

In ``results.h5``: ``/monitors/<probe>/time_s`` (N,) and ``/monitors/<probe>/<quantity>``
(N,) or (N, 3), one row per ``interval``; the probe's kind, cells and units in the meta.
"""
from __future__ import annotations

import numpy as np

from .schema_monitors import AXES, PROBE_QUANTITIES

__all__ = ["ProbeSet", "ProbeError", "resolve_probes"]

_CHUNK = 256


class ProbeError(ValueError):
    """A probe that reads no gas cell (one line naming the field)."""


def _cell_centres(grid):
    return [grid.origin[a] + (np.arange(grid.shape[a]) + 0.5) * grid.cell_size[a] for a in range(3)]


def _mask(probe, grid, fluid) -> np.ndarray:
    c = _cell_centres(grid)
    m = np.zeros(fluid.shape, dtype=bool)
    if probe.kind == "point":
        idx = tuple(int(np.clip(np.floor((probe.at[a] - grid.origin[a]) / grid.cell_size[a]), 0, grid.shape[a] - 1))
                    for a in range(3))
        m[idx] = True
    elif probe.kind == "plane":
        a = AXES[probe.axis]
        k = int(np.clip(np.floor((probe.position - grid.origin[a]) / grid.cell_size[a]), 0, grid.shape[a] - 1))
        sl = [slice(None)] * 3
        sl[a] = k
        m[tuple(sl)] = True
    else:
        inside = [(c[a] >= probe.lower[a]) & (c[a] <= probe.upper[a]) for a in range(3)]
        m = inside[0][:, None, None] & inside[1][None, :, None] & inside[2][None, None, :]
    return m & fluid


def resolve_probes(monitors, grid, fluid, default_interval_s: float):
    """``[(probe, cell mask, interval_s)]``; raises ProbeError for a probe on no gas cell."""
    out = []
    for pr in monitors.probes:
        m = _mask(pr, grid, fluid)
        if not m.any():
            what = {"point": "at", "plane": "position", "volume": "lower"}[pr.kind]
            raise ProbeError(f"monitors.probes.{pr.name}.{what}: reads no gas cell (a solid wall or "
                             f"internal there, or a box smaller than a cell between cell centres)")
        out.append((pr, m, float(pr.interval) if pr.interval is not None else float(default_interval_s)))
    return out


class ProbeSet:
    """The rows of every probe: sampled by callbacks, buffered, appended on flush."""

    def __init__(self, resolved, rho_p: float):
        self.items = resolved
        self.rho_p = float(rho_p)
        self.rows = {pr.name: 0 for pr, _, _ in resolved}
        self._buffer = {pr.name: [] for pr, _, _ in resolved}

    def meta(self) -> list[dict]:
        return [{"name": pr.name, "kind": pr.kind, "interval_s": iv, "cells": int(m.sum()),
                 "quantities": {q: PROBE_QUANTITIES[q][0] for q in pr.quantities}} for pr, m, iv in self.items]

    # ------------------------------------------------------------------ file
    def create_layout(self, f):
        for pr, _, _ in self.items:
            g = f"monitors/{pr.name}"
            f.create_dataset(f"{g}/time_s", shape=(0,), maxshape=(None,), chunks=(_CHUNK,), dtype="f8")
            for q in pr.quantities:
                n = PROBE_QUANTITIES[q][2]
                shape, maxshape, chunks = ((0,), (None,), (_CHUNK,)) if n == 1 else ((0, n), (None, n), (_CHUNK, n))
                f.create_dataset(f"{g}/{q}", shape=shape, maxshape=maxshape, chunks=chunks, dtype="f8")

    def copy_rows(self, old, new):
        """A resumed run: the rows up to the checkpoint from the old file."""
        for pr, _, _ in self.items:
            n = self.rows[pr.name]
            for q in ("time_s", *pr.quantities):
                key = f"monitors/{pr.name}/{q}"
                data = old[key][:n] if key in old else np.full((n,) + new[key].shape[1:], np.nan)
                if len(data) < n:
                    raise RuntimeError(f"{key} holds {len(data)} rows, the checkpoint {n}")
                ds = new[key]
                ds.resize((n,) + ds.shape[1:])
                ds[...] = data

    def flush(self, f):
        for pr, _, _ in self.items:
            rows = self._buffer[pr.name]
            if not rows:
                continue
            n0 = self.rows[pr.name]
            n1 = n0 + len(rows)
            for q in ("time_s", *pr.quantities):
                ds = f[f"monitors/{pr.name}/{q}"]
                ds.resize((n1,) + ds.shape[1:])
                ds[n0:n1] = np.array([r[q] for r in rows])
            self.rows[pr.name] = n1
            self._buffer[pr.name] = []

    # ------------------------------------------------------------------ sampling
    def sampler(self, k: int, heat=None):
        """The callback of probe k: one row of its quantities at the model's time."""
        pr, mask, _ = self.items[k]

        def sample(sim):
            m = sim.model
            if sim.resumed_start:
                return                  # a resumed run's start: that row is in the file
            row = {"time_s": m.time_s}
            for q in pr.quantities:
                row[q] = self._value(m, q, mask, heat)
            self._buffer[pr.name].append(row)
        return sample

    def _value(self, m, q, mask, heat):
        if q in ("solids_fraction", "bulk_density"):
            v = float(m.solids_fraction()[mask].mean())
            return v * self.rho_p if q == "bulk_density" else v
        if q == "pressure":
            return float(m.gas.p.to_numpy()[mask].mean())
        if q == "gas_velocity":
            from .results import cell_centre_velocity
            centre = cell_centre_velocity(m.gas)
            return [float(centre[..., a][mask].mean()) for a in range(3)]
        if q == "gas_temperature":
            return float(heat.gas_temperature()[mask].mean())
        raise KeyError(q)

    def drop_buffer(self):
        """Forget the rows sampled since the last flush (a run going back to its checkpoint)."""
        self._buffer = {k: [] for k in self._buffer}

    # ------------------------------------------------------------------ checkpoint state
    def state(self) -> dict:
        return {f"writer/probe_rows/{k}": np.int64(v) for k, v in self.rows.items()}

    def load_state(self, st: dict):
        self.rows = {k: int(st.get(f"writer/probe_rows/{k}", 0)) for k in self.rows}
