"""Units of the plant files: one pint registry, parsed to SI floats at load time.

Every dimensional value in a plant file is a string with a unit: ``"0.495 m/s"``,
``"160 kPa"``, ``"480 degC"``, ``"82 t/h"``, ``"70 um"``. :func:`to_si` turns such a string
into a float in SI units (m, kg, s, K, Pa, ...) after checking its dimension. Past loading
nothing carries units any more.

Engineering spellings handled explicitly (pint alone would get them wrong or not know them):

* normal volumetric flows ``"40 Nm3/h"``, ``"40 Nm^3/h"``, ``"2 Nm3/s"``, ``"40 Nl/min"``:
  volumes at 273.15 K and 101.325 kPa (pint would read ``Nm`` as newton-metre). Accepted only
  by fields of kind ``normal_flow``; the SI value is normal m^3/s.
* gauge pressures ``"0.4 barg"``, ``"5 psig"``, ``"10 kPag"``, ``"1 bar(g)"``: 101.325 kPa is
  added, so the SI value is absolute.
* ``m3``, ``cm3``, ``s2``: a digit right after a unit letter is read as a power (``m^3``).
* temperatures: absolute fields take ``K``, ``degC``, ``degF``, ``degR`` and must be above
  0 K; difference fields take ``K``, ``delta_degC``, ``delta_degF`` and refuse ``degC``
  (ambiguous: a difference of 20 degC is written ``20 delta_degC`` or ``20 K``).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import pint

__all__ = ["ureg", "UnitError", "KINDS", "to_si", "format_value", "NORMAL_T_K", "NORMAL_P_PA",
           "ATMOSPHERE_PA"]

ureg = pint.UnitRegistry()
Q_ = ureg.Quantity

NORMAL_T_K = 273.15
NORMAL_P_PA = 101325.0
ATMOSPHERE_PA = 101325.0


class UnitError(ValueError):
    """A value's unit is missing, unknown or of the wrong dimension; the message says why."""


@dataclass(frozen=True)
class Kind:
    name: str          # what the field holds, in words
    si: str            # the SI unit the value is converted to
    example: str       # a correct value to show in messages
    nonneg: bool = False
    positive: bool = False


KINDS: dict[str, Kind] = {k.name: k for k in [
    Kind("length", "m", "0.5 m"),
    Kind("area", "m^2", "0.1 m^2"),
    Kind("volume", "m^3", "1 m^3"),
    Kind("time", "s", "2 s"),
    Kind("mass", "kg", "13.5 t"),
    Kind("velocity", "m/s", "0.5 m/s"),
    Kind("acceleration", "m/s^2", "9.81 m/s^2"),
    Kind("mass_flow", "kg/s", "22.7 kg/s"),
    Kind("normal_flow", "m^3/s", "40 Nm3/h"),
    Kind("volumetric_flow", "m^3/s", "0.1 m^3/s"),
    Kind("pressure", "Pa", "160 kPa"),
    Kind("stress", "Pa", "1 Pa"),
    Kind("density", "kg/m^3", "1500 kg/m^3"),
    Kind("temperature", "K", "753 K"),
    Kind("temperature_difference", "K", "20 delta_degC"),
    Kind("heat_capacity", "J/(kg*K)", "1.1 kJ/(kg*K)"),
    Kind("viscosity", "Pa*s", "1.8e-5 Pa*s"),
    Kind("stiffness", "N/m", "1000 N/m"),
    Kind("molar_mass", "kg/mol", "28.97 g/mol"),
    Kind("angle", "rad", "10 deg"),
    Kind("heat_flux", "W/m^2", "1 kW/m^2"),
    Kind("heat_transfer_coefficient", "W/(m^2*K)", "10 W/(m^2*K)"),
    Kind("power", "W", "8.7 MW"),
]}

_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_VALUE_RE = re.compile(rf"^\s*({_NUMBER})\s*(.*?)\s*$")
_NORMAL_RE = re.compile(r"^N\s*(m\^?3|m\*\*3|m³|l|L|dm\^?3)\s*/\s*([A-Za-z]+)$")
_GAUGE_RE = re.compile(r"^(bar|mbar|kPa|MPa|Pa|psi|atm)\s*(?:g|\(g\)|_g|\s+gauge)$")
_POWER_RE = re.compile(r"(?<=[A-Za-zµμ])([23])(?![\d.])")


def format_value(value) -> str:
    """How a value is quoted in messages: strings in double quotes, others as written."""
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool) or value is None:
        return {True: "true", False: "false", None: "null"}[value]
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_inner(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_inner(v) for v in value) + "]"
    return str(value)


