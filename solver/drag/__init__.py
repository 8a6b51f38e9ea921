"""Gas-solid drag laws as Taichi functions, selected at compile time, and a NumPy front end.

Convention (Model A, MFiX ``F_GS``): ``beta`` in kg m^-3 s^-1 is the interphase momentum
exchange coefficient; the drag on the solids per unit mixture volume is ``beta (u_g - u_s)``
and on one particle ``F_p = beta V_p / (1 - eps_g) (u_g - u_p)``. Drag only: the
``-V_p grad p`` force is separate. (Model B codes such as OpenFOAM's DPMFoam use
``beta / eps_g``.) ``slip`` is |u_g - u_p| (interstitial velocities).

Solver use (compile-time selection, no per-parcel branching on a model index)::

    from solver import drag
    f = drag.beta_func(scene.physics.drag.model)       # a ti.func

    @ti.kernel
    def couple(...):
        for p in parcels:
            beta = ti.static(f)(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity)

``beta_func(model)(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity)``: all
scalars, SI. It computes in the precision of ``eps_g`` (f32 or f64; every literal is typed
accordingly, so an f32 kernel stays f32 even with ``default_fp = f64``), or in ``dtype`` if
``beta_func(model, dtype=ti.f32)`` is asked for. ``rho_p`` and ``filter_size`` are ignored by
laws that do not need them (pass anything, e.g. 0.0; see ``needs_particle_density`` and
``needs_filter``). ``filter_size`` is the filter width of the filtered laws: the local cell
size (cube root of the cell volume) unless the plant sets another.

Kernel clamps (so beta is finite and >= 0 for any input): eps_g to [EPS_G_MIN = 0.01, 1],
slip >= 1e-12 m/s, Re >= 1e-20, sphericity to [0.01, 1]. At eps_g = 1 beta = 0; with
eps_s > 0 it is finite and positive.

Sphericity phi: every law is evaluated with the surface-volume diameter d = phi d_p in place
of d_p, in all its terms (Re, the Stokes factor 18 mu / d^2, the Ergun terms and the
terminal velocity of the filtered laws). For Ergun-type laws (``gidaspow``'s Ergun branch,
``gidaspow_blend``, ``of_ergun_wen_yu``, ``of_plessis_masliyah``) this is the standard
Ergun / Carman-Kozeny treatment of non-spherical packings; applying the same diameter to the
dilute branches (``wen_yu``, Gidaspow's Wen-Yu branch) keeps the published switch intact.
For the DNS-based (``bvk``, ``tpkkv``, ``tgs*``), ``syamlal_obrien``, ``schiller_naumann``
and the filtered laws it is an extrapolation (they were fitted for spheres), reasonable for
phi >~ 0.7; with phi = 1 (default) nothing changes.

Models (``MODELS``), each a ``ti.func`` documented in its module:

* ``classic``: ``schiller_naumann`` (single particle), ``wen_yu``, ``gidaspow``,
  ``gidaspow_blend``, ``syamlal_obrien`` (C1 = 0.8, D1 = 2.65);
* ``dns``: ``bvk``, ``tpkkv``, ``tgs`` (the paper's reading), ``tgs_mfix``, ``tgs_openfoam``;
* ``filtered`` (need ``rho_p`` and ``filter_size``): ``radl2014``, ``radl2014_cfdem``,
  ``sarkar2016``, ``gao2018``;
* ``openfoam``: ``of_ergun_wen_yu``, ``of_plessis_masliyah``.

Every law is checked against ``shared/refs/drag/vectors.csv`` (readings in its README).
Not implemented: ``gao2009_fcc`` (Gao et al. 2009, AIChE J. 55, 1680, the FCC cluster drag of
the regenerator study): its cluster-diameter closure must come from the original paper,
which we do not have; FCC plants default to ``gao2018`` (same group, Geldart A, filtered by
the cell size).
"""

import math
from typing import Callable

import numpy as np
import taichi as ti

from . import classic, dns, filtered, openfoam
from ._common import (D_MIN, EPS_G_MIN, G, MU_MIN, PHI_MIN, RE_MIN, RHO_MIN, SLIP_MIN,  # noqa: F401
                      VSTAR_MIN, VT_MIN, make_beta)

__all__ = ["MODELS", "REQUIRED_MODELS", "FILTERED_MODELS", "beta_func", "needs_filter",
           "needs_particle_density", "describe", "evaluate", "G", "EPS_G_MIN", "filter_size_m"]

