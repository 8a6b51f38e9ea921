"""Plant -> ``solver.scene.Scene``: the one bridge from the design layer into the solver.

Conventions (what the solver sees):

* z up from the vessel bottom (the first section starts at its own z, normally 0); the
  vessel axis at x = y = 0; cylinders and cones centred on it; box sections centred on it
  too (x in [-width/2, width/2], y in [-depth/2, depth/2]).
* Grid: the vessel's bounding box at ``numerics.cell_size`` (per axis): shape =
  ceil(extent / cell); in x and y the grid is centred on the axis (origin = -n h / 2), in z
  it starts at the vessel bottom. A box vessel whose sides are whole numbers of cells is
  covered exactly.
* Gas inlets become fixed mass flows: ``superficial_velocity`` times the cross-section (the
  vessel's at a whole bottom/top, else the port's) times the ideal-gas density at the inlet
  temperature and pressure (declared ``pressure``, else the outlet pressure plus the initial
  bed's weight per area for a bottom inlet, else the outlet pressure); ``velocity`` likewise
  over the port area; ``normal_flow`` at 273.15 K and 101.325 kPa. A wall port with
  ``count: n`` becomes n inlets ``name_1 .. name_n`` sharing the total flow.
* Bottom patches: axis 2, side -1 at the vessel bottom; top: axis 2, side +1; wall ports:
  the x or y normal nearest the azimuth, centred on the wall at height z.
"""
from __future__ import annotations

import math

from . import properties
from .checks import bed_mass, bed_span, parcel_weight
from .templates import PlantError, Problem, _display

__all__ = ["build_scene", "scene_extras", "gas_inlet_mass_flow", "inlet_pressure", "grid_of"]


def _scene():
    from solver import scene
    return scene


def grid_of(plant):
    sc = _scene()
    v = plant.vessel
    hx, hy = v.half_extents_xy()
    cs = plant.numerics.cell_size
    ext = (2 * hx, 2 * hy, v.z_top - v.z_bottom)
    shape = tuple(max(1, math.ceil(e / h * (1 - 1e-9))) for e, h in zip(ext, cs))
    origin = (-shape[0] * cs[0] / 2, -shape[1] * cs[1] / 2, v.z_bottom)
    return sc.Grid(origin=origin, cell_size=tuple(cs), shape=shape)


def _shape(s, z0, z1):
    sc = _scene()
    if s.shape == "cylinder":
        return sc.Cylinder(z_bottom=z0, z_top=z1, radius=s.diameter / 2)
    if s.shape == "cone":
        return sc.Cone(z_bottom=z0, z_top=z1, r_bottom=s.d_bottom / 2, r_top=s.d_top / 2)
    return sc.Box(lower=(-s.width / 2, -s.depth / 2, z0), upper=(s.width / 2, s.depth / 2, z1))


def _internal(i):
    sc = _scene()
    if i.shape == "cylinder":
        return sc.Cylinder(z_bottom=i.z[0], z_top=i.z[1], radius=i.diameter / 2)
    return sc.Box(lower=tuple(i.lower), upper=tuple(i.upper))


def _patches(plant, loc) -> list:
    """PatchLocations of a location (one per port for wall ports with ``count``)."""
    sc = _scene()
    v = plant.vessel
    if loc.at in ("bottom", "top"):
        ox, oy = loc.offset or (0.0, 0.0)
        z = v.z_bottom if loc.at == "bottom" else v.z_top
        side = -1 if loc.at == "bottom" else 1
        if loc.diameter is not None:
            return [sc.PatchLocation(axis=2, side=side, center=(ox, oy, z), shape="disc", radius=loc.diameter / 2)]
        if loc.width is not None:
            return [sc.PatchLocation(axis=2, side=side, center=(ox, oy, z), shape="rect",
                                     half_widths=(loc.width / 2, loc.depth / 2))]
        return [sc.PatchLocation(axis=2, side=side, center=(ox, oy, z), shape="all")]
    out = []
    for k in range(loc.count):
        az = loc.azimuth_rad() + 2 * math.pi * k / loc.count
        c, s = math.cos(az), math.sin(az)
        axis, side = (0, 1 if c >= 0 else -1) if abs(c) >= abs(s) - 1e-12 else (1, 1 if s >= 0 else -1)
        r = v.half_extent_at(loc.z, az)
        center = (r * c if abs(c) > 1e-12 else 0.0, r * s if abs(s) > 1e-12 else 0.0, loc.z)
        if loc.diameter is not None:
            out.append(sc.PatchLocation(axis=axis, side=side, center=center, shape="disc", radius=loc.diameter / 2))
        else:
            out.append(sc.PatchLocation(axis=axis, side=side, center=center, shape="rect",
                                        half_widths=(loc.width / 2, loc.height / 2)))
    return out


