"""Design numbers from time series: batch-means uncertainty and the pressure-drop frequency."""
import numpy as np
import pytest

from reactor_designer.design import batch_means_half_width, dominant_frequency_Hz


def _ar1(rng, n, phi, mean, sigma):
    """An AR(1) series x_k = mean + phi (x_{k-1} - mean) + e_k, started in its stationary state."""
    e = rng.normal(0.0, sigma, n)
    x = np.empty(n)
    x[0] = mean + e[0] / np.sqrt(1 - phi ** 2)
    for k in range(1, n):
        x[k] = mean + phi * (x[k - 1] - mean) + e[k]
    return x


def test_batch_means_interval_covers_the_true_mean():
    """A correlated series (AR(1), phi = 0.9: correlation time about 10 samples) of known mean:
    the 95 % batch-means interval covers the mean in 88 % to 99 % of 200 trials; the naive
    interval that ignores the correlation (s / sqrt(n)) covers it far less often."""
    rng = np.random.default_rng(12)
    mean, hits, naive = 950.0, 0, 0
    for _ in range(200):
        x = _ar1(rng, 4000, 0.9, mean, 20.0)
        hw = batch_means_half_width(x)
        hits += abs(x.mean() - mean) <= hw
        naive += abs(x.mean() - mean) <= 1.96 * x.std(ddof=1) / np.sqrt(len(x))
    assert 0.88 <= hits / 200 <= 0.99
    assert naive / 200 < 0.7


def test_batch_means_needs_two_batches():
    assert batch_means_half_width([1.0, 2.0, 3.0]) is None
    assert batch_means_half_width([1.0, np.nan, 2.0, 3.0, 4.0]) is not None


def test_dominant_frequency_of_a_noisy_drifting_sine():
    """A 2.3 Hz pressure oscillation with noise and a slow drift, sampled at 20 Hz for 10 s:
    the dominant frequency within a fifth of the 0.1 Hz bin."""
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 10.0, 0.05)
    x = 5000.0 + 40.0 * t + 150.0 * np.sin(2 * np.pi * 2.3 * t + 0.4) + rng.normal(0.0, 60.0, t.size)
    assert dominant_frequency_Hz(t, x) == pytest.approx(2.3, abs=0.02)
    assert dominant_frequency_Hz(t[:5], x[:5]) is None


def test_mser5_finds_the_end_of_a_start_up_transient():
    """A pressure drop settling as 800 + 400 exp(-t / 0.5 s) with noise, sampled at 100 Hz
    for 10 s: MSER-5 truncates between 1 and 3.5 s (the transient is under the noise, 20 Pa,
    from 1.5 s on); a series stationary from the start is hardly truncated (< 10 % of it)."""
    from reactor_designer.design_monitors import mser5_truncation, startup_check
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 10.0, 0.01)
    x = 800.0 + 400.0 * np.exp(-t / 0.5) + rng.normal(0.0, 20.0, t.size)
    k = mser5_truncation(x)
    assert 1.0 <= t[k] <= 3.5
    assert startup_check(t, x, 0.5)["inside_window"] and not startup_check(t, x, 4.0)["inside_window"]
    flat = 800.0 + rng.normal(0.0, 20.0, t.size)
    assert mser5_truncation(flat) < 0.1 * t.size


def _section_file(path, eps, uz, fluid, usz=None, theta=None):
    import h5py
    nx, ny = eps.shape
    usz = np.full(eps.shape, np.nan) if usz is None else usz
    theta = np.full(eps.shape, np.nan) if theta is None else theta
    with h5py.File(path, "w") as f:
        f["grid/origin"] = np.array([-0.5, -0.5, 0.0])
        f["grid/cell_size"] = np.array([1.0 / nx, 1.0 / ny, 0.1])
        f["grid/shape"] = np.array([nx, ny, 2])
        f["grid/fluid"] = np.repeat(fluid[:, :, None], 2, axis=2)
        f["fields/mean/eps_s"] = np.repeat(eps[:, :, None], 2, axis=2)
        u = np.zeros((nx, ny, 2, 3))
        u[..., 2] = uz[:, :, None]
        f["fields/mean/u_g"] = u
        us = np.zeros((nx, ny, 2, 3))
        us[..., 2] = usz[:, :, None]
        f["fields/mean/u_s"] = us
        f["fields/mean/granular_temperature"] = np.repeat(theta[:, :, None], 2, axis=2)
        f["fields/mean/n_samples"] = np.int64(10)


