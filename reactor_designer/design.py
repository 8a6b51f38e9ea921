"""Design quantities of a run from its ``results.h5``: time averages, fluctuations and
batch-means uncertainty over the averaging window, mass balances, cost.

Everything here is recomputed from the file (``reactor-designer report DIR``), so the
summary of a run always equals what its results hold.
"""
from __future__ import annotations

import math

import numpy as np

from solver.simulation import DT_LIMITS

from . import design_gasifier, design_monitors, design_reactor, design_sections, design_vortex
from .results import open_results, read_meta, read_series

__all__ = ["batch_means_half_width", "dominant_frequency_Hz", "periodogram", "summarize", "aggregate_replicates", "HEADLINE"]

HEADLINE = ("pressure_drop_Pa", "pressure_drop_rows_Pa", "bed_height_m", "solids_inventory_kg")
N_BATCHES = 10


def _t95(dof: int) -> float:
    """Student's t 97.5 % quantile (the two-sided 95 % factor) for ``dof`` degrees of freedom.
    ``scipy.special.stdtrit`` is the same function as ``scipy.stats.t.ppf`` at a third of
    the import time (0.7 s against 2.1 s, paid by every run and report)."""
    from scipy.special import stdtrit
    return float(stdtrit(dof, 0.975))


def batch_means_half_width(x, n_batches: int = N_BATCHES) -> float | None:
    """95 % half-width of the mean of a correlated series by batch means (None if too short).

    The series is cut into ``n_batches`` equal consecutive batches (the earliest remainder
    dropped); half-width = t_{0.975, B-1} s_B / sqrt(B), s_B the std of the batch means.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    b = min(n_batches, len(x) // 2)
    if b < 2:
        return None
    m = (len(x) // b) * b
    means = x[len(x) - m:].reshape(b, -1).mean(axis=1)
    return float(_t95(b - 1) * means.std(ddof=1) / math.sqrt(b))


def periodogram(t, x):
    """(frequencies Hz, power) of a uniformly sampled series, detrended (mean and linear
    drift removed) and Hann-windowed; None with fewer than 8 finite samples."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    ok = np.isfinite(x)
    t, x = t[ok], x[ok]
    if len(x) < 8:
        return None
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        return None
    x = x - np.polyval(np.polyfit(t, x, 1), t)
    return np.fft.rfftfreq(len(x), dt), np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2


def dominant_frequency_Hz(t, x) -> float | None:
    """Frequency of the highest peak of a series' periodogram (Hz; None if too short).

    The series (uniform sample times ``t``) is detrended (its mean and linear drift removed)
    and Hann-windowed; the peak is refined by a parabola through the three highest bins of the
    log-spectrum, so a sine comes out within a fraction of the bin width 1/T. Bubbling-bed
    pressure fluctuations peak at about 1-5 Hz (the bubble eruption frequency); resolving f
    needs samples at least 2 f apart and a window of several periods."""
    ps = periodogram(t, x)
    if ps is None:
        return None
    freq, spec = ps
    spec = spec.copy()
    spec[0] = 0.0
    k = int(np.argmax(spec))
    if spec[k] <= 0:
        return None
    if 0 < k < len(spec) - 1 and spec[k - 1] > 0 and spec[k + 1] > 0:
        a, b, c = np.log(spec[k - 1]), np.log(spec[k]), np.log(spec[k + 1])
        shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        return float(freq[k] + shift * (freq[1] - freq[0]))
    return float(freq[k])


def model_has_flow(s: dict) -> bool:
    """Whether the run had solids inlets or outlets (its solids-in or cyclone ledgers moved)."""
    return any(k in s and np.nansum(s[k]) > 0 for k in ("solids_in_kg", "cyclone_loading_kg"))


def _f(x) -> float:
    return float(x)


def _balance(in_kg, out_kg, change_kg, inventory_kg) -> dict:
    denom = max(in_kg, inventory_kg)
    rel = (in_kg - out_kg - change_kg) / denom if denom > 0 else 0.0
    return {"in_kg": _f(in_kg), "out_kg": _f(out_kg), "change_kg": _f(change_kg), "relative_error": _f(rel)}