def has_jet(loc) -> bool:
    """Whether a gas inlet's location is a wall slot with ``angle_to_tangent``: a sub-grid jet."""
    return loc.at == "wall" and loc.angle_to_tangent is not None and loc.port_area is not None


def _jet(loc, k: int):
    """The jet of port k of a wall slot with ``angle_to_tangent`` (``solver.scene.Jet``), or
    None. The jet turns counter-clockwise seen from above (toward increasing azimuth), tilted
    inward from the wall's tangent by the angle: d = cos(a) t - sin(a) r."""
    if not has_jet(loc):
        return None
    az = loc.azimuth_rad() + 2 * math.pi * k / loc.count
    a = loc.angle_to_tangent
    c, s = math.cos(az), math.sin(az)
    d = (-math.sin(a) * c - math.cos(a) * s, -math.sin(a) * s + math.cos(a) * c, 0.0)
    n = math.hypot(d[0], d[1])
    return _scene().Jet(direction=(d[0] / n, d[1] / n, 0.0), port_area_m2=loc.port_area)


def _flow_area(plant, loc) -> float:
    """Area a velocity of this inlet is taken over (one port)."""
    a = loc.port_area
    if a is not None:
        return a
    v = plant.vessel
    return v.area_at(v.z_bottom if loc.at == "bottom" else v.z_top)


def inlet_pressure(plant, inlet) -> float:
    """Absolute pressure used for an inlet's density (Pa); see module docstring."""
    if inlet.pressure is not None:
        return inlet.pressure
    p_out = plant.outlets[0].pressure if plant.outlets else 101325.0
    if inlet.location.at == "bottom" and plant.initial_bed is not None and plant.kind != "vortex_unit":
        span = bed_span(plant)
        if span is not None:
            area = plant.vessel.area_at(span[0])
            return p_out + bed_mass(plant) * plant.physics.gravity / area
    return p_out


def gas_inlet_mass_flow(plant, inlet) -> float:
    """Total mass flow (kg/s) of a gas inlet over all its ports."""
    Y = properties.mass_fractions_of(inlet)
    if inlet.mass_flow is not None:
        return inlet.mass_flow
    if inlet.normal_flow is not None:
        from .units import NORMAL_P_PA, NORMAL_T_K
        return inlet.normal_flow * properties.density(Y, NORMAL_T_K, NORMAL_P_PA)
    rho = properties.density(Y, inlet.temperature, inlet_pressure(plant, inlet))
    u = inlet.superficial_velocity if inlet.superficial_velocity is not None else inlet.velocity
    return u * _flow_area(plant, inlet.location) * rho * inlet.location.count


def _gas(plant):
    sc = _scene()
    g = plant.gas
    inlets = [i for i in plant.gas_inlets if i.enabled]
    if g.has_composition:
        Y = properties.mass_fractions_of(g)
    elif inlets:
        Y = properties.mass_fractions_of(inlets[0])
    else:
        Y = properties.mole_to_mass({"N2": 0.79, "O2": 0.21})
    T = g.temperature or (plant.initial_bed.temperature if plant.initial_bed else None) or \
        (inlets[0].temperature if inlets else 293.15)
    P = g.pressure or (plant.outlets[0].pressure if plant.outlets else 101325.0)
    tables = None
    if {"heat_transfer", "species"} & set(plant.physics.effects):
        species = properties.GAS_SPECIES
        given = [Y] + [properties.mass_fractions_of(i) for i in inlets]
        if any(y.get("AR", 0.0) > 0 for y in given):
            species = species + ("AR",)
        tables = properties.gas_tables(Y, P, species=species)
    return sc.GasProperties(
        molar_mass_kg_mol=g.molar_mass or properties.molar_mass(Y),
        viscosity_Pa_s=g.viscosity or properties.viscosity(Y, T, P),
        temperature_K=T, pressure_Pa=P, mass_fractions=Y, tables=tables)


#: solids heat capacity when the plant gives neither a value nor a known chemical, J/(kg K)
DEFAULT_HEAT_CAPACITY = 1100.0


def _heat_capacity(plant, m) -> float:
    if m.heat_capacity is not None:
        return m.heat_capacity
    if m.chemical:
        T = plant.initial_bed.temperature if plant.initial_bed is not None else 293.15
        try:
            return properties.solid_heat_capacity(m.chemical, T)
        except ValueError as exc:
            disp = _display(plant.source) if plant.source is not None else "<plant>"
            raise PlantError([Problem(disp, f"materials.{m.name}.chemical", str(exc))]) from None
    return DEFAULT_HEAT_CAPACITY