def test_cross_section_radial_profile_and_maldistribution(tmp_path):
    """A round section (40 x 40 cells inside r < 0.5 m) with solids fraction 0.1 + 0.3 (r/R)^2
    (a dense annulus, a lean core) and a gas velocity 2 (1 - (r/R)^2): the rings' solids
    fraction follows the law at their mid radius within the ring width's spread, the
    section mean is the area mean of the law (0.1 + 0.3/2 = 0.25) within 2 %, and the
    maldistribution factor equals the velocity's std/mean (analytic: 1/sqrt(3) for
    1 - (r/R)^2 over a disc) within 3 %."""
    import h5py
    from reactor_designer.design_sections import cross_sections
    n = 40
    c = -0.5 + (np.arange(n) + 0.5) / n
    X, Y = np.meshgrid(c, c, indexing="ij")
    r = np.hypot(X, Y)
    fluid = r < 0.5
    s = (r / 0.5) ** 2
    _section_file(tmp_path / "r.h5", np.where(fluid, 0.1 + 0.3 * s, 0.0), np.where(fluid, 2.0 * (1 - s), 0.0), fluid)
    with h5py.File(tmp_path / "r.h5", "r") as f:
        (sec,) = cross_sections(f, [0.05])
    assert sec["solids_fraction_mean"] == pytest.approx(0.25, rel=0.02)
    assert sec["gas_velocity_maldistribution"] == pytest.approx(1 / np.sqrt(3), rel=0.03)
    for ring in sec["radial_profile"]:
        half = 0.5 / 8
        lo, hi = 0.1 + 0.3 * ((ring["r_m"] - half) / 0.5) ** 2, 0.1 + 0.3 * ((ring["r_m"] + half) / 0.5) ** 2
        assert lo - 1e-9 <= ring["solids_fraction"] <= hi + 1e-9
    assert sum(ring["cells"] for ring in sec["radial_profile"]) == int(fluid.sum())


def test_lateral_profile_across_a_pseudo_2d_section(tmp_path):
    """A 12 x 3 slice (x the long axis): solids fraction 0.2 + 0.1 j across the depth, axial
    particle velocity a(x) = 0.3 cos(pi x / W) - 0.1 (up in the middle, down at the walls) plus 0.02 j,
    granular temperature 0.01 + 0.005 j. Each column of the lateral profile is the
    solids-fraction-weighted mean over its three cells (sum_j e_j q_j / sum_j e_j, worked out
    here by hand: weights 0.2, 0.3, 0.4 give a mean j of 1.1/0.9), the profile runs along x,
    and the drag comparison's centre and wall velocities are the weighted means of the
    central third of the columns and of the two wall columns."""
    import h5py
    from reactor_designer.design_sections import cross_sections
    from reactor_designer.drag_comparison import lateral_summary
    nx, ny = 12, 3
    x = -0.5 + (np.arange(nx) + 0.5) / nx
    j = np.arange(ny)
    eps = np.tile(0.2 + 0.1 * j, (nx, 1))
    a = 0.3 * np.cos(np.pi * x) - 0.1
    usz = a[:, None] + 0.02 * j[None, :]
    theta = np.tile(0.01 + 0.005 * j, (nx, 1))
    _section_file(tmp_path / "p.h5", eps, np.ones_like(eps), np.ones((nx, ny), bool), usz=usz, theta=theta)
    with h5py.File(tmp_path / "p.h5", "r") as f:
        (sec,) = cross_sections(f, [0.05])
    assert sec["lateral_axis"] == "x"
    prof = sec["lateral_profile"]
    jbar = (0.2 * 0 + 0.3 * 1 + 0.4 * 2) / 0.9
    assert [p["position_m"] for p in prof] == pytest.approx(list(x))
    assert [p["solids_vertical_velocity_m_s"] for p in prof] == pytest.approx(list(a + 0.02 * jbar), rel=1e-12)
    assert [p["granular_temperature_m2_s2"] for p in prof] == pytest.approx([0.01 + 0.005 * jbar] * nx, rel=1e-12)
    assert [p["solids_fraction"] for p in prof] == pytest.approx([0.3] * nx)
    lat = lateral_summary(prof)
    assert lat["centre"] == pytest.approx(np.mean(a[4:8]) + 0.02 * jbar, rel=1e-12)    # columns 4..7 of 12
    assert lat["wall"] == pytest.approx(0.5 * (a[0] + a[-1]) + 0.02 * jbar, rel=1e-12)
    assert lat["centre"] > 0 > lat["wall"]
    assert sec["granular_temperature_mean_m2_s2"] == pytest.approx(0.01 + 0.005 * jbar, rel=1e-12)


