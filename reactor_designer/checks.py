"""Cross-checks of a validated plant: what no single field can know.

``cross_check(plant, raw)`` returns ``(errors, warnings)``; errors are
``(dotted_path, why, value)`` (value ``RAW``: quote what the file says at that path),
warnings ``(dotted_path, why)``. Checked:

* names unique; materials and carrier gases referenced exist;
* inlets, outlets and return points lie on or inside the vessel;
* the initial bed fits in the vessel; above MP-PIC close pack it warns (the packing
  correction relaxes it in the first steps), above the densest sphere packing it is refused;
* a solids inflow without a withdrawal (or the reverse) is an error unless
  ``initial_bed.changing_inventory: true``; mass flows that do not balance warn;
* declared inlet and outlet pressures agree with the inventory's weight per area (warn
  beyond 20 %);
* a parcel (as a sphere of its real particles) larger than a cell warns; one so large that
  alone it would overpack a cell (diameter over the smallest cell size above
  ``(6 eps_cp / pi)^(1/3)``, 1.05 at eps_cp 0.6) is refused, with the nearest valid
  parcel count, weight or diameter and the cell size that would take it;
* ``numerics.dt_min`` must let a step keep the CFL limit at the fastest gas inlet (the step
  never goes below dt_min, so a larger one cannot resolve that flow): refused, with the
  largest valid value; a ``dt_initial`` above that limit warns.
"""
from __future__ import annotations

import math

from .templates import _RAW as RAW

__all__ = ["cross_check", "bed_span", "bed_mass", "parcel_weight", "max_parcel_cell_ratio", "RAW"]

G_TOL = 1e-9
DENSEST_PACKING = math.pi / (3 * math.sqrt(2))   # 0.7405, face-centred cubic (Kepler; Hales 2005)


def max_parcel_cell_ratio(eps_cp: float) -> float:
    """The largest parcel diameter over cell size that can run: a parcel of diameter D at a
    cell centre deposits pi/6 (D/h)^3 into that cell, which must not exceed close pack."""
    return (6.0 * eps_cp / math.pi) ** (1.0 / 3.0)


def _kpa(p: float) -> str:
    return f"{p / 1000:.4g} kPa"


def bed_span(plant) -> tuple[float, float] | None:
    """(z_bottom, z_top) of the initial bed in m, or None (no bed, or it does not fit)."""
    bed = plant.initial_bed
    if bed is None:
        return None
    v = plant.vessel
    z0 = v.z_bottom if bed.z_bottom is None else bed.z_bottom
    if bed.height is not None:
        return z0, z0 + bed.height
    m = plant.material(bed.material)
    target = bed.mass / (m.density * bed.solids_fraction)
    if bed.outside_radius is None:
        h = v.height_for_volume(z0, target)
        return (z0, z0 + h) if math.isfinite(h) else None
    # an annulus: the vessel's volume less the inner cylinder's, by bisection
    lo, hi = 0.0, v.z_top - z0
    if _annulus_volume(plant, z0, z0 + hi) < target:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _annulus_volume(plant, z0, z0 + mid) < target else (lo, mid)
    return z0, z0 + hi


def _annulus_volume(plant, z0, z1) -> float:
    """The vessel's volume between z0 and z1 beyond the initial bed's ``outside_radius``."""
    r = plant.initial_bed.outside_radius
    return max(0.0, plant.vessel.volume_between(z0, z1) - math.pi * r * r * (z1 - z0))


def bed_mass(plant) -> float | None:
    """Solids mass of the initial bed in kg."""
    bed = plant.initial_bed
    if bed is None:
        return None
    if bed.mass is not None:
        return bed.mass
    span = bed_span(plant)
    m = plant.material(bed.material)
    if bed.outside_radius is not None:
        return m.density * bed.solids_fraction * _annulus_volume(plant, *span)
    return m.density * bed.solids_fraction * plant.vessel.volume_between(*span)


def parcel_weight(plant) -> float | None:
    """Real particles per parcel implied by the numerics (None if it cannot be known)."""
    n = plant.numerics
    if n.parcel_weight is not None:
        return n.parcel_weight
    bed = plant.initial_bed
    if bed is None:
        return None
    m = plant.material(bed.material)
    v_mean = m.size.mean_particle_mass_per_density()
    if n.parcel_diameter is not None:
        return (math.pi / 6 * n.parcel_diameter ** 3) / v_mean
    if n.n_parcels is not None:
        mass = bed_mass(plant)
        return mass / (m.density * v_mean) / n.n_parcels
    return None


