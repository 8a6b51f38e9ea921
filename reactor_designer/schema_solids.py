"""Solids of the plant schema: materials and their size distributions, solids inlets and
withdrawals, the initial bed. Values are SI floats after validation."""
from __future__ import annotations

import math
from typing import Any, Literal, Optional

from pydantic import Field, field_validator, model_validator

from .quantities import (PROXIMATE, SOLID_SPECIES, Coord, Density, Fraction, HeatCapacity, Length, Mass, MassFlow,
                         MolarMass, Name, NonNegNumber, Num, OpenFraction, PosLength, Pressure, Restitution, Stress,
                         Temperature, Time, check_fractions)
from .schema_base import Base
from .schema_vessel import Location

__all__ = ["SolidsInlet", "SolidsOutlet", "SOLIDS_OUTLET_MODES", "Lognormal", "SizeDistribution", "SpeciesProps",
           "Material", "InitialBed"]


def _solid_composition(comp: dict[str, float], what: str) -> None:
    check_fractions(comp, SOLID_SPECIES, what, must_sum_to_one=False)
    prox = [k for k in comp if k in PROXIMATE]
    if prox:
        total = sum(comp[k] for k in prox)
        if abs(total - 1) > 1e-6:
            raise ValueError(f"{what}: the proximate analysis ({', '.join(PROXIMATE)}) sums to {total:.9g}, not 1")


class SchedulePoint(Base):
    """One point of an inlet or withdrawal schedule: from ``time`` on, ``mass_flow``."""

    time: Time
    mass_flow: MassFlow


def check_schedule(points):
    times = [p.time for p in points]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"schedule times must increase (got {times})")
    return points


class SolidsInlet(Base):
    """Solids fed at ``mass_flow``; ``composition`` (mass fractions on the particle, e.g.
    ``{C: 0.009, H: 0.00072}``) defaults to the material's; ``carrier_gas`` names the gas inlet
    that conveys them (same port). ``schedule``: ``[{time: 0 s, mass_flow: 0 kg/s}, {time:
    60 s, mass_flow: 1 kg/s}]`` changes the feed in time, ``schedule_mode`` ``ramp`` (linear
    between the points) or ``steps`` (each value from its time on)."""

    name: Name
    location: Location
    material: Name
    mass_flow: MassFlow
    temperature: Temperature
    composition: Optional[dict[str, Fraction]] = None
    voidage: OpenFraction = 0.9
    carrier_gas: Optional[Name] = None
    schedule: list[SchedulePoint] = Field(default_factory=list)
    schedule_mode: Literal["ramp", "steps"] = "ramp"
    enabled: bool = True

    @field_validator("schedule")
    @classmethod
    def _schedule(cls, v):
        return check_schedule(v)

    @field_validator("composition")
    @classmethod
    def _comp(cls, v):
        if v is not None:
            _solid_composition(v, "composition")
        return v


SOLIDS_OUTLET_MODES = ("mass_flow", "level_control", "cyclone_return", "free")


class SolidsOutlet(Base):
    """A solids withdrawal. ``mode``:

    * ``mass_flow``: withdraw ``mass_flow``;
    * ``level_control``: withdraw what holds the inventory at ``target_inventory`` (default:
      the initial inventory), starting from ``mass_flow`` if given (the nominal rate);
    * ``cyclone_return``: solids leaving through ``location`` re-enter at ``return_to``
      ([x, y, z]); not a withdrawal from the plant;
    * ``free``: whatever reaches the patch leaves.

    ``mode`` defaults to ``mass_flow`` when a mass flow is given, else ``free``.
    """

    name: Name
    location: Location
    mode: Optional[Literal["mass_flow", "level_control", "cyclone_return", "free"]] = None
    mass_flow: Optional[MassFlow] = None
    target_inventory: Optional[Mass] = None
    return_to: Optional[tuple[Coord, Coord, Coord]] = None
    pressure: Optional[Pressure] = None
    schedule: list[SchedulePoint] = Field(default_factory=list)
    schedule_mode: Literal["ramp", "steps"] = "ramp"
    enabled: bool = True

    @field_validator("schedule")
    @classmethod
    def _schedule(cls, v):
        return check_schedule(v)

    @model_validator(mode="after")
    def _mode(self):
        if self.mode is None:
            self.mode = "mass_flow" if self.mass_flow is not None else "free"
        if self.mode == "mass_flow" and self.mass_flow is None:
            raise ValueError("mode mass_flow needs mass_flow")
        if self.mode in ("cyclone_return", "free") and self.mass_flow is not None:
            raise ValueError(f"mode {self.mode} takes no mass_flow (remove it or use mode: mass_flow)")
        if self.mode == "cyclone_return" and self.return_to is None:
            raise ValueError("mode cyclone_return needs return_to: [x, y, z]")
        if self.mode != "cyclone_return" and self.return_to is not None:
            raise ValueError(f"return_to is only for mode cyclone_return (mode is {self.mode})")
        if self.mode != "level_control" and self.target_inventory is not None:
            raise ValueError(f"target_inventory is only for mode level_control (mode is {self.mode})")
        return self

    @property
    def withdraws(self) -> bool:
        return self.enabled and self.mode != "cyclone_return"


class Lognormal(Base):
    """Lognormal by mass: median ``d50``, geometric standard deviation ``gsd`` (> 1), cut at
    ``span`` geometric standard deviations each side into ``bins`` equal-log-width bins."""

    d50: PosLength
    gsd: Num(1.0, lo_open=True)
    bins: Num(1, 64, integer=True) = 8
    span: Num(0.5, 5.0) = 2.5


