"""The Scene: everything the solver needs to know about a case, in plain SI numbers.

A Scene is built by the design layer (``reactor_designer.build``) from a plant file; the
solver never sees YAML, pint quantities or plant names. Every part is a frozen dataclass
that checks itself at construction, so a Scene that exists is one the solver can run.

Coordinates: x, y horizontal, z vertical (up); gravity is a vector (default -z). Lengths in
m, times in s, pressures in Pa (absolute), temperatures in K, mass flows in kg/s.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Mapping

import math

__all__ = [
    "Grid", "Cylinder", "Cone", "Box", "Vessel", "PatchLocation", "GasInlet", "GasOutlet",
    "SolidsInlet", "SolidsOutlet", "SolidsMaterial", "InitialBed", "GasProperties",
    "DragSpec", "MPPICParams", "Physics", "Numerics", "Scene", "SceneError", "GasTables", "WallThermal",
    "CokeKinetics", "FluxPlane", "BiomassKinetics", "GasReaction",
]


from .scene_checks import SceneError, _finite, _require  # noqa: F401  (SceneError is part of the API)
from .scene_physics import (SOLIDS_MODELS, CGHSParams, CokeKinetics, DragSpec, GasProperties, GasTables,  # noqa: F401
                            DEMParams, MPPICParams, Physics, WallThermal)
from .scene_reactions import BIOMASS_SPECIES, BiomassKinetics, GasReaction  # noqa: F401


# --------------------------------------------------------------------------- grid
@dataclass(frozen=True)
class Grid:
    """Uniform Cartesian grid: ``shape`` cells of ``cell_size`` starting at ``origin``.

    ``periodic`` per axis; a periodic axis has no walls across it (used by verification
    scenes: Poiseuille channels, settling columns).
    """

    origin: tuple[float, float, float]
    cell_size: tuple[float, float, float]
    shape: tuple[int, int, int]
    periodic: tuple[bool, bool, bool] = (False, False, False)

    def __post_init__(self):
        _require(len(self.origin) == 3 and _finite(self.origin), "grid.origin", self.origin, "must be 3 finite numbers")
        _require(len(self.cell_size) == 3 and all(_finite(h) and h > 0 for h in self.cell_size),
                 "grid.cell_size", self.cell_size, "must be 3 positive lengths in m")
        _require(len(self.shape) == 3 and all(int(n) == n and n >= 1 for n in self.shape),
                 "grid.shape", self.shape, "must be 3 positive integers")

    @property
    def n_cells(self) -> int:
        return self.shape[0] * self.shape[1] * self.shape[2]

    @property
    def cell_volume(self) -> float:
        return self.cell_size[0] * self.cell_size[1] * self.cell_size[2]

    @property
    def upper(self) -> tuple[float, float, float]:
        return tuple(o + n * h for o, n, h in zip(self.origin, self.shape, self.cell_size))


# --------------------------------------------------------------------------- vessel
@dataclass(frozen=True)
class Cylinder:
    """Vertical cylinder from z_bottom to z_top, axis at the vessel axis."""

    z_bottom: float
    z_top: float
    radius: float

    def __post_init__(self):
        _require(self.z_top > self.z_bottom, "cylinder.z_top", self.z_top, "must be above z_bottom")
        _require(self.radius > 0, "cylinder.radius", self.radius, "must be positive")

    def volume(self) -> float:
        return math.pi * self.radius ** 2 * (self.z_top - self.z_bottom)


@dataclass(frozen=True)
class Cone:
    """Vertical frustum from radius r_bottom at z_bottom to r_top at z_top."""

    z_bottom: float
    z_top: float
    r_bottom: float
    r_top: float

    def __post_init__(self):
        _require(self.z_top > self.z_bottom, "cone.z_top", self.z_top, "must be above z_bottom")
        _require(self.r_bottom >= 0 and self.r_top >= 0 and self.r_bottom + self.r_top > 0,
                 "cone radii", (self.r_bottom, self.r_top), "must be non-negative, not both zero")

    def volume(self) -> float:
        h = self.z_top - self.z_bottom
        return math.pi * h * (self.r_bottom ** 2 + self.r_bottom * self.r_top + self.r_top ** 2) / 3.0


@dataclass(frozen=True)
class Box:
    """Axis-aligned box given by its lower and upper corners (absolute coordinates)."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]

    def __post_init__(self):
        _require(all(u > l for l, u in zip(self.lower, self.upper)), "box", (self.lower, self.upper),
                 "upper corner must exceed lower corner on every axis")

    @property
    def z_bottom(self) -> float:
        return self.lower[2]

    @property
    def z_top(self) -> float:
        return self.upper[2]

    def volume(self) -> float:
        return math.prod(u - l for l, u in zip(self.lower, self.upper))


