"""``species``: transport of the gas mass fractions of the table's species set.

The mass fractions Y_s of ``scene.gas.tables.species`` (O2, N2, CO, CO2, H2O, H2, CH4 from a
plant) are carried with the step's mass fluxes by ``solver.gas.scalar_transport`` (first
order upwind, sub-stepped so that every new value is a convex combination of old values and
inlet values): they stay non-negative and sum to one at any time step the hydrodynamics
take, a sharp front included, and each species' mass is conserved as the gas's is. Inlets
bring their own composition. Molecular diffusion is not modelled (the scheme's own
diffusion exceeds it on reactor grids). The molar mass that follows enters the equation of
state (``RT = R T / M(Y)``) for the next pressure equation.

Ledger (f64, kg per species and per element C, H, O, N): mass in through inlets, out
through outlets, and the content.
"""
import re

import numpy as np
import taichi as ti

from ..grid import INLET
from ..gas import thermo as gas_thermo
from ..gas.scalar_transport import ScalarTransport
from . import Effect, register

f64 = ti.f64

ATOMIC_MASS_KG_MOL = {"C": 0.012011, "H": 0.001008, "O": 0.015999, "N": 0.014007, "AR": 0.039948}


def element_mass_fractions(species: str) -> dict:
    """Mass fraction of each element in a species given by its formula (``CH4``, ``CO2``)."""
    atoms = {}
    for el, n in re.findall(r"(AR|Ar|[A-Z])(\d*)", species):
        el = el.upper()
        atoms[el] = atoms.get(el, 0) + (int(n) if n else 1)
    total = sum(ATOMIC_MASS_KG_MOL[e] * n for e, n in atoms.items())
    return {e: ATOMIC_MASS_KG_MOL[e] * n / total for e, n in atoms.items()}


@register
@ti.data_oriented
class Species(Effect):
    name = "species"
    provides = ("gas.mass_fractions",)

    def __init__(self, model):
        super().__init__(model)
        self.gas = model.gas
        self.thermo = gas_thermo.of(model)
        self.names = self.thermo.tables.species
        self.transport = ScalarTransport(self.gas, model.gas_solver.enable_flux_record(), len(self.names))
        self.thermo.use_mass_fractions(self.transport)
        n = len(self.names)
        self.mass_in_kg = np.zeros(n)
        self.mass_out_kg = np.zeros(n)

    def initialize(self, model):
        Y0 = self.thermo.Y_vector(model.scene.gas.mass_fractions)
        phi = np.broadcast_to(Y0[:, None, None, None], (len(Y0), *self.gas.shape)).copy()
        self.transport.phi.from_numpy(phi)
        y_in = np.zeros((len(Y0), max(1, self.gas.n_patches)))
        for i, p in enumerate(model.geometry.patches):
            if p.kind == INLET:
                y_in[:, i] = self.thermo.Y_vector(p.spec.mass_fractions)
        self.transport.phi_in.from_numpy(y_in)
        self.thermo.refresh_eos()

    def transport_step(self, model, dt):
        self.transport.advance(dt)
        y_in, y_out = self.transport.boundary_totals()
        self.mass_in_kg += y_in
        self.mass_out_kg += y_out

    @ti.kernel
    def _content(self, out: ti.types.ndarray()):
        g = self.gas
        for I in ti.grouped(ti.ndrange(*g.shape)):
            if g.fluid[I]:
                m = g.cell_volume * g.eps_g[I] * g.rho[I]
                for s in ti.static(range(self.transport.n)):
                    out[s] += m * self.transport.phi[s, I]

    def content_kg(self) -> np.ndarray:
        out = np.zeros(self.transport.n)
        self._content(out)
        return out

    def mass_fractions(self) -> dict:
        """Per species, the cell mass fractions (grid-shaped NumPy arrays)."""
        phi = self.transport.phi.to_numpy()
        return {s: phi[i] for i, s in enumerate(self.names)}

    def element_matrix(self) -> tuple[tuple[str, ...], np.ndarray]:
        """(elements, E) with E[e, s] the mass fraction of element e in species s."""
        fr = [element_mass_fractions(s) for s in self.names]
        elements = tuple(sorted({e for f in fr for e in f}))
        return elements, np.array([[f.get(e, 0.0) for f in fr] for e in elements])

    def ledger(self, model) -> dict:
        """Per species and per element: cumulative ``in_kg``, ``out_kg`` and ``content_kg``."""
        c = self.content_kg()
        out = {f"{s}_{k}": float(v) for i, s in enumerate(self.names)
               for k, v in (("in_kg", self.mass_in_kg[i]), ("out_kg", self.mass_out_kg[i]), ("content_kg", c[i]))}
        elements, E = self.element_matrix()
        for e, row in zip(elements, E):
            out.update({f"element_{e}_in_kg": float(row @ self.mass_in_kg),
                        f"element_{e}_out_kg": float(row @ self.mass_out_kg),
                        f"element_{e}_content_kg": float(row @ c)})
        return out

    def state(self) -> dict:
        return {"Y": self.transport.phi.to_numpy(), "ledger": np.stack([self.mass_in_kg, self.mass_out_kg])}

    def load_state(self, st: dict):
        self.transport.phi.from_numpy(st["Y"])
        self.mass_in_kg, self.mass_out_kg = (np.array(v, float) for v in st["ledger"])
        self.thermo.refresh_eos()
