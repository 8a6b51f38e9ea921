"""Gas phase alone, before any parcel: analytic flows and the mass ledger."""
import dataclasses
import math

import fluids.packed_bed
import numpy as np
import pytest

from scenes import box_scene
from solver.grid import INTERIOR, build_geometry
from solver.gas import GasFields, GasSolver
from solver.linear_system import FaceSystem
from solver.gas.momentum import EXPLICIT_COURANT
from solver.scene import Cylinder, GasProperties, Numerics, Physics, SceneError, Vessel


def make_gas(scene, tol=1e-10, preconditioner="mg"):
    geo = build_geometry(scene)
    f = GasFields(scene, geo)
    return f, GasSolver(f, tolerance=tol, preconditioner=preconditioner)


def poiseuille_error(n):
    """Plane channel of height H, periodic along x and z, driven by a body force."""
    H, L, g = 0.01, 0.004, 0.5
    sc = box_scene((L, H, L), (4, n, 2), periodic=(True, False, True), gravity=(g, 0.0, 0.0))
    f, gs = make_gas(sc)
    f.p.fill(101325.0)
    f.update_density_from_pressure()
    rho = float(f.rho.to_numpy()[0, 0, 0])
    mu = sc.gas.viscosity_Pa_s
    nu = mu / rho
    dt = 0.4 * (H / n) ** 2 / nu / (1 + 2 * (H / n) ** 2 / (L / 4) ** 2)
    steps = int(math.ceil(1.2 * H * H / nu / dt))   # transient decays as exp(-pi^2 nu t / H^2)
    for _ in range(steps):
        gs.step(dt)
    u = f.u[0].to_numpy()[1, :, 0]
    y = (np.arange(n) + 0.5) * H / n
    exact = rho * g / (2 * mu) * y * (H - y)
    return np.abs(u - exact).max() / exact.max()


def test_poiseuille_profile():
    errors = [poiseuille_error(n) for n in (6, 12, 24)]
    assert errors[-1] < 2e-3
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


@pytest.mark.parametrize("preconditioner", ["jacobi", "mg"])
def test_porous_block_ergun(preconditioner):
    """A fixed porous block (eps_g, beta prescribed) gives fluids' Ergun pressure drop within 1 %."""
    d_p, eps, U = 1.0e-3, 0.4, 0.1
    nz, lz = 40, 0.2
    gas = GasProperties(temperature_K=293.15, viscosity_Pa_s=1.8e-5)
    rho_in = 101325.0 / (gas.specific_gas_constant * 293.15)
    area = 0.01 * 0.01
    sc = box_scene((0.01, 0.01, lz), (2, 2, nz), periodic=(True, True, False), gravity=(0.0, 0.0, 0.0),
                   inlet_kg_s=rho_in * U * area, outlet_Pa=101325.0, gas=gas)
    f, gs = make_gas(sc, preconditioner=preconditioner)
    f.set_pressure_column(f.hydrostatic_profile(101325.0, lz))
    mu, rho = gas.viscosity_Pa_s, rho_in
    # Gidaspow's dense (Ergun) coefficient at the interstitial slip U/eps, Model A
    eps_s = 1 - eps
    beta = 150 * eps_s ** 2 * mu / (eps * d_p ** 2) + 1.75 * rho * eps_s * (U / eps) / d_p
    k0, k1 = 10, 30                                  # block cells
    e = np.ones(f.shape)
    e[:, :, k0:k1] = eps
    f.eps_g.from_numpy(e)
    f.eps_g_prev.from_numpy(e)
    for a in range(3):                               # drag coefficient and voidage on the block's faces
        k = np.zeros(f.k_drag[a].shape)
        ef = np.ones(f.eps_face[a].shape)
        if a == 2:
            k[:, :, k0 + 1:k1] = beta
            k[:, :, [k0, k1]] = 0.5 * beta           # half of a face's volume lies in the block
            ef[:, :, k0 + 1:k1] = eps
            ef[:, :, [k0, k1]] = 0.5 * (1 + eps)
        else:
            k[:, :, k0:k1] = beta
            ef[:, :, k0:k1] = eps
        f.k_drag[a].from_numpy(k)
        f.eps_face[a].from_numpy(ef)
    for _ in range(300):
        led = gs.step(2e-3)
    assert led.converged
    p = f.p.to_numpy()[0, 0, :]
    dz = lz / nz
    length = (k1 - 1 - k0) * dz                       # between the first and last block cell centres
    dp = p[k0] - p[k1 - 1]
    rho_mean = float(f.rho.to_numpy()[0, 0, k0:k1].mean())
    Us = rho_in * U / rho_mean
    expected = fluids.packed_bed.Ergun(dp=d_p, voidage=eps, vs=Us, rho=rho_mean, mu=mu, L=length)
    assert dp == pytest.approx(expected, rel=0.01)


