"""Flux planes: the solids mass that crosses a plane, counted parcel by parcel, each way.

Each step the model marks every parcel's position before the push (``mark``) and, after
the push and the packing correction, adds the mass of each parcel whose path crossed a
plane to that plane's upward (towards +axis) or downward total (``count``). A parcel is
counted once per crossing whatever the time step, so the totals do not depend on dt: a
flux plane across a duct fed at G kg/s reads G (``tests/test_monitors.py``). On a periodic
axis the displacement is taken as the shortest image, so a parcel wrapping round the grid
crosses the planes it really passed, not all of them backwards. A parcel's in-plane
position at the crossing is interpolated along its step and tested against the plane's
rectangle. Not counted: a parcel that leaves the vessel in the step (through an outlet) at
a plane it crossed on its way out, parcels the solids inlets create and the cyclone
return's jump (they do not move through the vessel).

Allocated only when the scene declares flux planes: 25 bytes per parcel (the position
before the push and a live flag) and two f64 totals per plane.
"""
import math

import taichi as ti

f64 = ti.f64


@ti.data_oriented
class FluxPlanes:
    """Cumulative solids mass (kg) through each of ``scene.flux_planes``, up and down."""

    def __init__(self, scene, parcels):
        self.planes = tuple(scene.flux_planes)
        self.names = tuple(p.name for p in self.planes)
        self.parcels = parcels
        g = scene.grid
        # compile-time constants of the count kernel, per plane
        self._axes = tuple(int(p.axis) for p in self.planes)
        self._pos = tuple(float(p.position_m) for p in self.planes)
        self._lat = tuple(tuple(b for b in range(3) if b != p.axis) for p in self.planes)
        self._lo = tuple(tuple(p.lower) if p.lower is not None else (-1e300, -1e300) for p in self.planes)
        self._hi = tuple(tuple(p.upper) if p.upper is not None else (1e300, 1e300) for p in self.planes)
        self._length = tuple(float(n * h) for n, h in zip(g.shape, g.cell_size))
        self._origin = tuple(float(o) for o in g.origin)
        self._periodic = tuple(bool(b) for b in g.periodic)
        self.x0 = ti.Vector.field(3, f64, shape=parcels.capacity)
        self.alive0 = ti.field(ti.i8, shape=parcels.capacity)
        self.up = ti.field(f64, shape=len(self.planes))
        self.down = ti.field(f64, shape=len(self.planes))

    @ti.kernel
    def _flux_mark(self, n: ti.i32):
        for p in range(n):
            self.x0[p] = self.parcels.x[p]
            self.alive0[p] = ti.cast(1 if self.parcels.cell[p] >= 0 else 0, ti.i8)

    @ti.func
    def _shortest(self, d, b: ti.template()):
        """Displacement along axis b, the shortest image on a periodic axis."""
        out = d
        if ti.static(self._periodic[b]):
            L = self._length[b]
            if out > 0.5 * L:
                out -= L
            elif out < -0.5 * L:
                out += L
        return out

    @ti.kernel
    def _flux_count(self, n: ti.i32):
        pc = self.parcels
        for p in range(n):
            if self.alive0[p] == 1 and pc.cell[p] >= 0:
                a0 = self.x0[p]
                step = pc.x[p] - a0
                for b in ti.static(range(3)):
                    step[b] = self._shortest(step[b], b)
                m = ti.cast(pc.w[p], f64) * ti.cast(pc.rho[p], f64) * (math.pi / 6.0) * ti.cast(pc.d[p], f64) ** 3
                for k in ti.static(range(len(self._axes))):
                    a = ti.static(self._axes[k])
                    s0 = a0[a]
                    s1 = s0 + step[a]
                    for img in ti.static((-1, 0, 1)):
                        if ti.static(img == 0 or self._periodic[a]):
                            c = self._pos[k] + img * self._length[a]
                            sign = 0
                            if s0 < c and c <= s1:
                                sign = 1
                            elif s1 < c and c <= s0:
                                sign = -1
                            if sign != 0:
                                f = (c - s0) / step[a]
                                inside = 1
                                for j in ti.static(range(2)):
                                    b = ti.static(self._lat[k][j])
                                    y = a0[b] + f * step[b]
                                    if ti.static(self._periodic[b]):
                                        y = self._origin[b] + (y - self._origin[b]) % self._length[b]
                                    if not (self._lo[k][j] <= y and y < self._hi[k][j]):
                                        inside = 0
                                if inside == 1:
                                    if sign > 0:
                                        self.up[k] += m
                                    else:
                                        self.down[k] += m

    # ------------------------------------------------------------------ host side
    def mark(self, n: int):
        if n:
            self._flux_mark(n)

    def count(self, n: int):
        if n:
            self._flux_count(n)

    def totals_kg(self):
        """(up, down): cumulative mass through each plane since the start, kg (arrays)."""
        return self.up.to_numpy().copy(), self.down.to_numpy().copy()

    def state(self) -> dict:
        up, down = self.totals_kg()
        return {"up_kg": up, "down_kg": down}

    def load_state(self, st: dict):
        if "up_kg" in st and len(st["up_kg"]) == len(self.planes):
            self.up.from_numpy(st["up_kg"])
            self.down.from_numpy(st["down_kg"])

    def reset(self):
        self.up.fill(0.0)
        self.down.fill(0.0)
