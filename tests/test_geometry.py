"""Every plant's vessel on the solver's grid: mask volume and inlet areas against the plant's geometry."""
import math

import pytest

from reactor_designer import load_plant
from reactor_designer.build import build_scene
from reactor_designer.templates import list_plants
from solver.grid import build_geometry, plot_mask_slice

PLANTS = [p["name"] for p in list_plants() if not p.get("template")]


@pytest.fixture(scope="module", params=PLANTS)
def built(request):
    plant = load_plant(request.param)
    scene = build_scene(plant)
    return plant, scene, build_geometry(scene)


def _round_section_cells(scene) -> float:
    """Cells across the narrowest round (cylinder or cone) section; inf without one."""
    h = min(scene.grid.cell_size[:2])
    d = [2 * min(getattr(sec, "radius", math.inf), getattr(sec, "r_bottom", math.inf), getattr(sec, "r_top", math.inf))
         for sec in scene.vessel.sections]
    return min(d) / h


def test_plant_vessel_volume_on_grid(built):
    """The stair-step mask holds the analytic vessel volume within 2 % at the plant's cell size,
    within 5 % where a round section is under 10 cells across (the FCC regenerator's 2-core
    default, 7 cells across its 2.9 m bed; 0.13 % at its documented 0.1 m cells)."""
    plant, scene, geo = built
    rel = 0.02 if _round_section_cells(scene) >= 10 else 0.05
    assert geo.fluid_volume_m3 == pytest.approx(scene.vessel.volume(), rel=rel)


def test_plant_inlet_areas_on_grid(built):
    """Inlets at least two cells across cover their declared area (within the stair-step error)."""
    plant, scene, geo = built
    h = scene.grid.cell_size
    for inlet in plant.gas_inlets:
        loc = inlet.location
        patches = [p for p in geo.patches if p.name == inlet.name or p.name.startswith(inlet.name + "_")]
        assert patches, inlet.name
        if loc.at in ("bottom", "top") and loc.port_area is None:
            declared = plant.vessel.area_at(plant.vessel.z_bottom if loc.at == "bottom" else plant.vessel.z_top)
        else:
            declared = loc.port_area * loc.count
        size = math.sqrt(declared / max(1, loc.count))
        area = sum(p.area_m2 for p in patches)
        if size >= 2 * max(h):
            # a disc of a few cells on a stair-step grid: the face count rounds by about a cell's rim
            rim = 2.5 * max(h) / size
            assert area == pytest.approx(declared, rel=max(0.05, rim))
        else:
            # narrower than a cell (the vortex slots): the whole mass flow still enters
            assert area > 0
        m_dot = sum(p.spec.mass_flow_kg_s for p in patches)
        assert m_dot > 0


def test_plant_mask_renders(built, tmp_path):
    plant, scene, geo = built
    plot_mask_slice(geo, axis=1, path=tmp_path / "mask.png")
    assert (tmp_path / "mask.png").stat().st_size > 1000
