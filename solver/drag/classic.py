"""Empirical (pre-DNS) drag laws: Schiller-Naumann, Wen-Yu, Gidaspow, Syamlal-O'Brien.

All laws: ``law(R, e, es, s, d, rho_g, mu_g, rho_p, delta) -> beta`` (Model A,
kg m^-3 s^-1), ``e`` = eps_g (clamped), ``es`` = 1 - e, ``s`` = |u_g - u_p|, ``d`` the
surface-volume diameter phi d_p. See ``solver.drag`` for the conventions.
"""

import taichi as ti

from ._common import PI, RE_MIN, cdre_schiller_naumann, ergun_beta, wen_yu_beta


@ti.func
def schiller_naumann(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Isolated sphere: Schiller & Naumann (1933), Z. Ver. Dtsch. Ing. 77, 318-320.

    beta = (3/4) Cd rho_g |slip| eps_s / d, Cd = 24/Re (1 + 0.15 Re^0.687) for Re <= 1000 and
    0.44 above (Newton regime), Re = rho_g d |slip| / mu_g **without** eps_g. So beta / eps_s
    is exactly the single-sphere drag per particle volume and unit slip (no hindrance, no
    voidage function): F_p = Cd (pi d^2 / 8) rho_g |slip| slip. Validity: one sphere in an
    unbounded fluid, Re up to ~2e5 (the 0.44 plateau); use it for dilute sprays and
    freeboard particles, not for beds. Sphericity: d = phi d_p like every law here.
    """
    re = ti.max(rg * d * s / mu, R(RE_MIN))
    return R(0.75) * cdre_schiller_naumann(R, re) * mu * es / (d * d)


@ti.func
def wen_yu(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Wen & Yu (1966), "Mechanics of fluidization", Chem. Eng. Prog. Symp. Ser. 62, 100-111.

    beta = (3/4) Cd rho_g eps_g eps_s |slip| eps_g^-2.65 / d, Cd Schiller-Naumann of
    Re = eps_g rho_g d |slip| / mu_g (**with** eps_g), 0.44 above Re = 1000 (MFiX
    DRAG_WEN_YU reading). Validity: an isolated-sphere law times an empirical voidage
    function from liquid-fluidization / sedimentation data; good for dilute to moderately
    dense suspensions (eps_g >~ 0.8), overpredicts drag in dense beds. As eps_g -> 1, beta / eps_s -> Schiller-Naumann. Sphericity: d = phi d_p.
    """
    return wen_yu_beta(R, e, es, s, d, rg, mu)


@ti.func
def gidaspow(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Gidaspow (1994), Multiphase Flow and Fluidization, Academic Press (Ding & Gidaspow 1990, AIChE J. 36, 523-538).

    Ergun (1952, Chem. Eng. Prog. 48, 89-94) for eps_g <= 0.8:
    beta = 150 eps_s^2 mu / (eps_g d^2) + 1.75 eps_s rho_g |slip| / d; Wen-Yu above
    (Re with eps_g). The switch is the published **discontinuous** one; at exactly
    eps_g = 0.8 the Ergun branch is used (MFiX reading; OpenFOAM uses Wen-Yu there, see
    ``of_ergun_wen_yu``). No smoothing: use ``gidaspow_blend`` for the smoothed variant.
    Validity: Ergun for packed / bubbling beds, Wen-Yu for dilute; Geldart B.
    Sphericity: both branches use d = phi d_p (the Ergun surface-volume diameter), so the
    switch stays the published one for non-spherical powders too.
    """
    # a branch, not ti.select: a dense parcel does not pay the Wen-Yu branch's two powers
    beta = R(0.0)
    if e <= R(0.8):
        beta = ergun_beta(R, e, es, s, d, rg, mu)
    else:
        beta = wen_yu_beta(R, e, es, s, d, rg, mu)
    return beta


@ti.func
def gidaspow_blend(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Huilin & Gidaspow (2003), Chem. Eng. Sci. 58, 3777-3792: Gidaspow with a blended switch.

    beta = (1 - w) Ergun + w Wen-Yu, w = arctan(150 * 1.75 (eps_g - 0.8)) / pi + 1/2 (MFiX
    DRAG_GIDASPOW_BLEND). Re with eps_g. Continuous; the blend is narrow (w = 0.1 at
    eps_g = 0.788, 0.9 at 0.812). Validity as ``gidaspow``. Sphericity: d = phi d_p.
    """
    w = ti.atan2(R(262.5) * (e - R(0.8)), R(1.0)) / R(PI) + R(0.5)
    return (1 - w) * ergun_beta(R, e, es, s, d, rg, mu) + w * wen_yu_beta(R, e, es, s, d, rg, mu)


@ti.func
def syamlal_obrien(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Syamlal & O'Brien (1988), Int. J. Multiphase Flow 14, 473-481 (MFiX DRAG_SYAM_OBRIEN).

    beta = (3/4) mu eps_g eps_s (Cd Re)(Re / V_r) / (V_r d^2) with the Dalla Valle (1948)
    Cd = (0.63 + 4.8 / sqrt(Re))^2 and the Garside-Al-Dibouni terminal-velocity ratio
    V_r = 0.5 (A - 0.06 Re + sqrt((0.06 Re)^2 + 0.12 Re (2B - A) + A^2)), A = eps_g^4.14,
    B = C1 eps_g^1.28 for eps_g <= 0.85 and eps_g^D1 above, with the MFiX defaults
    C1 = 0.8, D1 = 2.65 (the 0.85 switch has a 0.085 % jump). Re = rho_g d |slip| / mu_g
    **without** eps_g. Validity: fitted to Richardson-Zaki / terminal-velocity data;
    commonly used for Geldart B bubbling beds (C1, D1 can be re-tuned to u_mf).
    Numerics: V_r is evaluated in the cancellation-free form
    0.5 (A + (0.12 Re (2B - A) + A^2) / (sqrt(...) + 0.06 Re)) (identical in exact
    arithmetic; keeps f32 accurate at large Re). Sphericity: d = phi d_p.
    """
    re = ti.max(rg * d * s / mu, R(RE_MIN))
    a = e ** R(4.14)
    b = R(0.0)
    if e <= R(0.85):      # a branch, not ti.select: one power, not two
        b = R(0.8) * e ** R(1.28)
    else:
        b = e ** R(2.65)
    q = R(0.12) * re * (2 * b - a) + a * a
    root = ti.sqrt(R(0.0036) * re * re + q)
    vr = R(0.5) * (a + q / (root + R(0.06) * re))
    x = re / vr
    cdre = (R(0.63) * ti.sqrt(x) + R(4.8)) ** 2
    return R(0.75) * mu * e * es * cdre / (vr * d * d)
