"""Vessel geometry and boundary locations of the plant schema.

A vessel is a stack of ``sections`` from the bottom up: ``cylinder`` {diameter, height},
``cone`` {d_bottom, d_top, height}, ``box`` {width (x), depth (y), height}; a section may
give ``z: [from, to]`` instead of ``height`` (it must start where the one below ends; the
first starts at 0 unless it says otherwise). Cylinders and cones share the vertical axis
x = y = 0; boxes are centred on it (x in [-width/2, width/2], y in [-depth/2, depth/2]).
"""
from __future__ import annotations

import math
from typing import Any, Literal, Optional

from pydantic import Field, PrivateAttr, model_validator

from .schema_base import Base as _Base
from .quantities import (Angle, Coord, HeatFlux, HeatTransferCoefficient, Length, Name, PosLength, PositiveInt,
                         Temperature)

__all__ = ["Location", "Section", "Internal", "Walls", "Vessel", "SIDES"]

SIDES = {"x+": 0.0, "y+": 90.0, "x-": 180.0, "y-": 270.0}


def _given(model, keys) -> list[str]:
    return [k for k in keys if getattr(model, k) is not None]


class Location(_Base):
    """Where a boundary sits.

    * ``bottom`` / ``top`` (shorthand: the plain word): the whole bottom or top of the vessel,
      or a central disc (``diameter``) or rectangle (``width`` in x, ``depth`` in y), centred
      at ``offset`` [x, y] (default: the axis);
    * ``wall``: a port centred at height ``z`` on the wall in direction ``azimuth`` (outward
      normal; 0 deg = +x, 90 deg = +y) or, on a box, ``side`` (x-, x+, y-, y+); a disc
      (``diameter``) or rectangle (``width`` along the wall, ``height``); ``count`` identical
      ports evenly spaced in azimuth starting at ``azimuth``; ``angle_to_tangent`` the jet
      direction of a gas slot (90 deg = radial, inward; below 90 deg the jet turns
      counter-clockwise seen from above, toward increasing azimuth).
    """

    at: Literal["bottom", "top", "wall"]
    diameter: Optional[PosLength] = None
    width: Optional[PosLength] = None
    depth: Optional[PosLength] = None
    height: Optional[PosLength] = None
    offset: Optional[tuple[Coord, Coord]] = None
    z: Optional[Length] = None
    azimuth: Optional[Angle] = None
    side: Optional[Literal["x-", "x+", "y-", "y+"]] = None
    count: PositiveInt = 1
    angle_to_tangent: Optional[Angle] = None

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, data: Any):
        if isinstance(data, str):
            return {"at": data}
        return data

    @model_validator(mode="after")
    def _fields_for_place(self):
        allowed = {
            "bottom": {"diameter", "width", "depth", "offset"},
            "top": {"diameter", "width", "depth", "offset"},
            "wall": {"diameter", "width", "height", "z", "azimuth", "side", "count", "angle_to_tangent"},
        }[self.at]
        extra = [k for k in self.model_fields_set if k != "at" and k not in allowed]
        if extra:
            raise ValueError(f"a {self.at} location takes {', '.join(sorted(allowed))}; not {', '.join(sorted(extra))}")
        if self.at in ("bottom", "top"):
            if self.diameter is not None and (self.width is not None or self.depth is not None):
                raise ValueError("give diameter (a disc) or width and depth (a rectangle), not both")
            if (self.width is None) != (self.depth is None):
                raise ValueError("a rectangle needs both width and depth")
        else:
            if self.z is None:
                raise ValueError("a wall location needs z (height of the port centre)")
            if len(_given(self, ("azimuth", "side"))) != 1:
                raise ValueError("a wall location needs exactly one of azimuth or side")
            if self.diameter is None and (self.width is None or self.height is None):
                raise ValueError("a wall port needs diameter, or width and height")
            if self.diameter is not None and (self.width is not None or self.height is not None):
                raise ValueError("give diameter (a disc) or width and height (a rectangle), not both")
            if self.side is not None and self.count != 1:
                raise ValueError("count needs azimuth (ports spaced around the axis), not side")
        return self

    def azimuth_rad(self) -> float:
        return self.azimuth if self.azimuth is not None else math.radians(SIDES[self.side])

    @property
    def port_area(self) -> Optional[float]:
        """Area of the port (disc or rectangle), or None for a whole bottom/top."""
        if self.diameter is not None:
            return math.pi * self.diameter ** 2 / 4
        if self.width is not None and (self.depth is not None or self.height is not None):
            return self.width * (self.depth if self.depth is not None else self.height)
        return None


