"""The floor of an MP-PIC step: the least work any parcel-in-cell step must do.

``reactor-designer bench`` states every figure also as a multiple of this floor, measured by
the same benchmark on the same machine at the same parcels per cell (issue 16): parcels
sorted by cell, then per step

1. a trilinear deposit of the parcels' volume to the cell centres (8 adds a parcel);
2. the Harris & Crighton (1994) solid stress ``tau = P_s a^b / (a_cp - a)`` (``a`` bounded at
   ``a_cp - 0.01``) on the grid and its gradient at the cell centres (central differences);
3. a trilinear interpolation of the gas velocity and of the stress gradient to each parcel;
4. a semi-implicit drag push ``v' = (v + dt (D u_g + g - grad tau / (rho_p a))) / (1 + dt D)``,
   ``x' = x + dt v'``;
5. reflection on the box's walls (and a clamp into the box).

No gas solve, no drag law (a constant drag rate ``D``), no effects, no sort inside the
timing (the parcels stay nearly sorted over a few steps). The layout is the solver's:
positions f64, velocities and grid fields f32. The grid is a closed box with the origin at 0.

This is a yardstick, not a model: nothing else imports it.
"""
import numpy as np
import taichi as ti

from . import runtime

f32, f64 = ti.f32, ti.f64

G = 9.80665


@ti.data_oriented
class FloorStep:
    def __init__(self, n_parcels: int, shape, h: float, d_p: float = 500e-6, rho_p: float = 2500.0,
                 P_s: float = 1.0, b: float = 3.0, eps_cp: float = 0.6, drag_rate: float = 50.0, seed: int = 0):
        self.n = int(n_parcels)
        self.shape = tuple(int(s) for s in shape)
        self.h = float(h)
        self.rho_p = float(rho_p)
        self.P_s, self.b, self.eps_cp = float(P_s), float(b), float(eps_cp)
        self.D = float(drag_rate)
        self.serial_scatter = runtime.serial_scatter()
        self.serial_cells = runtime.serial_loops(int(np.prod(self.shape)))
        self.x = ti.Vector.field(3, f64, shape=self.n)
        self.v = ti.Vector.field(3, f32, shape=self.n)
        self.vol = ti.field(f32, shape=self.n)
        self.eps = ti.field(f32, shape=self.shape)
        self.tau = ti.field(f32, shape=self.shape)
        self.grad = ti.Vector.field(3, f32, shape=self.shape)
        self.ug = ti.Vector.field(3, f32, shape=self.shape)
        rng = np.random.default_rng(seed)
        upper = np.array(self.shape, float) * self.h
        # the lower half filled uniformly, then sorted by cell (linear index, x fastest as in the solver's sort)
        x = rng.random((self.n, 3)) * upper * np.array([1.0, 1.0, 0.5])
        c = np.minimum((x / self.h).astype(np.int64), np.array(self.shape) - 1)
        lin = (c[:, 0] * self.shape[1] + c[:, 1]) * self.shape[2] + c[:, 2]
        x = x[np.argsort(lin, kind="stable")]
        self.x.from_numpy(x)
        self.v.from_numpy(np.zeros((self.n, 3), np.float32))
        # a volume per parcel that fills the lower half at solids fraction 0.55
        vol = 0.55 * 0.5 * float(np.prod(upper)) / self.n
        self.vol.fill(vol)
        ug = np.zeros(self.shape + (3,), np.float32)
        ug[..., 2] = 0.5
        self.ug.from_numpy(ug)
        self.upper = tuple(float(u) for u in upper)
        self.d_p = d_p

    @ti.func
    def _stencil(self, x):
        """Lower cell-centre index of x's trilinear stencil and x's fraction past it (f32)."""
        s = x / self.h - 0.5
        i0 = ti.cast(ti.floor(s), ti.i32)
        return i0, ti.cast(s - i0, f32)

    @ti.func
    def _corner(self, i0, fr, c: ti.template()):
        """Cell (clamped into the box) and trilinear weight of corner c (0..7) of the stencil."""
        J = i0
        wgt = ti.cast(1.0, f32)
        for a in ti.static(range(3)):
            if ti.static((c >> a) & 1):
                J[a] += 1
                wgt *= fr[a]
            else:
                wgt *= ti.cast(1.0, f32) - fr[a]
            J[a] = ti.min(ti.max(J[a], 0), self.shape[a] - 1)
        return J, wgt

    @ti.kernel
    def _deposit(self):
        inv_v = ti.static(1.0 / self.h ** 3)
        ti.loop_config(serialize=self.serial_cells)
        for I in ti.grouped(ti.ndrange(*self.shape)):
            self.eps[I] = ti.cast(0.0, f32)
        ti.loop_config(serialize=self.serial_scatter)
        for p in range(self.n):
            i0, fr = self._stencil(self.x[p])
            vp = ti.cast(self.vol[p] * inv_v, f32)
            for c in ti.static(range(8)):
                J, wgt = self._corner(i0, fr, c)
                self.eps[J] += vp * wgt

    @ti.kernel
    def _stress(self):
        ti.loop_config(serialize=self.serial_cells)
        for I in ti.grouped(ti.ndrange(*self.shape)):
            a = ti.min(self.eps[I], self.eps_cp - 0.01)     # bounded, as the solver bounds its stress
            self.tau[I] = ti.cast(self.P_s * a ** self.b / (self.eps_cp - a), f32)
        ti.loop_config(serialize=self.serial_cells)
        for I in ti.grouped(ti.ndrange(*self.shape)):
            gr = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            for a in ti.static(range(3)):
                lo = ti.max(I[a] - 1, 0)
                hi = ti.min(I[a] + 1, self.shape[a] - 1)
                L = I
                R = I
                L[a] = lo
                R[a] = hi
                if hi > lo:
                    gr[a] = ti.cast((self.tau[R] - self.tau[L]) / ((hi - lo) * self.h), f32)
            self.grad[I] = gr

    @ti.kernel
    def _push(self, dt: ti.f32):
        for p in range(self.n):
            i0, fr = self._stencil(self.x[p])
            ug = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            gr = ti.Vector([0.0, 0.0, 0.0], dt=f32)
            ea = ti.cast(0.0, f32)
            for c in ti.static(range(8)):
                J, wgt = self._corner(i0, fr, c)
                ug += wgt * self.ug[J]
                gr += wgt * self.grad[J]
                ea += wgt * self.eps[J]
            acc = -gr / ti.cast(self.rho_p * ti.max(ea, 0.01), f32)
            acc[2] -= ti.cast(G, f32)
            Df = ti.static(self.D)
            v = (self.v[p] + dt * (Df * ug + acc)) / (1.0 + dt * Df)
            x = self.x[p] + ti.cast(dt * v, f64)
            for a in ti.static(range(3)):
                r = ti.static(0.5 * self.d_p)
                hi = ti.static(self.upper[a] - 0.5 * self.d_p)
                if x[a] < r:
                    x[a] = 2 * r - x[a]
                    v[a] = -v[a]
                elif x[a] > hi:
                    x[a] = 2 * hi - x[a]
                    v[a] = -v[a]
                x[a] = ti.min(ti.max(x[a], r), hi)
            self.x[p] = x
            self.v[p] = ti.cast(v, f32)

    def step(self, dt: float):
        self._deposit()
        self._stress()
        self._push(dt)

    def state_checksum(self) -> float:
        """Sum of the solids volume on the grid over the box's (closed: constant) volume."""
        return float(self.eps.to_numpy().astype(np.float64).sum() * self.h ** 3)


