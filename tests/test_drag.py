"""Drag-law library: reference vectors, physical limits, input checks, use from kernels.

Taichi is initialised once per session by conftest (CPU, default_fp f64). Each law is
compiled once per precision; all rows of a law go through one kernel call.
"""
import csv
import math

import numpy as np
import pytest
import taichi as ti
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from solver import drag

REQUIRED = ("wen_yu", "gidaspow", "syamlal_obrien", "bvk", "tgs", "tpkkv", "radl2014",
            "sarkar2016", "gao2018", "schiller_naumann")
FCC = dict(d_p=70e-6, rho_p=1500.0, rho_g=0.5, mu_g=4.2e-5)
BEADS = dict(d_p=1.2e-3, rho_p=2500.0, rho_g=1.2, mu_g=1.8e-5)


# --------------------------------------------------------------------------- helpers
def _load_vectors(shared_dir):
    path = shared_dir / "refs" / "drag" / "vectors.csv"
    if not path.exists():
        pytest.skip(f"reference vectors not found at {path}")
    rows = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            rows.setdefault(r["model"], []).append(r)
    cols = ("eps_g", "slip", "d_p", "rho_p", "rho_g", "mu_g", "beta", "filter_size")
    out = {}
    for model, rs in rows.items():
        out[model] = {c: np.array([float(r[c]) if r[c] != "" else np.nan for r in rs]) for c in cols}
    return out


@pytest.fixture(scope="module")
def vectors(shared_dir):
    return _load_vectors(shared_dir)


def _eval_rows(model, v, dtype):
    fs = v["filter_size"] if drag.needs_filter(model) else None
    return drag.evaluate(model, v["eps_g"], v["slip"], v["d_p"], v["rho_g"], v["mu_g"],
                         rho_p=v["rho_p"], filter_size=fs, dtype=dtype)


def _vector_models():
    # every implemented law that has reference rows (all but schiller_naumann, which is
    # checked against its formula below)
    return [m for m in drag.MODELS if m != "schiller_naumann"]


def _cd_schiller_naumann(re):
    """Schiller & Naumann (1933): Cd = 24/Re (1 + 0.15 Re^0.687), Re < 1000; Newton 0.44 above."""
    re = np.asarray(re, dtype=float)
    return np.where(re <= 1000.0, 24.0 / re * (1.0 + 0.15 * re ** 0.687), 0.44)


def _sn_beta_over_eps_s(slip, d_p, rho_g, mu_g, **_):
    """Single sphere: F_p = Cd (pi d^2/8) rho |u| u  ->  F_p / (V_p |u|) = 3/4 Cd rho |u| / d."""
    re = rho_g * d_p * slip / mu_g
    return 0.75 * _cd_schiller_naumann(re) * rho_g * slip / d_p


# --------------------------------------------------------------------------- registry
def test_registry_has_required_models():
    assert isinstance(drag.MODELS, tuple) and all(isinstance(m, str) for m in drag.MODELS)
    for m in REQUIRED:
        assert m in drag.MODELS
    assert len(set(drag.MODELS)) == len(drag.MODELS)
    assert "gao2009_fcc" not in drag.MODELS
    assert "gao2009" in drag.__doc__
    assert {m for m in drag.MODELS if drag.needs_filter(m)} == {"radl2014", "radl2014_cfdem",
                                                              "sarkar2016", "gao2018"}
    for m in drag.MODELS:
        doc = drag.describe(m)
        assert doc and any(str(y) in doc for y in range(1930, 2030)), m
        assert "Re" in doc, m
    with pytest.raises(ValueError, match="model"):
        drag.beta_func("no_such_law")
    with pytest.raises(ValueError, match="model"):
        drag.needs_filter("no_such_law")


def test_every_vector_model_is_implemented(vectors):
    missing = set(vectors) - set(drag.MODELS)
    assert not missing, f"models in vectors.csv without an implementation: {sorted(missing)}"


# --------------------------------------------------------------------------- reference vectors
@pytest.mark.parametrize("model", _vector_models())
def test_reference_vectors_f64(model, vectors):
    v = vectors[model]
    beta = _eval_rows(model, v, np.float64)
    assert beta.dtype == np.float64
    rel = np.abs(beta / v["beta"] - 1.0)
    worst = int(np.argmax(rel))
    assert rel.max() < 1e-4, (f"{model}: max rel err {rel.max():.3e} at eps_g={v['eps_g'][worst]}, "
                              f"slip={v['slip'][worst]}, d_p={v['d_p'][worst]}")


