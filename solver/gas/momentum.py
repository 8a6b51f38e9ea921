"""Gas momentum predictor on the faces, with the interphase drag implicit.

For the normal velocity ``u`` on a face (Model A, Gidaspow's form of the gas equation)::

    eps rho (u* - u^n)/dt = -eps rho (u.grad)u + mu eps lap(u) + eps rho g - eps dp^n/dx
                            + K (U_s - u*)

with ``K``, ``K U_s`` and ``eps`` deposited on the face by the parcels (``GasFields.k_drag``,
``eps_face``)

so ``u* = (eps rho u^n/dt + explicit + K U_s - eps dp^n/dx) / a_f`` with
``a_f = eps rho/dt + K``; ``d_coef = eps / a_f`` is what the pressure correction needs
(``u^{n+1} = u* - d_coef grad p'``). Dense beds with fine powders have K >> eps rho / dt;
this form is stable for them at any dt (partial elimination).

Convection is first-order upwind in the advective form, viscous stress is ``mu eps_f lap u``
(the eps-gradient and transpose terms of the full stress are dropped: small against drag
in beds, and zero in the verification flows), both explicit; walls are no-slip via a
mirrored ghost value half a cell behind the wall. Face kinds: interior faces are solved;
wall faces hold 0; inlet faces hold the interstitial inflow velocity G / (eps rho); outlet
faces are solved with the half-cell gradient to the prescribed face pressure (with the flux
form, ``solver.gas.momentum_flux``, gas drawn in there enters at the outlet's total pressure).

Explicit upwind convection is stable while a face's Courant number ``c = dt sum_b |u_b| / h_b``
(its own velocity along a, the transverse ones averaged to it) stays below 1, hence the
step's gas CFL (``numerics.cfl``, 0.5 by default). With ``numerics.implicit_convection``
the part of each face's convective rate beyond ``EXPLICIT_COURANT / dt`` is taken implicit
in the face itself, its upwind neighbours lagged (point-implicit upwind, as SIMPLE's
diagonal): ``a_f += eps rho s`` and ``rhs += eps rho s u^n`` with
``s = max(0, sum_b |u_b| / h_b - EXPLICIT_COURANT / dt)``. The explicit part of the face's
update then acts over ``dt / (1 + c - EXPLICIT_COURANT)``, whose Courant number
``c / (1 + c - EXPLICIT_COURANT)`` is below 1 at any c: each new velocity is a convex
combination of the old one and its upwind neighbours, so a step may exceed the explicit
limit (``cfl`` up to 4) where fast gas is in a few cells (a fluidized bed's channels). Faces
below the limit are as before; a steady state is unchanged; what a face above it gains is
first order in time (for one Fourier mode of pure advection at Courant c the amplification
is ``(1 - c0 + c e^(-i theta)) / (1 + c - c0)``, c0 = ``EXPLICIT_COURANT``,
``tests/test_gas.py::test_implicit_convection_beyond_cfl``). The damping is not a flux:
momentum is not conserved exactly in the faces it acts on (a scene with jets, whose torque
ledger needs it, keeps the explicit convection).
"""

import taichi as ti

from ..grid import INTERIOR, INLET, OUTLET

#: the face Courant number (sum over the axes) up to which the convection stays explicit
EXPLICIT_COURANT = 0.9