Shape = Cylinder | Cone | Box


@dataclass(frozen=True)
class Vessel:
    """The gas space: the union of stacked sections minus solid internals.

    Cylinders and cones are centred on ``axis_xy``; boxes use absolute coordinates.
    """

    sections: tuple[Shape, ...]
    axis_xy: tuple[float, float] = (0.0, 0.0)
    internals: tuple[Shape, ...] = ()

    def __post_init__(self):
        _require(len(self.sections) >= 1, "vessel.sections", self.sections, "needs at least one section")

    def volume(self) -> float:
        """Analytic volume of the sections (stacked, assumed non-overlapping) less internals."""
        return sum(s.volume() for s in self.sections) - sum(s.volume() for s in self.internals)

    @property
    def z_bottom(self) -> float:
        return min(s.z_bottom for s in self.sections)

    @property
    def z_top(self) -> float:
        return max(s.z_top for s in self.sections)


# --------------------------------------------------------------------------- boundaries
@dataclass(frozen=True)
class PatchLocation:
    """Where a boundary patch sits: on boundary faces whose outward normal is ``axis``/``side``.

    ``axis`` 0, 1, 2 (x, y, z); ``side`` -1 (faces looking toward -axis, e.g. the bottom for
    axis 2) or +1. ``center`` is a point on the patch plane. ``shape``:
    * ``"all"``: every boundary face with that normal whose plane lies within one cell of
      ``center[axis]`` (a whole distributor or a whole top);
    * ``"disc"``: faces whose centre lies within ``radius`` of ``center`` in the plane;
    * ``"rect"``: faces within ``half_widths`` (the two in-plane axes, in axis order).
    """

    axis: int
    side: int
    center: tuple[float, float, float]
    shape: Literal["all", "disc", "rect"] = "all"
    radius: float = 0.0
    half_widths: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        _require(self.axis in (0, 1, 2), "patch.axis", self.axis, "must be 0, 1 or 2")
        _require(self.side in (-1, 1), "patch.side", self.side, "must be -1 or +1")
        _require(self.shape in ("all", "disc", "rect"), "patch.shape", self.shape, "must be all, disc or rect")
        if self.shape == "disc":
            _require(self.radius > 0, "patch.radius", self.radius, "must be positive for a disc")
        if self.shape == "rect":
            _require(all(h > 0 for h in self.half_widths), "patch.half_widths", self.half_widths, "must be positive")


def _check_schedule(what: str, schedule, mode: str) -> None:
    _require(mode in ("ramp", "steps"), f"{what}.schedule_mode", mode, "must be ramp or steps")
    times = [p[0] for p in schedule]
    _require(all(len(p) == 2 and _finite(p[0]) and _finite(p[1]) and p[1] >= 0 for p in schedule),
             f"{what}.schedule", schedule, "must be (time s, mass flow kg/s) pairs with non-negative flows")
    _require(all(b > a for a, b in zip(times, times[1:])), f"{what}.schedule", times,
             "times must increase")