def test_hydrostatic_gas_at_rest():
    """A tall closed box holds the ideal-gas barometric profile with spurious velocities < 1e-6 m/s."""
    lz, nz = 20.0, 50
    sc = box_scene((0.4, 0.4, lz), (2, 2, nz), gravity=(0.0, 0.0, -9.80665))
    f, gs = make_gas(sc)
    Rs, T, g = sc.gas.specific_gas_constant, sc.gas.temperature_K, 9.80665
    zc = (np.arange(nz) + 0.5) * lz / nz
    analytic = 101325.0 * np.exp(-g * zc / (Rs * T))        # barometric formula, not the discrete one
    f.set_pressure_column(analytic)
    for _ in range(200):
        led = gs.step(1e-2)
        assert led.converged
    assert gs.max_velocity() < 1e-6
    p = f.p.to_numpy()[0, 0, :]
    assert np.allclose(p, analytic, rtol=1e-6)
    # the weight of the column equals the pressure difference between bottom and top
    assert p[0] - p[-1] == pytest.approx(np.trapezoid(analytic * g / (Rs * T), zc), rel=1e-4)


def test_gas_mass_balance_open_box():
    """|in - out - accumulation| / throughput per step stays below 1e-9 (tolerance 1e-10)."""
    sc = box_scene((0.1, 0.1, 0.3), (5, 5, 15), inlet_kg_s=1.2e-3, outlet_Pa=101325.0)
    f, gs = make_gas(sc, tol=1e-10)
    f.set_pressure_column(f.hydrostatic_profile(101325.0, 0.3))
    rng = np.random.default_rng(1)
    worst = 0.0
    for step in range(40):
        # a changing volume fraction field, as moving solids would make
        e_prev = f.eps_g.to_numpy()
        e = np.clip(e_prev + 0.02 * rng.standard_normal(f.shape), 0.45, 1.0)
        f.eps_g_prev.from_numpy(e_prev)
        f.eps_g.from_numpy(e)
        if step == 20:
            f.set_inlet_mass_flow("bottom", 2.4e-3)       # a step in the inflow
        led = gs.step(1e-3)
        throughput = max(led.inflow_kg, abs(led.outflow_kg))
        worst = max(worst, abs(led.imbalance_kg) / throughput)
    assert worst < 1e-9
    assert led.inflow_kg == pytest.approx(2.4e-3 * 1e-3, rel=1e-12)


def test_gas_mass_balance_closed_box():
    sc = box_scene((0.1, 0.1, 0.2), (4, 4, 8))
    f, gs = make_gas(sc, tol=1e-10)
    f.set_pressure_column(f.hydrostatic_profile(101325.0, 0.2))
    rng = np.random.default_rng(2)
    m0 = f.gas_mass()
    for _ in range(30):
        e_prev = f.eps_g.to_numpy()
        e = np.clip(e_prev + 0.02 * rng.standard_normal(f.shape), 0.45, 1.0)
        f.eps_g_prev.from_numpy(e_prev)
        f.eps_g.from_numpy(e)
        led = gs.step(1e-3)
        assert abs(led.imbalance_kg) / m0 < 1e-9
    assert f.gas_mass() == pytest.approx(m0, rel=1e-9)


def _advected_mode(implicit, courant, steps=10, n=16, U=10.0, h=0.01):
    """A transverse velocity mode u_y = A sin(theta (i + 1/2)) carried by a uniform u_x = U
    through a fully periodic box (divergence-free: no pressure acts), stepped at
    dt = courant h / U; returns (the mode's complex amplitude over its initial one, theta,
    nu dt / h^2)."""
    gas = GasProperties(temperature_K=293.15, viscosity_Pa_s=1.8e-5)
    sc = box_scene((n * h, 2 * h, 2 * h), (n, 2, 2), periodic=(True, True, True), gravity=(0.0, 0.0, 0.0),
                   gas=gas, physics=Physics(gravity=(0.0, 0.0, 0.0)),
                   numerics=Numerics(implicit_convection=implicit, cfl=4.0 if implicit else 1.0))
    f, gs = make_gas(sc, tol=1e-12)
    f.p.fill(101325.0)
    f.update_density_from_pressure()
    rho = float(f.rho.to_numpy()[0, 0, 0])
    theta = 2 * math.pi / n
    i = np.arange(n)
    A = 1e-4 * U
    f.u[0].fill(U)
    uy = np.zeros(f.u[1].shape)
    uy[:] = (A * np.sin(theta * (i + 0.5)))[:, None, None]
    f.u[1].from_numpy(uy)
    phase = np.exp(-1j * theta * i)

    def amplitude():
        return (f.u[1].to_numpy()[:, 0, 0] * phase).sum()

    a0 = amplitude()
    dt = courant * h / U
    for _ in range(steps):
        assert gs.step(dt).converged
    return amplitude() / a0, theta, gas.viscosity_Pa_s / rho * dt / h ** 2