def _check_cgp_restitution(warnings, plant, material):
    """CGHS: warn where the scaling leaves no CGP restitution above ``physics.cghs.e_floor``
    at the parcels' weight (M5 beyond W = (1 - e_p^2)^-3), so e_cgp is floored."""
    from solver.solids.cgp_scaling import cgp_restitution, m5_weight_limit
    cg = plant.physics.cghs
    W = parcel_weight(plant)
    if W is None or cg.e_cgp is not None:
        return
    e_p = material.restitution
    e, floored = cgp_restitution(cg.scaling, W, e_p, None, cg.e_floor)
    if floored:
        limit = f" (M5 has none beyond W = {m5_weight_limit(e_p):.4g})" if cg.scaling == "M5" else ""
        warnings.append(("physics.cghs.e_floor",
                         f"{cg.scaling} at W = {W:.4g} real particles per parcel and restitution {e_p:g} leaves no CGP "
                         f"restitution above e_floor{limit}: e_cgp is floored at {cg.e_floor:g}; set physics.cghs.e_cgp "
                         f"directly (NETL's circulating bed used 0.14 at W = 1000)"))


def _unique(errors, items, what):
    names = [i.name for i in items]
    for n in sorted({n for n in names if names.count(n) > 1}):
        errors.append((f"{what}.{n}", "is used by more than one item (names must be unique)", n))


def _check_location(errors, plant, path: str, loc) -> None:
    v = plant.vessel
    lp = f"{path}.location"
    if loc.at in ("bottom", "top"):
        s, z0, z1 = v.stack[0] if loc.at == "bottom" else v.stack[-1]
        ox, oy = loc.offset or (0.0, 0.0)
        if loc.diameter is not None:
            r = loc.diameter / 2
            pts = [(ox + r * math.cos(a), oy + r * math.sin(a)) for a in
                   [i * math.pi / 8 for i in range(16)]]
            what = f"a {loc.diameter:g} m disc"
        elif loc.width is not None:
            pts = [(ox + sx * loc.width / 2, oy + sy * loc.depth / 2) for sx in (-1, 1) for sy in (-1, 1)]
            what = f"a {loc.width:g} m x {loc.depth:g} m rectangle"
        else:
            pts, what = [(ox, oy)], "the centre"
        zz = z0 if loc.at == "bottom" else z1
        if not all(v.contains(x, y, zz, tol=1e-9 + 1e-6 * max(v.half_extents_xy())) for x, y in pts):
            errors.append((lp, f"{what} at the {loc.at} does not fit on the {loc.at} of section {s.name}", RAW))
    elif loc.at == "wall":
        h = loc.diameter if loc.diameter is not None else loc.height
        w = loc.diameter if loc.diameter is not None else loc.width
        if not (v.z_bottom - G_TOL <= loc.z - h / 2 and loc.z + h / 2 <= v.z_top + G_TOL):
            errors.append((f"{lp}.z", f"puts the port ({h:g} m tall) outside the vessel "
                                      f"(z from {v.z_bottom:g} m to {v.z_top:g} m)", RAW))
            return
        s, z0, z1 = v.section_at(loc.z)
        if s.shape == "box":
            az = math.degrees(loc.azimuth_rad()) % 360
            if loc.count != 1 or min(abs(az - a) for a in (0, 90, 180, 270, 360)) > 1e-6:
                errors.append((f"{lp}.azimuth", f"is not on a wall of the box section {s.name} "
                                                f"(use side x-, x+, y-, y+ or azimuth 0/90/180/270 deg)", RAW))
                return
            along = s.depth if round(az) % 180 == 0 else s.width
            if w > along + G_TOL:
                errors.append((lp, f"a port {w:g} m wide does not fit on a {along:g} m wide wall of section {s.name}", RAW))
        else:
            r = s.radius_at((loc.z - z0) / (z1 - z0))
            if w > 2 * r + G_TOL:
                errors.append((lp, f"a port {w:g} m wide does not fit on section {s.name} ({2 * r:g} m across)", RAW))


