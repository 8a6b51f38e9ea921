"""Pydantic field types of the plant schema: quantities with units, bounded numbers, names.

Each type parses what an engineer writes in a plant file and stores an SI float; its error
message says only *why* a value is wrong (the loader adds file, field path and value).
"""
from __future__ import annotations

import math
import re
from typing import Annotated, Any

from pydantic import BeforeValidator

from .units import Q_, UnitError, to_si

__all__ = ["Quantity", "Num", "Name", "Length", "Coord", "PosLength", "Time", "PosTime", "Mass", "Velocity",
           "MassFlow", "NormalFlow", "Pressure", "Stress", "Density", "Temperature", "TempDiff",
           "HeatCapacity", "Viscosity", "Stiffness", "Angle", "Acceleration", "HeatFlux", "HeatTransferCoefficient", "MolarMass",
           "Fraction", "OpenFraction", "Restitution", "PositiveNumber", "NonNegNumber", "PositiveInt",
           "NonNegInt", "GAS_SPECIES", "SOLID_SPECIES", "check_fractions"]

GAS_SPECIES = ("O2", "N2", "CO", "CO2", "H2O", "H2", "CH4", "AR")
# Species a particle may carry, as mass fractions of the particle: elements of coke on a
# catalyst (C, H, ...) and the proximate analysis of a fuel (moisture, volatiles, fixed
# carbon, ash). What is left to 1 is the inert carrier (catalyst support, sand).
SOLID_SPECIES = ("C", "H", "O", "N", "S", "moisture", "volatiles", "fixed_carbon", "ash")
PROXIMATE = ("moisture", "volatiles", "fixed_carbon", "ash")


def Quantity(kind: str, positive: bool = False, nonneg: bool = False):
    """A dimensional field of ``kind`` (see ``units.KINDS``), stored as SI float."""

    def parse(value: Any) -> float:
        try:
            si = to_si(value, kind)
        except UnitError as exc:
            raise ValueError(str(exc)) from None
        if positive and not si > 0:
            raise ValueError("must be positive")
        if nonneg and si < 0:
            raise ValueError("must not be negative")
        return si

    return Annotated[float, BeforeValidator(parse)]


def _bounds_text(lo, hi, lo_open, hi_open) -> str:
    if lo is not None and hi is not None:
        return f"must lie in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        if lo == 0:
            return "must be positive" if lo_open else "must not be negative"
        return f"must be {'above' if lo_open else 'at least'} {lo:g}"
    return f"must be {'below' if hi_open else 'at most'} {hi:g}"


def Num(lo: float | None = None, hi: float | None = None, lo_open: bool = False,
        hi_open: bool = False, integer: bool = False):
    """A dimensionless number (plain, or a string such as ``"50 %"``) within bounds."""

    def parse(value: Any):
        if isinstance(value, bool) or value is None:
            raise ValueError("must be a number")
        if isinstance(value, str):
            try:
                q = Q_(value)
                if not hasattr(q, "dimensionless") or not q.dimensionless:
                    raise ValueError
                value = float(q.to("dimensionless").magnitude)
            except Exception:
                raise ValueError("must be a plain number (no unit)") from None
        if not isinstance(value, (int, float)):
            raise ValueError("must be a number")
        if not math.isfinite(float(value)):
            raise ValueError("must be a finite number")
        if integer:
            if float(value) != int(value):
                raise ValueError("must be a whole number")
            value = int(value)
        else:
            value = float(value)
        bad = ((lo is not None and (value < lo or (lo_open and value == lo))) or
               (hi is not None and (value > hi or (hi_open and value == hi))))
        if bad:
            raise ValueError(_bounds_text(lo, hi, lo_open, hi_open))
        return value

    return Annotated[int if integer else float, BeforeValidator(parse)]


_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_\-]*$")


def _name(value: Any) -> str:
    if not isinstance(value, str) or not _NAME_RE.match(value):
        raise ValueError("must be a name of letters, digits, _ or - (starting with a letter; no dots)")
    return value


Name = Annotated[str, BeforeValidator(_name)]

Length = Quantity("length", nonneg=True)
Coord = Quantity("length")
PosLength = Quantity("length", positive=True)
Time = Quantity("time", nonneg=True)
PosTime = Quantity("time", positive=True)
Mass = Quantity("mass", positive=True)
Velocity = Quantity("velocity", nonneg=True)
Acceleration = Quantity("acceleration", nonneg=True)
MassFlow = Quantity("mass_flow", nonneg=True)
NormalFlow = Quantity("normal_flow", nonneg=True)
Pressure = Quantity("pressure", positive=True)
Stress = Quantity("stress", positive=True)
Density = Quantity("density", positive=True)
Temperature = Quantity("temperature", positive=True)
TempDiff = Quantity("temperature_difference", positive=True)
HeatCapacity = Quantity("heat_capacity", positive=True)
Viscosity = Quantity("viscosity", positive=True)
Stiffness = Quantity("stiffness", positive=True)
Angle = Quantity("angle")
HeatFlux = Quantity("heat_flux")
HeatTransferCoefficient = Quantity("heat_transfer_coefficient", nonneg=True)
MolarMass = Quantity("molar_mass", positive=True)

Fraction = Num(0.0, 1.0)
OpenFraction = Num(0.0, 1.0, lo_open=True, hi_open=True)
Restitution = Num(0.0, 1.0)
PositiveNumber = Num(0.0, lo_open=True)
NonNegNumber = Num(0.0)
PositiveInt = Num(1, integer=True)
NonNegInt = Num(0, integer=True)


def check_fractions(fr: dict[str, float], species: tuple[str, ...], what: str, must_sum_to_one: bool = True) -> None:
    """Species names known, fractions in [0, 1], summing to 1 within 1e-6 (or at most 1)."""
    unknown = [k for k in fr if k not in species]
    if unknown:
        raise ValueError(f"{what}: {', '.join(map(repr, unknown))} is not a known species "
                         f"(known: {', '.join(species)})")
    for k, v in fr.items():
        if not (0.0 <= v <= 1.0):
            raise ValueError(f"{what}: {k} = {v:g} must lie in [0, 1]")
    total = sum(fr.values())
    if must_sum_to_one and abs(total - 1.0) > 1e-6:
        raise ValueError(f"{what} sum to {total:.9g}, not 1 (within 1e-6)")
    if not must_sum_to_one and total > 1.0 + 1e-6:
        raise ValueError(f"{what} sum to {total:.9g}, more than 1")