def _schedule(points, n_patches: int) -> tuple:
    """A plant schedule as the Scene's ((time s, kg/s per patch), ...)."""
    return tuple((p.time, p.mass_flow / n_patches) for p in points)


def _wall_thermal(plant):
    sc = _scene()
    w = plant.vessel.walls
    if w.thermal == "fixed_temperature":
        return sc.WallThermal("temperature", temperature_K=w.temperature, coefficient_W_m2K=w.heat_transfer_coefficient)
    if w.thermal == "heat_flux":
        return sc.WallThermal("heat_flux", heat_flux_W_m2=w.heat_flux)
    return sc.WallThermal()


def _scene_parts(plant):
    sc = _scene()
    v = plant.vessel
    vessel = sc.Vessel(sections=tuple(_shape(s, z0, z1) for s, z0, z1 in v.stack),
                       internals=tuple(_internal(i) for i in v.internals))
    gas_inlets = []
    for g in plant.gas_inlets:
        if not g.enabled:
            continue
        total = gas_inlet_mass_flow(plant, g)
        Y = properties.mass_fractions_of(g)
        patches = _patches(plant, g.location)
        for k, patch in enumerate(patches):
            name = g.name if len(patches) == 1 else f"{g.name}_{k + 1}"
            gas_inlets.append(sc.GasInlet(name=name, location=patch, mass_flow_kg_s=total / len(patches),
                                          temperature_K=g.temperature, mass_fractions=Y,
                                          schedule=_schedule(g.schedule, len(patches)),
                                          schedule_mode=g.schedule_mode, jet=_jet(g.location, k)))
    outlets = []
    for o in plant.outlets:
        patches = _patches(plant, o.location)
        for k, patch in enumerate(patches):
            outlets.append(sc.GasOutlet(name=o.name if len(patches) == 1 else f"{o.name}_{k + 1}",
                                        location=patch, pressure_Pa=o.pressure))
    materials = []
    for m in plant.materials:
        ds, fs = m.size.bins_by_mass()
        materials.append(sc.SolidsMaterial(
            name=m.name, density_kg_m3=m.density, diameters_m=ds, mass_fractions=fs, sphericity=m.sphericity,
            heat_capacity_J_kgK=_heat_capacity(plant, m), restitution=m.restitution, friction=m.friction,
            composition=dict(m.composition)))
    solids_inlets = []
    for s in plant.solids_inlets:
        if not s.enabled:
            continue
        comp = s.composition if s.composition is not None else plant.material(s.material).composition
        for k, patch in enumerate(ps := _patches(plant, s.location)):
            solids_inlets.append(sc.SolidsInlet(
                name=s.name if len(ps) == 1 else f"{s.name}_{k + 1}", location=patch, material=s.material,
                mass_flow_kg_s=s.mass_flow / len(ps), temperature_K=s.temperature, voidage=s.voidage,
                carrier_gas=s.carrier_gas, composition=dict(comp),
                schedule=_schedule(s.schedule, len(ps)), schedule_mode=s.schedule_mode))
    solids_outlets = []
    for s in plant.solids_outlets:
        if not s.enabled:
            continue
        for k, patch in enumerate(ps := _patches(plant, s.location)):
            solids_outlets.append(sc.SolidsOutlet(
                name=s.name if len(ps) == 1 else f"{s.name}_{k + 1}", location=patch, mode=s.mode,
                mass_flow_kg_s=(s.mass_flow or 0.0) / len(ps),
                return_to=tuple(s.return_to) if s.return_to is not None else None,
                target_inventory_kg=s.target_inventory,
                schedule=_schedule(s.schedule, len(ps)), schedule_mode=s.schedule_mode))
    beds = ()
    if plant.initial_bed is not None:
        b = plant.initial_bed
        z0, z1 = bed_span(plant)
        beds = (sc.InitialBed(material=b.material, z_bottom_m=z0, z_top_m=z1, solids_fraction=b.solids_fraction,
                              temperature_K=b.temperature, placement=b.placement, mass_kg=b.mass,
                              r_inner_m=b.outside_radius,
                              composition=dict(b.composition if b.composition is not None
                                               else plant.material(b.material).composition)),)
    ph = plant.physics
    mp = ph.mppic
    physics = sc.Physics(
        solids_model=ph.solids_model,
        drag=sc.DragSpec(model=ph.drag.model, params=dict(ph.drag.params)),
        effects=tuple(ph.effects),
        mppic=sc.MPPICParams(P_s_Pa=mp.P_s, b_exponent=mp.b, eps_cp=mp.eps_cp, eps_reg=mp.eps_reg,
                             e_correction=mp.e_correction, e_wall=mp.e_wall, damping=mp.damping,
                             isotropy=mp.isotropy),
        gravity=(0.0, 0.0, -ph.gravity), wall_thermal=_wall_thermal(plant), coke=_coke_kinetics(plant),
        dem=_dem_params(plant), cghs=_cghs_params(plant), biomass=_biomass_kinetics(plant),
        gas_reactions=_gas_reactions(plant))
    n = plant.numerics
    w = n.parcel_weight
    if n.parcel_diameter is not None:
        w = max(1.0, parcel_weight(plant) or 1.0)
    numerics = sc.Numerics(
        end_time_s=n.end_time, dt_initial_s=n.dt_initial, dt_min_s=n.dt_min, dt_max_s=n.dt_max, cfl=n.cfl,
        parcel_travel_cells=n.parcel_travel_cells, pressure_tolerance=n.pressure_tolerance,
        max_pressure_iterations=n.max_pressure_iterations, n_parcels=n.n_parcels, parcel_weight=w,
        sort_interval_steps=n.sort_interval_steps,
        parcel_capacity=int(n.parcel_capacity) if n.parcel_capacity is not None else None, averaging_start_s=n.averaging_start,
        output_interval_s=n.output_interval, checkpoint_interval_s=n.checkpoint_interval, seed=n.seed,
        guard_retries=n.guard_retries, momentum_convection=n.momentum_convection,
        implicit_convection=n.implicit_convection)
    return dict(grid=grid_of(plant), vessel=vessel, gas=_gas(plant), gas_inlets=tuple(gas_inlets),
                outlets=tuple(outlets), solids_inlets=tuple(solids_inlets), solids_outlets=tuple(solids_outlets),
                materials=tuple(materials), initial_beds=beds, physics=physics, numerics=numerics, name=plant.name,
                flux_planes=_flux_planes(plant))


