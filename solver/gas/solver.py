"""One gas step: momentum predictor, pressure correction, velocity and density update.

Inputs the solids model has written before the call: ``eps_g`` (and ``eps_g_prev``),
``k_drag``, ``k_drag_us``. After the call ``u``, ``p``, ``rho`` hold the new gas state and
``last_mass`` holds the step's mass ledger in kg (f64): inflow, outflow, accumulation.
"""

from dataclasses import dataclass

import taichi as ti

from ..grid import INTERIOR, OUTLET, INLET
from ..phase_timer import phase
from .momentum import MomentumPredictor
from .pressure import PressureSolver


@dataclass
class GasStepLedger:
    """Gas mass through one step, kg."""

    inflow_kg: float = 0.0
    outflow_kg: float = 0.0
    accumulation_kg: float = 0.0
    iterations: int = 0
    converged: bool = True

    @property
    def imbalance_kg(self) -> float:
        return self.inflow_kg - self.outflow_kg - self.accumulation_kg


@ti.data_oriented
class GasSolver:
    def __init__(self, fields, tolerance: float = 1e-8, max_iterations: int = 500, preconditioner: str = "mg"):
        self.f = fields
        self.phase_timer = None      # set by the Model for a timed step (solver.phase_timer)
        self.pressure = PressureSolver(fields, tolerance, max_iterations, preconditioner)
        if fields.scene.numerics.momentum_convection == "conservative":
            from .momentum_flux import FluxFormMomentumPredictor
            self.momentum = FluxFormMomentumPredictor(fields, self.pressure)
        else:
            self.momentum = MomentumPredictor(fields)
        self.last = GasStepLedger()
        self.flux_record = None      # a FluxRecord once a transported scalar needs the fluxes
        self.jets = None             # solver.gas.jets.JetSources, when the scene has sub-grid jets
        self.last_jet_torque = 0.0   # N m about the vessel axis the jets gave in the last step

    def enable_flux_record(self):
        """The step's face mass fluxes and old cell masses, recorded for scalar transport."""
        if self.flux_record is None:
            from .scalar_transport import FluxRecord
            self.flux_record = FluxRecord(self.f, self.pressure)
        return self.flux_record

    @ti.kernel
    def _correct_velocity(self, a: ti.template()):
        f = self.f
        x = ti.static(self.pressure.x)
        h = ti.static(f.h[a])
        ti.loop_config(serialize=self.f.serial)
        for I in ti.grouped(ti.ndrange(*f.u[a].shape)):
            kind = f.face_kind[a][I]
            ea = ti.Vector([0, 0, 0])
            ea[a] = 1
            if kind == INTERIOR:
                L, _ = f.wrap_cell(I - ea)
                R, _ = f.wrap_cell(I)
                f.u[a][I] = f.u_star[a][I] - f.d_coef[a][I] * (x[R] - x[L]) / h
            elif kind == OUTLET:
                C, side = f.boundary_cell(a, I)
                # p' = 0 on the outlet face
                f.u[a][I] = f.u_star[a][I] - side * f.d_coef[a][I] * (0.0 - x[C]) / (0.5 * h)
            else:
                f.u[a][I] = f.u_star[a][I]

    @ti.kernel
    def _boundary_flows(self, a: ti.template()) -> ti.types.vector(2, ti.f64):
        """(inflow, outflow) through the boundary faces of axis a, kg/s, at the new velocity."""
        f = self.f
        inflow = 0.0
        outflow = 0.0
        ti.loop_config(serialize=self.f.serial)
        for I in ti.grouped(ti.ndrange(*f.u[a].shape)):
            kind = f.face_kind[a][I]
            if kind == INLET or kind == OUTLET:
                _, side = f.boundary_cell(a, I)
                m_out = side * self.pressure.face_mass_flux(a, I, f.u[a][I])   # outward positive
                if kind == INLET:
                    inflow -= m_out
                else:
                    outflow += m_out
        return ti.Vector([inflow, outflow])

    @ti.kernel
    def _update_pressure_density(self) -> ti.f64:
        """p += p', rho^{n+1} = rho^n + p'/(R_s T) (p^{n+1}/RT with a variable EOS); returns
        the gas mass accumulation (kg)."""
        f = self.f
        x = ti.static(self.pressure.x)
        V = ti.static(f.cell_volume)
        acc = 0.0
        ti.loop_config(serialize=self.f.serial)
        for I in ti.grouped(ti.ndrange(*f.p.shape)):
            if f.fluid[I]:
                rho_old = f.rho[I]
                rho_new = 0.0
                if ti.static(f.variable_eos):
                    rho_new = (f.p[I] + x[I]) / f.RT[I]
                else:
                    rho_new = rho_old + x[I] / (f.R_specific * f.T0)
                f.p[I] = f.p[I] + x[I]       # (not ``+=``: an atomic add in a parallel loop)
                f.rho[I] = rho_new
                acc += V * (f.eps_g[I] * rho_new - f.eps_g_prev[I] * rho_old)
        return acc

    def step(self, dt: float) -> GasStepLedger:
        f = self.f
        t = self.phase_timer
        with phase(t, "gas_predictor"):
            self.momentum.run(dt)
            if self.jets is not None:
                self.last_jet_torque = self.jets.apply()
        with phase(t, "pressure_solve"):
            ref = f.inflow_kg_s + f.gas_mass() / 1.0
            it = self.pressure.solve(dt, ref)
            for a in range(3):
                self._correct_velocity(a)
            inflow = outflow = 0.0
            for a in range(3):
                io = self._boundary_flows(a)
                inflow += float(io[0])
                outflow += float(io[1])
            if self.flux_record is not None:
                self.flux_record.record()        # before rho is updated: the fluxes continuity used
            acc = self._update_pressure_density()
        self.last = GasStepLedger(inflow * dt, outflow * dt, acc, it, self.pressure.converged())
        return self.last

    def max_velocity(self) -> float:
        return max(self._max_abs(self.f.u[a]) for a in range(3))

    @ti.kernel
    def _max_abs(self, fld: ti.template()) -> ti.f64:
        m = 0.0
        ti.loop_config(serialize=self.f.serial)
        for I in ti.grouped(ti.ndrange(*fld.shape)):
            ti.atomic_max(m, ti.abs(fld[I]))
        return m
