"""Small verification scenes shared by the solver tests (pure SI, no plant files)."""
from solver.scene import (Box, GasInlet, GasOutlet, GasProperties, Grid, Numerics, PatchLocation, Physics,
                          Scene, Vessel)


def box_scene(size, shape, periodic=(False, False, False), gravity=(0.0, 0.0, -9.80665), inlet_kg_s=None,
              outlet_Pa=None, gas=None, **kw):
    """A box vessel filling the grid; optional bottom inlet (whole face) and top pressure outlet."""
    lx, ly, lz = size
    grid = Grid(origin=(0.0, 0.0, 0.0), cell_size=(lx / shape[0], ly / shape[1], lz / shape[2]), shape=shape,
                periodic=periodic)
    inlets, outlets = (), ()
    if inlet_kg_s is not None:
        inlets = (GasInlet("bottom", PatchLocation(2, -1, (lx / 2, ly / 2, 0.0), "all"), inlet_kg_s, 293.15),)
    if outlet_Pa is not None:
        outlets = (GasOutlet("top", PatchLocation(2, 1, (lx / 2, ly / 2, lz), "all"), outlet_Pa),)
    return Scene(grid=grid, vessel=Vessel((Box((0.0, 0.0, 0.0), (lx, ly, lz)),)),
                 gas=gas or GasProperties(temperature_K=293.15), gas_inlets=inlets, outlets=outlets,
                 physics=kw.pop("physics", Physics(gravity=gravity)), numerics=kw.pop("numerics", Numerics()), **kw)