class SizeDistribution(Base):
    """Particle sizes: exactly one of ``mono`` ("70 um"), ``table`` ([[d, fraction], ...]) or
    ``lognormal``; fractions by mass unless ``basis: number``."""

    mono: Optional[PosLength] = None
    table: Optional[list[tuple[PosLength, Fraction]]] = None
    lognormal: Optional[Lognormal] = None
    basis: Literal["mass", "number"] = "mass"

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any):
        if isinstance(data, str):  # size: 70 um
            return {"mono": data}
        return data

    @model_validator(mode="after")
    def _one_form(self):
        given = [k for k in ("mono", "table", "lognormal") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of mono, table, lognormal (got {', '.join(given) or 'none'})")
        if self.table is not None:
            if not self.table:
                raise ValueError("table needs at least one [diameter, fraction] row")
            total = sum(f for _, f in self.table)
            if abs(total - 1) > 1e-6:
                raise ValueError(f"table fractions sum to {total:.9g}, not 1 (within 1e-6)")
            ds = [d for d, _ in self.table]
            if len(set(ds)) != len(ds):
                raise ValueError("table diameters must be distinct")
        return self

    def bins_by_mass(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Discrete (diameters_m, mass_fractions) of this distribution."""
        if self.mono is not None:
            return (self.mono,), (1.0,)
        if self.table is not None:
            ds = [d for d, _ in self.table]
            fs = [f for _, f in self.table]
        else:
            ln = self.lognormal
            s = math.log(ln.gsd)
            n = ln.bins
            if n == 1:
                return (ln.d50,), (1.0,)
            edges = [-ln.span + 2 * ln.span * i / n for i in range(n + 1)]
            cdf = [0.5 * (1 + math.erf(e / math.sqrt(2))) for e in edges]
            fs = [cdf[i + 1] - cdf[i] for i in range(n)]
            ds = [ln.d50 * math.exp(s * 0.5 * (edges[i] + edges[i + 1])) for i in range(n)]
            if self.basis == "number":  # a lognormal by number: weight the bins by d^3
                fs = [f * d ** 3 for f, d in zip(fs, ds)]
            total = sum(fs)
            return tuple(ds), tuple(f / total for f in fs)
        if self.basis == "number":
            fs = [f * d ** 3 for f, d in zip(fs, ds)]
        total = sum(fs)
        return tuple(ds), tuple(f / total for f in fs)

    def mean_particle_mass_per_density(self) -> float:
        """Mass of the average particle / density (m^3): total volume over particle count."""
        ds, fs = self.bins_by_mass()
        n_per_volume = sum(f / (math.pi / 6 * d ** 3) for d, f in zip(ds, fs))
        return 1.0 / n_per_volume

    def sauter_diameter(self) -> float:
        ds, fs = self.bins_by_mass()
        return 1.0 / sum(f / d for d, f in zip(ds, fs))


class SpeciesProps(Base):
    """Properties of one particle species (e.g. biomass fixed carbon, ash, volatiles)."""

    density: Optional[Density] = None
    heat_capacity: Optional[HeatCapacity] = None
    molar_mass: Optional[MolarMass] = None
    formula: Optional[str] = None
    note: Optional[str] = None


class Material(Base):
    """A particulate material. ``composition``: mass fractions on the particle (coke C, H on a
    catalyst; proximate analysis of a fuel, which must sum to 1). ``heat_capacity``: given,
    or from ``thermo`` for a known ``chemical`` (alumina, silica, sand, quartz, glass, or a
    name/CAS thermo resolves) at the initial bed temperature, else 1100 J/(kg K)."""

    name: Name
    density: Density
    size: SizeDistribution
    heat_capacity: Optional[HeatCapacity] = None
    chemical: Optional[str] = None
    sphericity: Num(0.0, 1.0, lo_open=True) = 1.0
    restitution: Restitution = 0.9
    friction: NonNegNumber = 0.3
    youngs_modulus: Optional[Stress] = None
    poisson_ratio: Optional[Num(0.0, 0.5, hi_open=True)] = None
    composition: dict[str, Fraction] = Field(default_factory=dict)
    species: dict[str, SpeciesProps] = Field(default_factory=dict)
    ultimate_analysis_daf: Optional[dict[str, Fraction]] = None
    note: Optional[str] = None

    @field_validator("composition")
    @classmethod
    def _comp(cls, v):
        _solid_composition(v, "composition")
        return v

    @field_validator("ultimate_analysis_daf")
    @classmethod
    def _ult(cls, v):
        if v is not None:
            check_fractions(v, ("C", "H", "O", "N", "S"), "ultimate analysis", must_sum_to_one=True)
        return v


class InitialBed(Base):
    """The initial inventory: ``material`` from ``z_bottom`` (default: vessel bottom) up to
    ``height``, or as much height as ``mass`` fills, at ``solids_fraction``;
    ``outside_radius``: only beyond that radius from the vessel's axis (an annulus at the
    wall: a vortex unit's bed, kept away from its central outlet).
    ``changing_inventory: true`` declares that solids in- and outflows need not balance."""

    material: Name
    height: Optional[PosLength] = None
    mass: Optional[Mass] = None
    z_bottom: Optional[Length] = None
    solids_fraction: OpenFraction
    temperature: Temperature = 293.15
    composition: Optional[dict[str, Fraction]] = None
    placement: Literal["lattice", "random"] = "lattice"
    outside_radius: Optional[PosLength] = None
    changing_inventory: bool = False

    @model_validator(mode="after")
    def _one_amount(self):
        given = [k for k in ("height", "mass") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of height, mass (got {', '.join(given) or 'none'})")
        if self.composition is not None:
            _solid_composition(self.composition, "composition")
        return self
