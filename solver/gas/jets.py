"""Sub-grid jets: the momentum a port narrower than its faces brings, as a source in the
cells behind them (a vortex unit's slots, ``solver.scene.Jet``).

A slot 1 mm wide at 10 degrees to the wall enters through the column of boundary faces
nearest it (``solver.grid``): those faces carry its mass exactly, along their normal at
``u_n = m / (rho A_faces)``. The jet leaves its port at ``U = m / (rho_jet A_port)`` along
``d``; the momentum it brings beyond the faces' own is the source

    F = m U d - m u_n n        (N; n the faces' inward normal)

spread evenly over the gas cells behind the faces (``inflow_at_rest``, the flux-form
convection's slots, ``solver.gas.momentum_flux``: the faces bring their mass at rest and
``F = m U d``, the jet's whole momentum). The source's tangential part is scaled
so that its torque about the vessel axis plus the faces' own inflow torque is the jet's
``m U (r_port x d)_z`` exactly: the cells' centres sit half a cell inside the port's
radius, and the swirl, not the linear momentum, is what a vortex unit is about (the linear
momentum then differs from ``m U d`` by that half cell over the radius, 2.5 % on the 80 mm
chamber's 2 mm cells). ``rho_jet`` is the inlet gas at the first outlet's pressure.

The force enters the momentum predictor's faces after the prediction (``apply``): on each
axis, the cell's solved faces (interior or outlet) share it, each face's velocity
raised by ``(F_a / n_faces / V) / a_f`` (``a_f = eps_f / d_coef``, the predictor's
diagonal): the same as the force density in the predictor's right-hand side, so the
pressure correction and the implicit drag see it as any other force. Per step ``apply``
returns the torque the source gave (N m about the vertical axis through x = y = 0).
"""

import math

import numpy as np
import taichi as ti

from ..grid import INLET

f64 = ti.f64


