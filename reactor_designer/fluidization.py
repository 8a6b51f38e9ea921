"""Fluidization curve (physics.md 6d): the bed's pressure drop against superficial velocity
from packed to bubbling, and u_mf where its fixed-bed and fluidized branches meet.

One run makes the whole curve. The gas inlet follows a schedule of steps (``schedule_mode:
steps``): each velocity is held for ``hold_s``, so every point starts from the bed the one
before left (the first from the settled, packed bed; no refilling or resettling between
points), and the run is kept, resumed and reported like any other (``study.run_case``).
Each point's pressure drop is the mean of ``series/pressure_drop_Pa`` over the last
``1 - SETTLE_FRACTION`` of its hold, with its batch-means 95 % half-width
(``design.batch_means_half_width``).

Beside the points: the bed's weight per area; the Ergun line (``fluids.packed_bed.Ergun``
with the effective diameter phi d_32, the Sauter mean of the size distribution times the
sphericity, at the packed bed's own voidage, measured in the first point's window, and its
height); u_mf of Ergun balanced against the weight; u_mf of Wen & Yu (1966).

u_mf of the run: the points (by velocity) are split into a fixed-bed branch, fitted as a
multiple ``c`` of the Ergun line, and a fluidized branch, fitted as a constant plateau; the
split with the least squared residual wins, and u_mf is where ``c`` times Ergun reaches the
plateau. Its 95 % half-width propagates the half-widths of ``c`` and of the plateau.
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

__all__ = ["FluidizationError", "wen_yu_u_mf", "ergun_gradient_coefficients", "ergun_u_mf", "sauter_diameter",
           "default_velocities", "curve_overrides", "plateaus", "fit_u_mf", "fluidization_curve", "SETTLE_FRACTION"]

SETTLE_FRACTION = 0.5       # the first half of each hold lets the bed settle to the new velocity
DEFAULT_HOLD_S = 2.0
#: multiples of Ergun's u_mf (at close pack) for the default velocities: three packed, three bubbling
DEFAULT_MULTIPLES = (0.25, 0.5, 0.75, 1.5, 2.0, 3.0)
GRAVITY = 9.80665
META = "fluidization_meta.json"
RUN = "run"


class FluidizationError(ValueError):
    """A fluidization curve that cannot be made: the message names the field and the value."""


# --------------------------------------------------------------------------- correlations
def wen_yu_u_mf(d_m: float, rho_p: float, rho_g: float, mu: float, g: float = GRAVITY) -> float:
    """Minimum fluidization velocity (m/s) of Wen & Yu, "A generalized method for predicting
    the minimum fluidization velocity", AIChE J. 12 (1966) 610-612:
    Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7, Ar = d^3 rho_g (rho_p - rho_g) g / mu^2,
    u_mf = Re_mf mu / (rho_g d).

    Validity: their 284 points, Re_mf from 0.001 to 4000, spheres to irregular particles;
    the constants carry the authors' approximations 1/(phi eps_mf^3) ~ 14 and
    (1 - eps_mf)/(phi^2 eps_mf^3) ~ 11, so neither sphericity nor voidage enters (about
    +-34 % on their data). ``d_m`` a mean diameter (the Sauter mean for a distribution).

    >>> round(wen_yu_u_mf(84.06e-6, 3387.0, 1.204, 1.81e-5), 4)    # physics.md 6d: about 0.008
    0.0078
    """
    ar = d_m ** 3 * rho_g * (rho_p - rho_g) * g / mu ** 2
    re = math.sqrt(33.7 ** 2 + 0.0408 * ar) - 33.7
    return re * mu / (rho_g * d_m)


def ergun_gradient_coefficients(d_eff: float, voidage: float, rho_g: float, mu: float) -> tuple[float, float]:
    """(A, B) of Ergun's packed-bed pressure gradient dp/L = A U + B U^2 (Pa/m, U superficial
    m/s): A = 150 mu (1 - eps)^2 / (eps^3 d^2), B = 1.75 rho (1 - eps) / (eps^3 d), with
    d = phi d_p (Ergun, Chem. Eng. Prog. 48 (1952) 89-94; fluids.packed_bed.Ergun is the same
    law). Validity: packed beds of granular solids, voidage about 0.35-0.7, any Reynolds
    number of the bed (the two terms are its viscous and inertial limits)."""
    e = float(voidage)
    return 150.0 * mu * (1 - e) ** 2 / (e ** 3 * d_eff ** 2), 1.75 * rho_g * (1 - e) / (e ** 3 * d_eff)


def ergun_u_mf(d_eff: float, voidage: float, rho_g: float, mu: float, rho_p: float, g: float = GRAVITY) -> float:
    """Superficial velocity (m/s) at which Ergun's pressure gradient equals the buoyant
    weight of the bed per volume, (1 - eps)(rho_p - rho_g) g: the root of B U^2 + A U = W'.

    >>> round(ergun_u_mf(0.679 * 84.06e-6, 0.63, 1.204, 1.81e-5, 3387.0), 4)   # 6d: about 0.027
    0.0268
    """
    a, b = ergun_gradient_coefficients(d_eff, voidage, rho_g, mu)
    w = (1 - voidage) * (rho_p - rho_g) * g
    return (-a + math.sqrt(a * a + 4 * b * w)) / (2 * b)


def ergun_pressure_drop(u, d_eff: float, voidage: float, rho_g: float, mu: float, height_m: float):
    """Ergun's pressure drop (Pa) over a packed bed of ``height_m`` at superficial ``u``
    (``fluids.packed_bed.Ergun``, diameter phi d_p)."""
    from fluids.packed_bed import Ergun
    return np.array([Ergun(dp=d_eff, voidage=voidage, vs=float(x), rho=rho_g, mu=mu, L=height_m) if x > 0 else 0.0
                     for x in np.atleast_1d(u)])


def sauter_diameter(diameters_m, mass_fractions) -> float:
    """d_32 = 1 / sum(w_i / d_i) of a distribution by mass: the diameter of the same specific
    surface, the one Ergun's and Wen-Yu's terms scale with."""
    d = np.asarray(diameters_m, dtype=float)
    w = np.asarray(mass_fractions, dtype=float)
    return float(w.sum() / np.sum(w / d))


# --------------------------------------------------------------------------- the plant
def bed_facts(plant, inlet_name: str | None = None) -> dict:
    """What the curve needs of a plant: its fluidizing inlet (given by superficial velocity),
    its flow area, the gas (density at the bed's pressure and temperature, viscosity), the
    bed material (density, d_32, sphericity) and close pack."""
    from . import build, properties
    inlets = [g for g in plant.gas_inlets if g.enabled]
    if inlet_name is not None:
        named = [g for g in inlets if g.name == inlet_name]
        if not named:
            raise FluidizationError(f"--inlet: {inlet_name!r} names no enabled gas inlet "
                                    f"(have: {', '.join(g.name for g in inlets) or 'none'})")
        inlet = named[0]
    else:
        given = [g for g in inlets if g.superficial_velocity is not None]
        if len(given) != 1:
            raise FluidizationError("gas_inlets: the curve varies one inlet given by superficial_velocity; "
                                    f"found {len(given)} such inlets ({', '.join(g.name for g in given) or 'none'}): "
                                    "name it with --inlet")
        inlet = given[0]
    if inlet.superficial_velocity is None:
        raise FluidizationError(f"gas_inlets.{inlet.name}: give it by superficial_velocity for a fluidization curve "
                                "(the velocity over the bed's cross-section)")
    if plant.initial_bed is None:
        raise FluidizationError("initial_bed: a fluidization curve needs a bed (none is given)")
    scene = build.build_scene(plant)
    mat = next(m for m in scene.materials if m.name == plant.initial_bed.material) \
        if plant.initial_bed.material else scene.materials[0]
    gas = scene.gas
    rho_g = gas.density_kg_m3
    Y = properties.mass_fractions_of(inlet)
    rho_in = properties.density(Y, inlet.temperature, build.inlet_pressure(plant, inlet))
    area = build.gas_inlet_mass_flow(plant, inlet) / (rho_in * inlet.superficial_velocity)
    d32 = sauter_diameter(mat.diameters_m, mat.mass_fractions)
    eps_cp = float(scene.physics.mppic.eps_cp)
    return {"inlet": inlet.name, "area_m2": float(area), "inlet_density_kg_m3": float(rho_in),
            "gas_density_kg_m3": float(rho_g), "viscosity_Pa_s": float(gas.viscosity_Pa_s),
            "material": mat.name, "solids_density_kg_m3": float(mat.density_kg_m3), "sauter_diameter_m": d32,
            "sphericity": float(mat.sphericity), "effective_diameter_m": d32 * float(mat.sphericity),
            "close_pack": eps_cp, "gravity_m_s2": float(-scene.physics.gravity[2]),
            "output_interval_s": float(plant.numerics.output_interval)}


def default_velocities(facts: dict) -> list[float]:
    """``DEFAULT_MULTIPLES`` of Ergun's u_mf at close pack (m/s)."""
    u = ergun_u_mf(facts["effective_diameter_m"], 1 - facts["close_pack"], facts["gas_density_kg_m3"],
                   facts["viscosity_Pa_s"], facts["solids_density_kg_m3"], facts["gravity_m_s2"])
    return [float(f"{k * u:.4g}") for k in DEFAULT_MULTIPLES]


def check_velocities(velocities, hold_s) -> tuple[list[float], float]:
    v = [float(x) for x in velocities]
    if len(v) < 3:
        raise FluidizationError(f"--velocities: {len(v)} given; at least 3 are needed (packed and fluidized points)")
    if not all(math.isfinite(x) and x > 0 for x in v):
        raise FluidizationError(f"--velocities: {v} must all be positive superficial velocities")
    if any(b <= a for a, b in zip(v, v[1:])):
        raise FluidizationError(f"--velocities: {v} must increase (the curve goes from packed to bubbling)")
    if not (math.isfinite(float(hold_s)) and float(hold_s) > 0):
        raise FluidizationError(f"--hold: {hold_s!r} must be a positive time")
    return v, float(hold_s)


def curve_overrides(facts: dict, velocities, hold_s: float) -> dict:
    """The plant overrides of the curve's run: the inlet's steps (mass flow rho_in U A from
    each point's time on), the end time, the averaging window (the last point's settled
    part, for the run's own summary) and an output interval of at most a tenth of a hold."""
    name = facts["inlet"]
    flux = facts["inlet_density_kg_m3"] * facts["area_m2"]
    sched = [{"time": f"{k * hold_s:.10g} s", "mass_flow": f"{flux * u:.10g} kg/s"} for k, u in enumerate(velocities)]
    n = len(velocities)
    out = {f"gas_inlets.{name}.superficial_velocity": f"{velocities[0]:.10g} m/s",
           f"gas_inlets.{name}.schedule": sched, f"gas_inlets.{name}.schedule_mode": "steps",
           "numerics.end_time": f"{n * hold_s:.10g} s",
           "numerics.averaging_start": f"{(n - 1 + SETTLE_FRACTION) * hold_s:.10g} s"}
    if facts["output_interval_s"] > hold_s / 10:
        out["numerics.output_interval"] = f"{hold_s / 10:.10g} s"
    return out


# --------------------------------------------------------------------------- the points
def _bed_voidage(z, es_rows, height, dz) -> float:
    """Voidage inside the bed: 1 - the layer-mean solids fraction of the layers more than a
    layer from the distributor and from the surface, averaged over the rows."""
    es = np.nanmean(np.asarray(es_rows, dtype=float), axis=0)
    inner = (z > z[0] + dz) & (z < height - dz)
    if not inner.any():
        inner = z < height
    return float(1.0 - np.mean(es[inner]))


def plateaus(results_path, velocities, hold_s: float, settle: float = SETTLE_FRACTION) -> list[dict]:
    """One row per point: its velocity and the means (with the pressure drop's batch-means
    half-width) over the settled part of its hold."""
    from .design import batch_means_half_width
    from .results import open_results, read_series
    with open_results(results_path) as f:
        s = read_series(f)
        z = f["grid/z_m"][...]
        dz = float(f["grid/cell_size"][...][2])
    t = s["time_s"]
    rows = []
    for k, u in enumerate(velocities):
        sel = (t > (k + settle) * hold_s + 1e-12) & (t <= (k + 1) * hold_s + 1e-12)
        dp = s["pressure_drop_Pa"][sel]
        hw = batch_means_half_width(dp)
        height = float(np.nanmean(s["bed_height_m"][sel])) if sel.any() else float("nan")
        rows.append({"point": k, "superficial_velocity_m_s": float(u), "samples": int(sel.sum()),
                     "pressure_drop_Pa": float(np.mean(dp)) if sel.any() else float("nan"),
                     "pressure_drop_Pa_uncertainty": float(hw) if hw is not None else float("nan"),
                     "pressure_drop_rows_Pa": float(np.mean(s["pressure_drop_rows_Pa"][sel])) if sel.any() else float("nan"),
                     "bed_height_m": height, "mean_dt_s": float(np.mean(s["dt_s"][sel])) if sel.any() else float("nan"),
                     "bed_voidage": _bed_voidage(z, s["axial_solids_fraction"][sel], height, dz) if sel.any() else float("nan"),
                     "solids_inventory_kg": float(np.mean(s["solids_inventory_kg"][sel])) if sel.any() else float("nan")})
    return rows


def _hw(x) -> float:
    return float(x) if x is not None and math.isfinite(float(x)) else 0.0


def fit_u_mf(u, dp, hw, ergun_dp) -> dict:
    """The two-branch fit (module docstring). ``ergun_dp`` the Ergun line at the points'
    velocities, ``hw`` the points' half-widths (NaN counts as 0). Returns u_mf and its
    half-width, the plateau and ``ergun_ratio`` (c) with theirs, and which points are fixed."""
    from .design import _t95
    u, dp, hw, e = (np.asarray(x, dtype=float) for x in (u, dp, hw, ergun_dp))
    hw = np.where(np.isfinite(hw), hw, 0.0)
    n = len(u)
    best = None
    for k in range(1, n):               # points [0, k) fixed, [k, n) fluidized
        c = float(np.sum(dp[:k] * e[:k]) / np.sum(e[:k] ** 2))
        p = float(np.mean(dp[k:]))
        sse = float(np.sum((dp[:k] - c * e[:k]) ** 2) + np.sum((dp[k:] - p) ** 2))
        if best is None or sse < best[0]:
            best = (sse, k, c, p)
    _, k, c, p = best

    def spread(x) -> float:          # t-based half-width of a mean of scattered values
        return _t95(len(x) - 1) * float(np.std(x, ddof=1)) / math.sqrt(len(x)) if len(x) > 1 else 0.0
    ci = dp[:k] / e[:k]
    hw_c = math.hypot(spread(ci), float(np.sqrt(np.sum((hw[:k] / e[:k]) ** 2))) / k)
    hw_p = math.hypot(spread(dp[k:]), float(np.sqrt(np.sum(hw[k:] ** 2))) / (n - k))
    # Ergun per unit pressure: e(u) = a u + b u^2 from the line itself (two points of it)
    a, b = np.linalg.lstsq(np.column_stack([u, u * u]), e, rcond=None)[0]

    def cross(cc, pp) -> float:
        return float((-cc * a + math.sqrt((cc * a) ** 2 + 4 * cc * b * pp)) / (2 * cc * b))
    umf = cross(c, p)
    du_dc = (cross(c * 1.001, p) - cross(c * 0.999, p)) / (0.002 * c)
    du_dp = (cross(c, p * 1.001) - cross(c, p * 0.999)) / (0.002 * p)
    return {"u_mf_m_s": umf, "u_mf_uncertainty_m_s": math.hypot(du_dc * hw_c, du_dp * hw_p),
            "plateau_Pa": p, "plateau_uncertainty_Pa": hw_p, "ergun_ratio": c, "ergun_ratio_uncertainty": hw_c,
            "fixed_points": int(k), "fluidized_points": int(n - k)}


# --------------------------------------------------------------------------- the command
def _check_folder(out: Path, meta: dict):
    path = out / META
    if path.exists():
        old = json.loads(path.read_text())
        keys = ("plant", "overrides", "velocities_m_s", "hold_s")
        if any(old.get(k) != meta[k] for k in keys):
            raise FluidizationError(f"--out: {str(out)!r} holds a fluidization curve with other settings "
                                    "(use another folder, or the same plant, --set, --velocities and --hold)")
    elif out.exists() and any(out.iterdir()):
        raise FluidizationError(f"--out: {str(out)!r} is not empty and holds no fluidization curve")


def fluidization_curve(plant_arg, out_dir, *, velocities=None, hold_s: float | None = None, overrides=None,
                       inlet: str | None = None, threads: int | None = None, echo=None,
                       command: str | None = None) -> dict:
    """Run the curve into ``out_dir`` (resumable: the same call again continues the run) and
    write ``curve.csv``, ``curve.xlsx``, ``curve.png`` and
    ``summary.json`` (``u_mf_m_s`` and the rest); returns the summary."""
    from .export import write_json_atomic
    from .study import run_case
    from .templates import PlantError, load_plant
    echo = echo or (lambda m: None)
    try:
        plant = load_plant(plant_arg, overrides or {})
    except PlantError as exc:
        raise FluidizationError("; ".join(str(p) for p in exc.problems)) from None
    facts = bed_facts(plant, inlet)
    v, hold = check_velocities(velocities if velocities else default_velocities(facts),
                               DEFAULT_HOLD_S if hold_s is None else hold_s)
    run_overrides = dict(overrides or {}) | curve_overrides(facts, v, hold)
    try:
        load_plant(plant_arg, run_overrides)          # every point's plant must validate before anything runs
    except PlantError as exc:
        raise FluidizationError("; ".join(str(p) for p in exc.problems)) from None
    out = Path(out_dir)
    plant_file = str(plant.source) if plant.source is not None else str(plant_arg)
    meta = {"plant": plant.name, "plant_file": plant_file, "overrides": {k: str(x) for k, x in (overrides or {}).items()},
            "velocities_m_s": v, "hold_s": hold, "settle_fraction": SETTLE_FRACTION, "facts": facts,
            "command": command}
    _check_folder(out, meta)
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(meta, out / META)
    echo(f"{len(v)} points of {hold:g} s: {', '.join(f'{x:.4g}' for x in v)} m/s; run in {out / RUN}")
    t0 = time.time()
    r = run_case({"name": RUN, "dir": str(out / RUN), "plant": plant_file, "overrides": run_overrides,
                  "end_time_s": len(v) * hold, "seed": None, "replicates": 1,
                  "threads": threads if threads else max(1, os.cpu_count() or 1), "pictures": False})
    if r["status"] != "done":
        raise FluidizationError(f"the curve's run {r['status']}: {r['error']} (see {out / RUN}; rerun to resume)")
    echo(f"run done in {time.time() - t0:.0f} s")
    return report(out)


def report(out_dir) -> dict:
    """The curve's tables, figure and json from its finished run (``fluidization_curve``)."""
    from .export import write_json_atomic
    out = Path(out_dir)
    meta = json.loads((out / META).read_text())
    f, v, hold = meta["facts"], meta["velocities_m_s"], meta["hold_s"]
    rows = plateaus(out / RUN / "results.h5", v, hold, meta["settle_fraction"])
    inventory = rows[0]["solids_inventory_kg"]
    weight = inventory * f["gravity_m_s2"] * (1 - f["gas_density_kg_m3"] / f["solids_density_kg_m3"]) / f["area_m2"]
    # the packed bed as it settled at the first point: its voidage and height set the Ergun line
    voidage = rows[0]["bed_voidage"]
    height = inventory / (f["solids_density_kg_m3"] * (1 - voidage) * f["area_m2"])
    d_eff, rho, mu = f["effective_diameter_m"], f["gas_density_kg_m3"], f["viscosity_Pa_s"]
    ergun = ergun_pressure_drop(v, d_eff, voidage, rho, mu, height)
    fit = fit_u_mf(v, [r["pressure_drop_Pa"] for r in rows], [r["pressure_drop_Pa_uncertainty"] for r in rows], ergun)
    for r, e in zip(rows, ergun):
        r["ergun_pressure_drop_Pa"] = float(e)
        r["branch"] = "fixed" if r["point"] < fit["fixed_points"] else "fluidized"
        r["pressure_drop_to_weight"] = r["pressure_drop_Pa"] / weight
    res = {"plant": meta["plant"], "u_mf_m_s": fit["u_mf_m_s"], "u_mf_uncertainty_m_s": fit["u_mf_uncertainty_m_s"],
           "weight_per_area_Pa": weight, "plateau_Pa": fit["plateau_Pa"],
           "plateau_uncertainty_Pa": fit["plateau_uncertainty_Pa"], "plateau_to_weight": fit["plateau_Pa"] / weight,
           "ergun_ratio": fit["ergun_ratio"], "ergun_ratio_uncertainty": fit["ergun_ratio_uncertainty"],
           "fixed_points": fit["fixed_points"], "fluidized_points": fit["fluidized_points"],
           "ergun_u_mf_m_s": ergun_u_mf(d_eff, voidage, rho, mu, f["solids_density_kg_m3"], f["gravity_m_s2"]),
           "ergun_u_mf_close_pack_m_s": ergun_u_mf(d_eff, 1 - f["close_pack"], rho, mu, f["solids_density_kg_m3"],
                                                   f["gravity_m_s2"]),
           "wen_yu_u_mf_m_s": wen_yu_u_mf(f["sauter_diameter_m"], f["solids_density_kg_m3"], rho, mu, f["gravity_m_s2"]),
           "packed_voidage": voidage, "packed_height_m": height, "sauter_diameter_m": f["sauter_diameter_m"],
           "sphericity": f["sphericity"], "effective_diameter_m": d_eff, "gas_density_kg_m3": rho,
           "viscosity_Pa_s": mu, "hold_s": hold, "settle_fraction": meta["settle_fraction"],
           "velocities_m_s": v, "command": meta.get("command"), "points": rows,
           "voidage_treatment": "Ergun at the packed bed's own voidage (layer-mean solids fraction inside the bed "
                                "over the first point's window), diameter = sphericity x Sauter mean",
           "warnings": _warnings(fit)}
    _write_tables(out, rows)
    _write_plot(out, rows, res)
    write_json_atomic(res, out / "summary.json")
    return res


def _warnings(fit: dict) -> list[str]:
    """What makes the fit weak: a branch of one point (its line rests on that point alone)."""
    out = []
    if fit["fixed_points"] < 2:
        out.append(f"only {fit['fixed_points']} point on the fixed-bed branch: add velocities below "
                   f"u_mf ({fit['u_mf_m_s']:.3g} m/s) for a fit of Ergun's line")
    if fit["fluidized_points"] < 2:
        out.append(f"only {fit['fluidized_points']} point on the fluidized branch: add velocities above "
                   f"u_mf ({fit['u_mf_m_s']:.3g} m/s) for a plateau")
    return out


_UNITS = {"point": "-", "superficial_velocity_m_s": "m/s", "samples": "-", "pressure_drop_Pa": "Pa",
          "pressure_drop_Pa_uncertainty": "Pa", "pressure_drop_rows_Pa": "Pa", "bed_height_m": "m",
          "bed_voidage": "-", "solids_inventory_kg": "kg", "ergun_pressure_drop_Pa": "Pa", "branch": "-",
          "pressure_drop_to_weight": "-", "mean_dt_s": "s"}


def _write_tables(out: Path, rows):
    import pandas as pd

    from .export import write_table
    write_table(pd.DataFrame(rows), out / "curve.csv", out / "curve.xlsx", "Fluidization",
                lambda c: _UNITS.get(c, "-"))


def _write_plot(out: Path, rows, res):
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from .export import write_atomic
    u = np.array([r["superficial_velocity_m_s"] for r in rows])
    dp = np.array([r["pressure_drop_Pa"] for r in rows])
    hw = np.nan_to_num(np.array([r["pressure_drop_Pa_uncertainty"] for r in rows]))
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    uu = np.linspace(0.0, 1.1 * u.max(), 200)
    e = ergun_pressure_drop(uu, res["effective_diameter_m"], res["packed_voidage"], res["gas_density_kg_m3"],
                            res["viscosity_Pa_s"], res["packed_height_m"])
    ax.plot(uu, e, "k--", lw=1, label=f"Ergun (voidage {res['packed_voidage']:.3f}, $\\phi d_{{32}}$)")
    ax.axhline(res["weight_per_area_Pa"], color="0.5", lw=1, label="bed weight / area")
    fixed = np.array([r["branch"] == "fixed" for r in rows])
    ax.errorbar(u[fixed], dp[fixed], yerr=hw[fixed], fmt="o", capsize=3, label="run: fixed bed")
    ax.errorbar(u[~fixed], dp[~fixed], yerr=hw[~fixed], fmt="s", capsize=3, label="run: fluidized")
    ax.axvspan(res["u_mf_m_s"] - res["u_mf_uncertainty_m_s"], res["u_mf_m_s"] + res["u_mf_uncertainty_m_s"],
               color="C2", alpha=0.25, label=f"u_mf {res['u_mf_m_s']:.4f} ± {res['u_mf_uncertainty_m_s']:.4f} m/s")
    ax.axvline(res["ergun_u_mf_m_s"], color="k", ls=":", lw=1, label=f"Ergun u_mf {res['ergun_u_mf_m_s']:.4f} m/s")
    ax.axvline(res["wen_yu_u_mf_m_s"], color="C3", ls=":", lw=1, label=f"Wen-Yu u_mf {res['wen_yu_u_mf_m_s']:.4f} m/s")
    ax.set_xlim(0, 1.1 * u.max())
    ax.set_ylim(0, 1.3 * max(res["weight_per_area_Pa"], np.nanmax(dp)))
    ax.set_xlabel("superficial velocity [m/s]")
    ax.set_ylabel("pressure drop [Pa]")
    ax.set_title(f"{res['plant']}: fluidization curve")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    write_atomic(out / "curve.png", lambda p: fig.savefig(p, dpi=110))
    plt.close(fig)