def _energy_balance(s: dict, before: int, last: int) -> dict:
    """Enthalpy flows over the window (W) and the balance's error relative to the throughput."""
    span = float(s["time_s"][last] - s["time_s"][before])
    e_in = float(s["energy_in_total_J"][last] - s["energy_in_total_J"][before])
    e_out = float(s["energy_out_total_J"][last] - s["energy_out_total_J"][before])
    change = float(s["energy_content_J"][last] - s["energy_content_J"][before])
    through = max(abs(e_in), abs(e_out))
    per = (lambda v: _f(v / span)) if span > 0 else (lambda v: None)  # noqa: E731
    return {"in_W": per(e_in), "out_W": per(e_out), "accumulation_W": per(change),
            "relative_error": _f((e_in - e_out - change) / through) if through > 0 else 0.0}


def _solids_forces(s: dict, win, meta: dict) -> dict | None:
    """Time-averaged vertical forces on the solids (N, upward positive) over the window.

    A bed in a steady state is held by the gas (drag and pressure gradient: the pressure drop
    times the area), the walls (bounces off the distributor and the side walls, and the
    packing stops' reactions handed on to them) and the solid stress (the packing
    correction's velocity changes with their reactions): ``weight = gas + wall + stress``.
    Contacts are internal forces, so ``stress`` is round-off unless a periodic grid line of
    stopped solids cannot take its own reaction."""
    if "solids_wall_force_N" not in s or not np.isfinite(s["solids_wall_force_N"][win]).all():
        return None
    g = float(meta.get("gravity_m_s2", 9.80665))
    rho_p = float(meta.get("solids_density_kg_m3", 0.0))
    rho_g = float(meta.get("gas_density_kg_m3", 0.0))
    buoy = 1.0 - rho_g / rho_p if rho_p > 0 else 1.0
    weight = float(np.mean(s["solids_inventory_kg"][win])) * g * buoy
    wall = float(np.mean(s["solids_wall_force_N"][win]))
    stress = float(np.mean(s["solids_stress_force_N"][win]))
    return {"buoyant_weight": _f(weight), "wall": _f(wall), "stress": _f(stress), "gas": _f(weight - wall - stress)}


def time_step(s: dict, win, t_from_s: float) -> dict:
    """The window's time steps: ``mean_dt_s`` (its simulated time over its steps), and what
    set them, ``limits``: each limit's share of the window's simulated time
    (``solver.simulation.DT_LIMITS``: ``gas_cfl``, ``parcel_travel``, ``dt_max``, ``growth``
    for a ramp, ``landing`` on output times, ...), largest first; ``limited_by`` the largest.
    The window's rows count the steps since the row before them, from ``t_from_s``. A file
    of an earlier version, without the columns, gives the mean alone."""
    steps = float(np.sum(s["steps"][win]))
    span = float(s["time_s"][win][-1]) - t_from_s
    out = {"mean_dt_s": _f(span / steps) if steps > 0 else None}
    shares = {}
    for k in DT_LIMITS:
        col = s.get(f"dt_by_{k}_s")
        if col is not None and np.isfinite(col[win]).any():
            shares[k] = float(np.nansum(col[win]))
    total = sum(shares.values())
    if total > 0:
        out["limits"] = {k: _f(v / total) for k, v in sorted(shares.items(), key=lambda kv: -kv[1]) if v > 0}
        out["limited_by"] = next(iter(out["limits"]))
    return out