@ti.data_oriented
class JetSources:
    """The jets of ``scene.gas_inlets`` (those with ``jet``) on the gas fields."""

    def __init__(self, fields, geometry, scene, inflow_at_rest: bool = False):
        self.f = fields
        self.inflow_at_rest = bool(inflow_at_rest)
        g = scene.grid
        h = np.asarray(g.cell_size, dtype=float)
        o = np.asarray(g.origin, dtype=float)
        p_out = scene.outlets[0].pressure_Pa if scene.outlets else scene.gas.pressure_Pa
        R = scene.gas.specific_gas_constant
        cells, pids, coefs, rho_inv = [], [], [], []
        # nominal jet torque and the faces' own inflow torque, per (kg/s)^2 of the patch
        self.jets = []
        for pid, patch in enumerate(geometry.patches):
            spec = patch.spec
            jet = getattr(spec, "jet", None)
            if patch.kind != INLET or jet is None:
                continue
            rho_jet = p_out / (R * spec.temperature_K)
            a, side = patch.axis, patch.side
            A_f = float(patch.area_m2)
            A_p = float(jet.port_area_m2)
            d = np.asarray(jet.direction, dtype=float)
            n_in = np.zeros(3)
            n_in[a] = -side
            # cells behind the faces (the gas cell on the inward side of each face)
            behind = np.array(patch.faces, dtype=np.int64)
            if side > 0:
                behind[:, a] -= 1
            behind = np.unique(behind, axis=0)
            centres = o + (behind + 0.5) * h
            face_c = o + (np.asarray(patch.faces) + 0.5) * h
            face_c[:, a] = o[a] + np.asarray(patch.faces)[:, a] * h[a]
            port = np.asarray(spec.location.center, dtype=float)
            # written per G^2 / rho_jet (G the patch's mass flux, m = G A_f):
            # F = G^2/rho (A_f^2 / A_p d - A_f n)
            F_unit = A_f ** 2 / A_p * d - (0.0 if self.inflow_at_rest else A_f) * n_in
            tq_jet = A_f ** 2 / A_p * (port[0] * d[1] - port[1] * d[0])
            # the faces' inflow: G A_face each at u_n = G/rho along n (none when it enters at rest)
            a_face = A_f / len(patch.faces)
            tq_faces = 0.0 if self.inflow_at_rest else \
                a_face * float(sum(c[0] * n_in[1] - c[1] * n_in[0] for c in face_c))
            # per cell: an equal share, its tangential part scaled to the torque wanted
            n_c = len(behind)
            want = (tq_jet - tq_faces) / n_c
            for c in centres:
                coef = F_unit / n_c
                r2 = c[0] ** 2 + c[1] ** 2
                tq = c[0] * coef[1] - c[1] * coef[0]
                if r2 > 0:
                    t_hat = np.array([-c[1], c[0], 0.0]) / math.sqrt(r2)
                    coef = coef + (want - tq) / math.sqrt(r2) * t_hat
                coefs.append(coef)
            cells.extend(behind.tolist())
            pids.extend([pid] * n_c)
            rho_inv.extend([1.0 / rho_jet] * n_c)
            self.jets.append({"name": spec.name, "pid": pid, "rho_jet": rho_jet, "area_faces_m2": A_f,
                              "port_area_m2": A_p, "torque_per_G2": tq_jet / rho_jet,
                              "face_torque_per_G2": tq_faces / rho_jet})
        self.n = len(cells)
        n = max(self.n, 1)
        self.cell = ti.Vector.field(3, ti.i32, shape=n)
        self.pid = ti.field(ti.i32, shape=n)
        self.coef = ti.Vector.field(3, f64, shape=n)        # F = G^2 coef (rho_jet folded in)
        if self.n:
            self.cell.from_numpy(np.asarray(cells, dtype=np.int32))
            self.pid.from_numpy(np.asarray(pids, dtype=np.int32))
            self.coef.from_numpy(np.asarray(coefs) * np.asarray(rho_inv)[:, None])

    def nominal_torque(self) -> float:
        """The jets' torque at the patches' present mass fluxes, N m: sum m U (r_port x d)_z."""
        G = self.f.patch_mass_flux.to_numpy()
        return float(sum(G[j["pid"]] ** 2 * j["torque_per_G2"] for j in self.jets))

    @ti.kernel
    def _apply(self, n: ti.i32) -> f64:
        f = self.f
        V = ti.static(self.f.cell_volume)
        tq = 0.0
        for e in range(n):
            C = self.cell[e]
            G = f.patch_mass_flux[self.pid[e]]
            F = G * G * self.coef[e]
            for a in ti.static(range(3)):
                ea = ti.Vector([0, 0, 0])
                ea[a] = 1
                solved = 0
                for s in ti.static(range(2)):
                    if f.d_coef[a][C + s * ea] > 0.0:
                        solved += 1
                if solved > 0:
                    for s in ti.static(range(2)):
                        I = C + s * ea
                        d = f.d_coef[a][I]
                        if d > 0.0:
                            Fa = F[a] / solved
                            ti.atomic_add(f.u_star[a][I], Fa / V * d / f.eps_face[a][I])
                            # the face's position about the axis
                            x = f.origin[0] + (ti.cast(I[0], f64) + ti.static(0.0 if a == 0 else 0.5)) * f.h[0]
                            y = f.origin[1] + (ti.cast(I[1], f64) + ti.static(0.0 if a == 1 else 0.5)) * f.h[1]
                            if ti.static(a == 0):
                                tq += -y * Fa
                            elif ti.static(a == 1):
                                tq += x * Fa
        return tq

    def apply(self) -> float:
        """Add the jets' momentum to the predicted velocities; returns the torque given, N m."""
        if not self.n:
            return 0.0
        return float(self._apply(self.n))

    def face_torque(self) -> float:
        """The inlet faces' own inflow torque at the present mass fluxes, N m (approximate:
        the faces' normal velocity at the jet density)."""
        G = self.f.patch_mass_flux.to_numpy()
        return float(sum(G[j["pid"]] ** 2 * j["face_torque_per_G2"] for j in self.jets))
