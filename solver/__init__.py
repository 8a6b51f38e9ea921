"""reactor-designer's numerical engine: gas on a Cartesian grid, solids as parcels, in Taichi.

Knows SI numbers, grids, fields and kernels only; never imports ``reactor_designer``.
"""
from .scene import Scene  # noqa: F401
from .runtime import init  # noqa: F401