def test_implicit_convection_beyond_cfl(fresh_taichi):
    """Beyond the explicit limit the point-implicit convection carries a mode with the scheme's
    amplification (1 - c0 + c e^-i theta + viscous) / (1 + c - c0) (module docstring of
    solver.gas.momentum) and stays bounded, where the explicit upwind grows; below the limit
    it is the explicit scheme exactly."""
    c, steps = 2.0, 10
    ratio, theta, r = _advected_mode(True, c, steps)
    c0 = EXPLICIT_COURANT
    G = (1 - c0 + c * np.exp(-1j * theta) + r * (2 * math.cos(theta) - 2)) / (1 + c - c0)
    assert abs(G) < 1
    assert abs(ratio - G ** steps) < 2e-3 * abs(G ** steps), (ratio, G ** steps)
    # the explicit upwind at the same Courant number amplifies the mode: |1 - c + c e^-i theta| > 1
    ratio_explicit, _, r = _advected_mode(False, c, steps)
    G_explicit = 1 - c + c * np.exp(-1j * theta) + r * (2 * math.cos(theta) - 2)
    assert abs(ratio_explicit - G_explicit ** steps) < 2e-3 * abs(G_explicit ** steps)
    assert abs(ratio_explicit) > 1.5
    # below c0 both are one scheme
    same_implicit, _, _ = _advected_mode(True, 0.8, steps)
    same_explicit, _, _ = _advected_mode(False, 0.8, steps)
    assert same_implicit == same_explicit


def test_cfl_above_one_needs_implicit_convection():
    with pytest.raises(SceneError, match="numerics.cfl"):
        Numerics(cfl=2.0)
    with pytest.raises(SceneError, match="numerics.cfl"):
        Numerics(cfl=5.0, implicit_convection=True)
    assert Numerics(cfl=2.0, implicit_convection=True).cfl == 2.0
    # a scene with sub-grid jets keeps the explicit convection (its torque ledger)
    from reactor_designer.build import build_scene
    from reactor_designer.templates import load_plant
    scene = build_scene(load_plant("vortex_unit_gsvu80"))
    with pytest.raises(SceneError, match="numerics.implicit_convection.*jets"):
        dataclasses.replace(scene, numerics=dataclasses.replace(scene.numerics, implicit_convection=True))


# ---------------------------------------------------------------- multigrid preconditioner
def _coupling_sums(cfs):
    """Per cell, the sum of the couplings ``cfs[a]`` (face fields) of its six faces."""
    total = 0.0
    for a in range(3):
        lo, hi = [slice(None)] * 3, [slice(None)] * 3
        lo[a], hi[a] = slice(0, -1), slice(1, None)
        total = total + cfs[a][tuple(lo)] + cfs[a][tuple(hi)]
    return total


def _load_couplings(sy, f, scene, a, c):
    """Couplings ``c`` of axis ``a`` into system ``sy``: zero off the interior faces, and on a
    periodic axis faces 0 and n one face (n takes 0's value). Returns what was loaded."""
    c = np.where(f.face_kind[a].to_numpy() == INTERIOR, c, 0.0)
    if scene.grid.periodic[a]:
        sl0, sln = [slice(None)] * 3, [slice(None)] * 3
        sl0[a], sln[a] = 0, c.shape[a] - 1
        c[tuple(sln)] = c[tuple(sl0)]
    sy.cf[a].from_numpy(c)
    return c