@dataclass(frozen=True)
class Jet:
    """A sub-grid port's jet: the gas leaves a port of ``port_area_m2`` along ``direction``
    (a unit vector, into the vessel) at ``mass_flow / (rho port_area)``.

    The patch's faces carry the port's mass exactly, at the faces' own (lower) normal speed;
    the momentum the jet brings beyond that enters the cells behind the faces as a source
    (``solver.gas.jets``): a vortex unit's slots, 1 mm wide at 10 degrees to the wall."""

    direction: tuple[float, float, float]
    port_area_m2: float

    def __post_init__(self):
        n = math.sqrt(sum(float(c) ** 2 for c in self.direction))
        _require(len(self.direction) == 3 and abs(n - 1.0) < 1e-6, "jet.direction", self.direction,
                 "must be a unit 3-vector")
        _require(self.port_area_m2 > 0 and _finite(self.port_area_m2), "jet.port_area", self.port_area_m2,
                 "must be a positive area in m^2")


@dataclass(frozen=True)
class GasInlet:
    """A gas inflow with a fixed mass flow, spread uniformly over the patch's faces.

    ``schedule``: optional ((time_s, mass_flow_kg_s), ...) replacing ``mass_flow_kg_s`` in
    time: ``ramp`` interpolates linearly between the points (constant outside), ``steps``
    holds each value from its time on (``mass_flow_kg_s`` before the first). ``jet``: the
    direction and area of a port narrower than its faces (``Jet``), or None (the gas enters
    along the faces' normal)."""

    name: str
    location: PatchLocation
    mass_flow_kg_s: float
    temperature_K: float
    mass_fractions: Mapping[str, float] = field(default_factory=lambda: {"N2": 0.767, "O2": 0.233})
    schedule: tuple[tuple[float, float], ...] = ()
    schedule_mode: Literal["ramp", "steps"] = "ramp"
    jet: "Jet | None" = None

    def __post_init__(self):
        _check_schedule(f"gas_inlets.{self.name}", self.schedule, self.schedule_mode)
        _require(self.mass_flow_kg_s >= 0 and _finite(self.mass_flow_kg_s), f"gas_inlets.{self.name}.mass_flow",
                 self.mass_flow_kg_s, "must be a finite non-negative mass flow in kg/s")
        _require(self.temperature_K > 0, f"gas_inlets.{self.name}.temperature", self.temperature_K, "must be above 0 K")


@dataclass(frozen=True)
class GasOutlet:
    """A pressure outlet: the face pressure is held at ``pressure_Pa`` (absolute)."""

    name: str
    location: PatchLocation
    pressure_Pa: float

    def __post_init__(self):
        _require(self.pressure_Pa > 0, f"outlets.{self.name}.pressure", self.pressure_Pa, "must be a positive absolute pressure")


@dataclass(frozen=True)
class SolidsInlet:
    """Solids fed at a mass flow through a patch (with carrier gas given as a GasInlet)."""

    name: str
    location: PatchLocation
    material: str
    mass_flow_kg_s: float
    temperature_K: float
    voidage: float = 0.9
    carrier_gas: str | None = None
    composition: Mapping[str, float] = field(default_factory=dict)
    schedule: tuple[tuple[float, float], ...] = ()
    schedule_mode: Literal["ramp", "steps"] = "ramp"

    def __post_init__(self):
        _check_schedule(f"solids_inlets.{self.name}", self.schedule, self.schedule_mode)
        _require(self.mass_flow_kg_s >= 0, f"solids_inlets.{self.name}.mass_flow", self.mass_flow_kg_s, "must be non-negative")
        _require(0 < self.voidage < 1, f"solids_inlets.{self.name}.voidage", self.voidage, "must lie in (0, 1)")