@ti.data_oriented
class MomentumPredictor:
    #: gas an outlet draws in enters at the outlet's total pressure (``FluxFormMomentumPredictor``)
    inflow_at_total_pressure = False
    #: whether ``inlet_flux`` separates the inlets' share of the convection
    inlet_flux_known = False
    #: a jet's slot faces bring their mass at rest, all of the jet's momentum entering as its
    #: source (``solver.gas.jets``); else they bring their normal momentum, the source the rest
    jet_inflow_at_rest = False

    def __init__(self, fields, pressure=None):
        self.f = fields
        self.pressure = pressure
        #: compiled in: the convection beyond EXPLICIT_COURANT point-implicit (module docstring)
        self.implicit_convection = bool(getattr(fields.scene.numerics, "implicit_convection", False))

    @ti.func
    def face_value(self, a: ti.template(), I, b: ti.template(), step: ti.template(), wall_sign: ti.template()):
        """u_a at the face one step along axis b; a no-slip ghost (wall_sign * u) where none."""
        f = self.f
        e = ti.Vector([0, 0, 0])
        e[b] = step
        J, inside = f.wrap_face(a, I + e)
        val = wall_sign * f.u[a][I]
        if ti.static(b == a):
            if inside:
                val = f.u[a][J]
        else:
            # tangential neighbour exists when both of its adjacent cells are gas
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            if f.is_fluid(I + e - ea) and f.is_fluid(I + e):
                val = f.u[a][J]
        return val

    @ti.func
    def transverse_velocity(self, a: ti.template(), b: ti.template(), I):
        """u_b averaged to face I of axis a (four surrounding b-faces)."""
        f = self.f
        ea = ti.Vector([0, 0, 0])
        ea[a] = 1
        eb = ti.Vector([0, 0, 0])
        eb[b] = 1
        L = I - ea
        s = 0.0
        for c in ti.static(range(4)):
            base = L + (ea if c >= 2 else ti.Vector([0, 0, 0])) + (eb if c % 2 == 1 else ti.Vector([0, 0, 0]))
            J, inside = f.wrap_face(b, base)
            if inside:
                s += f.u[b][J]
        return 0.25 * s

    @ti.func
    def convection(self, a: ti.template(), I, u0, eps, rho):
        """eps rho (u.grad) u on face I of axis a, first-order upwind (advective form)."""
        f = self.f
        h = ti.static(f.h)
        conv = 0.0
        for b in ti.static(range(3)):
            up = self.face_value(a, I, b, 1, -1.0)
            dn = self.face_value(a, I, b, -1, -1.0)
            vel = u0
            if ti.static(b != a):
                vel = self.transverse_velocity(a, b, I)
                # zero-gradient ghost for convection next to walls
                up = self.face_value(a, I, b, 1, 1.0)
                dn = self.face_value(a, I, b, -1, 1.0)
            if vel > 0:
                conv += vel * (u0 - dn) / h[b]
            else:
                conv += vel * (up - u0) / h[b]
        return eps * rho * conv

    @ti.func
    def convective_rate(self, a: ti.template(), I, u0):
        """sum_b |u_b| / h_b on face I of axis a (1/s): its own velocity along a, the others
        averaged to the face; dt times it is the face's Courant number."""
        h = ti.static(self.f.h)
        rate = ti.abs(u0) / h[a]
        for b in ti.static(range(3)):
            if ti.static(b != a):
                rate += ti.abs(self.transverse_velocity(a, b, I)) / h[b]
        return rate

    @ti.func
    def wall_flux(self, a: ti.template(), I, u0):
        """Momentum per unit volume the walls take through the convection of face I (the flux
        form's stair steps, ``solver.gas.momentum_flux``); none in the advective form."""
        return 0.0

    @ti.func
    def inlet_flux(self, a: ti.template(), I, u0):
        """Momentum per unit volume an inlet face hands face I through the convection (the
        flux form's, ``solver.gas.momentum_flux``); not separated in the advective form."""
        return 0.0

    @ti.kernel
    def predict(self, a: ti.template(), dt: ti.f64):
        f = self.f
        h = ti.static(f.h)
        g_a = ti.static(f.gravity[a])
        mu = ti.static(f.mu)
        ti.loop_config(serialize=self.f.serial)
        for I in ti.grouped(ti.ndrange(*f.u[a].shape)):
            kind = f.face_kind[a][I]
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            if kind == INTERIOR:
                L, _ = f.wrap_cell(I - ea)
                R, _ = f.wrap_cell(I)
                eps = f.eps_face[a][I]
                rho = 0.5 * (f.rho[L] + f.rho[R])
                k = f.k_drag[a][I]
                kus = f.k_drag_us[a][I]
                u0 = f.u[a][I]
                visc = 0.0
                for b in ti.static(range(3)):
                    up = self.face_value(a, I, b, 1, -1.0)
                    dn = self.face_value(a, I, b, -1, -1.0)
                    visc += (up - 2.0 * u0 + dn) / (h[b] * h[b])
                dpdx = (f.p[R] - f.p[L]) / h[a]
                a_f = eps * rho / dt + k
                rhs = eps * rho * u0 / dt - self.convection(a, I, u0, eps, rho) + mu * eps * visc + \
                    eps * rho * g_a - eps * dpdx + kus
                if ti.static(self.implicit_convection):
                    beyond = eps * rho * ti.max(0.0, self.convective_rate(a, I, u0) - EXPLICIT_COURANT / dt)
                    a_f += beyond
                    rhs += beyond * u0
                f.u_star[a][I] = rhs / a_f
                f.d_coef[a][I] = eps / a_f
            elif kind == OUTLET:
                C, side = f.boundary_cell(a, I)
                pid = f.face_patch[a][I]
                eps = f.eps_face[a][I]
                rho = f.rho[C]
                k = f.k_drag[a][I]
                kus = f.k_drag_us[a][I]
                dpdx = ti.cast(side, ti.f64) * (f.patch_pressure[pid] - f.p[C]) / (0.5 * h[a])
                a_f = eps * rho / dt + k
                if ti.static(self.inflow_at_total_pressure):
                    if side * f.u[a][I] < 0.0:
                        # gas drawn in enters at the outlet's total pressure, p - rho u^2 / 2
                        a_f += eps * rho * ti.abs(f.u[a][I]) / h[a]
                f.u_star[a][I] = (eps * rho * f.u[a][I] / dt + eps * rho * g_a - eps * dpdx + kus) / a_f
                f.d_coef[a][I] = eps / a_f
            elif kind == INLET:
                C, side = f.boundary_cell(a, I)
                pid = f.face_patch[a][I]
                # mass flux G enters the vessel: velocity points against the outward side
                f.u_star[a][I] = -ti.cast(side, ti.f64) * f.patch_mass_flux[pid] / (f.eps_g[C] * f.rho[C])
                f.d_coef[a][I] = 0.0
            else:
                f.u_star[a][I] = 0.0
                f.d_coef[a][I] = 0.0

    def run(self, dt: float):
        for a in range(3):
            self.predict(a, dt)