def _check_monitors(errors, plant) -> None:
    """Probes and flux planes inside the vessel, their names unique, their quantities computed."""
    from .schema_monitors import AXES, PROBE_QUANTITIES
    v, mon = plant.vessel, plant.monitors
    _unique(errors, [*mon.probes, *mon.flux_planes], "monitors")
    hx, hy = v.half_extents_xy()
    box = ((-hx, hx), (-hy, hy), (v.z_bottom, v.z_top))

    def outside(c, axes):
        return any(not (box[a][0] - G_TOL <= x <= box[a][1] + G_TOL) for x, a in zip(c, axes))
    for pr in mon.probes:
        p = f"monitors.probes.{pr.name}"
        if pr.kind == "point" and not v.contains(*pr.at, tol=G_TOL):
            errors.append((f"{p}.at", "lies outside the vessel", RAW))
        if pr.kind == "plane" and outside((pr.position,), (AXES[pr.axis],)):
            errors.append((f"{p}.position", f"lies outside the vessel along {pr.axis}", RAW))
        if pr.kind == "volume" and any(pr.upper[a] < box[a][0] - G_TOL or pr.lower[a] > box[a][1] + G_TOL
                                       for a in range(3)):
            errors.append((f"{p}.lower", "the box lies outside the vessel", RAW))
        for q in pr.quantities:
            need = PROBE_QUANTITIES[q][1]
            if need is not None and need not in plant.physics.effects:
                errors.append((f"{p}.quantities", f"{q} needs the {need} effect in physics.effects", q))
    for fp in mon.flux_planes:
        a = AXES[fp.axis]
        if not (box[a][0] < fp.position < box[a][1]):
            errors.append((f"monitors.flux_planes.{fp.name}.position",
                           f"lies outside the vessel along {fp.axis} ({box[a][0]:g} to {box[a][1]:g} m)", RAW))
    for k, z in enumerate(mon.cross_sections):
        if not (v.z_bottom <= z <= v.z_top):
            errors.append((f"monitors.cross_sections.{k}", f"{z:g} m lies outside the vessel "
                                                          f"(z from {v.z_bottom:g} m to {v.z_top:g} m)", RAW))


