"""Implicit solid stress for MP-PIC: a packing correction velocity from the grid.

The Harris & Crighton (1994) stress ``tau(a) = P_s a^b / max(a_cp - a, eps_reg (1 - a))``
(``a`` the solids volume fraction) is singular at close pack, so an explicit force would
need a time step from its wave speed. Here it is treated implicitly on the grid, in the
manner of OpenFOAM's implicit packing model (itself after Snider 2001): the solids volume
fraction at the end of the step obeys

    a - dt div( D grad a ) = a*,        D = dt tau'(a) / rho_p,

where ``a*`` is the fraction the parcels reach in the step without stress (deposited from
their predicted positions: a projection), and ``tau' = d tau / d a`` at ``a*``. The
correction flux ``-D grad a`` divided by the face solids fraction is a velocity on the
faces; parcels receive it (interpolated) in velocity and position, so the gas sees it
through the drag like any other solids motion. Near close pack D is huge and the equation
spreads any excess over neighbouring cells within the step: dense regions cannot
overpack, at any dt, and a bed falling as a block stops at close pack. Far below close
pack D is tiny and the correction vanishes.

Linearised (D from the predicted fraction ``a*``), solved by the same multigrid-preconditioned
CG as the pressure (``solver.linear_system``), to a residual of 1e-6 of the solids volume,
with the cells whose coupling exceeds 1 (``solver.stiff_block.STIFF_COUPLING``) solved
exactly inside the preconditioner: the islands at close pack, where the couplings span six
decades, took the V-cycle alone 40-125 iterations a step on the bench box; with the block, 1-3.
Walls and outlets carry no correction flux.

The face coupling ``c = dt D / h^2`` (the square of how many cells the correction reaches in
a step) is capped at ``MAX_COUPLING`` = 1e8. Beyond close pack D is 1e4-1e5 times that of
the rest of the bed: small dense islands in a nearly diagonal system, which take the
preconditioned CG 100-170 iterations on a bubbling 1e5-cell bed (``reactor-designer
bench``, 1e6 parcels) where the pressure takes 27. A cap of 100 (where the parcels'
clamped correction, below 0.9 cell per axis, can no longer follow) cut that to 20-26 and
the step from 2.3 s to 1.0 s. Before the stops' reaction (``solver.solids.recoil``) the
pseudo-2-D bed's pressure drop read +3.5/+3.2 % over its weight with it, +1.8/+1.1/+3.4 %
without (3 s runs; a cap of 1e3: +2.2 %): no clear effect, but not yet shown to be none,
so the cap stays high until a replicate study says. The replicate study (2026-12-23, the
same bed under MP-PIC, 3 s, seeds 0-2): the mean pressure drop -0.57 % under the weight
uncapped, -0.55 % capped at 100 (difference 0.02 +- 0.48 points, 95 %), the bed height
0.4 % higher capped, but the pressure drop's fluctuation 10.0-11.2 Pa capped against
13.1-15.7 Pa uncapped in every seed: the cap changes the bubbling's pressure signal, so it
stays high until a reference (the experiment's fluctuation, or a DEM run) says which is
right. At 1e6 parcels the cap of 100 took the sustained packing CG from 46-126 iterations
a step to 16-25 and the step from 1437 to 798 ms (README, bench). Those iterations were the
islands' (above): with the stiff block the uncapped system takes 1-3 (2026-12-24), so the
cap's cost is gone and only its physics question is left.
The CG starts from the predicted fraction (no correction).
"""
import taichi as ti

from ..grid import INTERIOR
from ..linear_system import FaceSystem
from ..stiff_block import STIFF_COUPLING

f32, f64 = ti.f32, ti.f64

MAX_COUPLING = 1e8       # cap of dt D / h^2 on a face (see the module docstring)


