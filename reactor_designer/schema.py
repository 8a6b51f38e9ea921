"""The plant schema: what a plant file may say, as pydantic models holding SI floats.

Top-level keys of a plant (see README for a tour):

``name, kind, description, extends, sources, vessel, gas, gas_inlets, solids_inlets,
solids_outlets, outlets, materials, initial_bed, physics, numerics, monitors``

After validation every dimensional attribute is an SI float (``inlet.temperature`` in K,
``outlet.pressure`` in Pa, ``material.size.mono`` in m, ...). Unknown keys are errors.
Cross-checks between parts (references, positions, balances) live in ``checks.py``.
"""
from __future__ import annotations

from typing import Any, Literal, Optional

from pydantic import Field, PrivateAttr, field_validator, model_validator

from .quantities import (GAS_SPECIES, Acceleration, Fraction, MassFlow, MolarMass, Name, NonNegInt, NonNegNumber,
                         NormalFlow, Num, PositiveInt, Length, PositiveNumber, PosLength, PosTime, Pressure, Restitution,
                         Stiffness, Stress, TempDiff, Temperature, Time, Velocity, Viscosity, check_fractions)
from .schema_base import Base
from .schema_solids import (InitialBed, Lognormal, Material, SchedulePoint, SizeDistribution, SolidsInlet, SolidsOutlet,
                            check_schedule,
                            SpeciesProps)
from .schema_monitors import Monitors
from .schema_vessel import Location, Vessel

__all__ = ["Plant", "GasComposition", "GasInlet", "SolidsInlet", "SolidsOutlet", "Outlet", "Material",
           "SizeDistribution", "InitialBed", "Physics", "Drag", "MPPIC", "CGHS", "DEM", "Numerics", "Source",
           "Gas", "KINDS", "DRAG_MODELS", "EFFECTS", "Location", "Vessel", "Lognormal", "SpeciesProps"]

KINDS = ("fcc_regenerator", "bubbling_bed", "gasifier", "vortex_unit")

# Drag laws of physics.md section 3 (solver.drag.MODELS implements them; optional variants too).
# Kept equal to solver.drag.MODELS by tests/test_validation.py (validation imports no Taichi).
DRAG_MODELS = ("wen_yu", "gidaspow", "syamlal_obrien", "bvk", "tgs", "tpkkv", "radl2014", "sarkar2016",
               "gao2018", "schiller_naumann", "gidaspow_blend", "tgs_mfix", "tgs_openfoam", "radl2014_cfdem",
               "of_ergun_wen_yu", "of_plessis_masliyah")
# Effects the solver knows or plans (solver.effects REGISTRY | PLANNED; kept equal by
# tests/test_validation.py so validation needs no Taichi).
EFFECTS = ("heat_transfer", "species", "coke_combustion", "drying", "pyrolysis", "char_gasification",
           "gas_reactions", "wall_heat")


