"""Pictures and ParaView files of a run: ``DIR/plots/*.png`` and ``DIR/vtk/``.

* ``plots/axial_profile.png``: bulk density (and gas and solids temperatures) against height;
* ``plots/pressure_drop.png``: the pressure-drop time series, the averaging window marked,
  and its spectrum (periodogram of the window, the dominant frequency marked);
* ``plots/vortex_profiles.png`` (a vortex unit): azimuthal and radial particle velocity near
  the bottom plate against the relative position between slots, at r = 37 and 39 mm, beside
  the ring-averaged solids fraction against radius;
* ``plots/solids_fraction_slice.png``: a vertical slice through the axis of the
  time-averaged solids fraction (pyvista, off-screen);
* ``plots/parcels.png``: the last parcel snapshot, coloured by temperature with heat, else
  by speed (pyvista, off-screen);
* ``vtk/mean_fields.vti``: the time-averaged fields (solids fraction, gas and solids
  velocity, gas-cell mask) as cell data on the grid; ``vtk/parcels_last.vtp``: the last
  snapshot's parcels (diameter, velocity, temperature).

Everything renders without a display (matplotlib's Agg, pyvista off-screen).
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

__all__ = ["read_fields", "write_plots", "write_renderings", "write_vtk", "write_pictures"]


def _atomic_png(fig_or_plotter, path: Path, pyvista_plotter: bool = False):
    tmp = path.with_name(path.stem + ".tmp.png")
    if pyvista_plotter:
        fig_or_plotter.screenshot(str(tmp))
        fig_or_plotter.close()
    else:
        fig_or_plotter.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def write_plots(summary: dict, results_path, out_dir) -> list[Path]:
    """The matplotlib figures (axial profile, pressure drop and its spectrum)."""
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    from .design import periodogram
    from .results import open_results, read_series
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    prof = summary.get("axial_profile") or []
    if prof:
        z = [p["z_m"] for p in prof]
        fig, ax = plt.subplots(1, 2 if "gas_temperature_K" in prof[0] else 1, figsize=(9, 5), squeeze=False)
        ax[0][0].plot([p["bulk_density_kg_m3"] for p in prof], z, "o-")
        ax[0][0].set_xlabel("bulk density [kg/m^3]")
        ax[0][0].set_ylabel("height z [m]")
        if summary.get("bed_height_m") is not None:
            ax[0][0].axhline(summary["bed_height_m"], ls="--", c="grey", label="bed level")
            ax[0][0].legend()
        if "gas_temperature_K" in prof[0]:
            for key, lab in (("gas_temperature_K", "gas"), ("solids_temperature_K", "solids")):
                ax[0][1].plot([np.nan if p[key] is None else p[key] for p in prof], z, label=lab)
            ax[0][1].set_xlabel("temperature [K]")
            ax[0][1].legend()
        fig.suptitle(f"{summary.get('plant')}: time-averaged axial profile")
        fig.tight_layout()
        _atomic_png(fig, out / "axial_profile.png")
        plt.close(fig)
        written.append(out / "axial_profile.png")
    with open_results(results_path) as f:
        s = read_series(f)
    t, dp = s["time_s"], s["pressure_drop_Pa"]
    if len(t) > 1:
        t0, t1 = summary["averaging_window_s"]
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7))
        a1.plot(t, dp)
        a1.axvspan(t0, t1, color="C1", alpha=0.15, label="averaging window")
        a1.set_xlabel("time [s]")
        a1.set_ylabel("pressure drop [Pa]")
        a1.legend()
        win = t > t0
        ps = periodogram(t[win], dp[win])
        if ps is not None:
            freq, spec = ps
            a2.semilogy(freq[1:], np.maximum(spec[1:], 1e-300))
            fdom = summary.get("pressure_drop_dominant_frequency_Hz")
            if fdom:
                a2.axvline(fdom, ls="--", c="C3", label=f"dominant {fdom:.3g} Hz")
                a2.legend()
        a2.set_xlabel("frequency [Hz]")
        a2.set_ylabel("power [Pa^2, arbitrary scale]")
        fig.tight_layout()
        _atomic_png(fig, out / "pressure_drop.png")
        plt.close(fig)
        written.append(out / "pressure_drop.png")
    vx = summary.get("vortex") or {}
    if vx.get("profiles"):
        written.append(_vortex_plot(plt, summary, vx, out / "vortex_profiles.png"))
    return written


def _vortex_plot(plt, summary, vx, path):
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 4.2))
    for r in sorted({p["r_m"] for p in vx["profiles"]}):
        rows = [p for p in vx["profiles"] if p["r_m"] == r]
        x = [p["relative_azimuthal_position"] for p in rows]
        nan = float("nan")
        a1.plot(x, [nan if p["azimuthal_velocity_m_s"] is None else p["azimuthal_velocity_m_s"] for p in rows],
                "o-", label=f"r = {r * 1e3:.0f} mm")
        a2.plot(x, [nan if p["radial_velocity_m_s"] is None else p["radial_velocity_m_s"] for p in rows],
                "o-", label=f"r = {r * 1e3:.0f} mm")
    for a, lab in ((a1, "azimuthal"), (a2, "radial")):
        a.set_xlabel("relative azimuthal position between slots [-]")
        a.set_ylabel(f"{lab} particle velocity near the bottom plate [m/s]")
        a.legend()
    rp = vx.get("radial_profile") or []
    a3.plot([p["r_m"] * 1e3 for p in rp], [p["solids_fraction"] for p in rp], "-")
    if vx.get("bed_thickness_m") is not None and rp:
        a3.axvline((rp[-1]["r_m"] + 0.25e-3 - vx["bed_thickness_m"]) * 1e3, ls="--", c="grey",
                   label=f"bed {vx['bed_thickness_m'] * 1e3:.1f} mm")
        a3.legend()
    a3.set_xlabel("radius [mm]")
    a3.set_ylabel("solids fraction (ring, window mean) [-]")
    fig.suptitle(f"{summary.get('plant')}: the rotating bed")
    fig.tight_layout()
    _atomic_png(fig, path)
    plt.close(fig)
    return path


def _image_data(f):
    import pyvista as pv
    shape = f["grid/shape"][...]
    g = pv.ImageData(dimensions=tuple(int(n) + 1 for n in shape), spacing=tuple(f["grid/cell_size"][...]),
                     origin=tuple(f["grid/origin"][...]))
    fluid = f["grid/fluid"][...].astype(bool)
    g.cell_data["fluid"] = fluid.ravel(order="F").astype(np.uint8)
    eps = f["fields/mean/eps_s"][...]
    g.cell_data["solids_fraction"] = np.where(fluid, eps, np.nan).ravel(order="F")
    for name in ("u_g", "u_s"):
        v = f[f"fields/mean/{name}"][...]
        g.cell_data["gas_velocity_m_s" if name == "u_g" else "solids_velocity_m_s"] = v.reshape(-1, 3, order="F")
    if "fields/mean/granular_temperature" in f:        # results of an earlier version have none
        g.cell_data["granular_temperature_m2_s2"] = f["fields/mean/granular_temperature"][...].ravel(order="F")
    return g


def _last_snapshot(f):
    n = len(f["parcels/time_s"])
    if n == 0:
        return None
    off = f["parcels/offset"][...]
    a, b = int(off[n - 1]), int(off[n])
    snap = {k: f[f"parcels/{k}"][a:b] for k in ("x", "v", "d") if f"parcels/{k}" in f}
    if "parcels/T" in f:
        snap["T"] = f["parcels/T"][a:b]
    snap["time_s"] = float(f["parcels/time_s"][n - 1])
    return snap


def read_fields(results_path):
    """(the mean fields as a pyvista ImageData, the last parcel snapshot or None)."""
    from .results import open_results
    with open_results(results_path) as f:
        return _image_data(f), _last_snapshot(f)


def write_vtk(fields, out_dir) -> list[Path]:
    """``mean_fields.vti`` and ``parcels_last.vtp`` for ParaView (``fields``: read_fields)."""
    import pyvista as pv
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    g, snap = fields
    tmp = out / "mean_fields.tmp.vti"
    g.save(str(tmp))
    os.replace(tmp, out / "mean_fields.vti")
    written.append(out / "mean_fields.vti")
    if snap is not None and len(snap["d"]):
        cloud = pv.PolyData(np.asarray(snap["x"], dtype=float))
        cloud.point_data["diameter_m"] = snap["d"]
        cloud.point_data["velocity_m_s"] = snap["v"]
        if "T" in snap:
            cloud.point_data["temperature_K"] = snap["T"]
        tmp = out / "parcels_last.tmp.vtp"
        cloud.save(str(tmp))
        os.replace(tmp, out / "parcels_last.vtp")
        written.append(out / "parcels_last.vtp")
    return written


def write_renderings(fields, out_dir) -> list[Path]:
    """The two pyvista off-screen pictures (slice of the mean solids fraction, parcels;
    ``fields``: read_fields)."""
    import vtk
    vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)   # no "bad X server" without a display
    import pyvista as pv
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    g, snap = fields
    if np.isfinite(g.cell_data["solids_fraction"]).any():
        pl = pv.Plotter(off_screen=True, window_size=(700, 900))
        sl = g.slice(normal="y", origin=g.center)
        pl.add_mesh(sl, scalars="solids_fraction", cmap="viridis", nan_opacity=0.0,
                    scalar_bar_args={"title": "time-averaged solids fraction [-]"})
        pl.view_xz()
        _atomic_png(pl, out / "solids_fraction_slice.png", pyvista_plotter=True)
        written.append(out / "solids_fraction_slice.png")
    if snap is not None and len(snap["d"]):
        cloud = pv.PolyData(np.asarray(snap["x"], dtype=float))
        if "T" in snap:
            cloud.point_data["temperature [K]"] = snap["T"]
            name = "temperature [K]"
        else:
            cloud.point_data["speed [m/s]"] = np.linalg.norm(snap["v"], axis=1)
            name = "speed [m/s]"
        pl = pv.Plotter(off_screen=True, window_size=(700, 900))
        pl.add_mesh(g.outline(), color="black")
        pl.add_mesh(cloud, scalars=name, point_size=4, render_points_as_spheres=False,
                    scalar_bar_args={"title": f"parcels at t = {snap['time_s']:.3g} s, {name}"})
        pl.view_xz()
        _atomic_png(pl, out / "parcels.png", pyvista_plotter=True)
        written.append(out / "parcels.png")
    return written


def write_pictures(summary: dict, run_dir, warn=None) -> list[Path]:
    """Plots, renderings and VTK files of a run folder; a failure here costs a warning, never
    the summary (returns what was written)."""
    run_dir = Path(run_dir)
    res = run_dir / "results.h5"

    def attempt(what, fn):
        try:
            return fn()
        except Exception as exc:       # pictures are a convenience: the numbers are already written
            if warn is not None:
                warn(f"warning: {what} not written ({exc.__class__.__name__}: {str(exc).splitlines()[0] if str(exc) else ''})")
            return None
    written = attempt("plots", lambda: write_plots(summary, res, run_dir / "plots")) or []
    fields = attempt("renderings and vtk", lambda: read_fields(res))    # the file read once for both
    if fields is not None:
        written += attempt("renderings", lambda: write_renderings(fields, run_dir / "plots")) or []
        written += attempt("vtk", lambda: write_vtk(fields, run_dir / "vtk")) or []
    return written
