"""Flux planes count the solids mass through a plane, independent of the time step.

The duct is the solids-flow tests' box (one compiled kernel set): sand fed from the side
at 1 kg/s falls through a horizontal plane onto a packed bed drained by level control.
"""
import os
from dataclasses import replace

import numpy as np
import pytest

import solver.runtime

from solver.model import Model
from solver.scene import FluxPlane, PatchLocation, SceneError, SolidsOutlet
from test_solids_flow import LX, LY, _restart_taichi, flow_scene, side_feed

FEED_KG_S = 1.0
DTS = (2e-3, 5e-3)
STOP_S = 1.5
N_PARCELS = 1000      # 10 g parcels: the 1.5 kg fed is 150 of them


def _duct_run(dt):
    draw = SolidsOutlet("drain", PatchLocation(2, -1, (LX / 2, LY / 2, 0.0), "all"), mode="level_control")
    sc = flow_scene(0.02, 300e-6, solids_inlets=(side_feed(FEED_KG_S, ((0.0, FEED_KG_S), (STOP_S, 0.0)), "steps"),),
                    solids_outlets=(draw,))
    sc = replace(sc, flux_planes=(FluxPlane("mid", 2, 0.4), FluxPlane("above_feed", 2, 0.75)),
                 numerics=replace(sc.numerics, n_parcels=N_PARCELS))
    m = Model(sc)
    m.initialize()
    while m.time_s < STOP_S + 0.5 - 1e-12:
        m.step(dt)
    up, down = m.flux_planes.totals_kg()
    return {"fed_kg": m.solids_in_kg, "up": up, "down": down, "m_parcel": m.initial_parcel_mass_kg}


@pytest.fixture(scope="module")
def duct():
    solver.runtime.init("cpu", threads=int(os.environ.get("REACTOR_DESIGNER_THREADS", "2")))
    out = {dt: _duct_run(dt) for dt in DTS}
    _restart_taichi()       # the next test's fields take the ids they have alone (cached kernels)
    return out


@pytest.mark.parametrize("dt", DTS)
def test_flux_plane_reports_the_known_solids_mass_flow(duct, dt):
    """Sand fed at 1 kg/s for 1.5 s falls through the plane at z = 0.4 m onto the bed: the
    plane's net downward mass over the run, per second of feed, is the 1 kg/s fed within
    1 %, at dt = 2 ms and at 5 ms (all of the feed has crossed 0.5 s after it stops: the fall
    takes 0.3 s); and no parcel crosses the plane above the feed port."""
    r = duct[dt]
    net_down = r["down"][0] - r["up"][0]
    assert net_down / STOP_S == pytest.approx(FEED_KG_S, rel=0.01)
    assert net_down == pytest.approx(r["fed_kg"], abs=0.5 * r["m_parcel"])
    assert r["up"][1] == 0.0 and r["down"][1] == 0.0


def test_flux_plane_totals_are_independent_of_the_time_step(duct):
    """The same feed at two time steps four times apart: the same net mass through the plane
    (each parcel counted once per crossing, not per step)."""
    a, b = duct[DTS[0]], duct[DTS[1]]
    assert a["down"][0] - a["up"][0] == pytest.approx(b["down"][0] - b["up"][0], abs=a["m_parcel"] * 1.01)


def test_flux_plane_outside_the_grid_is_refused():
    sc = flow_scene(0.02, 300e-6)
    with pytest.raises(SceneError, match="monitors.flux_planes.high.at"):
        replace(sc, flux_planes=(FluxPlane("high", 2, 2.0),))


MONITORED = """
name: demo_monitored
kind: bubbling_bed
extends: demo
description: the demo with one more monitor
monitors:
  probes:
    - {extra}
"""


@pytest.mark.parametrize("probe, fragment", [
    ("{name: high, kind: point, at: [0 m, 0 m, 2 m], quantities: [pressure]}", "monitors.probes.high.at"),
    ("{name: hot, kind: point, at: [0 m, 0 m, 0.1 m], quantities: [gas_temperature]}", "heat_transfer"),
    ("{name: flat, kind: plane, at: [0 m, 0 m, 0.1 m], quantities: [pressure]}", "monitors.probes"),
    ("{name: odd, kind: point, at: [0 m, 0 m, 0.1 m], quantities: [colour]}", "monitors.probes"),
    ("{name: above, kind: volume, lower: [-0.05 m, -0.05 m, 0.5 m], upper: [0.05 m, 0.05 m, 0.6 m], "
     "quantities: [pressure]}", "monitors.probes.above.lower"),
])
def test_a_bad_monitor_is_refused_naming_its_field(tmp_path, probe, fragment):
    from reactor_designer import load_plant
    from reactor_designer.templates import PlantError
    p = tmp_path / "plant.yaml"
    p.write_text(MONITORED.format(extra=probe))
    with pytest.raises(PlantError) as exc:
        load_plant(str(p))
    assert fragment in "\n".join(str(x) for x in exc.value.problems)


def test_a_box_probe_larger_than_the_vessel_is_accepted(tmp_path):
    from reactor_designer import load_plant
    p = tmp_path / "plant.yaml"
    p.write_text(MONITORED.format(extra="{name: all, kind: volume, lower: [-1 m, -1 m, -1 m], upper: [1 m, 1 m, 1 m], "
                                        "quantities: [solids_fraction]}"))
    assert [pr.name for pr in load_plant(str(p)).monitors.probes][-1] == "all"
