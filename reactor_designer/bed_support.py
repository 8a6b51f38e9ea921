"""Can the drag law hold the bed? The uniform suspension's support at the plant's gas flow.

Before an overnight run: a uniform suspension of solids fraction ``eps_s``, at rest, with the
plant's fluidizing gas passing at the superficial velocity ``U`` (interstitial slip
``U / eps_g``), is held when the drag carries its buoyant weight. The gas's momentum balance
and the mixture's (Model A, the drag library's convention: drag per mixture volume
``beta (u_g - u_s)``, the pressure gradient on both phases) give, at rest and uniform,
``-dp/dz = (eps_s rho_p + eps_g rho_g) g`` and ``beta U / eps_g = eps_g eps_s (rho_p - rho_g) g``,
so the **support**

    S(eps_s) = beta(eps_g, U / eps_g) (U / eps_g) / (eps_s eps_g (rho_p - rho_g) g)

is 1 where the drag holds the suspension, above 1 where it lifts it (the suspension
expands), below 1 where it lets it settle. ``support(plant)`` evaluates S from nearly no
solids to close pack with the solver's own drag functions (``solver.drag.evaluate``) and
reads the bed's fate off it:

* ``holds``: S rises through 1 at ``eps_s*`` below close pack: a uniform bed settles or
  expands to ``eps_s*`` (the densest such crossing is reported, with its bulk density
  ``eps_s* rho_p``);
* ``over-supported``: S > 1 at every solids fraction up to close pack: the law has no
  uniform bed at this velocity. A run carries the solids out (transport), or holds them only
  in dense structures the grid resolves, the gas bypassing them in channels of a few cells
  whose speed (tens of m/s) then sets the time step: the FCC regenerator template under
  ``gao2018`` at its 0.88 m/s (README, "What limits the FCC's dt at 10 cm");
* ``packed``: S < 1 at every solids fraction up to close pack: the velocity is below
  minimum fluidization (at close pack S = U / u_mf for an Ergun-type law); the bed stays
  packed.

Where S falls through 1 as eps_s rises, the balance there is unstable (a denser region is
held less and gathers more); such crossings are listed (``unstable_crossings``) but do not
make a bed.

Inputs, from the plant (with its overrides): the fluidizing gas is the enabled gas inlets
at the vessel's bottom (their mass flows summed, the first one's composition); its density
and viscosity at the initial bed's temperature (a dense bed brings the gas to its own
temperature within a cell, physics.md 4; the first inlet's temperature without a bed) and
at the first bottom inlet's pressure (``build.inlet_pressure``: declared, or the outlet's
plus the bed's weight per area); the flow area is the vessel's cross-section at the bed's
bottom; the particles are the bed material's Sauter diameter d_32 (the one Ergun's and
Wen-Yu's terms scale with), density and sphericity; the filter size of a filtered law is
the drag's ``filter_size`` or the cell size (``solver.drag.filter_size_m``), as in the
solver. It is a uniform, solids-at-rest balance: it says whether a law can hold a bed and
at what density, not how the bed bubbles.

Checks (tests/test_bed_support.py): Wen-Yu in the Stokes limit has
S = (U / v_t) eps_g^-4.65, the Richardson & Zaki (1954) law with n = 4.65; Gidaspow's Ergun
branch at close pack has S = Ergun's pressure gradient over the packed bed's buoyant weight
per height (``fluids.packed_bed.Ergun``).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["BedSupportError", "SUPPORT_POINTS", "bed_gas", "describe", "support", "support_curve"]

#: solids fractions S is evaluated at, evenly from EPS_S_MIN to close pack
SUPPORT_POINTS = 400
EPS_S_MIN = 1e-3


class BedSupportError(ValueError):
    """A support that cannot be computed: the message names the field or option and the value."""


def bed_gas(plant, velocity_m_s: float | None = None) -> dict:
    """The fluidizing gas and the bed's particles of ``plant`` (see the module docstring):
    superficial velocity (``velocity_m_s`` if given, and then the mass flow it means), gas
    density and viscosity, the particles' d_32, density and sphericity, close pack, gravity,
    the filter size."""
    from solver import drag
    from . import build, properties
    from .checks import bed_span
    from .fluidization import sauter_diameter
    bed = plant.initial_bed
    if not plant.physics.gravity > 0:
        raise BedSupportError(f"physics.gravity: {plant.physics.gravity!r} m/s^2 gives the bed no weight to support")
    if bed is None:
        raise BedSupportError("initial_bed: the support of a bed needs a bed (none is given)")
    bottoms = [g for g in plant.gas_inlets if g.enabled and g.location.at == "bottom"]
    if not bottoms:
        raise BedSupportError("gas_inlets: no enabled gas inlet at the bottom (location: bottom) fluidizes the bed "
                              f"(have: {', '.join(g.name for g in plant.gas_inlets) or 'none'})")
    span = bed_span(plant)
    if span is None:
        raise BedSupportError("initial_bed.mass: the bed does not fit in the vessel")
    area = plant.vessel.area_at(span[0])
    if not area > 0:
        raise BedSupportError(f"vessel: no cross-section at the bed's bottom (z = {span[0]:g} m)")
    inlet = bottoms[0]
    Y = properties.mass_fractions_of(inlet)
    T = float(bed.temperature) if bed.temperature is not None else float(inlet.temperature)
    p = float(build.inlet_pressure(plant, inlet))
    rho_g = float(properties.density(Y, T, p))
    mu = float(properties.viscosity(Y, T, p))
    mass_flow = float(sum(build.gas_inlet_mass_flow(plant, g) for g in bottoms))
    U = mass_flow / (rho_g * area) if velocity_m_s is None else float(velocity_m_s)
    if not (math.isfinite(U) and U > 0):
        raise BedSupportError(f"--velocity: {U!r} m/s must be a superficial velocity > 0")
    if velocity_m_s is not None:
        mass_flow = U * rho_g * area          # the flow that velocity means, not the plant's
    scene = build.build_scene(plant)
    mat = next(m for m in scene.materials if m.name == bed.material)
    cell = scene.grid.cell_size
    return {"inlets": [g.name for g in bottoms], "superficial_velocity_m_s": U, "mass_flow_kg_s": mass_flow,
            "flow_area_m2": float(area), "temperature_K": T, "pressure_Pa": p, "gas_density_kg_m3": rho_g,
            "viscosity_Pa_s": mu, "material": mat.name, "solids_density_kg_m3": float(mat.density_kg_m3),
            "sauter_diameter_m": sauter_diameter(mat.diameters_m, mat.mass_fractions),
            "sphericity": float(mat.sphericity), "close_pack": float(scene.physics.mppic.eps_cp),
            "gravity_m_s2": float(plant.physics.gravity),
            "filter_size_m": drag.filter_size_m(dict(plant.physics.drag.params), cell[0] * cell[1] * cell[2])}


def support_curve(law: str, gas: dict, points: int = SUPPORT_POINTS):
    """(eps_s, S) of ``law`` for the fluidizing gas and particles ``gas`` (``bed_gas``), eps_s
    evenly from ``EPS_S_MIN`` to close pack."""
    from solver import drag
    es = np.linspace(EPS_S_MIN, gas["close_pack"], int(points))
    eg = 1.0 - es
    slip = gas["superficial_velocity_m_s"] / eg
    n = es.size
    kw = {}
    if drag.needs_filter(law) or drag.needs_particle_density(law):
        kw = {"rho_p": np.full(n, gas["solids_density_kg_m3"]), "filter_size": np.full(n, gas["filter_size_m"])}
    beta = drag.evaluate(law, eg, slip, np.full(n, gas["sauter_diameter_m"]), np.full(n, gas["gas_density_kg_m3"]),
                         np.full(n, gas["viscosity_Pa_s"]), sphericity=gas["sphericity"], **kw)
    buoyant = gas["solids_density_kg_m3"] - gas["gas_density_kg_m3"]
    S = beta * slip / (es * eg * buoyant * gas["gravity_m_s2"])
    return es, S


def _crossings(es, S, rising: bool) -> list[float]:
    """Solids fractions where S - 1 changes sign upward (``rising``) or downward, by linear
    interpolation between the evaluated points."""
    f = S - 1.0
    out = []
    for i in range(len(f) - 1):
        a, b = f[i], f[i + 1]
        if (a < 0 <= b) if rising else (a >= 0 > b):
            out.append(float(es[i] + (es[i + 1] - es[i]) * (-a) / (b - a)))
    return out


def support(plant, laws=None, velocity_m_s: float | None = None) -> dict:
    """The support of the bed of ``plant`` under each of ``laws`` (default: the plant's drag
    law) at the plant's superficial velocity (or ``velocity_m_s``): ``{"gas": bed_gas(...),
    "laws": [{law, verdict, solids_fraction, bulk_density_kg_m3, min_support,
    min_support_at, support_at_close_pack, unstable_crossings}, ...]}``."""
    from solver import drag
    names = list(laws) if laws else [plant.physics.drag.model]
    known = drag.MODELS
    for law in names:
        if law not in known:
            raise BedSupportError(f"--drag: {law!r} is not a drag law (have: {', '.join(sorted(known))})")
    gas = bed_gas(plant, velocity_m_s)
    rows = []
    for law in names:
        es, S = support_curve(law, gas)
        up = _crossings(es, S, rising=True)
        k = int(np.argmin(S))
        if up:
            verdict, eps = "holds", up[-1]
        elif S.min() > 1.0:
            verdict, eps = "over-supported", None
        else:
            verdict, eps = "packed", None
        rows.append({"law": law, "verdict": verdict, "solids_fraction": eps,
                     "bulk_density_kg_m3": None if eps is None else eps * gas["solids_density_kg_m3"],
                     "min_support": float(S[k]), "min_support_at": float(es[k]),
                     "support_at_close_pack": float(S[-1]), "unstable_crossings": _crossings(es, S, rising=False)})
    return {"gas": gas, "laws": rows}


def describe(row: dict) -> str:
    """One line for ``row`` (an entry of ``support(...)["laws"]``)."""
    law = row["law"]
    if row["verdict"] == "holds":
        s = (f"{law}: holds a uniform bed at solids fraction {row['solids_fraction']:.3f} "
             f"({row['bulk_density_kg_m3']:.0f} kg/m^3)")
    elif row["verdict"] == "over-supported":
        s = (f"{law}: over-supported at every solids fraction up to close pack (least {row['min_support']:.2f} "
             f"times the weight, at {row['min_support_at']:.3f}): no uniform bed; expect transport, or dense regions "
             f"bypassed by fast gas channels that set the time step")
    else:
        s = (f"{law}: packed (at close pack the drag carries {row['support_at_close_pack']:.2f} of the weight: "
             f"below minimum fluidization)")
    if row["unstable_crossings"]:
        s += "; unstable balance at " + ", ".join(f"{e:.3f}" for e in row["unstable_crossings"])
    return s
