"""Filtered (sub-grid) drag laws for coarse grids: Radl & Sundaresan, Sarkar et al., Gao et al.

beta_filtered = (1 - H) beta_micro, with H a sub-grid (cluster) correction of the local
solids fraction, the dimensionless slip and the filter size Delta (``delta``; the caller
passes the local cell size unless the plant sets another). The Stokes terminal velocity
v_t = g d^2 |rho_p - rho_g| / (18 mu_g) with g = 9.80665 m/s^2 makes them dimensionless.
They were fitted for Geldart A powders (FCC-like); for coarse Geldart B/D particles they
give H = 0 (Sarkar, Gao) or depend wholly on v_t (Radl). Sphericity: d = phi d_p, also in v_t.
"""

import taichi as ti

from ._common import G, RE_MIN, VSTAR_MIN, bvk_f, stokes_vt, wen_yu_beta


@ti.func
def _bvk_beta(R: ti.template(), e, es, s, d, rg, mu):
    re = ti.max(rg * e * d * s / mu, R(RE_MIN))
    return 18 * mu * e * es * bvk_f(R, e, es, re) / (d * d)


@ti.func
def _cubic(R: ti.template(), x, x0: ti.template(), c0: ti.template(), c1: ti.template(),
           c2: ti.template(), c3: ti.template()):
    t = x - R(x0)
    return R(c0) + t * (R(c1) + t * (R(c2) + t * R(c3)))


@ti.func
def _radl_h(R: ti.template(), p, extrapolate: ti.template()):
    """h(phi) of Radl & Sundaresan 2014 (piecewise cubic). MFiX: 0 above phi = 0.6 (inclusive
    segment ends); CFDEM (``extrapolate``): the last cubic continues, strict segment ends."""
    h = R(0.0)
    if p < R(0.03):
        h = R(7.97) * p
    elif p < R(0.08):
        h = _cubic(R, p, 0.03, 0.239, 4.64, -4.41, 253.63)
    elif p < R(0.12):
        h = _cubic(R, p, 0.08, 0.492, 6.10, 33.63, -789.6)
    elif p < R(0.18):
        h = _cubic(R, p, 0.12, 0.739, 5.01, -61.1, 310.8)
    elif (p < R(0.34)) if ti.static(extrapolate) else (p <= R(0.34)):
        h = _cubic(R, p, 0.18, 0.887, 1.03, -5.17, 5.99)
    elif (p < R(0.48)) if ti.static(extrapolate) else (p <= R(0.48)):
        h = _cubic(R, p, 0.34, 0.943, -0.170, -2.29, -9.12)
    elif (p < R(0.55)) if ti.static(extrapolate) else (p <= R(0.55)):
        h = _cubic(R, p, 0.48, 0.850, -1.35, -6.13, -132.6)
    elif (p >= R(0.0)) if ti.static(extrapolate) else (p <= R(0.60)):
        h = _cubic(R, p, 0.55, 0.680, -2.34, -225.2, 0.0)
    return h


@ti.func
def _radl_a(R: ti.template(), p, a1: ti.template(), strict: ti.template()):
    """a(phi) of Radl & Sundaresan 2014; ``a1`` is the linear coefficient on [0.25, 0.40]."""
    a = R(1.79)
    if p < R(0.016):
        a = R(21.51)
    elif p < R(0.10):
        a = _cubic(R, p, 0.0, 1.96, 29.40, 164.91, -1923.0)
    elif p < R(0.18):
        a = _cubic(R, p, 0.10, 4.63, 4.68, -412.04, 2254.0)
    elif p < R(0.25):
        a = _cubic(R, p, 0.18, 3.52, -17.99, 128.80, -603.0)
    elif (p < R(0.40)) if ti.static(strict) else (p <= R(0.40)):
        a = _cubic(R, p, 0.25, 2.68, a1, 2.18, 112.33)
    return a


@ti.func
def _radl_correction(R: ti.template(), p, vt, d, delta, a1: ti.template(), cfdem: ti.template()):
    # L_c = (v_t^2 / g) Fr_p^(-2/3), Fr_p = v_t^2 / (g d)  ==  (v_t^2 / g)^(1/3) d^(2/3)
    lc = (vt * vt / R(G)) ** R(1.0 / 3.0) * d ** R(2.0 / 3.0)
    return _radl_h(R, p, cfdem) / (_radl_a(R, p, a1, cfdem) * lc / delta + 1)


