"""OpenFOAM's lagrangian dense drag models (DPMFoam / MPPICFoam), converted to Model A.

OpenFOAM returns a per-particle coefficient K (force = V_p K (u_g - u_p), Model B, with the
pressure-gradient force separate); beta_A = eps_g eps_s K. Re there is the plain particle
Reynolds number rho_g d |slip| / mu_g (**without** eps_g). Sphericity: d = phi d_p.
"""

import taichi as ti

from ._common import RE_MIN, cdre_schiller_naumann


@ti.func
def of_ergun_wen_yu(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """OpenFOAM ``ErgunWenYu``: Ergun (1952) for eps_g < 0.8, Wen & Yu (1966) for eps_g >= 0.8.

    K = (150 eps_s / eps_g + 1.75 Re) mu / (eps_g d^2) below 0.8, else
    K = 3/4 CdRe_SN(eps_g Re) mu eps_g^-2.65 / (eps_g d^2); beta = eps_g eps_s K. Identical
    to ``gidaspow`` except at exactly eps_g = 0.8, where OpenFOAM takes Wen-Yu (strict <).
    Validity as ``gidaspow``.
    """
    re = ti.max(rg * d * s / mu, R(RE_MIN))
    k = R(0.0)
    if e < R(0.8):        # a branch, not ti.select: a dense parcel skips Wen-Yu's powers
        k = (150 * es / e + R(1.75) * re) * mu / (e * d * d)
    else:
        k = R(0.75) * cdre_schiller_naumann(R, ti.max(e * re, R(RE_MIN))) * mu * e ** R(-2.65) / (e * d * d)
    return e * es * k


@ti.func
def of_plessis_masliyah(R: ti.template(), e, es, s, d, rg, mu, rp, delta):
    """OpenFOAM ``PlessisMasliyah``: du Plessis & Masliyah (1988), Transport in Porous Media 3, 145-161.

    With c = eps_s^(1/3): A = 26.8 eps_g^3 / (c^2 (1 - c) (1 - c^2)^2),
    B = eps_g^2 / (1 - c^2)^2, K = (A eps_s / eps_g + B Re) mu / (eps_g d^2), beta = eps_g eps_s K.
    A eps_s is simplified analytically to 26.8 eps_g^3 c / ((1 - c)(1 - c^2)^2), which is
    finite at eps_s -> 0 (OpenFOAM adds a tiny constant to the denominator instead; 4e-14
    relative in the vectors' range). Validity: consolidated isotropic porous media
    (representative unit cell), i.e. packed/dense beds.
    """
    re = ti.max(rg * d * s / mu, R(RE_MIN))
    c = es ** R(1.0 / 3.0)
    one_c2 = 1 - c * c
    a_es = R(26.8) * e * e * e * c / ((1 - c) * one_c2 * one_c2)
    b = e * e / (one_c2 * one_c2)
    return es * (a_es / e + b * re) * mu / (d * d)
