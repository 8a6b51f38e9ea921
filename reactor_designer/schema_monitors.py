"""The plant's ``monitors`` section: probes, flux planes and the report's cross-sections.

```yaml
monitors:
  probes:
    - {name: bed_centre, kind: point, at: [0 m, 0 m, 0.05 m], quantities: [pressure, solids_fraction]}
    - {name: layer_20cm, kind: plane, axis: z, position: 0.2 m, quantities: [solids_fraction], interval: 0.01 s}
    - {name: dense_bed, kind: volume, lower: [-0.05 m, -0.05 m, 0 m], upper: [0.05 m, 0.05 m, 0.1 m],
       quantities: [bulk_density, gas_velocity]}
  flux_planes:
    - {name: above_bed, axis: z, position: 0.2 m}          # optional lower/upper: [a, b] in-plane
  cross_sections: [0.05 m, 0.2 m]                          # heights of radial profiles and maps
```

Coordinates as everywhere in a plant: x and y from the vessel axis, z from the plant's
datum. A probe reads the cell holding its point, or the mean over the gas cells whose
centres lie on its plane's layer of cells or inside its box, every ``interval`` (default:
the time-series sample interval, a fifth of ``numerics.output_interval``).
"""
from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field, model_validator

from .quantities import Coord, Length, Name, PosTime
from .schema_base import Base

__all__ = ["Monitors", "Probe", "FluxPlaneSpec", "PROBE_QUANTITIES", "AXES"]

AXES = {"x": 0, "y": 1, "z": 2}

#: quantity -> (unit, effect it needs or None, components)
PROBE_QUANTITIES = {
    "solids_fraction": ("-", None, 1),
    "bulk_density": ("kg/m^3", None, 1),
    "pressure": ("Pa", None, 1),
    "gas_velocity": ("m/s", None, 3),
    "gas_temperature": ("K", "heat_transfer", 1),
}

ProbeQuantity = Literal["solids_fraction", "bulk_density", "pressure", "gas_velocity", "gas_temperature"]


class Probe(Base):
    """A point, plane or volume read every ``interval``."""

    name: Name
    kind: Literal["point", "plane", "volume"]
    quantities: list[ProbeQuantity] = Field(min_length=1)
    at: Optional[tuple[Coord, Coord, Coord]] = None          # point
    axis: Literal["x", "y", "z"] = "z"                      # plane
    position: Optional[Coord] = None                        # plane
    lower: Optional[tuple[Coord, Coord, Coord]] = None      # volume
    upper: Optional[tuple[Coord, Coord, Coord]] = None      # volume
    interval: Optional[PosTime] = None

    @model_validator(mode="after")
    def _fields_for_kind(self):
        need = {"point": ("at",), "plane": ("position",), "volume": ("lower", "upper")}[self.kind]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.kind} probe needs {' and '.join(missing)}")
        others = {"at", "position", "lower", "upper"} - set(need)
        extra = sorted(k for k in others if getattr(self, k) is not None)
        if extra:
            raise ValueError(f"a {self.kind} probe takes {', '.join(need)}, not {', '.join(extra)}")
        if self.kind == "volume" and not all(u > lo for lo, u in zip(self.lower, self.upper)):
            raise ValueError("upper must be above lower in x, y and z")
        if len(set(self.quantities)) != len(self.quantities):
            raise ValueError("quantities are listed more than once")
        return self


class FluxPlaneSpec(Base):
    """A plane normal to ``axis`` at ``position`` counting the solids mass through it, each
    way (``solver.monitors``); ``lower``/``upper``: its rectangle in the two other
    coordinates (x, y for a z plane), default the whole vessel."""

    name: Name
    axis: Literal["x", "y", "z"] = "z"
    position: Coord
    lower: Optional[tuple[Coord, Coord]] = None
    upper: Optional[tuple[Coord, Coord]] = None

    @model_validator(mode="after")
    def _rectangle(self):
        if (self.lower is None) != (self.upper is None):
            raise ValueError("give both lower and upper (the plane's rectangle), or neither")
        if self.lower is not None and not all(u > lo for lo, u in zip(self.lower, self.upper)):
            raise ValueError("upper must be above lower in both in-plane coordinates")
        return self


class Monitors(Base):
    probes: list[Probe] = Field(default_factory=list)
    flux_planes: list[FluxPlaneSpec] = Field(default_factory=list)
    cross_sections: list[Length] = Field(default_factory=list)
