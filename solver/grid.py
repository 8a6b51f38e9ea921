"""Cartesian staggered grid and vessel geometry: cell flags, face kinds, boundary patches.

Set-up only (NumPy, once per scene); the per-step work lives in Taichi kernels that read
the arrays this module produces.

Layout (MAC grid): pressure, density and volume fractions at cell centres, shape
``(nx, ny, nz)``; the normal velocity of axis ``a`` on the faces of that axis, shape
``(nx+1, ny, nz)`` for x and so on. Face ``i`` of axis x lies between cells ``i-1`` and
``i``. On a periodic axis faces ``0`` and ``n`` are the same face (both are computed, from
the wrapped neighbours, and hold the same value).

Vessel cells: a cell is gas space when its centre lies inside the vessel (stair-step walls).
Face kinds: ``INTERIOR`` (both sides gas, momentum solved), ``WALL`` (no flux, no slip),
``INLET`` (prescribed mass flux into the vessel), ``OUTLET`` (prescribed pressure).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene import Box, Cone, Cylinder, GasInlet, GasOutlet, PatchLocation, Scene, SceneError, Vessel

INTERIOR, WALL, INLET, OUTLET = 0, 1, 2, 3
FACE_KIND_NAMES = {INTERIOR: "interior", WALL: "wall", INLET: "inlet", OUTLET: "outlet"}


def cell_centres(scene_grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1-D arrays of cell-centre coordinates along x, y, z."""
    return tuple(o + (np.arange(n) + 0.5) * h
                 for o, n, h in zip(scene_grid.origin, scene_grid.shape, scene_grid.cell_size))