def _random_face_system(scene, seed, f=None):
    """A FaceSystem on ``scene``'s grid (on the gas fields ``f`` where given) with random
    couplings on its interior faces and a diagonal that dominates them (the shape of the
    pressure and packing systems)."""
    if f is None:
        f = GasFields(scene, build_geometry(scene))
    sy = FaceSystem(f, preconditioner="mg")
    rng = np.random.default_rng(seed)
    fluid = f.fluid.to_numpy().astype(bool)
    cfs = []
    for a in range(3):
        cfs.append(_load_couplings(sy, f, scene, a, rng.uniform(0.1, 10.0, sy.cf[a].shape)))
    diag = np.where(fluid, _coupling_sums(cfs) + rng.uniform(0.01, 1.0, f.shape), 0.0)
    sy.diag.from_numpy(diag)
    return f, sy, fluid


def _stencil_matrix(diag, cfs, periodic, rows):
    """The matrix a level applies (``Multigrid._offdiag``): ``diag`` on the diagonal, -cf
    across each face to the neighbouring cell (wrapped on periodic axes), only on ``rows``."""
    n = diag.shape
    idx = np.arange(diag.size).reshape(n)
    A = np.diag(diag.ravel().astype(float))
    for a in range(3):
        for I in np.ndindex(*n):
            if not rows.ravel()[idx[I]]:
                continue
            for step, face in ((-1, I[a]), (1, I[a] + 1)):
                J = list(I)
                J[a] += step
                if periodic[a]:
                    J[a] %= n[a]
                elif not 0 <= J[a] < n[a]:
                    continue
                F = list(I)
                F[a] = face
                A[idx[I], idx[tuple(J)]] -= cfs[a][tuple(F)]
    return A