def cross_check(plant, raw: dict | None = None):
    errors: list[tuple] = []
    warnings: list[tuple] = []
    v = plant.vessel

    _unique(errors, plant.materials, "materials")
    _unique(errors, plant.solids_inlets, "solids_inlets")
    _unique(errors, plant.solids_outlets, "solids_outlets")
    names = [*(g.name for g in plant.gas_inlets), *(o.name for o in plant.outlets)]
    for n in sorted({n for n in names if names.count(n) > 1}):
        errors.append((f"gas_inlets.{n}", "is also the name of another gas inlet or outlet (gas patch names must be unique)", n))
    materials = [m.name for m in plant.materials]
    gas_names = [g.name for g in plant.gas_inlets]

    for g in plant.gas_inlets:
        _check_location(errors, plant, f"gas_inlets.{g.name}", g.location)
        if g.velocity is not None and g.location.port_area is None and g.location.at == "wall":
            errors.append((f"gas_inlets.{g.name}.velocity", "needs a port size (diameter, or width and height)", RAW))
    from .build import has_jet
    jets = [g.name for g in plant.gas_inlets if has_jet(g.location)]
    if jets and plant.numerics.implicit_convection:
        errors.append(("numerics.implicit_convection", f"cannot be used with the sub-grid jets of "
                       f"{', '.join(jets)}: their torque ledger needs the explicit convection (set it false)",
                       plant.numerics.implicit_convection))
    for o in plant.outlets:
        _check_location(errors, plant, f"outlets.{o.name}", o.location)
    for si in plant.solids_inlets:
        p = f"solids_inlets.{si.name}"
        _check_location(errors, plant, p, si.location)
        if si.material not in materials:
            errors.append((f"{p}.material", f"is not a listed material (have: {', '.join(materials)})", si.material))
        if si.carrier_gas is not None and si.carrier_gas not in gas_names:
            errors.append((f"{p}.carrier_gas", f"is not a gas inlet (have: {', '.join(gas_names) or 'none'})", si.carrier_gas))
    for so in plant.solids_outlets:
        p = f"solids_outlets.{so.name}"
        _check_location(errors, plant, p, so.location)
        if so.return_to is not None and not v.contains(*so.return_to):
            errors.append((f"{p}.return_to", "lies outside the vessel", RAW))

    _check_monitors(errors, plant)

    bed = plant.initial_bed
    span = None
    if bed is not None:
        if bed.material not in materials:
            errors.append(("initial_bed.material", f"is not a listed material (have: {', '.join(materials)})", bed.material))
            return errors, warnings
        z0 = v.z_bottom if bed.z_bottom is None else bed.z_bottom
        if not (v.z_bottom - G_TOL <= z0 < v.z_top):
            errors.append(("initial_bed.z_bottom", f"lies outside the vessel (z from {v.z_bottom:g} m to {v.z_top:g} m)", RAW))
            return errors, warnings
        span = bed_span(plant)
        if span is None:
            errors.append(("initial_bed.mass", f"does not fit in the vessel at solids_fraction {bed.solids_fraction:g}", RAW))
        elif span[1] > v.z_top + G_TOL:
            errors.append(("initial_bed.height", f"reaches z = {span[1]:g} m, above the vessel top ({v.z_top:g} m)", RAW))
            span = None
        if bed.solids_fraction > DENSEST_PACKING:
            errors.append(("initial_bed.solids_fraction", f"is above {DENSEST_PACKING:.4f}, the densest packing of "
                                                          f"equal spheres; use at most {DENSEST_PACKING:.4f} (close "
                                                          f"pack physics.mppic.eps_cp = {plant.physics.mppic.eps_cp:g})",
                           RAW))
        elif plant.physics.solids_model == "mppic" and bed.solids_fraction > plant.physics.mppic.eps_cp + 1e-12:
            warnings.append(("initial_bed.solids_fraction",
                             f"{bed.solids_fraction:g} is above close pack (physics.mppic.eps_cp = "
                             f"{plant.physics.mppic.eps_cp:g}): the packing correction relaxes the bed in the first "
                             f"steps, moving parcels apart"))
        if plant.physics.solids_model == "cghs":
            _check_cgp_restitution(warnings, plant, plant.material(bed.material))

    t_lo, t_hi = 200.0, 3500.0  # range of the gas data (Cantera gri30 NASA polynomials)
    temps = [(f"gas_inlets.{g.name}.temperature", g.temperature) for g in plant.gas_inlets]
    temps += [("gas.temperature", plant.gas.temperature)] if plant.gas.temperature is not None else []
    temps += [("initial_bed.temperature", plant.initial_bed.temperature)] if plant.initial_bed is not None else []
    for path, t in temps:
        if not (t_lo <= t <= t_hi):
            warnings.append((path, f"{t:g} K lies outside {t_lo:g} K to {t_hi:g} K, the range of the gas property data"))

    used = {si.material for si in plant.solids_inlets} | ({bed.material} if bed is not None else set())
    for m in plant.materials:
        if m.name not in used:
            warnings.append((f"materials.{m.name}", "is not used by the initial bed or any solids inlet "
                                                    "(drop an inherited one with {name: ..., remove: true})"))

    # ---- solids balance
    feeds = [s for s in plant.solids_inlets if s.enabled and s.mass_flow > 0]
    draws = [s for s in plant.solids_outlets if s.withdraws]
    changing = bed is None or bed.changing_inventory
    if not changing:
        if feeds and not draws:
            total = sum(s.mass_flow for s in feeds)
            errors.append((f"solids_inlets.{feeds[0].name}.mass_flow",
                           f"feeds {total:g} kg/s of solids with no withdrawal: add a solids_outlets item "
                           f"(mass_flow or level_control) or declare initial_bed.changing_inventory: true", RAW))
        if draws and not feeds:
            errors.append((f"solids_outlets.{draws[0].name}.mode",
                           "withdraws solids with no solids inflow: add a solids_inlets item "
                           "or declare initial_bed.changing_inventory: true", draws[0].mode))
        if feeds and draws and all(d.mode == "mass_flow" for d in draws):
            fin, fout = sum(s.mass_flow for s in feeds), sum(d.mass_flow for d in draws)
            if abs(fin - fout) > 0.01 * max(fin, fout):
                warnings.append((f"solids_outlets.{draws[0].name}.mass_flow",
                                 f"solids in ({fin:g} kg/s) and out ({fout:g} kg/s) differ by more than 1 %: "
                                 f"the inventory will drift (use mode: level_control to hold it)"))

    # ---- pressures vs inventory weight per area
    if span is not None and plant.kind != "vortex_unit" and plant.physics.gravity > 0:
        mass = bed_mass(plant)
        area = v.area_at(span[0])
        weight_pa = mass * plant.physics.gravity / area if area > 0 else 0.0
        tops = [o for o in plant.outlets if o.location.at == "top"]
        bottoms = [g for g in plant.gas_inlets if g.enabled and g.location.at == "bottom" and g.pressure is not None]
        if tops and bottoms and weight_pa > 0:
            p_out = tops[0].pressure
            for g in bottoms:
                dp = g.pressure - p_out
                if abs(dp - weight_pa) > 0.2 * weight_pa:
                    warnings.append((f"gas_inlets.{g.name}.pressure",
                                     f"declares {_kpa(g.pressure)}, {_kpa(dp)} above outlet {tops[0].name} "
                                     f"({_kpa(p_out)}), but the initial bed weighs {_kpa(weight_pa)} per area "
                                     f"({abs(dp - weight_pa) / weight_pa:.0%} apart; more than 20 %)"))

    # ---- parcels vs cells
    if bed is not None and not errors:
        w = parcel_weight(plant)
        n = plant.numerics
        key = next((k for k in ("n_parcels", "parcel_weight", "parcel_diameter") if getattr(n, k) is not None), None)
        if w is not None and key is not None:
            m = plant.material(bed.material)
            d_mean = (6 * m.size.mean_particle_mass_per_density() / math.pi) ** (1 / 3)
            if w < 1 - 1e-9:
                errors.append((f"numerics.{key}", f"gives {w:.3g} particles per parcel: fewer than one "
                                                  f"(use fewer parcels)", RAW))
            else:
                d_parcel = d_mean * w ** (1 / 3)
                h = min(n.cell_size)
                limit = max_parcel_cell_ratio(plant.physics.mppic.eps_cp)
                if d_parcel > limit * h * (1 + 1e-9):
                    shrink = (limit * h / d_parcel) ** 3          # parcel volume factor that fits
                    nearest = {"n_parcels": lambda: f"n_parcels >= {math.ceil(n.n_parcels / shrink)}",
                               "parcel_weight": lambda: f"parcel_weight <= {w * shrink:.4g}",
                               "parcel_diameter": lambda: f"parcel_diameter <= {limit * h * 1000:.4g} mm"}[key]()
                    errors.append((f"numerics.{key}",
                                   f"makes a parcel a sphere of {d_parcel * 1000:.3g} mm, {d_parcel / h:.3g} times the "
                                   f"smallest cell ({h * 1000:.3g} mm): alone it would overpack a cell (at most "
                                   f"{limit:.3g} cells, (6 eps_cp / pi)^(1/3)); use {nearest}, or cells of at least "
                                   f"{d_parcel / limit * 1000:.3g} mm", RAW))
                elif d_parcel > h * (1 + 1e-9):
                    warnings.append((f"numerics.{key}",
                                     f"makes a parcel ({w:.3g} particles of {d_mean * 1e6:.4g} um) a sphere of "
                                     f"{d_parcel * 1000:.3g} mm, larger than the smallest cell ({h * 1000:.3g} mm)"))
    _check_time_step(errors, warnings, plant)
    return errors, warnings