class Section(_Base):
    name: Name
    shape: Literal["cylinder", "cone", "box"]
    diameter: Optional[PosLength] = None
    d_bottom: Optional[Length] = None
    d_top: Optional[Length] = None
    width: Optional[PosLength] = None
    depth: Optional[PosLength] = None
    height: Optional[PosLength] = None
    z: Optional[tuple[Length, Length]] = None

    @model_validator(mode="after")
    def _fields_for_shape(self):
        need = {"cylinder": ("diameter",), "cone": ("d_bottom", "d_top"), "box": ("width", "depth")}[self.shape]
        dims = ("diameter", "d_bottom", "d_top", "width", "depth")
        extra = [k for k in dims if getattr(self, k) is not None and k not in need]
        if extra:
            raise ValueError(f"a {self.shape} takes {', '.join(need)} and height (or z); not {', '.join(extra)}")
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.shape} needs {', '.join(missing)}")
        if self.shape == "cone" and self.d_bottom == 0 and self.d_top == 0:
            raise ValueError("a cone needs d_bottom or d_top above zero")
        if len(_given(self, ("height", "z"))) != 1:
            raise ValueError("give exactly one of height or z: [from, to]")
        if self.z is not None and not self.z[1] > self.z[0]:
            raise ValueError(f"z ends ({self.z[1]:g} m) at or below where it starts ({self.z[0]:g} m)")
        return self

    def radius_at(self, frac: float) -> float:
        """Radius (cylinder, cone) at fraction ``frac`` of the section height."""
        if self.shape == "cylinder":
            return self.diameter / 2
        return (self.d_bottom + (self.d_top - self.d_bottom) * frac) / 2

    def half_extent(self, azimuth: float, frac: float = 0.5) -> float:
        """Distance from the axis to the wall in direction ``azimuth`` (rad)."""
        if self.shape != "box":
            return self.radius_at(frac)
        c, s = abs(math.cos(azimuth)), abs(math.sin(azimuth))
        ts = [h / v for h, v in ((self.width / 2, c), (self.depth / 2, s)) if v > 1e-12]
        return min(ts)

    def half_xy(self, frac: float = None) -> tuple[float, float]:
        if self.shape == "box":
            return self.width / 2, self.depth / 2
        if self.shape == "cylinder":
            return self.diameter / 2, self.diameter / 2
        r = max(self.d_bottom, self.d_top) / 2
        return r, r


class Internal(_Base):
    """A solid obstacle inside the vessel: a coaxial ``cylinder`` {diameter, z: [from, to]}
    or a ``box`` {lower: [x, y, z], upper: [x, y, z]}."""

    name: Name
    shape: Literal["cylinder", "box"]
    diameter: Optional[PosLength] = None
    z: Optional[tuple[Length, Length]] = None
    lower: Optional[tuple[Coord, Coord, Coord]] = None
    upper: Optional[tuple[Coord, Coord, Coord]] = None

    @model_validator(mode="after")
    def _fields_for_shape(self):
        if self.shape == "cylinder":
            if self.diameter is None or self.z is None or self.lower is not None or self.upper is not None:
                raise ValueError("a cylinder internal takes diameter and z: [from, to]")
            if not self.z[1] > self.z[0]:
                raise ValueError("z must end above where it starts")
        else:
            if self.lower is None or self.upper is None or self.diameter is not None or self.z is not None:
                raise ValueError("a box internal takes lower: [x, y, z] and upper: [x, y, z]")
            if not all(u > l for l, u in zip(self.lower, self.upper)):
                raise ValueError("upper must exceed lower on every axis")
        return self