@pytest.mark.parametrize("model", _vector_models())
def test_reference_vectors_f32(model, vectors):
    v = vectors[model]
    beta = _eval_rows(model, v, np.float32)
    assert beta.dtype == np.float32
    rel = np.abs(beta.astype(np.float64) / v["beta"] - 1.0)
    assert rel.max() < 1e-3, f"{model}: max rel err {rel.max():.3e}"
    # the arithmetic is really single precision (not f64 rounded at the end)
    b64 = _eval_rows(model, v, np.float64).astype(np.float32)
    assert np.any(beta != b64), f"{model}: f32 kernel gives exactly the rounded f64 result"


def test_schiller_naumann_law_is_the_single_sphere_formula():
    slip = np.array([1e-3, 0.05, 0.3, 2.0, 20.0, 80.0])
    for sysp in (FCC, BEADS):
        for eps_g in (0.5, 0.9, 0.999):
            beta = drag.evaluate("schiller_naumann", eps_g, slip, sysp["d_p"], sysp["rho_g"], sysp["mu_g"])
            ref = (1.0 - eps_g) * _sn_beta_over_eps_s(slip, **sysp)
            np.testing.assert_allclose(beta, ref, rtol=1e-10)


# --------------------------------------------------------------------------- physical limits
@pytest.mark.parametrize("model", ["wen_yu", "gidaspow"])
def test_dilute_limit_schiller_naumann(model):
    slip = np.array([0.01, 0.3, 1.0, 5.0, 25.0])  # beads at 25 m/s: Re = 2000 (Newton branch)
    for sysp in (FCC, BEADS):
        ref = _sn_beta_over_eps_s(slip, **sysp)
        errs = []
        for eps_s in (1e-2, 1e-3, 1e-4, 1e-5):
            beta = drag.evaluate(model, 1.0 - eps_s, slip, sysp["d_p"], sysp["rho_g"], sysp["mu_g"])
            errs.append(np.max(np.abs(beta / eps_s / ref - 1.0)))
        assert errs[-1] < 1e-4, errs
        assert all(b <= a * 1.0001 for a, b in zip(errs, errs[1:])), errs  # converges


def test_gidaspow_jump_at_0_8():
    slip = np.array([0.01, 0.1, 1.0, 5.0])
    for sysp in (FCC, BEADS):
        d, rg, mu = sysp["d_p"], sysp["rho_g"], sysp["mu_g"]
        # Ergun (1952) in Gidaspow's form, at eps_g = 0.8
        e = 0.8
        ergun = 150.0 * (1 - e) ** 2 * mu / (e * d ** 2) + 1.75 * (1 - e) * rg * slip / d
        at = drag.evaluate("gidaspow", e, slip, d, rg, mu)
        np.testing.assert_allclose(at, ergun, rtol=1e-10)
        # Wen & Yu (1966) just above
        e2 = np.nextafter(0.8, 1.0)
        re = e2 * rg * d * slip / mu
        wen_yu = 0.75 * _cd_schiller_naumann(re) * rg * e2 * (1 - e2) * slip * e2 ** -2.65 / d
        above = drag.evaluate("gidaspow", e2, slip, d, rg, mu)
        np.testing.assert_allclose(above, wen_yu, rtol=1e-10)
        jump = np.abs(above / at - 1.0)
        assert np.all(jump > 1e-2), jump  # the published switch is discontinuous
        # the blended variant is continuous there
        lo = drag.evaluate("gidaspow_blend", 0.8 - 1e-7, slip, d, rg, mu)
        hi = drag.evaluate("gidaspow_blend", 0.8 + 1e-7, slip, d, rg, mu)
        np.testing.assert_allclose(lo, hi, rtol=1e-4)


def test_bvk_stokes_limit():
    d, rg, mu = FCC["d_p"], FCC["rho_g"], FCC["mu_g"]
    dev = []
    for eps_s in (1e-2, 1e-4, 1e-6, 1e-8):
        e = 1.0 - eps_s
        for slip in (1e-9, 0.0):  # Re -> 0 (and the exact zero-slip limit)
            beta = float(drag.evaluate("bvk", e, slip, d, rg, mu))
            f_norm = beta * d ** 2 / (18.0 * mu * e * eps_s)
            assert math.isfinite(f_norm)
        dev.append(abs(f_norm - 1.0))
    assert dev[-1] < 1e-3, dev
    assert all(b < a for a, b in zip(dev, dev[1:])), dev


