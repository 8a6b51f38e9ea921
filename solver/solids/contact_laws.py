"""Soft-sphere contact laws (physics.md 2c) and the scaling of contacts with parcel weight.

Both laws give the force on particle i from a contact with j (or a wall) from the overlap
``delta`` (> 0), the unit normal ``n`` from i to j, the normal and tangential relative
velocity of i's contact point against j's, and the tangential spring ``xi`` (the history):

* ``linear`` spring-dashpot (Cundall & Strack 1979): ``F_n = -(k_n delta + eta_n v_n) n``,
  ``eta_n = -2 ln(e) sqrt(m_eff k_n) / sqrt(pi^2 + ln(e)^2)``, which gives restitution e
  exactly for a contact that ends when the overlap closes; collision time
  ``t_c = sqrt(pi^2 + ln(e)^2) sqrt(m_eff / k_n)``. Tangential: ``k_t = k_t_ratio k_n``,
  ``eta_t = eta_t_ratio eta_n``. Valid for any e in (0, 1]; stiffness is a model choice
  (a soft k_n is the usual economy and shifts a packed bed's compaction).
* ``hertz`` (Hertz–Mindlin with the damping of Tsuji et al. 1992 as written in physics.md):
  ``k_n = 4/3 Y_eff sqrt(R_eff delta)``, ``k_t = 8 G_eff sqrt(R_eff delta)``,
  ``gamma = -2 sqrt(5/6) beta_e sqrt(S m_eff)``, ``S_n = 2 Y_eff sqrt(R_eff delta)``,
  ``S_t = 8 G_eff sqrt(R_eff delta)``, ``beta_e = ln e / sqrt(ln^2 e + pi^2)``; elastic
  spheres of one material (Y, nu), ``Y_eff = Y / (2 (1 - nu^2))``,
  ``G_eff = Y / (4 (2 - nu)(1 + nu))``. Collision time at impact speed v (Hertz):
  ``t_c = 2.87 (m_eff^2 / (R_eff Y_eff^2 v))^(1/5)``.

Tangential: the spring grows with the tangential slip ``xi += v_t dt`` (kept in the
tangent plane), ``F_t = -k_t xi - eta_t v_t``, capped by Coulomb ``|F_t| <= mu |F_n|``;
sliding resets the spring to what the cap leaves (``xi = -(F_t + eta_t v_t) / k_t``).

A restitution of 0 gives an infinite collision time: e is floored at ``E_MIN``.

Parcels of W real particles (coarse graining, physics.md 2b): the parcel is a sphere of
``W^(1/3) d``; its contact stiffness and restitution follow ``scaled_contact`` (M1-M4).
"""
import math

import taichi as ti

f32, f64 = ti.f32, ti.f64

E_MIN = 1e-3
HERTZ_TC_FACTOR = 2.87


def floored(e: float) -> float:
    return max(float(e), E_MIN)


def eta_factor(e: float) -> float:
    """-2 ln(e) / sqrt(pi^2 + ln(e)^2): eta_n = this * sqrt(m_eff k_n) (linear law)."""
    le = math.log(floored(e))
    return -2.0 * le / math.sqrt(math.pi ** 2 + le * le)


def beta_e(e: float) -> float:
    """ln e / sqrt(ln^2 e + pi^2) (Hertz–Mindlin damping)."""
    le = math.log(floored(e))
    return le / math.sqrt(le * le + math.pi ** 2)


def linear_collision_time(m_eff: float, k_n: float, e: float) -> float:
    """t_c = sqrt(pi^2 + ln(e)^2) sqrt(m_eff / k_n), s."""
    le = math.log(floored(e))
    return math.sqrt(math.pi ** 2 + le * le) * math.sqrt(m_eff / k_n)


def hertz_moduli(youngs_Pa: float, poisson: float) -> tuple[float, float]:
    """(Y_eff, G_eff) of two spheres of one material."""
    Y, nu = float(youngs_Pa), float(poisson)
    return Y / (2.0 * (1.0 - nu * nu)), Y / (4.0 * (2.0 - nu) * (1.0 + nu))


def hertz_collision_time(m_eff: float, r_eff: float, y_eff: float, speed: float) -> float:
    """Duration of an elastic Hertz impact at relative speed ``speed``, s."""
    return HERTZ_TC_FACTOR * (m_eff * m_eff / (r_eff * y_eff * y_eff * speed)) ** 0.2


