"""What a row of ``results.h5`` and its mean fields read from a model: the series' columns
(:data:`SERIES`, documented in ``reactor_designer.results``) and the readers of the model's
state that fill them (effect ledgers, layer temperatures, cell-centre gas velocity, the
cells' granular temperature, a vortex unit's geometry). ``reactor_designer.results`` writes
them; it re-exports these names."""
from __future__ import annotations

import math

import numpy as np

from solver.simulation import DT_LIMITS

__all__ = ["SERIES", "EFFECT_SERIES", "axial_temperatures", "cell_centre_velocity", "cell_granular_temperature",
           "effect_columns", "effect_named", "vortex_meta"]

SERIES = (
    "time_s", "step", "dt_s", "wall_time_s", "parcel_steps",
    "pressure_drop_Pa", "pressure_drop_rows_Pa", "bed_height_m", "solids_inventory_kg", "n_parcels",
    "gas_mass_kg", "gas_in_kg", "gas_out_kg", "gas_accumulation_kg", "solids_out_kg", "solids_in_kg",
    "cyclone_loading_kg", "pressure_iterations_mean", "pressure_iterations_max", "pressure_unconverged_steps", "steps",
    "max_gas_speed_m_s", "max_parcel_speed_m_s", "solids_wall_force_N", "solids_stress_force_N",
    "energy_in_total_J", "energy_out_total_J", "energy_content_J", "gas_temperature_K", "solids_temperature_K",
    *(f"element_{e}_{q}" for e in ("C", "H", "O", "N") for q in ("in_total_kg", "out_total_kg", "content_kg")),
    "regenerated_solids_total_kg", "regenerated_carbon_total_kg", "bed_carbon_kg",
    "biomass_fed_total_kg", "biomass_carbon_fed_total_kg", "bed_char_kg", "spent_particles_total",
    "spent_solids_total_kg", "spent_carbon_total_kg", "solids_to_gas_kg",
    "solids_fraction_p999", "peak_solids_fraction",
    # simulated seconds since the last row whose step's dt was set by each limit (DT_LIMITS)
    *(f"dt_by_{k}_s" for k in DT_LIMITS),
)
#: columns of the heat and species effects: NaN in a run without them
EFFECT_SERIES = SERIES[SERIES.index("energy_in_total_J"):SERIES.index("solids_to_gas_kg")]

def vortex_meta(model) -> dict:
    """What the design layer needs to read a vortex unit's parcels: the chamber's radius and
    height and the slots' azimuths (their patches' centres)."""
    sc = model.scene
    cyl = sc.vessel.sections[0]
    az = [math.atan2(p.spec.location.center[1], p.spec.location.center[0]) for p in model.geometry.patches
          if getattr(p.spec, "jet", None) is not None]
    return {"radius_m": float(getattr(cyl, "radius", float("nan"))), "z_bottom_m": float(sc.vessel.z_bottom),
            "z_top_m": float(sc.vessel.z_top), "slot_azimuths_rad": [float(a) for a in az],
            "axis_xy_m": [float(v) for v in sc.vessel.axis_xy]}


def cell_centre_velocity(gas) -> np.ndarray:
    u = [gas.u[a].to_numpy() for a in range(3)]
    return np.stack([0.5 * (u[0][:-1] + u[0][1:]), 0.5 * (u[1][:, :-1] + u[1][:, 1:]),
                     0.5 * (u[2][:, :, :-1] + u[2][:, :, 1:])], axis=-1)