def summarize(results_path, run_meta: dict | None = None) -> dict:
    """The summary (contract keys for cold flow) from ``results.h5`` and the run's metadata."""
    run_meta = dict(run_meta or {})
    with open_results(results_path) as f:
        meta = read_meta(f)
        s = read_series(f)
    t = s["time_s"]
    if len(t) == 0:
        raise RuntimeError(f"{results_path}: no samples yet")
    t0 = float(meta["window_start_s"])
    win = t > t0 + 1e-9 * max(1.0, t0)
    if not win.any():      # interrupted before the window: everything after the start
        win = t > 0
        t0 = 0.0
    if not win.any():
        win = np.ones_like(t, dtype=bool)
    idx = np.where(win)[0]
    before = max(idx[0] - 1, 0)
    rho_p = float(meta.get("solids_density_kg_m3", 0.0))
    out = {"plant": run_meta.get("plant", meta.get("plant")), "provenance": run_meta.get("provenance", {})}
    out["simulated_time_s"] = _f(t[-1])
    out["averaging_window_s"] = [_f(t0), _f(t[-1])]
    out["averaging_window_rule"] = meta.get("averaging_rule", "plant")
    last = len(t) - 1
    wall = _f(s["wall_time_s"][last])
    psteps = _f(s["parcel_steps"][last])
    out["wall_time_s"] = wall
    out["steps"] = int(s["step"][last])
    out["n_parcels"] = int(s["n_parcels"][last])
    out["ns_per_parcel_step"] = _f(wall * 1e9 / psteps) if psteps > 0 else None
    out["time_step"] = time_step(s, win, float(t[idx[0] - 1]) if idx[0] > 0 else 0.0)
    for q in HEADLINE:
        out[q] = _f(np.mean(s[q][win]))
    out["bed_height_method"] = ("solids fraction: the height where the layer-mean solids fraction falls below half "
                                "its dense-bed value (the mean of the layers holding the lowest half of the solids)")
    out["pressure_drop_std_Pa"] = _f(np.std(s["pressure_drop_Pa"][win], ddof=1)) if win.sum() > 1 else 0.0
    out["pressure_drop_dominant_frequency_Hz"] = dominant_frequency_Hz(t[win], s["pressure_drop_Pa"][win])
    with open_results(results_path) as f:
        axial = f["series/axial_solids_fraction"]
        axial.refresh()
        prof = axial[: len(t)][win].mean(axis=0)
        z = f["grid/z_m"][...]
        temps = design_reactor.profile_means(f, win)
        flue = design_reactor.flue_gas(f, meta, before, len(t) - 1)
        flue_unc = flue.pop("_uncertainty", {})
        out.update(flue)
        product = design_gasifier.product_gas(f, meta, s, before, len(t) - 1)
        flue_unc.update(product.pop("_uncertainty", {}))
        out.update(product)
        flux = design_monitors.flux_planes(f, meta, s, win, before, last)
        probes = design_monitors.probe_means(f, meta, t0)
        z_lo = float(f["grid/origin"][2])
        z_hi = z_lo + float(f["grid/shape"][2]) * float(f["grid/cell_size"][2])
        heights = meta.get("cross_section_heights_m") or design_sections.default_heights(z_lo, z_hi, out["bed_height_m"])
        out["cross_sections"] = design_sections.cross_sections(f, heights)
        vortex = design_vortex.vortex(f, meta, s, t0, before, last)
    if vortex:
        out["vortex"] = vortex
    if flux:
        out["flux_planes"] = flux
    if probes:
        out["probes"] = probes
    out["startup"] = design_monitors.startup_check(t, s["pressure_drop_Pa"], t0)
    out["warnings"] = []
    if out["startup"]["inside_window"]:
        out["warnings"].append(
            f"the pressure drop was still settling inside the averaging window: MSER-5 puts the end of the "
            f"start-up transient at {out['startup']['transient_end_s']:.4g} s, after the window's start at "
            f"{t0:.4g} s (set numerics.averaging_start later, or run longer)")
    out["axial_profile"] = [{"z_m": _f(zk), "solids_fraction": _f(ek), "bulk_density_kg_m3": _f(ek * rho_p)}
                            for zk, ek in zip(z, prof)]
    if temps:
        for k, row in enumerate(out["axial_profile"]):
            row["gas_temperature_K"] = design_reactor._f(temps["axial_gas_temperature_K"][k])
            row["solids_temperature_K"] = design_reactor._f(temps["axial_solids_temperature_K"][k])
    inv = s["solids_inventory_kg"]
    # mass reactions moved from the parcels to the gas (burnt coke): out of the solids, into the gas
    to_gas = float(np.sum(s["solids_to_gas_kg"][win])) if "solids_to_gas_kg" in s else 0.0
    to_gas = to_gas if np.isfinite(to_gas) else 0.0
    out["mass_balance"] = {
        "solids": _balance(float(np.sum(s["solids_in_kg"][win])) if "solids_in_kg" in s else 0.0,
                           np.sum(s["solids_out_kg"][win]) + to_gas, inv[last] - inv[before], inv[before]),
        "gas": _balance(np.sum(s["gas_in_kg"][win]) + to_gas, np.sum(s["gas_out_kg"][win]),
                        np.sum(s["gas_accumulation_kg"][win]) + to_gas, np.mean(s["gas_mass_kg"][win])),
    }
    if to_gas:
        out["solids_to_gas_kg_s"] = _f(to_gas / float(t[last] - t[before])) if t[last] > t[before] else None
    span = float(t[last] - t[before])
    if "cyclone_loading_kg" in s and span > 0:
        # solids the gas carried out (the cyclones' loading), returned or not
        out["cyclone_loading_kg_s"] = _f(float(np.sum(s["cyclone_loading_kg"][win])) / span)
    if span > 0:
        # entrainment: what the gas carried out of the vessel (with solids flow, the cyclones'
        # loading, returned or not; else everything that left, all of it through gas outlets)
        flow = meta["solids_flow"] if "solids_flow" in meta else model_has_flow(s)
        key = "cyclone_loading_kg" if flow else "solids_out_kg"
        out["entrainment_kg_s"] = _f(float(np.sum(s[key][win])) / span)
    if "solids_in_kg" in s and span > 0:
        out["solids_feed_kg_s"] = feed = _f(float(np.sum(s["solids_in_kg"][win])) / span)
        # mean residence time of the solids fed: inventory over throughput
        out["solids_residence_time_s"] = _f(float(np.mean(inv[win])) / feed) if feed > 0 else None
    if "energy_content_J" in s and np.isfinite(s["energy_content_J"][last]):
        out["energy_balance"] = _energy_balance(s, before, last)
        out["gas_temperature_K"] = _f(np.mean(s["gas_temperature_K"][win]))
        out["solids_temperature_K"] = _f(np.mean(s["solids_temperature_K"][win]))
        if temps:
            out.update(design_reactor.temperatures(z, prof, temps["axial_gas_temperature_K"],
                                                   temps["axial_solids_temperature_K"], out["bed_height_m"]))
    out.update(design_reactor.carbon_on_catalyst(s, win, before, last))
    if "product_gas_dry_n2_free_mole_fractions" in out and out.get("dense_bed_temperature_K") is not None:
        out["bed_temperature_K"] = out["dense_bed_temperature_K"]
    for el in ("C", "H", "O", "N"):
        key = f"element_{el}_content_kg"
        if key in s and np.isfinite(s[key][last]):
            d_in = s[f"element_{el}_in_total_kg"][last] - s[f"element_{el}_in_total_kg"][before]
            d_out = s[f"element_{el}_out_total_kg"][last] - s[f"element_{el}_out_total_kg"][before]
            out["mass_balance"][el] = _balance(d_in, d_out, s[key][last] - s[key][before], s[key][before])
    out["solids_vertical_forces_N"] = _solids_forces(s, win, meta)
    unc = {q: batch_means_half_width(s[q][win]) for q in HEADLINE}
    for q in ("gas_temperature_K", "solids_temperature_K"):
        if q in out:
            unc[q] = batch_means_half_width(s[q][win])
    unc.update(flue_unc)       # per species, batch means of the batches' outflow composition
    unc["method"] = f"batch means ({N_BATCHES} batches), 95 % half-width of the time average"
    out["uncertainty"] = unc
    out["pressure_unconverged_steps"] = int(np.sum(s["pressure_unconverged_steps"]))
    out["effects"] = list(meta.get("effects", []))
    out["solids_model"] = meta.get("solids_model")
    out["drag_model"] = meta.get("drag_model")
    if run_meta.get("guard_retries"):
        out["guard_retries"] = run_meta["guard_retries"]
    if run_meta.get("failure"):
        out["failure"] = run_meta["failure"]
    if run_meta.get("interrupted"):
        out["interrupted"] = True
    if run_meta.get("forecast"):            # run --forecast: estimate's forecast against the run
        out.update(run_meta["forecast"])
    support = run_meta.get("bed_support")   # the drag law's support of the bed (reactor_designer.bed_support)
    if support:
        out["bed_support"] = support
        if support.get("verdict") == "over-supported":
            out.setdefault("warnings", []).append(support["description"])
    return out