@ti.data_oriented
class ImplicitPacking:
    def __init__(self, scene, gas, interphase, max_coupling: float = MAX_COUPLING):
        self.g = gas
        self.ip = interphase
        prm = scene.physics.mppic
        self.P_s = float(prm.P_s_Pa)
        self.b = float(prm.b_exponent)
        self.eps_cp = float(prm.eps_cp)
        self.eps_reg = float(prm.eps_reg)
        self.rho_p = float(scene.materials[0].density_kg_m3) if scene.materials else 1000.0
        self.max_coupling = float(max_coupling)
        self.system = FaceSystem(gas, max_iterations=200, preconditioner="mg", stiff_coupling=STIFF_COUPLING)
        fshape = [tuple(gas.shape[b] + (1 if b == a else 0) for b in range(3)) for a in range(3)]
        self.uc = [ti.field(f32, shape=fshape[a]) for a in range(3)]
        self.last_iterations = 0

    @ti.func
    def dtau_da(self, a):
        """d tau / d a of Harris & Crighton, on whichever branch of the max is active."""
        num = self.P_s * a ** self.b
        dnum = self.P_s * self.b * a ** (self.b - 1.0)
        gap = self.eps_cp - a
        reg = self.eps_reg * (1.0 - a)
        res = 0.0
        if gap > reg:
            res = (dnum * gap + num) / (gap * gap)
        else:
            res = (dnum * reg + num * self.eps_reg) / (reg * reg)
        return res

    @ti.kernel
    def _faces(self, a: ti.template(), dt: ti.f64):
        g = self.g
        h = ti.static(g.h[a])
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.uc[a].shape)):
            c = 0.0
            if g.face_kind[a][I] == INTERIOR:
                ea = ti.Vector([0, 0, 0])
                ea[a] = 1
                L, _ = g.wrap_cell(I - ea)
                R, _ = g.wrap_cell(I)
                # the stress across a face is the denser side's once that side nears close
                # pack: the surface of an overpacked bed must be able to expand
                aL = self.ip.eps_s[L]
                aR = self.ip.eps_s[R]
                af = 0.5 * (aL + aR)
                if ti.max(aL, aR) > self.eps_cp - 0.02:
                    af = ti.max(aL, aR)
                af = ti.min(af, 0.95)
                if af > 1e-12:
                    dc = dt * self.dtau_da(af) / self.rho_p
                    c = ti.min(dt * dc / (h * h), self.max_coupling)
            # the face's D (capped with c) is c h^2 / dt: ``_correction`` takes it from c
            self.system.cf[a][I] = c

    @ti.kernel
    def _assemble(self) -> ti.f64:
        g = self.g
        total = 0.0
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.system.diag.shape)):
            if g.fluid[I]:
                dg = 1.0
                for a in ti.static(range(3)):
                    ea = ti.Vector([0, 0, 0])
                    ea[a] = 1
                    lo, _ = g.wrap_face(a, I)
                    hi, _ = g.wrap_face(a, I + ea)
                    dg += self.system.cf[a][lo] + self.system.cf[a][hi]
                self.system.diag[I] = dg
                self.system.rhs[I] = self.ip.eps_s[I]
                self.system.x[I] = self.ip.eps_s[I]      # the guess: no correction
                total += self.ip.eps_s[I]
            else:
                self.system.diag[I] = 1.0
                self.system.rhs[I] = 0.0
                self.system.x[I] = 0.0
        return total

    @ti.kernel
    def _correction(self, a: ti.template(), dt: ti.f64):
        g = self.g
        x = ti.static(self.system.x)
        h = ti.static(g.h[a])
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.uc[a].shape)):
            u = 0.0
            # the face's (capped) D, as ``_faces`` capped it
            dc = self.system.cf[a][I] * h * h / dt
            if dc > 0.0:
                ea = ti.Vector([0, 0, 0])
                ea[a] = 1
                L, _ = g.wrap_cell(I - ea)
                R, _ = g.wrap_cell(I)
                af = 0.5 * (x[L] + x[R])
                if af > 1e-6:
                    u = -dc * (x[R] - x[L]) / h / af
            self.uc[a][I] = ti.cast(u, f32)

    @ti.kernel
    def _wall_faces(self, a: ti.template()):
        """A wall face takes the packing velocity of its cell's far face, so that the parcels
        of a cell packed against a wall can be relieved (the wall itself reflects them)."""
        g = self.g
        ti.loop_config(serialize=self.g.serial)
        for I in ti.grouped(ti.ndrange(*self.uc[a].shape)):
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            if g.face_kind[a][I] != INTERIOR:
                lo = g.is_fluid(I - ea)
                hi = g.is_fluid(I)
                if lo + hi == 1:
                    F = I + ea if hi == 1 else I - ea
                    Fw, inside = g.wrap_face(a, F)
                    if inside and g.face_kind[a][Fw] == INTERIOR:
                        self.uc[a][I] = self.uc[a][Fw]

    def solve(self, dt: float):
        for a in range(3):
            self._faces(a, dt)
        total = self._assemble()
        self.last_iterations = self.system.solve_system(1e-6 * total + 1e-300, warm=True)
        for a in range(3):
            self._correction(a, dt)
        for a in range(3):
            self._wall_faces(a)
