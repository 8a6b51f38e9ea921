"""Shared pieces of the drag laws: constants, clamps, precision handling, common closures.

Precision
---------
Every law is written as ``law(R, e, es, s, d, rho_g, mu_g, rho_p, delta)`` where ``R`` is a
Taichi real type (``ti.f32`` or ``ti.f64``) passed as a template. Every floating literal
in a law is written ``R(0.15)``: Taichi types a bare Python float as the runtime's
``default_fp`` (f64 in this project), which would silently promote an f32 kernel's drag
arithmetic to f64. ``R(...)`` makes it a constant of the kernel's own precision. Integer
literals in ``+ - * **`` and comparisons (``1 - e``, ``e**2``, ``24 * x``) do not promote and
are left bare, but true division casts an integer operand to default_fp: never write
``1 / x`` or ``x / 24``; write ``R(1.0) / x``, ``x / R(24.0)``.

The public wrapper (``make_beta``) picks ``R`` from the type of the ``eps_g`` argument at
compile time, casts all arguments to it, applies the clamps below and calls the law.
"""

import math

import taichi as ti

#: Gravity used for the Stokes terminal velocity of the filtered laws, m/s^2 (standard g;
#: the reference vectors use it, with 9.81 the filtered laws differ by about 4e-4).
G = 9.80665
#: Lower clamp of the gas volume fraction inside the kernels. Below it every law is far
#: outside its fitted range; the clamp only keeps beta finite for over-packed parcels.
EPS_G_MIN = 0.01
#: Lower clamp of |u_g - u_p| (m/s); beta tends to a finite limit as slip -> 0.
SLIP_MIN = 1e-12
#: Lower clamp of every particle Reynolds number (keeps Re**negative finite).
RE_MIN = 1e-20
#: Lower clamps of the diameter (m), viscosity (Pa s) and gas density (kg/m^3): only to
#: avoid division by zero on garbage input, far below any physical value.
D_MIN = 1e-9
MU_MIN = 1e-12
RHO_MIN = 1e-12
#: Lower clamp of the Stokes terminal velocity (m/s) and of v* = slip / v_t in the filtered laws.
VT_MIN = 1e-12
VSTAR_MIN = 1e-6
#: Sphericity clamp (0 < phi <= 1 is validated by ``evaluate``; kernels clamp).
PHI_MIN = 0.01

PI = math.pi
LN10 = math.log(10.0)


def real_of(x, forced=None):
    """Compile-time helper: the Taichi real type a law should compute in, as a 1-tuple.

    ``forced`` (a Taichi real type) wins; otherwise the type of the expression ``x``
    (f32 or f64), otherwise the runtime's default_fp. A tuple, so ``ti.static`` accepts it.
    """
    if forced is not None:
        return (ti.f32 if forced == ti.f32 else ti.f64,)
    dt = None
    if isinstance(x, ti.lang.expr.Expr):
        try:
            dt = x.ptr.get_rvalue_type()
        except Exception:  # pragma: no cover - defensive: internal API changed
            dt = None
    if dt is None:
        dt = ti.lang.impl.get_runtime().default_fp
    if dt == ti.f32:
        return (ti.f32,)
    if dt == ti.f64:
        return (ti.f64,)
    default = ti.lang.impl.get_runtime().default_fp
    return (ti.f64 if default == ti.f64 else ti.f32,)


def make_beta(law, forced=None):
    """Wrap ``law(R, e, es, s, d, rho_g, mu_g, rho_p, delta)`` into the public ti.func.

    The result has the uniform signature
    ``beta(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity)`` and returns beta
    (Model A, kg m^-3 s^-1) >= 0. Clamps: eps_g to [EPS_G_MIN, 1], slip >= SLIP_MIN,
    sphericity to [PHI_MIN, 1]; the law sees the surface-volume diameter d = phi d_p.
    """

    @ti.func
    def beta(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity):
        return _clamped(ti.static(real_of(eps_g, forced))[0], eps_g, slip, d_p, rho_g, mu_g,
                        rho_p, filter_size, sphericity)

    @ti.func
    def _clamped(R: ti.template(), eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity):
        e = ti.min(ti.max(R(eps_g), R(EPS_G_MIN)), R(1.0))
        es = 1 - e
        s = ti.max(R(slip), R(SLIP_MIN))
        phi = ti.min(ti.max(R(sphericity), R(PHI_MIN)), R(1.0))
        d = ti.max(R(d_p) * phi, R(D_MIN))
        rg = ti.max(R(rho_g), R(RHO_MIN))
        mu = ti.max(R(mu_g), R(MU_MIN))
        rp = R(rho_p)
        delta = ti.max(R(filter_size), R(D_MIN))
        return ti.max(law(R, e, es, s, d, rg, mu, rp, delta), R(0.0))

    beta.__doc__ = law.__doc__
    return beta


# --------------------------------------------------------------------------- closures
@ti.func
def cdre_schiller_naumann(R: ti.template(), re):
    """Cd * Re of an isolated sphere (Schiller & Naumann 1933; Newton value 0.44 above Re = 1000)."""
    return ti.select(re <= 1000, 24 * (1 + R(0.15) * re ** R(0.687)), R(0.44) * re)


@ti.func
def wen_yu_beta(R: ti.template(), e, es, s, d, rg, mu):
    """Wen & Yu (1966): beta = 3/4 Cd(Re) rho_g eps_g eps_s |slip| eps_g^-2.65 / d, Re with eps_g.

    Written as 3/4 (Cd Re) mu eps_s eps_g^-2.65 / d^2 so that slip -> 0 stays finite.
    """
    re = ti.max(rg * e * d * s / mu, R(RE_MIN))
    return R(0.75) * cdre_schiller_naumann(R, re) * mu * es * e ** R(-2.65) / (d * d)


@ti.func
def ergun_beta(R: ti.template(), e, es, s, d, rg, mu):
    """Ergun (1952) as used by Gidaspow: 150 eps_s^2 mu / (eps_g d^2) + 1.75 eps_s rho_g |slip| / d."""
    return 150 * es * es * mu / (e * d * d) + R(1.75) * es * rg * s / d


@ti.func
def bvk_f(R: ti.template(), e, p, re):
    """Beetstra, van der Hoef & Kuipers (2007) normalised drag F(eps_s, Re), Re with eps_g.

    The factor 10^(3 p) Re^-(1 + 4 p)/2 is evaluated as exp(min(., 80)) so that Re -> 0
    gives a vanishing inertial term instead of inf/inf.
    """
    f0 = 10 * p / (e * e) + e * e * (1 + R(1.5) * ti.sqrt(p))
    x = ti.min(R(3.0 * LN10) * p - (R(0.5) + 2 * p) * ti.log(re), R(80.0))
    f1 = R(0.413 / 24.0) * re / (e * e) * (R(1.0) / e + 3 * e * p + R(8.4) * re ** R(-0.343)) / (1 + ti.exp(x))
    return f0 + f1


@ti.func
def stokes_vt(R: ti.template(), d, rg, mu, rp):
    """Stokes terminal velocity g d^2 |rho_p - rho_g| / (18 mu), floored at VT_MIN."""
    return ti.max(R(G) * d * d * ti.abs(rp - rg) / (18 * mu), R(VT_MIN))