def _mean_nested(objs):
    """The element-wise mean of numbers in equally shaped dicts/lists (other values: the first's)."""
    first = objs[0]
    if isinstance(first, dict) and all(isinstance(o, dict) and o.keys() == first.keys() for o in objs):
        return {k: _mean_nested([o[k] for o in objs]) for k in first}
    if isinstance(first, list) and all(isinstance(o, list) and len(o) == len(first) for o in objs):
        return [_mean_nested([o[k] for o in objs]) for k in range(len(first))]
    if isinstance(first, float) and all(isinstance(o, (int, float)) and not isinstance(o, bool) for o in objs):
        return _f(np.mean(objs))
    return first


def aggregate_replicates(summaries: list[dict], seeds: list[int]) -> dict:
    """One summary for replicate runs: headline numbers averaged over seeds, with the 95 %
    half-width across seeds (t-distribution) in ``uncertainty.replicates``."""
    base = dict(summaries[0])
    n = len(summaries)
    rep = {}
    for q in HEADLINE + ("pressure_drop_std_Pa",):
        vals = np.array([sm[q] for sm in summaries], dtype=float)
        base[q] = _f(vals.mean())
        rep[q] = _f(_t95(n - 1) * vals.std(ddof=1) / math.sqrt(n)) if n > 1 else None
    prof = np.mean([[p["solids_fraction"] for p in sm["axial_profile"]] for sm in summaries], axis=0)
    rho = [p["bulk_density_kg_m3"] / p["solids_fraction"] if p["solids_fraction"] else 0.0
           for p in summaries[0]["axial_profile"]]
    base["axial_profile"] = [{"z_m": p["z_m"], "solids_fraction": _f(e), "bulk_density_kg_m3": _f(e * r)}
                             for p, e, r in zip(summaries[0]["axial_profile"], prof, rho)]
    for key in ("gas_temperature_K", "solids_temperature_K"):      # scenes with heat
        if key in summaries[0]["axial_profile"][0]:
            vals = np.array([[np.nan if p[key] is None else p[key] for p in sm["axial_profile"]] for sm in summaries])
            count = np.isfinite(vals).sum(axis=0)
            mean = np.where(count > 0, np.nansum(vals, axis=0) / np.maximum(count, 1), np.nan)
            for row, v in zip(base["axial_profile"], mean):
                row[key] = _f(v) if np.isfinite(v) else None
    for key in ("flux_planes", "probes", "cross_sections"):     # monitors: the means over the seeds
        if all(key in sm for sm in summaries):
            base[key] = _mean_nested([sm[key] for sm in summaries])
    forces = [sm.get("solids_vertical_forces_N") for sm in summaries]
    if all(forces):
        base["solids_vertical_forces_N"] = {k: _f(np.mean([fc[k] for fc in forces])) for k in forces[0]}
    steps = [sm.get("time_step") or {} for sm in summaries]       # the seeds' means
    if all(ts.get("mean_dt_s") for ts in steps):
        base["time_step"] = {"mean_dt_s": _f(np.mean([ts["mean_dt_s"] for ts in steps]))}
        if all(ts.get("limits") for ts in steps):
            shares = {k: float(np.mean([ts["limits"].get(k, 0.0) for ts in steps]))
                      for k in DT_LIMITS if any(k in ts["limits"] for ts in steps)}
            base["time_step"]["limits"] = {k: _f(v) for k, v in sorted(shares.items(), key=lambda kv: -kv[1])}
            base["time_step"]["limited_by"] = next(iter(base["time_step"]["limits"]))
    base["wall_time_s"] = _f(sum(sm["wall_time_s"] for sm in summaries))
    base["steps"] = int(sum(sm["steps"] for sm in summaries))
    unc = {q: summaries[0]["uncertainty"].get(q) for q in HEADLINE}
    unc["method"] = summaries[0]["uncertainty"].get("method")
    unc["replicates"] = rep
    base["uncertainty"] = unc
    base["replicates"] = {"seeds": list(seeds), "dirs": [f"replicate_{k}" for k in range(n)]}
    fails = [sm.get("failure") for sm in summaries if sm.get("failure")]
    if fails:
        base["failure"] = fails[0]
    return base