def scaled_contact(model: str, W: float, k_n: float, e: float) -> tuple[float, float]:
    """(k, e) of a parcel of W real particles under coarse-graining model ``model``
    (physics.md 2b): M1 k, e (Sakano et al. 2000); M2 W k, e (Sakai et al. 2009); M3 W k and
    ln e_cgp = W^(1/2) ln e (Benyahia & Galvin 2010); M4 W^(1/3) k, e (Radl et al. 2011)."""
    W = max(float(W), 1.0)
    if model == "M1":
        return k_n, e
    if model == "M2":
        return W * k_n, e
    if model == "M3":
        return W * k_n, math.exp(math.sqrt(W) * math.log(floored(e)))
    if model == "M4":
        return W ** (1.0 / 3.0) * k_n, e
    raise ValueError(f"coarse_graining: {model!r} is not one of M1, M2, M3, M4")


@ti.data_oriented
class ContactLaw:
    """One contact law with its constants (particle-particle and particle-wall), for kernels.

    ``force(delta, n, vn, vt, xi, m_eff, r_eff, wall)`` -> (F on i, new xi); ``vn`` is the
    scalar approach speed (positive: closing), ``vt`` the tangential relative velocity."""

    def __init__(self, params, W: float = 1.0):
        self.kind = params.contact
        k_n, e = scaled_contact(params.coarse_graining, W, params.k_n_N_m, params.e)
        e_w = params.e if params.e_wall is None else params.e_wall
        _, e_w = scaled_contact(params.coarse_graining, W, params.k_n_N_m, e_w)
        self.k_n = float(k_n)
        self.k_t = float(params.k_t_ratio * k_n)
        self.e = floored(e)
        self.e_wall = floored(e_w)
        self.mu = float(params.mu)
        self.mu_wall = float(params.mu if params.mu_wall is None else params.mu_wall)
        self.eta_t_ratio = float(params.eta_t_ratio)
        self.eta_p = eta_factor(self.e)
        self.eta_w = eta_factor(self.e_wall)
        self.beta_p = beta_e(self.e)
        self.beta_w = beta_e(self.e_wall)
        self.y_eff, self.g_eff = (hertz_moduli(params.youngs_modulus_Pa, params.poisson_ratio)
                                  if self.kind == "hertz" else (0.0, 0.0))
        self.reference_speed = float(params.reference_speed_m_s)

    def collision_time(self, m_eff: float, r_eff: float) -> float:
        """Contact duration of two particles (or one on a wall: m_eff = m, r_eff = r), s."""
        if self.kind == "linear":
            return linear_collision_time(m_eff, self.k_n, min(self.e, self.e_wall))
        return hertz_collision_time(m_eff, r_eff, self.y_eff, self.reference_speed)

    @ti.func
    def force(self, delta, n, vn, vt, xi, m_eff, r_eff, wall: ti.template()):
        kn = 0.0
        kt = 0.0
        gn = 0.0
        gt = 0.0
        mu = self.mu_wall if ti.static(wall) else self.mu
        if ti.static(self.kind == "linear"):
            eta = self.eta_w if ti.static(wall) else self.eta_p
            kn = self.k_n
            kt = self.k_t
            gn = eta * ti.sqrt(m_eff * kn)
            gt = self.eta_t_ratio * gn
        else:
            beta = self.beta_w if ti.static(wall) else self.beta_p
            root = ti.sqrt(r_eff * delta)
            kn = 4.0 / 3.0 * self.y_eff * root
            kt = 8.0 * self.g_eff * root
            gn = -2.0 * ti.sqrt(5.0 / 6.0) * beta * ti.sqrt(2.0 * self.y_eff * root * m_eff)
            gt = -2.0 * ti.sqrt(5.0 / 6.0) * beta * ti.sqrt(kt * m_eff)
        fn_mag = kn * delta + gn * vn
        fn = -fn_mag * n
        ft = -kt * xi - gt * vt
        ft_norm = ft.norm()
        cap = mu * ti.abs(fn_mag)
        xi_new = xi
        if ft_norm > cap:
            if ft_norm > 0.0:
                ft = ft * (cap / ft_norm)
            if kt > 0.0:
                xi_new = -(ft + gt * vt) / kt
        return fn + ft, xi_new