_LAWS: dict[str, Callable] = {
    # required
    "wen_yu": classic.wen_yu,
    "gidaspow": classic.gidaspow,
    "syamlal_obrien": classic.syamlal_obrien,
    "bvk": dns.bvk,
    "tgs": dns.tgs,
    "tpkkv": dns.tpkkv,
    "radl2014": filtered.radl2014,
    "sarkar2016": filtered.sarkar2016,
    "gao2018": filtered.gao2018,
    "schiller_naumann": classic.schiller_naumann,
    # optional variants (other codes' readings)
    "gidaspow_blend": classic.gidaspow_blend,
    "tgs_mfix": dns.tgs_mfix,
    "tgs_openfoam": dns.tgs_openfoam,
    "radl2014_cfdem": filtered.radl2014_cfdem,
    "of_ergun_wen_yu": openfoam.of_ergun_wen_yu,
    "of_plessis_masliyah": openfoam.of_plessis_masliyah,
}

#: Every implemented drag law, by the name plant files use (``physics.drag.model``).
MODELS: tuple[str, ...] = tuple(_LAWS)
#: The laws the design study requires (the rest are other codes' readings, for comparison).
REQUIRED_MODELS: tuple[str, ...] = ("wen_yu", "gidaspow", "syamlal_obrien", "bvk", "tgs", "tpkkv",
                                     "radl2014", "sarkar2016", "gao2018", "schiller_naumann")
#: Laws that need a filter size and the particle density (sub-grid corrections).
FILTERED_MODELS: tuple[str, ...] = ("radl2014", "radl2014_cfdem", "sarkar2016", "gao2018")


def _check_model(model) -> str:
    if not isinstance(model, str) or model not in _LAWS:
        raise ValueError(f"model: {model!r} is not a known drag law; valid: {', '.join(MODELS)}")
    return model


def needs_filter(model: str) -> bool:
    """True if the law takes a filter size (the filtered, sub-grid laws)."""
    return _check_model(model) in FILTERED_MODELS


def needs_particle_density(model: str) -> bool:
    """True if the law uses rho_p (for the Stokes terminal velocity of the filtered laws)."""
    return _check_model(model) in FILTERED_MODELS


def describe(model: str) -> str:
    """The law's docstring: paper, formula, Re convention, validity and reading."""
    return (_LAWS[_check_model(model)].__doc__ or "").strip()


_FUNCS: dict = {}


def beta_func(model: str, dtype=None):
    """The ``ti.func`` computing beta for ``model``, for use inside the solver's kernels.

    Signature: ``f(eps_g, slip, d_p, rho_g, mu_g, rho_p, filter_size, sphericity) -> beta``,
    scalars in SI, Model A (see module docstring). Call it as ``ti.static(f)(...)`` or
    directly. ``dtype`` (``ti.f32`` / ``ti.f64``) forces the arithmetic precision; by default
    it follows the type of ``eps_g``. The same object is returned for the same arguments.
    """
    _check_model(model)
    key_dt = None
    if dtype is not None:
        key_dt = _ti_real(dtype)
    key = (model, None if key_dt is None else str(key_dt))
    if key not in _FUNCS:
        _FUNCS[key] = make_beta(_LAWS[model], key_dt)
    return _FUNCS[key]


# --------------------------------------------------------------------------- evaluate
def _ti_real(dtype):
    """ti.f32 / ti.f64 for a NumPy or Taichi float type (or its name); ValueError otherwise."""
    for real in (ti.f32, ti.f64):
        try:
            if dtype is real or dtype == real:
                return real
        except Exception:  # comparing a DataType with an unrelated object
            pass
    try:
        npd = np.dtype(dtype)
    except Exception:
        npd = None
    if npd == np.float32:
        return ti.f32
    if npd == np.float64:
        return ti.f64
    raise ValueError(f"dtype: {dtype!r} is not supported; valid: numpy.float32 or numpy.float64 "
                     f"(or ti.f32 / ti.f64)")


_KERNELS: dict = {}


def _kernel(model: str, real):
    key = (model, str(real))
    k = _KERNELS.get(key)
    if k is None:
        f = beta_func(model)
        arr2 = ti.types.ndarray(dtype=real, ndim=2)
        arr1 = ti.types.ndarray(dtype=real, ndim=1)

        @ti.kernel
        def k(inp: arr2, out: arr1):
            for i in range(out.shape[0]):
                out[i] = f(inp[0, i], inp[1, i], inp[2, i], inp[3, i], inp[4, i], inp[5, i],
                           inp[6, i], inp[7, i])

        _KERNELS[key] = k
    return k


def _ensure_taichi() -> None:
    if ti.lang.impl.get_runtime().prog is None:
        from .. import runtime
        runtime.init("cpu")


def _as_float_array(name: str, value) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: {value!r} is not a number or an array of numbers") from None
    return a