def test_zero_at_eps_g_one_and_finite_at_zero_slip():
    for m in drag.MODELS:
        kw = dict(rho_p=1500.0, filter_size=0.01) if drag.needs_filter(m) else {}
        for dt in (np.float64, np.float32):
            b1 = drag.evaluate(m, 1.0, [0.0, 0.5], 70e-6, 0.5, 4.2e-5, dtype=dt, **kw)
            assert np.all(b1 == 0.0), (m, b1)
            b0 = drag.evaluate(m, [0.45, 0.9], 0.0, 70e-6, 0.5, 4.2e-5, dtype=dt, **kw)
            assert np.all(np.isfinite(b0)) and np.all(b0 > 0), (m, b0)


def test_sphericity_uses_surface_volume_diameter():
    e = np.array([0.45, 0.7, 0.8, 0.95])
    for m in drag.MODELS:
        kw = dict(rho_p=2500.0, filter_size=0.02) if drag.needs_filter(m) else {}
        with_phi = drag.evaluate(m, e, 0.7, 1.2e-3, 1.2, 1.8e-5, sphericity=0.8, **kw)
        d_eff = drag.evaluate(m, e, 0.7, 0.8 * 1.2e-3, 1.2, 1.8e-5, **kw)
        np.testing.assert_allclose(with_phi, d_eff, rtol=1e-12, err_msg=m)
    # Ergun branch of Gidaspow with phi d_p
    phi, d, mu, rg, s = 0.75, 1.2e-3, 1.8e-5, 1.2, 0.5
    ergun = 150 * 0.55 ** 2 * mu / (0.45 * (phi * d) ** 2) + 1.75 * 0.55 * rg * s / (phi * d)
    np.testing.assert_allclose(drag.evaluate("gidaspow", 0.45, s, d, rg, mu, sphericity=phi), ergun, rtol=1e-10)


