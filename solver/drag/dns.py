"""Drag laws fitted to particle-resolved simulations of fixed arrays: BVK, TPKKV, TGS.

All are written as beta = 18 mu_g eps_g^k eps_s F / d^2 with a normalised drag F and
Re = eps_g rho_g d |slip| / mu_g (superficial, i.e. **with** eps_g). Sphericity: d = phi d_p
(surface-volume diameter) throughout, an extrapolation: the fits are for spheres.
"""

import taichi as ti

from ._common import RE_MIN, bvk_f, cdre_schiller_naumann


@ti.func
def _re_eps(R: ti.template(), e, s, d, rg, mu):
    return ti.max(rg * e * d * s / mu, R(RE_MIN))


@ti.func
def bvk(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53(2), 489-501 (monodisperse form).

    beta = 18 mu eps_g eps_s F / d^2,
    F = 10 eps_s / eps_g^2 + eps_g^2 (1 + 1.5 sqrt(eps_s))
        + 0.413 Re / (24 eps_g^2) (1/eps_g + 3 eps_g eps_s + 8.4 Re^-0.343)
          / (1 + 10^(3 eps_s) Re^-(1 + 4 eps_s)/2),
    Re with eps_g. In the Stokes limit F -> 1 as eps_g -> 1 (isolated sphere). The
    coefficient is 0.413/24 exactly (MFiX rounds it to 0.017208, 1.8e-5 relative).
    Validity: lattice-Boltzmann data 0.1 <= eps_s <= 0.6, Re <= 1000; monodisperse (no
    polydisperse correction here). Sphericity: d = phi d_p.
    """
    re = _re_eps(R, e, s, d, rg, mu)
    return 18 * mu * e * es * bvk_f(R, e, es, re) / (d * d)


@ti.func
def tpkkv(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Tang, Peters, Kuipers, Kriebitzsch & van der Hoef (2015), AIChE J. 61(2), 688-698, eq. 21.

    beta = 18 mu eps_g eps_s F / d^2,
    F = 10 eps_s / eps_g^2 + eps_g^2 (1 + 1.5 sqrt(eps_s)) + (0.169 eps_g + 0.0644 / eps_g^4) Re^0.657
        + (0.11 eps_s (1 + eps_s) - 0.00456 / eps_g^4) Re,
    Re with eps_g (MFiX DRAG_TPKKV). Validity: immersed-boundary data for static arrays,
    0.1 <= eps_s <= 0.6, Re <= 1000 (it reduces to BVK's Stokes part at Re -> 0).
    Guard: the last term is negative, so far beyond the fit (Re >~ 3e4 at eps_g = 0.4, a
    few thousand at eps_g < 0.3) F would fall below its Stokes value and then below zero;
    F is floored at its Re = 0 value there. Sphericity: d = phi d_p.
    """
    re = _re_eps(R, e, s, d, rg, mu)
    e4 = (e * e) * (e * e)
    f0 = 10 * es / (e * e) + e * e * (1 + R(1.5) * ti.sqrt(es))
    f = (f0 + (R(0.169) * e + R(0.0644) / e4) * re ** R(0.657)
         + (R(0.11) * es * (1 + es) - R(4.56e-3) / e4) * re)
    return 18 * mu * e * es * ti.max(f, f0) / (d * d)


@ti.func
def _tgs_f(R: ti.template(), e, es, re):
    """TGS normalised force including the mean pressure gradient (paper eqs. 42-43)."""
    e2 = e * e
    e3 = e2 * e
    f_iso = (1 + R(0.15) * re ** R(0.687)) / e3
    f_eps = R(5.81) * es / e3 + R(0.48) * es ** R(1.0 / 3.0) / (e3 * e)
    f_re = es ** 3 * re * (R(0.95) + R(0.61) * es ** 3 / e2)
    return f_iso + f_eps + f_re


@ti.func
def tgs(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """Tenneti, Garg & Subramaniam (2011), Int. J. Multiphase Flow 37(9), 1072-1092, eq. 43. The paper's reading.

    F = F_isol(Re) / eps_g^3 + F_eps(eps_s) + F_eps,Re(eps_s, Re), with
    F_isol = 1 + 0.15 Re^0.687, F_eps = 5.81 eps_s / eps_g^3 + 0.48 eps_s^(1/3) / eps_g^4,
    F_eps,Re = eps_s^3 Re (0.95 + 0.61 eps_s^3 / eps_g^2), Re = Re_m with eps_g.
    The paper's F is the total force, mean pressure gradient included; the drag alone is
    eps_g F, so in Model A beta = 18 mu eps_g^2 eps_s F / d^2 (refs/drag/README reading,
    recommended). ``tgs_mfix`` (1/eps_g larger) and ``tgs_openfoam`` are the other readings.
    Validity: PR-DNS of fixed random arrays, 0.1 <= eps_s <= 0.5, 0.01 <= Re <= 300.
    Sphericity: d = phi d_p.
    """
    re = _re_eps(R, e, s, d, rg, mu)
    return 18 * mu * e * e * es * _tgs_f(R, e, es, re) / (d * d)


@ti.func
def tgs_mfix(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """TGS (2011) as MFiX 25.2.1 reads it: beta = 18 mu eps_g eps_s F / d^2 (F as ``tgs``).

    Treats the paper's total force as drag, hence 1/eps_g larger than ``tgs``. Kept for
    comparison with MFiX results only. Re with eps_g; validity as ``tgs``.
    """
    re = _re_eps(R, e, s, d, rg, mu)
    return 18 * mu * e * es * _tgs_f(R, e, es, re) / (d * d)


@ti.func
def tgs_openfoam(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """TGS (2011) as OpenFOAM's multiphaseEuler ``Tenneti`` model reads it, in Model A.

    beta = 18 mu eps_s / d^2 (CdRe_SN(Re) / 24 + eps_g^2 (F_eps + F_eps,Re)): the
    isolated-sphere term is left unscaled (no 1/eps_g^3, and with the 0.44 Newton branch
    above Re = 1000), the rest multiplied by eps_g to remove the pressure part. Re with
    eps_g; validity as ``tgs``. For comparison with OpenFOAM only.
    """
    re = _re_eps(R, e, s, d, rg, mu)
    e2 = e * e
    f_eps = R(5.81) * es / (e2 * e) + R(0.48) * es ** R(1.0 / 3.0) / (e2 * e2)
    f_re = es ** 3 * re * (R(0.95) + R(0.61) * es ** 3 / e2)
    return 18 * mu * es * (cdre_schiller_naumann(R, re) / R(24.0) + e2 * (f_eps + f_re)) / (d * d)