# --------------------------------------------------------------------------- gas
class GasComposition(Base):
    """Exactly one of ``mass_fractions`` or ``mole_fractions`` (species of the gas set)."""

    mass_fractions: Optional[dict[str, Fraction]] = None
    mole_fractions: Optional[dict[str, Fraction]] = None

    @field_validator("mass_fractions", "mole_fractions")
    @classmethod
    def _fractions(cls, v, info):
        if v is not None:
            check_fractions(v, GAS_SPECIES, info.field_name.replace("_", " "))
        return v

    @model_validator(mode="after")
    def _one_composition(self):
        given = [k for k in ("mass_fractions", "mole_fractions") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError("give mass_fractions or mole_fractions, not both")
        return self

    @property
    def has_composition(self) -> bool:
        return self.mass_fractions is not None or self.mole_fractions is not None


FLOW_KEYS = ("velocity", "superficial_velocity", "mass_flow", "normal_flow")


class GasInlet(GasComposition):
    """A gas inflow. Give exactly one of:

    * ``mass_flow`` ("3.17 kg/s", "82 t/h"),
    * ``normal_flow`` ("40 Nm3/h", volume at 273.15 K and 101.325 kPa),
    * ``superficial_velocity`` (over the vessel cross-section at the inlet),
    * ``velocity`` (through the port's own area: disc or rectangle).

    ``pressure`` is the expected absolute pressure at the inlet (a result of the run; used to
    turn velocities into mass flows and cross-checked against the bed weight).
    """

    name: Name
    location: Location
    velocity: Optional[Velocity] = None
    superficial_velocity: Optional[Velocity] = None
    mass_flow: Optional[MassFlow] = None
    normal_flow: Optional[NormalFlow] = None
    pressure: Optional[Pressure] = None
    temperature: Temperature
    schedule: list[SchedulePoint] = Field(default_factory=list)
    schedule_mode: Literal["ramp", "steps"] = "ramp"
    enabled: bool = True

    @field_validator("schedule")
    @classmethod
    def _schedule(cls, v):
        return check_schedule(v)

    @model_validator(mode="after")
    def _one_flow(self):
        given = [k for k in FLOW_KEYS if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of {', '.join(FLOW_KEYS)} (got {', '.join(given) or 'none'})")
        if not self.has_composition:
            raise ValueError("needs a composition: mass_fractions or mole_fractions")
        return self

    @property
    def flow_key(self) -> str:
        return next(k for k in FLOW_KEYS if getattr(self, k) is not None)


class Gas(GasComposition):
    """The gas filling the vessel at the start (defaults: the first gas inlet's composition,
    the initial bed's temperature, the first outlet's pressure). ``viscosity`` and
    ``molar_mass`` override the values computed from the composition (e.g. "air 1.8e-5 Pa s")."""

    temperature: Optional[Temperature] = None
    pressure: Optional[Pressure] = None
    viscosity: Optional[Viscosity] = None
    molar_mass: Optional[MolarMass] = None


class Outlet(Base):
    """A gas pressure outlet (absolute pressure held at its faces)."""

    name: Name
    location: Location
    pressure: Pressure


# --------------------------------------------------------------------------- physics
class Drag(Base):
    """Drag law: ``model`` (a name of solver.drag.MODELS) and its ``params``; a plain name
    (``drag: bvk``) is shorthand for ``{model: bvk}``."""

    model: str
    params: dict[str, float] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any):
        if isinstance(data, str):
            return {"model": data}
        return data

    @field_validator("model")
    @classmethod
    def _known(cls, v):
        if v not in DRAG_MODELS:
            raise ValueError(f"is not a known drag law (known: {', '.join(DRAG_MODELS)})")
        return v


class MPPIC(Base):
    """MP-PIC solid stress tau_s = P_s eps_s^b / max(eps_cp - eps_s, eps_reg (1 - eps_s))
    (Harris & Crighton 1994) and the bounded velocity correction (Snider 2001)."""

    P_s: Stress = 1.0
    b: Num(1.0) = 3.0
    eps_cp: Num(0.3, 0.75, hi_open=True) = 0.6
    eps_reg: PositiveNumber = 1e-8
    e_correction: Restitution = 0.85
    e_wall: Restitution = 0.9
    damping: bool = True
    isotropy: bool = True


class CGHS(Base):
    """Coarse-grained hard spheres (Lu, Li, Benyahia 2017): collision-parameter scaling
    ``M1``..``M5`` (physics.md 2b) of the bed material's restitution; ``e_cgp`` sets the CGP
    restitution directly; ``e_floor`` bounds it from below where M5 has no answer; ``e_wall``
    the CGPs' wall restitution (default: the material's, not scaled);
    ``max_rounds`` collision rounds per collision step; ``sweeps`` overlap-removal sweeps
    after each; ``travel``: the relative travel of
    two CGPs per collision step, in the smallest CGP diameter (``solver.solids.cghs``)."""

    scaling: Literal["M1", "M2", "M3", "M4", "M5"] = "M5"
    e_cgp: Optional[Num(0.0, 1.0, lo_open=True)] = None
    e_floor: Num(0.0, 1.0, lo_open=True, hi_open=True) = 0.05
    e_wall: Optional[Restitution] = None
    max_rounds: PositiveInt = 8
    sweeps: PositiveInt = 2
    travel: Num(0.0, 0.25, lo_open=True) = 0.1


class DEM(Base):
    """Soft-sphere DEM (Cundall & Strack 1979): ``linear`` spring-dashpot with ``k_n`` or
    ``hertz`` (Hertz–Mindlin, from the material's Young's modulus and Poisson ratio)."""

    contact: Literal["linear", "hertz"] = "linear"
    k_n: Optional[Stiffness] = None
    k_t_ratio: PositiveNumber = 2.0 / 7.0
    eta_t_ratio: NonNegNumber = 0.5
    e: Num(0.0, 1.0, lo_open=True) = 0.9
    mu: NonNegNumber = 0.3
    e_wall: Optional[Num(0.0, 1.0, lo_open=True)] = None
    mu_wall: Optional[NonNegNumber] = None
    youngs_modulus: Optional[Stress] = None
    poisson_ratio: Optional[Num(0.0, 0.5, hi_open=True)] = None
    steps_per_collision: Num(20.0) = 50.0
    reference_speed: Velocity = 1.0
    coarse_graining: Literal["M1", "M2", "M3", "M4"] = "M1"

    @model_validator(mode="after")
    def _contact(self):
        if self.contact == "linear" and self.k_n is None:
            raise ValueError("linear contact needs k_n (e.g. \"1000 N/m\")")
        return self


#: the plant file's coke kinetics (physics.kinetics.<reaction>.<constant>) -> the solver's
#: ``CokeKinetics`` field each sets (physics.md 7; the template lists them with sources)
COKE_KINETICS = {
    "coke_carbon_burn": {"A_per_atm_s": "carbon_A_per_atm_s", "T_a_K": "carbon_T_a_K"},
    "coke_hydrogen_burn": {"ratio_to_carbon": "hydrogen_ratio"},
    "surface_co_co2": {"A": "co_co2_A", "T_a_K": "co_co2_T_a_K"},
    "co_oxidation": {"A_kmol": "co_ox_A_kmol", "T_a_K": "co_ox_T_a_K", "order_O2": "order_O2",
                     "order_H2O": "order_H2O"},
}


#: the plant file's biomass kinetics (physics.kinetics.<reaction>.<constant>) -> the solver's
#: ``BiomassKinetics`` field each sets (physics.md 5); R1's product coefficients are its
#: ``CO``, ``CO2``, ``CH4``, ``H2``, ``C`` (kmol per kmol volatiles). R4 and R5 live in the
#: mechanism (``physics.mechanism``), not here
BIOMASS_KINETICS = {
    "R0_drying": {"A_per_s": "drying_A_per_s", "T_a_K": "drying_T_a_K"},
    "R1_pyrolysis": {"A_per_s": "pyrolysis_A_per_s", "E_J_kmol": "pyrolysis_E_J_kmol",
                     "heat_J_kg": "heat_of_pyrolysis_J_kg", "CO": "CO", "CO2": "CO2", "CH4": "CH4", "H2": "H2",
                     "C": "C"},
    "R2_boudouard": {"A_kin": "boudouard_A_kin", "E_J_kmol": "boudouard_E_J_kmol", "A_diff": "boudouard_A_diff"},
    "R3_steam_gasification": {"A_kin": "steam_A_kin", "E_J_kmol": "steam_E_J_kmol", "A_diff": "steam_A_diff"},
}
#: reactions a plant may list under physics.kinetics, with their constants
KINETICS = COKE_KINETICS | BIOMASS_KINETICS
#: signed constants (everything else must be >= 0)
_SIGNED = {("R1_pyrolysis", "heat_J_kg")}


class Biomass(Base):
    """Biomass particles (``drying``, ``pyrolysis``, ``char_gasification``): a converted
    particle (char and ash) smaller than ``size_floor`` is removed and counted as spent."""

    size_floor: Length = 0.3e-3


class Physics(Base):
    """What physics runs: ``solids_model``, ``drag``, ``effects`` and their parameters.
    ``gravity`` is the magnitude along -z. ``kinetics`` keeps every rate constant in the plant
    file (reaction name -> constants: the coke burn's and the biomass R0-R3); ``mechanism``
    names a Cantera-format YAML file for the gas reactions (``gas_reactions``: R4, R5 of the
    gasifier, ``reactor_designer.mechanism``); ``biomass`` the biomass particles' size floor."""

    solids_model: Literal["mppic", "cghs", "dem"] = "mppic"
    drag: Drag = Field(default_factory=lambda: Drag(model="gidaspow"))
    effects: list[str] = Field(default_factory=list)
    mppic: MPPIC = Field(default_factory=MPPIC)
    cghs: CGHS = Field(default_factory=CGHS)
    dem: Optional[DEM] = None
    gravity: Acceleration = 9.80665
    kinetics: dict[str, dict[str, float | str]] = Field(default_factory=dict)
    mechanism: Optional[str] = None
    biomass: Biomass = Field(default_factory=Biomass)

    @field_validator("effects")
    @classmethod
    def _effects(cls, v):
        bad = [e for e in v if e not in EFFECTS]
        if bad:
            raise ValueError(f"{', '.join(map(repr, bad))} is not a known effect (known: {', '.join(EFFECTS)})")
        if len(set(v)) != len(v):
            raise ValueError("lists an effect twice")
        return v

    @field_validator("kinetics")
    @classmethod
    def _kinetics(cls, v):
        for reaction, constants in v.items():
            if reaction not in KINETICS:
                if reaction.startswith(("R4", "R5")):
                    raise ValueError(f"{reaction}: gas-phase reactions come from physics.mechanism (a Cantera-format "
                                     "YAML file), not physics.kinetics")
                continue                           # another effect's reaction
            known = KINETICS[reaction]
            for const, value in constants.items():
                if const == "source":
                    continue
                if const not in known:
                    raise ValueError(f"{reaction}.{const}: not a constant of {reaction} "
                                     f"(known: {', '.join(known)}, source)")
                try:
                    x = float(value)            # YAML reads 1.069e8 (no sign in the exponent) as text
                except (TypeError, ValueError):
                    x = float("nan")
                if (reaction, const) in _SIGNED and abs(x) < float("inf"):
                    constants[const] = x
                    continue
                if not (0 <= x < float("inf")):
                    raise ValueError(f"{reaction}.{const}: {value!r} must be a finite non-negative number")
                constants[const] = x
        return v

    @model_validator(mode="after")
    def _mechanism(self):
        if "gas_reactions" in self.effects and not self.mechanism:
            raise ValueError("effect gas_reactions needs physics.mechanism (a Cantera-format YAML file, e.g. "
                             "biomass_gas_reactions.yaml from templates/mechanisms)")
        return self

    @model_validator(mode="after")
    def _dem(self):
        if self.solids_model == "dem" and self.dem is None:
            raise ValueError("solids_model dem needs a dem: section (k_n, e, mu, ...)")
        return self


# --------------------------------------------------------------------------- numerics
def _cell_size(value: Any):
    if isinstance(value, (list, tuple)):
        if len(value) != 3:
            raise ValueError("must be one length or three (x, y, z)")
        return tuple(value)
    return (value, value, value)


class Numerics(Base):
    """Grid, parcels, time stepping and output. ``cell_size`` is one length or [dx, dy, dz];
    or give ``cells: [nx, ny, nz]`` to divide the vessel's bounding box into that many.
    Parcels: exactly one of ``n_parcels`` (in the initial bed), ``parcel_weight`` (real
    particles per parcel) or ``parcel_diameter`` (a parcel as a sphere of that diameter).
    ``parcel_capacity``: parcels the store holds (default: 1.2 x the initial bed's plus what
    the solids inlets feed, see the README's "Solids flowing through").
    ``momentum_convection``: ``advective`` (default) or ``conservative`` (flux form: what leaves
    one control volume enters the next; a vortex unit's swirl needs it, README "Vortex unit").
    ``implicit_convection``: the gas convection beyond a face Courant number of 0.9 point-implicit
    (``solver.gas.momentum``), so that ``cfl`` may go above 1, up to 4 (README "Running")."""

    cell_size: Optional[tuple[PosLength, PosLength, PosLength]] = None
    cells: Optional[tuple[PositiveInt, PositiveInt, PositiveInt]] = None
    n_parcels: Optional[PositiveInt] = None
    parcel_weight: Optional[Num(1.0)] = None
    parcel_diameter: Optional[PosLength] = None
    end_time: PosTime
    averaging_start: Optional[Time] = None
    dt_min: PosTime = 1e-7
    dt_initial: PosTime = 1e-4
    dt_max: PosTime = 1e-3
    implicit_convection: bool = False          # before cfl: its check reads it
    cfl: Num(0.0, 4.0, lo_open=True) = 0.5
    parcel_travel_cells: Num(0.0, 1.0, lo_open=True) = 0.5
    max_temperature_step: Optional[TempDiff] = None
    pressure_tolerance: Num(0.0, 1e-2, lo_open=True, hi_open=True) = 1e-8
    max_pressure_iterations: PositiveInt = 500
    sort_interval_steps: PositiveInt = 50
    parcel_capacity: Optional[Num(16, integer=True)] = None
    output_interval: PosTime = 0.05
    checkpoint_interval: Optional[PosTime] = None
    seed: NonNegInt = 0
    guard_retries: NonNegInt = 3
    momentum_convection: Literal["advective", "conservative"] = "advective"

    _cs = field_validator("cell_size", mode="before")(classmethod(lambda cls, v: _cell_size(v)))

    @model_validator(mode="after")
    def _consistent(self):
        if (self.cell_size is None) == (self.cells is None):
            raise ValueError("give exactly one of cell_size or cells")
        given = [k for k in ("n_parcels", "parcel_weight", "parcel_diameter") if getattr(self, k) is not None]
        if len(given) > 1:
            raise ValueError(f"give one of n_parcels, parcel_weight, parcel_diameter (got {', '.join(given)})")
        return self

    @field_validator("cfl")
    @classmethod
    def _explicit_cfl(cls, v, info):
        if v > 1.0 and not info.data.get("implicit_convection", False):
            raise ValueError("is above 1, which the explicit gas convection cannot take: use cfl <= 1, or set "
                             "numerics.implicit_convection: true (cfl up to 4)")
        return v

    @field_validator("averaging_start")
    @classmethod
    def _before_end(cls, v, info):
        end = info.data.get("end_time")
        if v is not None and end is not None and v >= end:
            raise ValueError(f"must be before end_time ({end:g} s)")
        return v

    @field_validator("dt_max")
    @classmethod
    def _dt_order(cls, v, info):
        lo, mid = info.data.get("dt_min"), info.data.get("dt_initial")
        if lo is not None and mid is not None and not (lo <= mid <= v):
            raise ValueError(f"time steps must satisfy dt_min <= dt_initial <= dt_max "
                             f"(got {lo:g} s, {mid:g} s, {v:g} s)")
        return v


# --------------------------------------------------------------------------- plant
class Source(Base):
    """Where numbers come from: ``ref`` (a physics.md section or a citation), what it
    ``covers``, and its ``basis``: measured, literature, representative or assumed."""

    ref: str
    covers: str
    basis: Literal["measured", "literature", "representative", "assumed", "study_setup"]


class Plant(Base):
    name: Name
    kind: Literal["fcc_regenerator", "bubbling_bed", "gasifier", "vortex_unit"]
    description: str
    extends: Optional[str] = None
    sources: list[Source] = Field(default_factory=list)
    vessel: Vessel
    gas: Gas = Field(default_factory=Gas)
    gas_inlets: list[GasInlet] = Field(default_factory=list)
    solids_inlets: list[SolidsInlet] = Field(default_factory=list)
    solids_outlets: list[SolidsOutlet] = Field(default_factory=list)
    outlets: list[Outlet] = Field(default_factory=list)
    materials: list[Material]
    initial_bed: Optional[InitialBed] = None
    physics: Physics = Field(default_factory=Physics)
    numerics: Numerics
    monitors: Monitors = Field(default_factory=Monitors)

    _raw: dict = PrivateAttr(default_factory=dict)
    _source: Any = PrivateAttr(default=None)
    _warnings: list = PrivateAttr(default_factory=list)
    _overrides: dict = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _cells(self):
        n = self.numerics
        if n.cells is not None:
            hx, hy = self.vessel.half_extents_xy()
            ext = (2 * hx, 2 * hy, self.vessel.z_top - self.vessel.z_bottom)
            n.cell_size = tuple(e / c for e, c in zip(ext, n.cells))
        return self

    @field_validator("description")
    @classmethod
    def _one_line(cls, v):
        if "\n" in v.strip():
            raise ValueError("must be one line")
        return v.strip()

    @property
    def raw(self) -> dict:
        """The plant file as resolved (extends merged, overrides applied), before validation."""
        return self._raw

    @property
    def source(self):
        """Path of the plant file."""
        return self._source

    @property
    def warnings(self) -> list[str]:
        return self._warnings

    @property
    def overrides(self) -> dict:
        return self._overrides

    def material(self, name: str) -> Material:
        for m in self.materials:
            if m.name == name:
                return m
        raise KeyError(name)

    def gas_inlet(self, name: str) -> GasInlet:
        for g in self.gas_inlets:
            if g.name == name:
                return g
        raise KeyError(name)