@dataclass(frozen=True)
class SolidsOutlet:
    """Solids withdrawn from a patch region: at a mass flow, by level control, or freely;
    or, ``cyclone_return``, solids that left with the gas there returned at ``return_to``.

    ``target_inventory_kg``: level control's inventory (None: the initial inventory);
    ``schedule``/``schedule_mode`` as for a gas inlet (mass_flow mode)."""

    name: str
    location: PatchLocation
    mode: Literal["free", "mass_flow", "level_control", "cyclone_return"] = "free"
    mass_flow_kg_s: float = 0.0
    return_to: tuple[float, float, float] | None = None
    target_inventory_kg: float | None = None
    schedule: tuple[tuple[float, float], ...] = ()
    schedule_mode: Literal["ramp", "steps"] = "ramp"

    def __post_init__(self):
        w = f"solids_outlets.{self.name}"
        _require(self.mode in ("free", "mass_flow", "level_control", "cyclone_return"), f"{w}.mode", self.mode,
                 "must be free, mass_flow, level_control or cyclone_return")
        _require(self.mass_flow_kg_s >= 0 and _finite(self.mass_flow_kg_s), f"{w}.mass_flow", self.mass_flow_kg_s,
                 "must be a finite non-negative mass flow in kg/s")
        _require(self.mode != "cyclone_return" or self.return_to is not None, f"{w}.return_to", self.return_to,
                 "is needed for a cyclone return ([x, y, z] in m)")
        _require(self.target_inventory_kg is None or self.target_inventory_kg > 0, f"{w}.target_inventory",
                 self.target_inventory_kg, "must be a positive mass in kg")
        _check_schedule(w, self.schedule, self.schedule_mode)


# --------------------------------------------------------------------------- materials
@dataclass(frozen=True)
class SolidsMaterial:
    """A particulate material. Sizes as a discrete distribution by mass.

    ``diameters_m`` and ``mass_fractions`` have equal length; fractions sum to 1.
    ``sphericity`` enters Ergun-type drag terms through phi * d_p.
    """

    name: str
    density_kg_m3: float
    diameters_m: tuple[float, ...]
    mass_fractions: tuple[float, ...] = (1.0,)
    sphericity: float = 1.0
    heat_capacity_J_kgK: float = 1100.0
    restitution: float = 0.9
    friction: float = 0.3
    composition: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self):
        n = f"materials.{self.name}"
        _require(self.density_kg_m3 > 0, f"{n}.density", self.density_kg_m3, "must be positive")
        _require(len(self.diameters_m) >= 1 and all(d > 0 for d in self.diameters_m), f"{n}.diameters",
                 self.diameters_m, "must be positive")
        _require(len(self.mass_fractions) == len(self.diameters_m), f"{n}.mass_fractions", self.mass_fractions,
                 "needs one fraction per diameter")
        _require(all(f >= 0 for f in self.mass_fractions) and abs(sum(self.mass_fractions) - 1) < 1e-6,
                 f"{n}.mass_fractions", self.mass_fractions, "must be non-negative and sum to 1")
        _require(0 < self.sphericity <= 1, f"{n}.sphericity", self.sphericity, "must lie in (0, 1]")
        _require(0 <= self.restitution <= 1, f"{n}.restitution", self.restitution, "must lie in [0, 1]")

    @property
    def sauter_diameter_m(self) -> float:
        return 1.0 / sum(f / d for f, d in zip(self.mass_fractions, self.diameters_m))