def _check_time_step(errors, warnings, plant):
    """dt_min against the CFL limit of the fastest gas inlet (see the module docstring)."""
    from . import properties
    from .build import _flow_area, gas_inlet_mass_flow, inlet_pressure
    n = plant.numerics
    if n.cell_size is None or errors:
        return
    h = min(n.cell_size)
    fastest = None
    for g in plant.gas_inlets:
        if not g.enabled:
            continue
        try:
            rho = properties.density(properties.mass_fractions_of(g), g.temperature, inlet_pressure(plant, g))
            speed = gas_inlet_mass_flow(plant, g) / (g.location.count * _flow_area(plant, g.location) * rho)
        except Exception:       # a property the other checks refuse
            continue
        if speed > 0 and (fastest is None or speed > fastest[1]):
            fastest = (g.name, speed)
    if fastest is None:
        return
    dt_cfl = n.cfl * h / fastest[1]
    why = (f"gas_inlets.{fastest[0]} enters at {fastest[1]:.3g} m/s: a step of {h * 1000:.3g} mm cells at "
           f"cfl {n.cfl:g} is at most {dt_cfl:.3g} s")
    if n.dt_min > dt_cfl * (1 + 1e-9):
        errors.append(("numerics.dt_min", f"{n.dt_min:.3g} s cannot resolve the inflow ({why}); use dt_min <= "
                                          f"{dt_cfl:.3g} s", RAW))
    elif n.dt_initial > dt_cfl * (1 + 1e-9):
        warnings.append(("numerics.dt_initial", f"{n.dt_initial:.3g} s is above the first step the inflow allows "
                                                f"({why}); the guards will refuse and retry a first step too long"))