@ti.func
def radl2014(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Radl & Sundaresan (2014), Chem. Eng. Sci. 117, 416-425, as MFiX DRAG_RADL reads it.

    beta = (1 - H) beta_BVK, H = h(phi) / (a(phi) L_c / Delta + 1), L_c = (v_t^2/g) Fr_p^(-2/3),
    Fr_p = v_t^2 / (g d), v_t the Stokes terminal velocity; h, a the paper's piecewise
    cubics (a-coefficient -8.82 on [0.25, 0.40], continuous), h = 0 above phi = 0.6.
    Micro-drag BVK, Re with eps_g. Validity: fitted to filtered Euler-Lagrange simulations of
    clustered, FCC-like (Geldart A) suspensions, phi <= 0.6. Needs rho_p and the filter size.
    """
    vt = stokes_vt(R, d, rg, mu, rp)
    hh = _radl_correction(R, es, vt, d, delta, -8.82, False)
    return (1 - hh) * _bvk_beta(R, e, es, s, d, rg, mu)


@ti.func
def _terminal_velocity_bvk(R: ti.template(), d, rg, mu, rp):
    """Single-particle terminal velocity with BVK's isolated-sphere F (CFDEM reading):
    fixed point of v = v_Stokes / F(eps_g = 1, Re = rho_g v d / mu), iterated as
    v <- sqrt(v_Stokes v / F) (a contraction of at least 1/2 in log v)."""
    vst = stokes_vt(R, d, rg, mu, rp)
    v = vst
    tol = ti.static(1e-13 if R == ti.f64 else 1e-6)
    for _ in range(80):
        re = ti.max(rg * v * d / mu, R(RE_MIN))
        v_new = ti.sqrt(vst * v / bvk_f(R, R(1.0), R(0.0), re))
        done = ti.abs(v_new - v) <= R(tol) * v_new
        v = v_new
        if done:
            break
    return v


@ti.func
def radl2014_cfdem(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Radl & Sundaresan (2014) as CFDEMcoupling-PFM's BeetstraDrag (useFilteredDragModel) reads it.

    Same structure as ``radl2014`` but: v_t is the iterated single-sphere terminal velocity
    with BVK's F at eps_g = 1 (not Stokes); the a-coefficient on [0.25, 0.40) is -8.20
    (so a(phi) jumps by about 5 % at phi = 0.40); h is not cut to zero above phi = 0.6
    (the last cubic is extrapolated, so H < 0 there). Micro-drag BVK, Re with eps_g. For comparison with
    CFDEM; prefer ``radl2014``. Cost: up to 80 fixed-point steps per call (typically
    10-35). Needs rho_p and the filter size.
    """
    vt = _terminal_velocity_bvk(R, d, rg, mu, rp)
    hh = _radl_correction(R, es, vt, d, delta, -8.20, True)
    return (1 - hh) * _bvk_beta(R, e, es, s, d, rg, mu)


@ti.func
def _dimensionless(R: ti.template(), s, d, rg, mu, rp, delta):
    vt = stokes_vt(R, d, rg, mu, rp)
    vstar = ti.max(s / vt, R(VSTAR_MIN))
    dstar = ti.max(delta * R(G) / (vt * vt), R(0.5))
    return vstar, dstar


@ti.func
def sarkar2016(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Sarkar, Milioli, Ozarkar, Li, Sun & Sundaresan (2016), Chem. Eng. Sci. 152, 443-456 (MFiX DRAG_SARKAR).

    beta = (1 - H) beta_WenYu, H = min((0.9506 + 0.1708 / v*) phi^(c + 0.3358 / v*), 0.97),
    c = 0.049 (1/Delta* - 1), v* = |slip| / v_t, Delta* = Delta g / v_t^2 floored at 0.5,
    v_t Stokes, H >= 0. Micro-drag Wen-Yu (Re with eps_g). Validity: fitted to 3-D fine-grid
    two-fluid simulations of Geldart A powders; in this reading H saturates at
    0.97 for dilute, high-slip states (c < 0 when Delta* > 1). v* is floored at 1e-6 (there
    H is already 0). Needs rho_p and the filter size.
    """
    vstar, dstar = _dimensionless(R, s, d, rg, mu, rp, delta)
    c = R(0.049) * (R(1.0) / dstar - 1)
    p = ti.max(es, R(1e-30))
    hh = (R(0.9506) + R(0.1708) / vstar) * p ** (c + R(0.3358) / vstar)
    hh = ti.min(ti.max(hh, R(0.0)), R(0.97))
    return (1 - hh) * wen_yu_beta(R, e, es, s, d, rg, mu)


# Gao et al. (2018) coefficients p1..p18 (as in MFiX DRAG_GAO).
_GAO_P = (0.75597773, 2.73931487, -5.60196497, -1.65853820, 16.70299223, 0.18195034,
          -0.44145335, -0.01827347, 0.28441799, -1.94357377, 0.22177961, 0.31175890,
          -0.15971960, 0.47750002, 0.06279418, 5.13011673, -0.54535726, 0.67680355)


@ti.func
def gao2018(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Gao, Li, Sarkar, Lu & Rogers (2018), Chem. Eng. Sci. 184, 33-51 (MFiX DRAG_GAO).

    Enhanced filtered drag for Geldart A in all regimes: beta = (1 - H) beta_WenYu,
    H = h_inf (1 - exp(-alpha (v* - v0)^n)) for v* >= v0, else 0, h_inf = 0.95, H >= 0;
    alpha(phi, Delta*, v*) = (p1 + p2 phi + p3 phi^2 + p4 phi^3 + p5 phi^4)
    (1 - e^(-300 phi)) / (1 + e^(100 (phi - 0.55))) (1 + p7/Delta* + p6/Delta*^2) (1 + p8/v*^2),
    v0 = (p9 + p10 phi) / (phi^p11 + 0.01) (1 + p12/Delta* + p13/Delta*^2),
    n = (p14 + p15 phi + p16 phi^2) (1 + p18/Delta* + p17/Delta*^2),
    v* = |slip| / v_t, Delta* = Delta g / v_t^2 floored at 0.5, v_t Stokes, the 18
    coefficients exact (MFiX stores them in single precision, 3e-6). Micro-drag Wen-Yu (Re
    with eps_g). The exponent is clipped to +-73.68 as in MFiX. Validity: fitted to fine-grid
    two-fluid simulations of Geldart A powders over the fluidization regimes (the paper's
    "all flow regimes"). The default for FCC plants.
    Needs rho_p and the filter size.
    """
    P = ti.static(_GAO_P)
    vstar, dstar = _dimensionless(R, s, d, rg, mu, rp, delta)
    p = es
    p2 = p * p
    idl = R(1.0) / dstar
    v0 = ((R(P[8]) + R(P[9]) * p) / (p ** R(P[10]) + R(0.01))
          * (1 + R(P[11]) * idl + R(P[12]) * idl * idl))
    hh = R(0.0)
    if vstar >= v0:
        # a branch (not ti.select): below v0 a parcel skips the correction's three
        # exponentials and its power
        poly = R(P[0]) + p * (R(P[1]) + p * (R(P[2]) + p * (R(P[3]) + p * R(P[4]))))
        alpha = (poly * (1 - ti.exp(R(-300.0) * p)) / (1 + ti.exp(R(100.0) * (p - R(0.55))))
                 * (1 + R(P[6]) * idl + R(P[5]) * idl * idl) * (1 + R(P[7]) / (vstar * vstar)))
        n = (R(P[13]) + R(P[14]) * p + R(P[15]) * p2) * (1 + R(P[17]) * idl + R(P[16]) * idl * idl)
        pot = -alpha * (vstar - v0) ** n
        pot = ti.min(ti.max(pot, R(-73.6827)), R(73.6827))
        hh = ti.max(R(0.95) * (1 - ti.exp(pot)), R(0.0))
    return (1 - hh) * wen_yu_beta(R, e, es, s, d, rg, mu)