# --------------------------------------------------------------------------- robustness
_DOMAIN = dict(
    eps_g=st.floats(1e-4, 1.0 - 1e-5),
    slip=st.floats(0.0, 100.0),
    d_p=st.floats(1e-6, 1e-2),
    rho_g=st.floats(0.05, 100.0),
    mu_g=st.floats(1e-6, 1e-3),
    rho_p=st.floats(100.0, 2e4),
    filter_size=st.floats(1e-4, 1.0),
    sphericity=st.floats(0.3, 1.0),
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(**_DOMAIN)
def test_evaluate_finite_positive(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity):
    for m in drag.MODELS:
        for dt in (np.float64, np.float32):
            b = drag.evaluate(m, eps_g, slip, d_p, rho_g, mu_g, rho_p=rho_p, filter_size=filter_size,
                              sphericity=sphericity, dtype=dt)
            assert np.isfinite(b) and b > 0, (m, np.dtype(dt).name, float(b))


def test_evaluate_finite_positive_at_domain_corners():
    grids = [np.array([1e-4, 0.01, 0.3, 0.6, 0.8, 0.85, 0.99, 1 - 1e-5]), np.array([0.0, 1e-9, 1.0, 100.0]),
             np.array([1e-6, 1e-2]), np.array([0.05, 100.0]), np.array([1e-6, 1e-3]),
             np.array([100.0, 2e4]), np.array([1e-4, 1.0]), np.array([0.3, 1.0])]
    mesh = [g.ravel() for g in np.meshgrid(*grids, indexing="ij")]
    for m in drag.MODELS:
        for dt in (np.float64, np.float32):
            b = drag.evaluate(m, *mesh[:5], rho_p=mesh[5], filter_size=mesh[6], sphericity=mesh[7], dtype=dt)
            bad = ~(np.isfinite(b) & (b > 0))
            assert not bad.any(), (m, np.dtype(dt).name, [x[bad][:3] for x in mesh], b[bad][:3])


def test_broadcasting_and_shapes():
    b = drag.evaluate("gidaspow", 0.5, 1.0, 70e-6, 0.5, 4.2e-5)
    assert isinstance(b, np.ndarray) and b.shape == ()
    b = drag.evaluate("bvk", np.linspace(0.4, 0.9, 3)[:, None], np.array([0.1, 0.2, 0.5, 1.0]), 70e-6, 0.5, 4.2e-5)
    assert b.shape == (3, 4)
    assert drag.evaluate("bvk", [], 1.0, 70e-6, 0.5, 4.2e-5).shape == (0,)
    with pytest.raises(ValueError, match="broadcast"):
        drag.evaluate("bvk", [0.5, 0.6], [1.0, 2.0, 3.0], 70e-6, 0.5, 4.2e-5)


_OK = dict(model="gidaspow", eps_g=0.5, slip=1.0, d_p=70e-6, rho_g=0.5, mu_g=4.2e-5)


@pytest.mark.parametrize("override, arg", [
    (dict(eps_g=0.0), "eps_g"), (dict(eps_g=-0.2), "eps_g"), (dict(eps_g=1.2), "eps_g"),
    (dict(eps_g=float("nan")), "eps_g"), (dict(eps_g=[0.5, 1.5]), "eps_g"),
    (dict(slip=-1.0), "slip"), (dict(slip=float("inf")), "slip"),
    (dict(d_p=0.0), "d_p"), (dict(d_p=-70e-6), "d_p"),
    (dict(rho_g=0.0), "rho_g"), (dict(mu_g=-1e-5), "mu_g"), (dict(mu_g=0.0), "mu_g"),
    (dict(sphericity=0.0), "sphericity"), (dict(sphericity=1.3), "sphericity"),
    (dict(model="gao2018", rho_p=1500.0), "filter_size"),
    (dict(model="gao2018", filter_size=0.01), "rho_p"),
    (dict(model="radl2014", rho_p=1500.0, filter_size=0.0), "filter_size"),
    (dict(model="sarkar2016", rho_p=-1.0, filter_size=0.01), "rho_p"),
    (dict(model="gao2009_fcc"), "model"), (dict(model="Gidaspow"), "model"),
    (dict(dtype=np.int32), "dtype"), (dict(eps_g="dense"), "eps_g"),
])
def test_evaluate_rejects_bad_input(override, arg):
    kw = dict(_OK, **override)
    with pytest.raises(ValueError, match=arg) as info:
        drag.evaluate(**kw)
    msg = str(info.value)
    assert "valid" in msg or "needs" in msg or "not a number" in msg or "known" in msg, msg


# --------------------------------------------------------------------------- use inside kernels
@pytest.mark.parametrize("model", ["gidaspow", "syamlal_obrien", "bvk", "tgs", "gao2018", "radl2014_cfdem"])
def test_beta_func_in_user_kernel(model):
    n = 64
    rng = np.random.default_rng(7)
    eps = rng.uniform(0.4, 0.999, n)
    slip = rng.uniform(0.0, 3.0, n)
    d = rng.uniform(50e-6, 2e-3, n)
    fsz = rng.uniform(2e-3, 5e-2, n)
    f = drag.beta_func(model)
    assert drag.beta_func(model) is f  # cached, one object per law
    for real, np_dt, rtol in ((ti.f64, np.float64, 1e-12), (ti.f32, np.float32, 1e-5)):
        fe, fs_, fd, fsz_, out = (ti.field(real, n) for _ in range(5))
        for fld, arr in ((fe, eps), (fs_, slip), (fd, d), (fsz_, fsz)):
            fld.from_numpy(arr.astype(np_dt))

        @ti.kernel
        def couple(rho_g: ti.f64, mu_g: ti.f64):
            for i in range(n):
                out[i] = ti.static(f)(fe[i], fs_[i], fd[i], rho_g, mu_g, 1500.0, fsz_[i], 1.0)

        couple(1.2, 1.8e-5)
        ref = drag.evaluate(model, eps.astype(np_dt), slip.astype(np_dt), d.astype(np_dt), 1.2, 1.8e-5,
                            rho_p=1500.0, filter_size=fsz.astype(np_dt), dtype=np_dt)
        np.testing.assert_allclose(out.to_numpy(), ref, rtol=rtol, err_msg=f"{model} {real}")


def test_beta_func_forced_precision():
    f32 = drag.beta_func("bvk", dtype=ti.f32)
    f64 = drag.beta_func("bvk")
    assert f32 is not f64
    out = ti.field(ti.f64, 2)

    @ti.kernel
    def k():
        out[0] = f32(0.6, 0.4, 70e-6, 0.5, 4.2e-5, 0.0, 0.0, 1.0)
        out[1] = f64(0.6, 0.4, 70e-6, 0.5, 4.2e-5, 0.0, 0.0, 1.0)

    k()
    a, b = out.to_numpy()
    assert a != b and abs(a / b - 1) < 1e-5