@dataclass(frozen=True)
class InitialBed:
    """Initial solids: ``material`` filling the vessel between two heights at ``solids_fraction``.

    ``mass_kg``: when given, the bed holds exactly this mass (the solids fraction is then
    that mass over the solver's gas-cell volume between the heights, which the stair-step
    vessel makes differ from the plant's smooth one). ``r_inner_m``: only the gas cells whose
    centre lies beyond that radius from the vertical axis x = y = 0 (an annulus)."""

    material: str
    z_bottom_m: float
    z_top_m: float
    solids_fraction: float
    temperature_K: float = 300.0
    placement: Literal["lattice", "random"] = "lattice"
    mass_kg: float | None = None
    composition: Mapping[str, float] = field(default_factory=dict)
    r_inner_m: float | None = None

    def __post_init__(self):
        _require(self.r_inner_m is None or (self.r_inner_m >= 0 and _finite(self.r_inner_m)),
                 "initial_bed.outside_radius", self.r_inner_m, "must be a non-negative radius in m")
        _require(self.z_top_m > self.z_bottom_m, "initial_bed.height", self.z_top_m - self.z_bottom_m, "must be positive")
        _require(0 < self.solids_fraction < 1, "initial_bed.solids_fraction", self.solids_fraction, "must lie in (0, 1)")
        _require(self.mass_kg is None or (self.mass_kg > 0 and _finite(self.mass_kg)), "initial_bed.mass",
                 self.mass_kg, "must be a positive mass in kg")


#: the largest gas CFL a step may take with ``numerics.implicit_convection``
MAX_IMPLICIT_CFL = 4.0


@dataclass(frozen=True)
class Numerics:
    """Time stepping, parcels and output cadence.

    Parcels: give ``n_parcels`` (total in the initial bed) or ``parcel_weight`` (real
    particles per parcel); ``n_parcels`` wins when both are set. The parcel store holds
    ``parcel_capacity`` parcels when given, else ``parcel_capacity_factor`` times the initial
    bed's plus room for what the solids inlets feed (``solver.parcels.solids_flow``).
    """

    end_time_s: float = 1.0
    dt_initial_s: float = 1e-4
    dt_min_s: float = 1e-7
    dt_max_s: float = 1e-3
    cfl: float = 0.5
    parcel_travel_cells: float = 0.5
    pressure_tolerance: float = 1e-8
    max_pressure_iterations: int = 500
    n_parcels: int | None = None
    parcel_weight: float | None = None
    parcel_capacity_factor: float = 1.2
    parcel_capacity: int | None = None
    sort_interval_steps: int = 50
    averaging_start_s: float | None = None
    output_interval_s: float = 0.05
    checkpoint_interval_s: float | None = None
    seed: int = 0
    guard_retries: int = 3          # retries (smaller dt) of a step a guard refused, per episode
    #: the gas momentum's convection: ``advective`` (upwind u.grad u, solver.gas.momentum) or
    #: ``conservative`` (upwind fluxes of the faces' control volumes, solver.gas.momentum_flux)
    momentum_convection: Literal["advective", "conservative"] = "advective"
    #: the gas convection beyond a face Courant number of 0.9 point-implicit (solver.gas.momentum),
    #: so that ``cfl`` may exceed 1 (up to MAX_IMPLICIT_CFL)
    implicit_convection: bool = False

    def __post_init__(self):
        _require(self.end_time_s > 0, "numerics.end_time", self.end_time_s, "must be positive")
        _require(0 < self.dt_min_s <= self.dt_initial_s <= self.dt_max_s, "numerics.dt",
                 (self.dt_min_s, self.dt_initial_s, self.dt_max_s), "must satisfy 0 < dt_min <= dt_initial <= dt_max")
        if self.implicit_convection:
            _require(0 < self.cfl <= MAX_IMPLICIT_CFL, "numerics.cfl", self.cfl,
                     f"must lie in (0, {MAX_IMPLICIT_CFL:g}] with implicit_convection")
        else:
            _require(0 < self.cfl <= 1, "numerics.cfl", self.cfl,
                     "must lie in (0, 1] (above 1 needs numerics.implicit_convection: true)")
        _require(0 < self.parcel_travel_cells <= 1, "numerics.parcel_travel_cells", self.parcel_travel_cells, "must lie in (0, 1]")
        _require(0 < self.pressure_tolerance < 1e-2, "numerics.pressure_tolerance", self.pressure_tolerance, "must lie in (0, 1e-2)")
        if self.n_parcels is not None:
            _require(self.n_parcels >= 1, "numerics.n_parcels", self.n_parcels, "must be >= 1")
        if self.parcel_weight is not None:
            _require(self.parcel_weight >= 1, "numerics.parcel_weight", self.parcel_weight, "must be >= 1 particle")
        _require(self.momentum_convection in ("advective", "conservative"), "numerics.momentum_convection",
                 self.momentum_convection, "must be advective or conservative")
        if self.parcel_capacity is not None:
            _require(self.parcel_capacity >= 16, "numerics.parcel_capacity", self.parcel_capacity,
                     "must be >= 16 parcels")