def floor_ns_per_parcel_step(n_parcels: int, parcels_per_cell: float = 10.0, steps: int = 20, warmup: int = 5,
                             repeats: int = 3, cell: float = 0.01) -> dict:
    """The floor's ns per parcel-step (median over ``repeats`` of ``steps`` steps) on a box of
    twice its width in height with ``parcels_per_cell`` parcels per cell (the bench's box)."""
    import statistics
    import time
    n_cells = max(8.0, n_parcels / parcels_per_cell)
    nx = max(2, round((n_cells / 2.0) ** (1.0 / 3.0)))
    nz = max(4, round(n_cells / nx ** 2))
    fs = FloorStep(n_parcels, (nx, nx, nz), cell)
    dt = 1e-4
    for _ in range(warmup):
        fs.step(dt)
    ti.sync()
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            fs.step(dt)
        ti.sync()
        per.append((time.perf_counter() - t0) * 1e9 / (steps * n_parcels))
    vol = fs.vol.to_numpy().astype(np.float64).sum()
    return {"parcels": n_parcels, "grid": f"{nx}x{nx}x{nz}", "ns_per_parcel_step": statistics.median(per),
            "ns_min": min(per), "ns_max": max(per), "volume_closure": fs.state_checksum() / vol}


__all__ = ["FloorStep", "floor_ns_per_parcel_step"]