def effect_columns(model) -> dict:
    """The heat, species and coke columns of a series row (NaN for an effect the run lacks).
    Element terms add up over the effects that carry the element (gas species, coke)."""
    row = dict.fromkeys(EFFECT_SERIES, math.nan)
    ledgers = {e.name: e.ledger(model) for e in model.effects}
    if "heat_transfer" in ledgers:
        led = ledgers["heat_transfer"]
        # enthalpy terms add up over the effects that carry one (the biomass particles'
        # formation enthalpy beside heat_transfer's gas and sensible solids enthalpy)
        row["energy_in_total_J"] = sum(v.get("energy_in_J", 0.0) for v in ledgers.values())
        row["energy_out_total_J"] = sum(v.get("energy_out_J", 0.0) for v in ledgers.values())
        row["energy_content_J"] = led["gas_enthalpy_J"] + led["solids_enthalpy_J"] + \
            sum(v.get("solids_formation_enthalpy_J", 0.0) for v in ledgers.values())
        row["gas_temperature_K"] = led["gas_temperature_K"]
        row["solids_temperature_K"] = led["solids_temperature_K"]
    if "species" in ledgers:
        for el in ("C", "H", "O", "N"):
            for q, key in (("in_total_kg", "in_kg"), ("out_total_kg", "out_kg"), ("content_kg", "content_kg")):
                row[f"element_{el}_{q}"] = sum(led.get(f"element_{el}_{key}", 0.0) for led in ledgers.values())
    if "coke_combustion" in ledgers:
        led = ledgers["coke_combustion"]
        row["regenerated_solids_total_kg"] = led["solids_out_kg"]
        row["regenerated_carbon_total_kg"] = led["solids_carbon_out_kg"]
        row["bed_carbon_kg"] = led["bed_carbon_kg"]
    bio = next((v for v in ledgers.values() if "biomass_fed_kg" in v), None)
    if bio is not None:                     # drying, pyrolysis, char_gasification: the particles'
        row.update(biomass_fed_total_kg=bio["biomass_fed_kg"], biomass_carbon_fed_total_kg=bio["biomass_carbon_fed_kg"],
                   bed_char_kg=bio["bed_char_kg"], spent_particles_total=float(bio["spent_particles"]),
                   spent_solids_total_kg=bio["spent_solids_kg"], spent_carbon_total_kg=bio["spent_carbon_kg"])
    return row


def effect_named(model, name):
    return next((e for e in model.effects if e.name == name), None)


def axial_temperatures(model, heat):
    """Per z layer: gas temperature (gas-mass weighted) and parcel temperature (solids-mass
    weighted; NaN in a layer without parcels), K."""
    g = model.gas
    fluid = model.geometry.fluid
    m_gas = g.eps_g.to_numpy() * g.rho.to_numpy() * fluid
    T = heat.gas_temperature()
    with np.errstate(invalid="ignore", divide="ignore"):
        t_gas = (m_gas * T).sum(axis=(0, 1)) / m_gas.sum(axis=(0, 1))
    pc = model.parcels
    n = pc.n
    nz = fluid.shape[2]
    t_sol = np.full(nz, np.nan)
    if n:
        grid = model.scene.grid
        z = pc.x.to_numpy()[:n, 2]
        k = np.clip(np.floor((z - grid.origin[2]) / grid.cell_size[2]).astype(int), 0, nz - 1)
        d = pc.d.to_numpy()[:n].astype(float)
        m = pc.w.to_numpy()[:n].astype(float) * pc.rho.to_numpy()[:n].astype(float) * d ** 3
        alive = pc.cell.to_numpy()[:n] >= 0
        mk = np.bincount(k[alive], m[alive], nz)
        mt = np.bincount(k[alive], (m * heat.parcel_temperature())[alive], nz)
        with np.errstate(invalid="ignore", divide="ignore"):
            t_sol = np.where(mk > 0, mt / mk, np.nan)
    return t_gas, t_sol


def cell_granular_temperature(s_vol, s_vol_v, s_vol_v2) -> np.ndarray:
    """Granular temperature (m^2/s^2) of each cell's parcels, Theta = (<|v|^2> - |<v>|^2) / 3
    with <.> the solids-volume-weighted mean over the parcels whose centre the cell holds,
    from the deposit's sums s_vol = sum V, s_vol_v = sum V v and s_vol_v2 = sum V v*v (per
    component); 0 where the cell holds no solids. The fluctuation resolved by the parcels:
    every particle of a parcel moves with it, so under MP-PIC (parcels of many particles)
    it is the parcel-scale part only, and a cell of one parcel reads 0."""
    s_vol = np.asarray(s_vol, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (np.asarray(s_vol_v2, dtype=float).sum(axis=-1)
               - (np.asarray(s_vol_v, dtype=float) ** 2).sum(axis=-1) / s_vol) / s_vol
    return np.where(s_vol > 0, np.maximum(var, 0.0) / 3.0, 0.0)