def _inner(v) -> str:
    return v if isinstance(v, str) else format_value(v)


def _split(text: str) -> tuple[float, str]:
    m = _VALUE_RE.match(text)
    if not m:
        raise UnitError("is not a number followed by a unit")
    return float(m.group(1)), m.group(2)


def _parse_unit(unit: str):
    unit = unit.replace("²", "^2").replace("³", "^3")
    unit = _POWER_RE.sub(r"^\1", unit)
    try:
        return ureg.Unit(unit)
    except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError,
            TypeError, ValueError, AssertionError, SyntaxError, KeyError) as exc:
        raise UnitError(f'has an unknown unit "{unit}"') from exc
    except Exception as exc:  # pint raises a zoo of errors for malformed expressions
        raise UnitError(f'has an unreadable unit "{unit}"') from exc


def to_si(value, kind: str) -> float:
    """Parse ``value`` (a string with a unit) as a quantity of ``kind``; return SI float.

    Raises :class:`UnitError` with a message that says why (the caller adds field and value).
    """
    k = KINDS[kind]
    if isinstance(value, bool) or value is None:
        raise UnitError(f"must be a {k.name.replace('_', ' ')} with a unit, e.g. \"{k.example}\"")
    if isinstance(value, (int, float)):
        raise UnitError(f'needs a unit, e.g. "{k.example}"')
    if not isinstance(value, str):
        raise UnitError(f"must be a string with a unit, e.g. \"{k.example}\"")
    number, unit = _split(value)
    if not math.isfinite(number):
        raise UnitError("is not a finite number")
    if unit == "":
        raise UnitError(f'needs a unit, e.g. "{k.example}"')

    m_normal = _NORMAL_RE.match(unit)
    if m_normal:
        if kind != "normal_flow":
            if kind == "mass_flow":
                raise UnitError("is a normal volumetric flow; give it as normal_flow")
            raise UnitError(f"is a normal volumetric flow, expected a {k.name.replace('_', ' ')} "
                            f'(e.g. "{k.example}")')
        vol = m_normal.group(1).replace("**", "^").replace("³", "^3")
        vol = {"l": "liter", "L": "liter", "dm3": "dm^3"}.get(vol, vol)
        if vol == "m3":
            vol = "m^3"
        q = Q_(number, _parse_unit(f"{vol}/{m_normal.group(2)}"))
        return float(q.to("m^3/s").magnitude)
    if kind == "normal_flow":
        raise UnitError('must be a normal volumetric flow (at 273.15 K, 101.325 kPa), e.g. "40 Nm3/h"')

    m_gauge = _GAUGE_RE.match(unit)
    if m_gauge:
        if kind != "pressure":
            raise UnitError(f"is a gauge pressure, expected a {k.name.replace('_', ' ')} (e.g. \"{k.example}\")")
        q = Q_(number, _parse_unit(m_gauge.group(1)))
        return float(q.to("Pa").magnitude) + ATMOSPHERE_PA

    u = _parse_unit(unit)
    if kind == "temperature":
        if "delta" in str(u):
            raise UnitError('is a temperature difference; expected an absolute temperature, e.g. "753 K"')
        try:
            kelvin = float(Q_(number, u).to("K").magnitude)
        except pint.errors.DimensionalityError:
            raise UnitError(_wrong_dimension(u, k)) from None
        if kelvin <= 0:
            raise UnitError("is below absolute zero" if kelvin < 0 else "is at absolute zero")
        return kelvin
    if kind == "temperature_difference":
        name = str(u)
        if name in ("degree_Celsius", "degree_Fahrenheit"):
            raise UnitError('is ambiguous as a temperature difference; write "20 delta_degC" or "20 K"')
        try:
            return float(Q_(number, u).to("K").magnitude)
        except pint.errors.DimensionalityError:
            raise UnitError(_wrong_dimension(u, k)) from None
    try:
        si = float(Q_(number, u).to(k.si).magnitude)
    except pint.errors.DimensionalityError:
        raise UnitError(_wrong_dimension(u, k)) from None
    except pint.errors.OffsetUnitCalculusError:
        raise UnitError(_wrong_dimension(u, k)) from None
    return si


def _wrong_dimension(u, k: Kind) -> str:
    try:
        dim = str(ureg.get_dimensionality(u)) or "dimensionless"
    except Exception:
        dim = "unknown"
    return (f"has dimension {dim}, expected a {k.name.replace('_', ' ')} "
            f"({ureg.get_dimensionality(k.si)}), e.g. \"{k.example}\"")
