"""The gas as a collision model's particle feels it (DEM, CGHS), interpolated as MP-PIC's push does.

``GasAtParticle`` is a mixin of the solids models ``solver.solids.dem.DEM`` and
``solver.solids.cghs.CGHS``. Its ``gas_at(p)`` gives, for particle p at its position and
velocity: the gas velocity there, gravity less the pressure-gradient force per unit mass,
and the drag rate ``D = beta / (eps_s rho_p)`` of the plant's drag law (physics.md 2, 3) at
the interpolated voidage, the solids fraction in the drag capped at random close packing
(``DRAG_EPS_S_MAX``). The mixin's user sets ``g`` (GasFields), ``pc`` (ParcelStore), ``ip``
(Interphase) and calls ``_init_gas_coupling(scene, gas)``.
"""
import taichi as ti

from .. import drag

f32, f64 = ti.f32, ti.f64

DRAG_EPS_S_MAX = 0.64      # the drag's solids fraction is capped at random close packing


@ti.data_oriented
class GasAtParticle:
    def _init_gas_coupling(self, scene, gas):
        spec = scene.physics.drag
        self.beta = drag.beta_func(spec.model)
        # filtered laws: the filter width (m), by default the cell size, as for MP-PIC
        self.filter_size = drag.filter_size_m(spec.params, gas.cell_volume)
        mats = scene.materials
        self.sphericity = float(mats[0].sphericity) if mats else 1.0

    @ti.func
    def gas_at(self, p):
        """(gas velocity, gravity less the pressure-gradient force per unit mass, drag rate D)
        at particle p, f32."""
        g = self.g
        pc = self.pc
        ip = self.ip
        grav = ti.Vector([g.gravity[0], g.gravity[1], g.gravity[2]], dt=f32)
        mu = ti.cast(g.mu, f32)
        x = pc.x[p]
        v = pc.v[p]
        own = ip.own_cell(x)
        ug = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        gp = ti.Vector([0.0, 0.0, 0.0], dt=f32)
        fm, eg64 = ip.interp_faces(x, own)
        for a in ti.static(range(3)):
            ug[a] = fm[a, 0]
            gp[a] = fm[a, 1]
        eg = ti.cast(eg64, f32)
        eg_d = ti.min(ti.max(eg, ti.cast(1.0 - DRAG_EPS_S_MAX, f32)), ti.cast(1.0 - 1e-7, f32))
        rp = ti.cast(pc.rho[p], f32)
        rg = ti.cast(g.rho[own], f32)
        slip = (ug - v).norm()
        beta = ti.static(self.beta)(eg_d, slip, pc.d[p], rg, mu, rp, ti.cast(self.filter_size, f32),
                                    ti.cast(self.sphericity, f32))
        return ug, grav - gp / rp, ti.cast(beta / ((1.0 - eg_d) * rp), f32)
