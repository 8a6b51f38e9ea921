"""Design numbers of the monitors: flux-plane mass flows, probe means, the start-up check.

* Flux planes: mass through each plane over the averaging window per second, up (towards
  +axis), down and net, the net's 95 % half-width by batch means on the per-row flows.
* Probes: each quantity's time mean over the window and its batch-means half-width.
* Start-up: MSER-5 (White, Simulation 69 (1997) 323; White, Cobb & Spratt, WSC 2000), the
  truncation point that minimises the marginal standard error of the mean of the remaining
  5-sample batch means, on the pressure drop, searched over the first half of the run. If it
  lies after the window's start, the pressure drop was still settling inside the window:
  the summary says so in ``warnings``.
"""
from __future__ import annotations

import numpy as np

from .design_sections import _f

__all__ = ["flux_planes", "probe_means", "mser5_truncation", "startup_check"]


def _half_width(x):
    from .design import batch_means_half_width
    return batch_means_half_width(x)


def flux_planes(f, meta, s, win, before, last) -> dict:
    """``{name: {up_kg_s, down_kg_s, net_kg_s, net_uncertainty_kg_s, axis, position_m}}``."""
    planes = meta.get("flux_planes") or []
    if not planes or "series/flux_plane_up_total_kg" not in f:
        return {}
    n = len(s["time_s"])
    up = f["series/flux_plane_up_total_kg"][:n]
    down = f["series/flux_plane_down_total_kg"][:n]
    t = s["time_s"]
    span = float(t[last] - t[before])
    out = {}
    idx = np.where(win)[0]
    for j, p in enumerate(planes):
        d_up, d_down = float(up[last, j] - up[before, j]), float(down[last, j] - down[before, j])
        rows = np.concatenate([[before], idx])
        dt = np.diff(t[rows])
        net_rows = np.diff(up[rows, j] - down[rows, j]) / np.where(dt > 0, dt, np.nan)
        out[p["name"]] = {"axis": p["axis"], "position_m": p["position_m"],
                          "up_kg_s": _f(d_up / span) if span > 0 else None,
                          "down_kg_s": _f(d_down / span) if span > 0 else None,
                          "net_kg_s": _f((d_up - d_down) / span) if span > 0 else None,
                          "net_uncertainty_kg_s": _half_width(net_rows)}
    return out


def probe_means(f, meta, t0: float) -> dict:
    """``{probe: {quantity: mean, quantity_uncertainty: half-width}}`` over rows after t0."""
    out = {}
    for p in meta.get("probes") or []:
        g = f.get(f"monitors/{p['name']}")
        if g is None:
            continue
        t = g["time_s"][...]
        n = len(t)
        sel = t > t0 + 1e-9 * max(1.0, t0)
        if not sel.any():
            sel = np.ones(n, dtype=bool)
        row = {"kind": p["kind"], "samples": int(sel.sum())}
        for q in p["quantities"]:
            v = g[q][:n][sel]
            if v.ndim == 1:
                row[q] = _f(np.mean(v)) if len(v) else None
                row[f"{q}_uncertainty"] = _half_width(v)
            else:
                row[q] = [_f(c) for c in v.mean(axis=0)] if len(v) else None
                row[f"{q}_uncertainty"] = [_half_width(v[:, a]) for a in range(v.shape[1])]
        out[p["name"]] = row
    return out


def mser5_truncation(x) -> int:
    """Index of the first sample kept by MSER-5 (0: no transient found).

    The series is cut into batches of 5; for each truncation d (in batches, over the first
    half) the statistic is var(remaining batch means) / (remaining count); the d minimising
    it is returned as a sample index."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    nb = len(x) // 5
    if nb < 4:
        return 0
    b = x[: nb * 5].reshape(nb, 5).mean(axis=1)
    best, best_d = np.inf, 0
    for d in range(nb // 2):
        rest = b[d:]
        stat = rest.var() / len(rest)
        if stat < best:
            best, best_d = stat, d
    return best_d * 5


def startup_check(t, x, window_start_s: float) -> dict:
    """The start-up rule's verdict on the pressure-drop series (see module docstring)."""
    k = mser5_truncation(x)
    end = float(t[k]) if len(t) else 0.0
    return {"rule": "MSER-5 (White 1997) on pressure_drop_Pa over the first half of the run",
            "transient_end_s": _f(end), "inside_window": bool(end > window_start_s + 1e-12)}