def inside_shape(shape, axis_xy, x, y, z) -> np.ndarray:
    """Boolean array: points (broadcast x, y, z) inside one vessel shape."""
    if isinstance(shape, Box):
        lo, hi = shape.lower, shape.upper
        return (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (z >= lo[2]) & (z <= hi[2])
    r2 = (x - axis_xy[0]) ** 2 + (y - axis_xy[1]) ** 2
    inz = (z >= shape.z_bottom) & (z <= shape.z_top)
    if isinstance(shape, Cylinder):
        return inz & (r2 <= shape.radius ** 2)
    if isinstance(shape, Cone):
        t = np.clip((z - shape.z_bottom) / (shape.z_top - shape.z_bottom), 0.0, 1.0)
        r = shape.r_bottom + t * (shape.r_top - shape.r_bottom)
        return inz & (r2 <= r ** 2)
    raise SceneError(f"vessel section: {type(shape).__name__} is not a known shape")


def vessel_mask(grid, vessel: Vessel) -> np.ndarray:
    """Cells whose centre lies inside the vessel and outside every internal: bool (nx, ny, nz)."""
    xc, yc, zc = cell_centres(grid)
    X, Y, Z = np.meshgrid(xc, yc, zc, indexing="ij")
    mask = np.zeros(grid.shape, dtype=bool)
    for s in vessel.sections:
        mask |= inside_shape(s, vessel.axis_xy, X, Y, Z)
    for s in vessel.internals:
        mask &= ~inside_shape(s, vessel.axis_xy, X, Y, Z)
    return mask


@dataclass
class Patch:
    """A boundary patch resolved onto the grid: which faces of which axis, and its data."""

    name: str
    kind: int                      # INLET or OUTLET
    axis: int
    side: int                      # outward normal direction along axis
    faces: np.ndarray              # (n, 3) integer face indices on that axis
    area_m2: float
    spec: GasInlet | GasOutlet

    @property
    def n_faces(self) -> int:
        return len(self.faces)


@dataclass
class GridGeometry:
    """Everything geometric the kernels need, as NumPy arrays."""

    fluid: np.ndarray                         # bool (nx, ny, nz)
    face_kind: tuple[np.ndarray, np.ndarray, np.ndarray]   # int8 per axis
    face_patch: tuple[np.ndarray, np.ndarray, np.ndarray]  # int32 per axis, -1 when none
    patches: list[Patch]
    grid: object

    @property
    def fluid_volume_m3(self) -> float:
        return float(self.fluid.sum()) * self.grid.cell_volume

    @property
    def deep(self) -> np.ndarray:
        """Bool per cell: the cell and its 26 neighbours are gas cells inside the grid, none
        reached across a periodic face. A parcel in such a cell has every corner of its
        trilinear stencils (cell-centred, and face-centred on each axis) in the gas, unwrapped,
        so the interpolation and the deposit index them without the fold
        (``Interphase.corner_cell``, ``face_corner``): the same corners, found faster."""
        f = np.pad(np.asarray(self.fluid, dtype=bool), 1)
        nx, ny, nz = self.fluid.shape
        out = np.ones((nx, ny, nz), dtype=bool)
        for i in range(3):
            for j in range(3):
                for k in range(3):
                    out &= f[i:i + nx, j:j + ny, k:k + nz]
        return out

    def patch(self, name: str) -> Patch:
        for p in self.patches:
            if p.name == name:
                return p
        raise KeyError(name)


def _face_shape(shape, axis):
    s = list(shape)
    s[axis] += 1
    return tuple(s)


def _boundary_faces(fluid: np.ndarray, axis: int, periodic: bool):
    """Face kinds for one axis before patches: INTERIOR between two gas cells, else WALL.

    Returns the kind array and, per face, the outward side (+1 / -1) of the gas cell that
    owns a boundary face (0 for interior or fully solid faces).
    """
    n = fluid.shape[axis]
    fs = _face_shape(fluid.shape, axis)
    left = np.zeros(fs, dtype=bool)
    right = np.zeros(fs, dtype=bool)
    sl = [slice(None)] * 3
    # cell i-1 is "left" of face i, cell i is "right"
    sl[axis] = slice(1, n + 1)
    left[tuple(sl)] = fluid
    sl[axis] = slice(0, n)
    right[tuple(sl)] = fluid
    if periodic:
        first = [slice(None)] * 3
        last = [slice(None)] * 3
        first[axis] = 0
        last[axis] = n
        cell_last = [slice(None)] * 3
        cell_first = [slice(None)] * 3
        cell_last[axis] = n - 1
        cell_first[axis] = 0
        left[tuple(first)] = fluid[tuple(cell_last)]
        right[tuple(last)] = fluid[tuple(cell_first)]
    kind = np.full(fs, WALL, dtype=np.int8)
    kind[left & right] = INTERIOR
    outward = np.zeros(fs, dtype=np.int8)
    outward[left & ~right] = +1       # gas on the left, boundary looks toward +axis
    outward[right & ~left] = -1
    return kind, outward


def _face_centres(grid, axis, idx: np.ndarray) -> np.ndarray:
    o = np.asarray(grid.origin)
    h = np.asarray(grid.cell_size)
    c = o + (idx + 0.5) * h
    c[:, axis] = o[axis] + idx[:, axis] * h[axis]
    return c


def _select_patch_faces(grid, outward: np.ndarray, loc: PatchLocation, taken: np.ndarray) -> np.ndarray:
    """Boundary faces of ``loc.axis`` with the patch's outward normal, inside the patch region."""
    cand = np.argwhere((outward == loc.side) & ~taken)
    if len(cand) == 0:
        return cand
    fc = _face_centres(grid, loc.axis, cand)
    h = grid.cell_size[loc.axis]
    a = loc.axis
    others = [b for b in range(3) if b != a]
    dist = np.abs(fc[:, a] - loc.center[a])
    if loc.shape == "all":
        # whole distributor / whole top: the boundary faces nearest the patch plane
        sel = dist <= 1.0 * h + 1e-12
    elif loc.shape == "disc":
        r2 = sum((fc[:, b] - loc.center[b]) ** 2 for b in others)
        sel = (r2 <= loc.radius ** 2 + 1e-12) & (dist <= 1.5 * h + 1e-12)
    else:
        sel = (dist <= 1.5 * h + 1e-12)
        narrow = []
        for b, hw in zip(others, loc.half_widths):
            if hw < 0.5 * grid.cell_size[b]:
                narrow.append(b)        # narrower than a face: the line of faces nearest it
            else:
                sel &= np.abs(fc[:, b] - loc.center[b]) <= hw + 1e-12
        for b in narrow:
            off = np.abs(fc[:, b] - loc.center[b])
            if sel.any():
                sel &= off <= off[sel].min() + 1e-9 * grid.cell_size[b]
    if not sel.any() and loc.shape != "all":
        # a port smaller than a face both ways: its nearest boundary face carries the whole
        # flow, so mass enters exactly (a slot narrower than a face but taller takes the
        # column of faces nearest it, above; its jet is a sub-grid source, solver.gas.jets)
        d2 = dist ** 2 + sum((fc[:, b] - loc.center[b]) ** 2 for b in others)
        k = int(np.argmin(d2))
        if d2[k] <= (2.0 * max(grid.cell_size)) ** 2:
            sel = np.zeros(len(cand), dtype=bool)
            sel[k] = True
    return cand[sel]


def patch_faces(geometry: GridGeometry, loc: PatchLocation):
    """Boundary faces of the vessel at a location, whatever their kind (solids inlets and
    withdrawals sit on walls or on gas patches): (faces (k, 3), axis, side)."""
    g = geometry.grid
    _, outward = _boundary_faces(geometry.fluid, loc.axis, g.periodic[loc.axis])
    faces = _select_patch_faces(g, outward, loc, np.zeros(outward.shape, dtype=bool))
    return faces, loc.axis, loc.side


def build_geometry(scene: Scene) -> GridGeometry:
    """Cell flags, face kinds and patches of a scene. Raises SceneError for an empty patch."""
    g = scene.grid
    fluid = vessel_mask(g, scene.vessel)
    if not fluid.any():
        raise SceneError("vessel: no cell centre lies inside the vessel at this cell size")
    kinds, patches_idx, outwards = [], [], []
    for a in range(3):
        k, out = _boundary_faces(fluid, a, g.periodic[a])
        kinds.append(k)
        outwards.append(out)
        patches_idx.append(np.full(k.shape, -1, dtype=np.int32))
    patches: list[Patch] = []
    for spec in (*scene.gas_inlets, *scene.outlets):
        loc = spec.location
        a = loc.axis
        if g.periodic[a]:
            raise SceneError(f"{spec.name}: patch on axis {a}, which is periodic")
        taken = patches_idx[a] >= 0
        faces = _select_patch_faces(g, outwards[a], loc, taken)
        if len(faces) == 0:
            raise SceneError(f"{'gas_inlets' if isinstance(spec, GasInlet) else 'outlets'}.{spec.name}.location: "
                             f"{loc.center} has no vessel boundary face there at this cell size")
        kind = INLET if isinstance(spec, GasInlet) else OUTLET
        pid = len(patches)
        kinds[a][tuple(faces.T)] = kind
        patches_idx[a][tuple(faces.T)] = pid
        h = g.cell_size
        face_area = h[(a + 1) % 3] * h[(a + 2) % 3]
        patches.append(Patch(spec.name, kind, a, loc.side, faces, face_area * len(faces), spec))
    return GridGeometry(fluid, tuple(kinds), tuple(patches_idx), patches, g)


def plot_mask_slice(geometry: GridGeometry, axis: int = 1, index: int | None = None, path=None):
    """Matplotlib picture of a slice of the vessel mask with its inlet/outlet faces marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fluid = geometry.fluid
    if index is None:
        index = fluid.shape[axis] // 2
    sl = [slice(None)] * 3
    sl[axis] = index
    img = fluid[tuple(sl)].astype(float)
    g = geometry.grid
    ax_names = "xyz"
    keep = [b for b in range(3) if b != axis]
    lo = [g.origin[b] for b in keep]
    hi = [g.upper[b] for b in keep]
    fig, ax = plt.subplots(figsize=(4, 8))
    ax.imshow(img.T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), cmap="Greys_r", vmin=0, vmax=1)
    for p in geometry.patches:
        fc = _face_centres(g, p.axis, p.faces)
        near = np.abs(fc[:, axis] - (g.origin[axis] + (index + 0.5) * g.cell_size[axis])) <= 0.5 * g.cell_size[axis]
        ax.plot(fc[near, keep[0]], fc[near, keep[1]], "o" if p.kind == INLET else "s", ms=3,
                label=f"{p.name} ({'inlet' if p.kind == INLET else 'outlet'})")
    ax.set_xlabel(f"{ax_names[keep[0]]} [m]")
    ax.set_ylabel(f"{ax_names[keep[1]]} [m]")
    ax.legend(fontsize=6, loc="upper right")
    ax.set_title(f"vessel mask, {ax_names[axis]} index {index}")
    if path is not None:
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
    return fig