def _flux_planes(plant):
    """``monitors.flux_planes`` as the solver's FluxPlane (axis index, SI positions)."""
    from .schema_monitors import AXES
    sc = _scene()
    return tuple(sc.FluxPlane(name=f.name, axis=AXES[f.axis], position_m=f.position,
                              lower=tuple(f.lower) if f.lower is not None else None,
                              upper=tuple(f.upper) if f.upper is not None else None)
                 for f in plant.monitors.flux_planes)


def _coke_kinetics(plant):
    """``physics.kinetics`` (reaction -> constants, every one in the plant file, checked by
    the schema) as the solver's CokeKinetics; a constant not given keeps physics.md 7's
    default. ``source`` entries are documentation."""
    from .schema import COKE_KINETICS
    values = {}
    for reaction, constants in plant.physics.kinetics.items():
        for key, v in constants.items():
            if reaction in COKE_KINETICS and key in COKE_KINETICS[reaction]:
                values[COKE_KINETICS[reaction][key]] = float(v)
    return _scene().CokeKinetics(**values)


def _biomass_kinetics(plant):
    """``physics.kinetics`` R0-R3 and ``physics.biomass`` as the solver's BiomassKinetics; a
    constant not given keeps physics.md 5's value (R1's products as a whole when none is given)."""
    from .schema import BIOMASS_KINETICS
    from solver.scene_reactions import PYROLYSIS_PRODUCTS
    values, products = {}, {}
    for reaction, constants in plant.physics.kinetics.items():
        for key, v in constants.items():
            target = BIOMASS_KINETICS.get(reaction, {}).get(key)
            if target is None:
                continue
            if reaction == "R1_pyrolysis" and target in dict(PYROLYSIS_PRODUCTS):
                products[target] = float(v)
            else:
                values[target] = float(v)
    if products:
        values["pyrolysis_products"] = tuple((s, products.get(s, 0.0)) for s, _ in PYROLYSIS_PRODUCTS)
    return _scene().BiomassKinetics(size_floor_m=plant.physics.biomass.size_floor, **values)


def _gas_reactions(plant):
    """The reactions of ``physics.mechanism`` (with ``gas_reactions``), read by Cantera."""
    from . import mechanism
    ph = plant.physics
    if "gas_reactions" not in ph.effects or not ph.mechanism:
        return ()
    disp = _display(plant.source) if plant.source is not None else "<plant>"
    try:
        path = mechanism.resolve(ph.mechanism, plant.source)
        return mechanism.gas_reactions(path, properties.GAS_SPECIES)
    except mechanism.MechanismError as exc:
        raise PlantError([Problem(disp, "physics.mechanism", str(exc), ph.mechanism)]) from None