def test_cell_granular_temperature_is_a_third_of_the_velocity_variance():
    """Parcels of unequal volumes in three cells (one of them a single parcel): from the
    deposit's sums (sum V, sum V v, sum V v*v per component) the granular temperature equals a
    third of the volume-weighted variance of the velocities about the cell's mean, computed
    directly with numpy.average; 0 for the lone parcel and for an empty cell."""
    from reactor_designer.results import cell_granular_temperature
    rng = np.random.default_rng(4)
    cell = np.array([0] * 50 + [1] * 80 + [2])
    vol = rng.uniform(0.5, 2.0, cell.size)
    v = rng.normal([0.1, -0.2, 0.5], [0.3, 0.2, 0.6], (cell.size, 3))
    n = 4
    s_vol = np.bincount(cell, vol, n)
    s_vol_v = np.stack([np.bincount(cell, vol * v[:, a], n) for a in range(3)], axis=-1)
    s_vol_v2 = np.stack([np.bincount(cell, vol * v[:, a] ** 2, n) for a in range(3)], axis=-1)
    theta = cell_granular_temperature(s_vol, s_vol_v, s_vol_v2)
    for c in (0, 1):
        sel = cell == c
        mean = np.average(v[sel], axis=0, weights=vol[sel])
        direct = np.average(((v[sel] - mean) ** 2).sum(axis=1), weights=vol[sel]) / 3
        assert theta[c] == pytest.approx(direct, rel=1e-10)
    assert theta[2] == pytest.approx(0.0, abs=1e-12) and theta[3] == 0.0


def test_flue_gas_composition_half_width_by_batch_means():
    """400 rows of outflow whose O2 mole fraction scatters independently about 0.02 (sd
    0.002) under a varying total flow: the batch-means half-width of the window's composition
    is within a factor 2 of 1.96 sd / sqrt(n), covers the true 0.02, and a composition that
    does not change has a half-width of round-off."""
    from reactor_designer.design_reactor import composition_half_widths
    rng = np.random.default_rng(8)
    n = 400
    x_o2 = 0.02 + rng.normal(0.0, 0.002, n)
    total = 1.0 + 0.2 * rng.random(n)
    rows = np.stack([x_o2 * total, (1 - x_o2) * total], axis=1)
    hw = composition_half_widths(rows)
    assert 0.5 <= hw[0] / (1.96 * 0.002 / np.sqrt(n)) <= 2.0
    assert abs(rows[:, 0].sum() / rows.sum() - 0.02) <= hw[0]
    steady = np.stack([0.02 * total, 0.98 * total], axis=1)
    assert max(composition_half_widths(steady)) < 1e-15