@dataclass(frozen=True)
class FluxPlane:
    """A plane normal to ``axis`` at ``position_m`` through which the solids mass flow is
    counted (``solver.monitors``), over the rectangle ``lower``..``upper`` of the two other
    coordinates (in axis order; None: the whole grid)."""

    name: str
    axis: int
    position_m: float
    lower: tuple[float, float] | None = None
    upper: tuple[float, float] | None = None

    def __post_init__(self):
        w = f"monitors.flux_planes.{self.name}"
        _require(self.axis in (0, 1, 2), f"{w}.axis", self.axis, "must be 0, 1 or 2 (x, y or z)")
        _require(_finite(self.position_m), f"{w}.at", self.position_m, "must be a finite position")
        _require((self.lower is None) == (self.upper is None), f"{w}.lower", self.lower, "needs upper too")
        if self.lower is not None:
            _require(len(self.lower) == 2 and len(self.upper) == 2 and all(u > l for l, u in zip(self.lower, self.upper)),
                     f"{w}.upper", self.upper, "must be above lower in both in-plane coordinates")


# --------------------------------------------------------------------------- scene
@dataclass(frozen=True)
class Scene:
    grid: Grid
    vessel: Vessel
    gas: GasProperties = field(default_factory=GasProperties)
    gas_inlets: tuple[GasInlet, ...] = ()
    outlets: tuple[GasOutlet, ...] = ()
    solids_inlets: tuple[SolidsInlet, ...] = ()
    solids_outlets: tuple[SolidsOutlet, ...] = ()
    materials: tuple[SolidsMaterial, ...] = ()
    initial_beds: tuple[InitialBed, ...] = ()
    physics: Physics = field(default_factory=Physics)
    numerics: Numerics = field(default_factory=Numerics)
    name: str = "scene"
    flux_planes: tuple[FluxPlane, ...] = ()

    def __post_init__(self):
        names = [m.name for m in self.materials]
        for bed in self.initial_beds:
            _require(bed.material in names, "initial_bed.material", bed.material,
                     f"is not a listed material ({', '.join(names) or 'none'})")
        for si in self.solids_inlets:
            _require(si.material in names, f"solids_inlets.{si.name}.material", si.material, "is not a listed material")
        fnames = [f.name for f in self.flux_planes]
        _require(len(fnames) == len(set(fnames)), "monitors.flux_planes", fnames, "names must be unique")
        for fp in self.flux_planes:
            lo, hi = self.grid.origin[fp.axis], self.grid.upper[fp.axis]
            _require(lo < fp.position_m < hi, f"monitors.flux_planes.{fp.name}.at", fp.position_m,
                     f"must lie inside the grid ({lo:g} to {hi:g} m along the axis)")
        pnames = [p.name for p in (*self.gas_inlets, *self.outlets)]
        _require(len(pnames) == len(set(pnames)), "patch names", pnames, "must be unique")
        jets = [g.name for g in self.gas_inlets if g.jet is not None]
        _require(not (jets and self.numerics.implicit_convection), "numerics.implicit_convection",
                 self.numerics.implicit_convection,
                 f"cannot be used with the sub-grid jets of {', '.join(jets)}: their torque ledger needs the explicit "
                 "convection (set it false)")

    def material(self, name: str) -> SolidsMaterial:
        for m in self.materials:
            if m.name == name:
                return m
        raise SceneError(f"material: {name!r} is not defined")