class Walls(_Base):
    """Wall conditions: ``velocity`` no_slip | free_slip; ``thermal`` adiabatic |
    fixed_temperature (needs ``temperature``; gas-to-wall ``heat_transfer_coefficient``,
    default 10 W/(m^2 K), natural convection order) | heat_flux (needs ``heat_flux``, W/m^2
    into the vessel). Thermal conditions act with the ``heat_transfer`` effect."""

    velocity: Literal["no_slip", "free_slip"] = "no_slip"
    thermal: Literal["adiabatic", "fixed_temperature", "heat_flux"] = "adiabatic"
    temperature: Optional[Temperature] = None
    heat_flux: Optional[HeatFlux] = None
    heat_transfer_coefficient: HeatTransferCoefficient = 10.0

    @model_validator(mode="after")
    def _thermal(self):
        if self.thermal == "fixed_temperature" and self.temperature is None:
            raise ValueError("thermal fixed_temperature needs temperature")
        if self.thermal == "heat_flux" and self.heat_flux is None:
            raise ValueError("thermal heat_flux needs heat_flux")
        if self.thermal != "fixed_temperature" and self.temperature is not None:
            raise ValueError(f"temperature is only for thermal fixed_temperature (thermal is {self.thermal})")
        return self


class Vessel(_Base):
    sections: list[Section] = Field(min_length=1)
    internals: list[Internal] = Field(default_factory=list)
    walls: Walls = Field(default_factory=Walls)

    _stack: list = PrivateAttr(default_factory=list)

    @model_validator(mode="after")
    def _stack_sections(self):
        names = [s.name for s in self.sections]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"section names must be unique ({', '.join(dup)} repeated)")
        stack, top = [], None
        for s in self.sections:
            if s.z is not None:
                z0, z1 = s.z
                if top is not None and abs(z0 - top) > 1e-9 * max(1.0, abs(top)):
                    raise ValueError(f"section {s.name} starts at z = {z0:g} m but the section below ends at {top:g} m "
                                     f"(sections stack bottom to top)")
            else:
                z0 = 0.0 if top is None else top
                z1 = z0 + s.height
            stack.append((s, z0, z1))
            top = z1
        self._stack = stack
        return self

    # ------------------------------------------------------------------ geometry
    @property
    def stack(self) -> list[tuple[Section, float, float]]:
        """(section, z_bottom, z_top) from the bottom up, in m."""
        return self._stack

    @property
    def z_bottom(self) -> float:
        return self._stack[0][1]

    @property
    def z_top(self) -> float:
        return self._stack[-1][2]

    def section_at(self, z: float) -> Optional[tuple[Section, float, float]]:
        for s, z0, z1 in self._stack:
            if z0 - 1e-12 <= z <= z1 + 1e-12:
                return s, z0, z1
        return None

    def half_extent_at(self, z: float, azimuth: float) -> Optional[float]:
        hit = self.section_at(z)
        if hit is None:
            return None
        s, z0, z1 = hit
        return s.half_extent(azimuth, (z - z0) / (z1 - z0))

    def area_at(self, z: float) -> float:
        hit = self.section_at(z)
        if hit is None:
            return 0.0
        s, z0, z1 = hit
        if s.shape == "box":
            return s.width * s.depth
        return math.pi * s.radius_at((z - z0) / (z1 - z0)) ** 2

    def volume_between(self, za: float, zb: float) -> float:
        """Volume of the sections between heights za < zb (internals not subtracted)."""
        v = 0.0
        for s, z0, z1 in self._stack:
            a, b = max(za, z0), min(zb, z1)
            if b <= a:
                continue
            if s.shape == "box":
                v += s.width * s.depth * (b - a)
            else:
                ra, rb = s.radius_at((a - z0) / (z1 - z0)), s.radius_at((b - z0) / (z1 - z0))
                v += math.pi * (b - a) * (ra * ra + ra * rb + rb * rb) / 3
        return v

    def height_for_volume(self, z0: float, volume: float) -> float:
        """Height above z0 that holds ``volume``; inf if the vessel is too small."""
        if self.volume_between(z0, self.z_top) < volume:
            return math.inf
        lo, hi = z0, self.z_top
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if self.volume_between(z0, mid) < volume:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi) - z0

    def half_extents_xy(self) -> tuple[float, float]:
        """Largest half extents in x and y over all sections (the grid's bounding box)."""
        hx = max(s.half_xy()[0] for s, _, _ in self._stack)
        hy = max(s.half_xy()[1] for s, _, _ in self._stack)
        return hx, hy

    def contains(self, x: float, y: float, z: float, tol: float = 1e-9) -> bool:
        hit = self.section_at(z)
        if hit is None:
            return False
        s, z0, z1 = hit
        if s.shape == "box":
            return abs(x) <= s.width / 2 + tol and abs(y) <= s.depth / 2 + tol
        return math.hypot(x, y) <= s.radius_at((z - z0) / (z1 - z0)) + tol