def _check(name: str, a: np.ndarray, ok: np.ndarray, unit: str, valid: str) -> None:
    bad = ~ok
    if np.any(bad):
        first = a[bad].flat[0] if a.ndim else a.item()
        count = int(np.count_nonzero(bad))
        where = "" if a.ndim == 0 else f" ({count} of {a.size} values bad, first shown)"
        raise ValueError(f"{name}: {float(first)!r} {unit} is outside the valid range{where}; valid: {valid}")


def evaluate(model: str, eps_g, slip, d_p, rho_g, mu_g, rho_p=None, filter_size=None,
             sphericity=1.0, dtype=np.float64) -> np.ndarray:
    """beta (kg m^-3 s^-1, Model A) of ``model`` for NumPy inputs, broadcast together.

    Computed by a small Taichi kernel that calls the same ``ti.func`` the solver uses
    (``beta_func(model)``), in ``dtype`` (float64 or float32) arithmetic; one kernel is
    compiled per (model, dtype) and cached. Returns an array of the broadcast shape and of
    ``dtype`` (0-d for scalar inputs).

    Inputs: eps_g in (0, 1]; slip = |u_g - u_p| >= 0 (m/s); d_p > 0 (m); rho_g > 0 (kg/m^3);
    mu_g > 0 (Pa s); rho_p > 0 (kg/m^3), required by the filtered laws; filter_size > 0 (m),
    required by the filtered laws (normally the local cell size); sphericity in (0, 1].
    Anything else raises ``ValueError`` naming the argument, the bad value and the valid
    range. Taichi is initialised on the CPU (f64) if nobody has initialised it.
    """
    model = _check_model(model)
    real = _ti_real(dtype)
    np_dt = np.float32 if real == ti.f32 else np.float64
    needs = needs_filter(model)
    if needs and rho_p is None:
        raise ValueError(f"rho_p: None, but model {model!r} needs the particle density rho_p "
                         f"(kg/m^3, > 0) for its Stokes terminal velocity")
    if needs and filter_size is None:
        raise ValueError(f"filter_size: None, but model {model!r} needs the filter size "
                         f"(m, > 0; normally the local cell size)")

    e = _as_float_array("eps_g", eps_g)
    s = _as_float_array("slip", slip)
    d = _as_float_array("d_p", d_p)
    rg = _as_float_array("rho_g", rho_g)
    mu = _as_float_array("mu_g", mu_g)
    ph = _as_float_array("sphericity", sphericity)
    _check("eps_g", e, (e > 0) & (e <= 1), "", "0 < eps_g <= 1 (gas volume fraction)")
    _check("slip", s, np.isfinite(s) & (s >= 0), "m/s", "finite slip |u_g - u_p| >= 0")
    _check("d_p", d, np.isfinite(d) & (d > 0), "m", "finite particle diameter d_p > 0")
    _check("rho_g", rg, np.isfinite(rg) & (rg > 0), "kg/m^3", "finite gas density rho_g > 0")
    _check("mu_g", mu, np.isfinite(mu) & (mu > 0), "Pa s", "finite gas viscosity mu_g > 0")
    _check("sphericity", ph, (ph > 0) & (ph <= 1), "", "0 < sphericity <= 1")
    if rho_p is None:
        rp = np.zeros(())
    else:
        rp = _as_float_array("rho_p", rho_p)
        _check("rho_p", rp, np.isfinite(rp) & (rp > 0), "kg/m^3", "finite particle density rho_p > 0")
    if filter_size is None:
        fs = np.ones(())
    else:
        fs = _as_float_array("filter_size", filter_size)
        _check("filter_size", fs, np.isfinite(fs) & (fs > 0), "m", "finite filter size > 0")

    try:
        parts = np.broadcast_arrays(e, s, d, rg, mu, rp, fs, ph)
    except ValueError:
        shapes = {n: a.shape for n, a in zip(("eps_g", "slip", "d_p", "rho_g", "mu_g", "rho_p",
                                              "filter_size", "sphericity"), (e, s, d, rg, mu, rp, fs, ph))}
        raise ValueError(f"inputs: shapes {shapes} do not broadcast together") from None
    shape = parts[0].shape
    n = int(math.prod(shape))
    out = np.empty(n, dtype=np_dt)
    if n:
        inp = np.ascontiguousarray(np.stack([p.reshape(-1) for p in parts]), dtype=np_dt)
        _ensure_taichi()
        _kernel(model, real)(inp, out)
    return out.reshape(shape)


def filter_size_m(params: dict, cell_volume_m3: float) -> float:
    """The filter width of the filtered (sub-grid) laws, m: the drag's ``filter_size``
    parameter, by default the cell size (the cube root of a gas cell's volume)."""
    return float(params.get("filter_size", params.get("filter_size_m", cell_volume_m3 ** (1.0 / 3.0))))
