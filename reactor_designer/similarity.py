"""Scale-up similarity: the dimensionless groups fluidized-bed scaling rules hold constant.

Glicksman's simplified set (Glicksman, Hyre & Woloshun, Powder Technol. 77 (1993) 177;
Glicksman, Chem. Eng. Sci. 39 (1984) 1373), for beds at the same Froude number and density
ratio with viscous and inertial drag in the same balance:

* ``froude`` = U^2 / (g d_p),
* ``density_ratio`` = rho_p / rho_g,
* ``particle_reynolds`` = rho_g U d_p / mu_g,
* ``height_to_diameter`` = H / D (initial bed height over the bed section's equivalent
  diameter sqrt(4 A / pi)),
* ``solids_flux_ratio`` = G_s / (rho_p U) (solids fed per area of the bed section),
* ``sphericity`` and ``size_spread`` (the geometric standard deviation of the mass
  distribution, 1 for a single size): the particle shape and size distribution.

U is the superficial velocity of the gas fed through the bottom (all bottom inlets, at
the gas's density), d_p the Sauter mean diameter of the bed material, rho_g and mu_g the
gas's (``solver.scene.GasProperties``). Valid for bubbling and turbulent beds where the
simplified set applies (the paper's range: Re_p up to ~1e3, Geldart A-B-D); a case's
departure from the reference is ``group / group_ref - 1``.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["GROUPS", "groups", "departures"]

GROUPS = ("froude", "density_ratio", "particle_reynolds", "height_to_diameter", "solids_flux_ratio", "sphericity",
          "size_spread")


def groups(plant, scene) -> dict:
    """The groups of a validated plant and its Scene (see module docstring)."""
    from .checks import bed_span
    v = plant.vessel
    z0 = v.z_bottom
    area = v.area_at(z0 + 1e-9)
    rho_g = float(scene.gas.density_kg_m3)
    mu = float(scene.gas.viscosity_Pa_s)
    g = abs(float(scene.physics.gravity[2])) or 9.80665
    bottom = [gi for gi in scene.gas_inlets if gi.location.axis == 2 and gi.location.side == -1]
    U = sum(gi.mass_flow_kg_s for gi in bottom) / (rho_g * area) if area > 0 else 0.0
    bed = plant.initial_bed
    mat = scene.material(bed.material) if bed is not None else (scene.materials[0] if scene.materials else None)
    out = dict.fromkeys(GROUPS)
    if mat is None:
        return out
    d = np.asarray(mat.diameters_m, float)
    f = np.asarray(mat.mass_fractions, float)
    d32 = float(1.0 / np.sum(f / d))
    ln_mean = float(np.sum(f * np.log(d)))
    rho_p = float(mat.density_kg_m3)
    span = bed_span(plant) if bed is not None else None
    H = span[1] - span[0] if span else 0.0
    D = math.sqrt(4.0 * area / math.pi) if area > 0 else 0.0
    Gs = sum(si.mass_flow_kg_s for si in scene.solids_inlets) / area if area > 0 else 0.0
    out.update(froude=U * U / (g * d32), density_ratio=rho_p / rho_g, particle_reynolds=rho_g * U * d32 / mu,
               height_to_diameter=H / D if D > 0 else None,
               solids_flux_ratio=Gs / (rho_p * U) if U > 0 else None, sphericity=float(mat.sphericity),
               size_spread=float(math.exp(math.sqrt(float(np.sum(f * (np.log(d) - ln_mean) ** 2))))))
    out["superficial_velocity_m_s"] = U
    out["sauter_diameter_m"] = d32
    return out


def departures(case: dict, reference: dict) -> dict:
    """``{group: case/reference - 1}`` (0 where both are 0; None where undefined) and the
    largest absolute departure as ``max``."""
    out = {}
    for k in GROUPS:
        a, b = case.get(k), reference.get(k)
        if a is None or b is None:
            out[k] = None
        elif b == 0:
            out[k] = 0.0 if a == 0 else None
        else:
            out[k] = a / b - 1.0
    vals = [abs(x) for x in out.values() if x is not None]
    out["max"] = max(vals) if vals else None
    return out