def _aggregation(shape, fac):
    coarse = tuple((shape[a] + fac[a] - 1) // fac[a] for a in range(3))
    P = np.zeros((int(np.prod(shape)), int(np.prod(coarse))))
    for I in np.ndindex(*shape):
        J = tuple(I[a] // fac[a] for a in range(3))
        P[np.ravel_multi_index(I, shape), np.ravel_multi_index(J, coarse)] = 1.0
    return P


MG_GRIDS = {
    # odd counts (a last aggregate of one cell) and a cylinder masking a third of the cells
    "masked_odd": lambda: _cylinder_scene((9, 7, 11)),
    # periodic along x (even: aggregated down to one cell, coupled to itself) and y (odd:
    # never aggregated)
    "periodic": lambda: box_scene((0.04, 0.03, 0.4), (4, 3, 40), periodic=(True, True, False)),
}


def _cylinder_scene(shape):
    sc = box_scene((0.09, 0.07, 0.11), shape)
    grid = dataclasses.replace(sc.grid, origin=(-0.045, -0.035, 0.0))
    return dataclasses.replace(sc, grid=grid, vessel=Vessel((Cylinder(0.0, 0.11, 0.04),)))


@pytest.mark.parametrize("grid", sorted(MG_GRIDS))
def test_multigrid_coarse_operators_are_galerkin(fresh_taichi, grid):
    """Each coarse level of the aggregation multigrid applies P^T A P of the level above
    (P: piecewise constant on the aggregates), A the fine system on its gas cells: checked
    against the product formed here with dense matrices."""
    scene = MG_GRIDS[grid]()
    f, sy, fluid = _random_face_system(scene, seed=3)
    mg = sy.mg
    mg.setup()
    periodic = scene.grid.periodic
    A = _stencil_matrix(np.where(fluid, sy.diag.to_numpy(), 0.0), [c.to_numpy() for c in sy.cf], periodic, fluid)
    A[:, ~fluid.ravel()] = 0.0
    assert len(mg.levels) >= 3
    for lvl, fac in enumerate(mg.factors):
        fine, coarse = mg.levels[lvl], mg.levels[lvl + 1]
        P = _aggregation(fine.shape, fac)
        expected = P.T @ A @ P
        empty = np.diag(expected) <= 0.0          # aggregates of solid cells only: identity rows
        expected[empty, empty] = 1.0
        got = _stencil_matrix(coarse.diag.to_numpy(), [c.to_numpy() for c in coarse.cf], periodic,
                              np.ones(coarse.shape, bool))
        got[np.ix_(empty, ~empty)] = 0.0
        got[np.ix_(~empty, empty)] = 0.0
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max()), (grid, lvl)
        A = np.where(np.eye(len(expected), dtype=bool) & empty[:, None], 0.0, expected)


@pytest.mark.parametrize("grid", sorted(MG_GRIDS))
def test_multigrid_preconditioner_is_symmetric(fresh_taichi, grid):
    """CG needs a symmetric preconditioner: u . M(v) = v . M(u) on the gas cells for random
    u, v (the restriction is the prolongation's transpose, the smoothing symmetric)."""
    scene = MG_GRIDS[grid]()
    f, sy, fluid = _random_face_system(scene, seed=5)
    sy.mg.setup()
    rng = np.random.default_rng(11)
    u, v = (np.where(fluid, rng.standard_normal(f.shape), 0.0) for _ in range(2))
    out = []
    for vec in (u, v):
        sy.r.from_numpy(vec)
        sy.precondition_and_direction(1)
        out.append(np.where(fluid, sy.z.to_numpy(), 0.0))
    Mu, Mv = out
    assert abs(u.ravel() @ Mv.ravel() - v.ravel() @ Mu.ravel()) <= 1e-10 * abs(u.ravel() @ Mu.ravel())
    assert u.ravel() @ Mu.ravel() > 0.0 and v.ravel() @ Mv.ravel() > 0.0


def test_systems_of_a_grid_share_their_work_fields_and_solve_as_alone(fresh_taichi):
    """A grid's linear systems (the pressure's, the packing's) share the CG's and the
    multigrid's work fields (``solver.linear_system._scratch``, ``multigrid._hierarchy``):
    solved in turn, each gets the solution of its own matrix (a dense solve here), and a
    system solved again after the other repeats its first answer bit for bit."""
    scene = MG_GRIDS["masked_odd"]()
    f, one, fluid = _random_face_system(scene, seed=3)
    _, two, _ = _random_face_system(scene, seed=4, f=f)
    assert one.r is two.r and one.z is two.z and one.mg.levels[1].x is two.mg.levels[1].x
    rng = np.random.default_rng(8)
    rows = fluid.ravel()
    answers = []
    for sy in (one, two, one):
        b = np.where(fluid, rng.standard_normal(f.shape), 0.0) if sy is not one or not answers else answers[0][0]
        sy.rhs.from_numpy(b)
        sy.solve_system(1e-10 * np.abs(b).sum())
        x = sy.x.to_numpy()
        A = _stencil_matrix(np.where(fluid, sy.diag.to_numpy(), 0.0), [c.to_numpy() for c in sy.cf],
                            scene.grid.periodic, fluid)
        exact = np.linalg.solve(A[np.ix_(rows, rows)], b.ravel()[rows])
        assert np.abs(x.ravel()[rows] - exact).max() <= 1e-8 * np.abs(exact).max()
        answers.append((b, x))
    np.testing.assert_array_equal(answers[2][1], answers[0][1])


def _nearly_incompressible_solve(scene, b, **multigrid):
    """CG on a pressure-like system of ``scene``'s grid (unit couplings, a diagonal 1e-4
    above their sum) to 1e-9 of sum |b|, preconditioned by a multigrid built with
    ``multigrid``; returns (iterations, x)."""
    from solver.gas.multigrid import Multigrid
    f = GasFields(scene, build_geometry(scene))
    sy = FaceSystem(f, preconditioner="mg")
    sy.mg = Multigrid(f, sy, **multigrid)
    cfs = [np.where(f.face_kind[a].to_numpy() == INTERIOR, 1.0, 0.0) for a in range(3)]
    for a in range(3):
        sy.cf[a].from_numpy(cfs[a])
    sy.diag.from_numpy(_coupling_sums(cfs) + 1e-4)
    sy.rhs.from_numpy(b)
    sy.solve_system(1e-9 * np.abs(b).sum())
    assert sy.converged()
    return sy.last_iterations, sy.x.to_numpy()


def test_scaled_coarse_correction_needs_fewer_cg_iterations(fresh_taichi):
    """Piecewise-constant aggregation under-corrects smooth errors; scaling each level's
    coarse correction (``multigrid.COARSE_SCALE``, Braess 1995) must cut the CG's iterations
    on a nearly incompressible pressure-like system, to the same solution."""
    from solver.gas.multigrid import COARSE_SCALE
    scene = box_scene((0.16, 0.16, 0.64), (16, 16, 64))
    b = np.random.default_rng(21).standard_normal(scene.grid.shape)
    it_plain, x_plain = _nearly_incompressible_solve(scene, b, coarse_scale=1.0)
    it_scaled, x_scaled = _nearly_incompressible_solve(scene, b, coarse_scale=COARSE_SCALE)
    assert it_scaled <= 0.8 * it_plain, (it_plain, it_scaled)
    assert np.abs(x_scaled - x_plain).max() <= 1e-6 * np.abs(x_plain).max()