def build_scene(plant):
    """The solver Scene (pure SI) of a validated plant; a Scene the solver refuses becomes
    a :class:`PlantError` naming the field."""
    sc = _scene()
    disp = _display(plant.source) if plant.source is not None else "<plant>"
    try:
        return sc.Scene(**_scene_parts(plant))
    except sc.SceneError as exc:
        text = str(exc)
        path, _, why = text.partition(": ")
        raise PlantError([Problem(disp, path if why else "", why or text)]) from None


def _cghs_params(plant):
    """The plant's ``physics.cghs`` as the solver's ``CGHSParams``: the real particles'
    restitution and friction are the bed material's (the first material without a bed), and
    the wall restitution too unless ``physics.cghs.e_wall`` sets it."""
    sc = _scene()
    cg = plant.physics.cghs
    mat = None
    if plant.initial_bed is not None:
        mat = next((m for m in plant.materials if m.name == plant.initial_bed.material), None)
    if mat is None and plant.materials:
        mat = plant.materials[0]
    e_p = mat.restitution if mat is not None else 0.9
    mu = mat.friction if mat is not None else 0.3
    e_wall = cg.e_wall if cg.e_wall is not None else e_p
    return sc.CGHSParams(scaling=cg.scaling, e_cgp=cg.e_cgp, e_floor=cg.e_floor, e_wall=e_wall, e_p=e_p, mu=mu,
                         max_rounds=cg.max_rounds, sweeps=cg.sweeps, travel=cg.travel)


def _dem_params(plant):
    """The plant's ``physics.dem`` as the solver's ``DEMParams`` (defaults without one); Hertz
    contact takes Young's modulus and Poisson ratio from the bed's material where the dem
    section leaves them out."""
    sc = _scene()
    dm = plant.physics.dem
    if dm is None:
        return sc.DEMParams()
    mat = None
    if plant.initial_bed is not None:
        mat = next((m for m in plant.materials if m.name == plant.initial_bed.material), None)
    Y = dm.youngs_modulus if dm.youngs_modulus is not None else getattr(mat, "youngs_modulus", None)
    nu = dm.poisson_ratio if dm.poisson_ratio is not None else getattr(mat, "poisson_ratio", None)
    return sc.DEMParams(contact=dm.contact, k_n_N_m=dm.k_n if dm.k_n is not None else 1000.0,
                        k_t_ratio=dm.k_t_ratio, eta_t_ratio=dm.eta_t_ratio, e=dm.e, mu=dm.mu, e_wall=dm.e_wall,
                        mu_wall=dm.mu_wall, youngs_modulus_Pa=Y, poisson_ratio=nu,
                        steps_per_collision=dm.steps_per_collision, reference_speed_m_s=dm.reference_speed,
                        coarse_graining=dm.coarse_graining)


def scene_extras(plant) -> dict:
    """What the plant says that ``solver.scene.Scene`` has no field for yet, in SI, keyed by
    the part it belongs to (walls, CGHS and DEM parameters, kinetics, jet directions, level
    control targets, initial solids composition, ...). The solver can read these until the
    Scene grows the fields."""
    ph, n, b = plant.physics, plant.numerics, plant.initial_bed
    return {
        "walls": plant.vessel.walls.model_dump(),
        "cghs": ph.cghs.model_dump(),
        "dem": ph.dem.model_dump() if ph.dem is not None else None,
        "kinetics": {k: dict(v) for k, v in ph.kinetics.items()},
        "mechanism": ph.mechanism,
        "gas_inlet_jets": {g.name: {"count": g.location.count, "angle_to_tangent_rad": g.location.angle_to_tangent,
                                    "port_area_m2": g.location.port_area}
                           for g in plant.gas_inlets if g.enabled and g.location.at == "wall"},
        "level_control_target_kg": {s.name: (s.target_inventory if s.target_inventory is not None else bed_mass(plant))
                                    for s in plant.solids_outlets if s.enabled and s.mode == "level_control"},
        "initial_bed_composition": dict(b.composition) if b is not None and b.composition is not None else {},
        "materials": {m.name: {"youngs_modulus_Pa": m.youngs_modulus, "poisson_ratio": m.poisson_ratio,
                               "species": {k: v.model_dump() for k, v in m.species.items()}}
                      for m in plant.materials},
        "max_temperature_step_K": n.max_temperature_step,
        "declared_inlet_pressures_Pa": {g.name: g.pressure for g in plant.gas_inlets if g.pressure is not None},
    }
