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


def air():
    from reactor_designer import properties
    return properties.mole_to_mass({"N2": 0.79, "O2": 0.21})


def thermal_gas(T_K, mass_fractions=None, pressure_Pa=101325.0):
    """GasProperties with Cantera tables (for the heat_transfer and species effects)."""
    from reactor_designer import properties
    Y = mass_fractions or air()
    return GasProperties(molar_mass_kg_mol=properties.molar_mass(Y), viscosity_Pa_s=properties.viscosity(Y, T_K),
                         temperature_K=T_K, pressure_Pa=pressure_Pa, mass_fractions=Y,
                         tables=properties.gas_tables(air(), pressure_Pa))


def column_scene(nz, h, inlets, gas, materials=(), initial_beds=(), effects=("heat_transfer",),
                 gravity=(0.0, 0.0, 0.0), numerics=None, width_cells=2):
    """A vertical column of ``nz`` cubic cells of size ``h``, periodic across (no side walls),
    with bottom inlets ``[(name, kg/s, T, mass fractions)]`` over the whole bottom and a top
    pressure outlet at 1 atm."""
    from solver.scene import Box, GasInlet, GasOutlet, Grid, PatchLocation, Physics, Scene, Vessel
    w = width_cells * h
    L = nz * h
    grid = Grid(origin=(0.0, 0.0, 0.0), cell_size=(h, h, h), shape=(width_cells, width_cells, nz),
                periodic=(True, True, False))
    gin = tuple(GasInlet(n, PatchLocation(2, -1, (w / 2, w / 2, 0.0)), m, T, Y) for n, m, T, Y in inlets)
    return Scene(grid=grid, vessel=Vessel((Box((0.0, 0.0, 0.0), (w, w, L)),)), gas=gas, gas_inlets=gin,
                 outlets=(GasOutlet("top", PatchLocation(2, 1, (w / 2, w / 2, L)), 101325.0),),
                 materials=materials, initial_beds=initial_beds,
                 physics=Physics(effects=tuple(effects), gravity=gravity), numerics=numerics or Numerics())


def run(model, t_end, on_step=None):
    """Step a model to ``t_end`` at its stable time step (from ``dt_initial_s``), each step
    finite; ``on_step(model, report)`` after each."""
    dt = model.scene.numerics.dt_initial_s
    while model.time_s < t_end - 1e-12:
        r = model.step(min(dt, t_end - model.time_s))
        assert r.finite
        if on_step:
            on_step(model, r)
        dt = model.stable_dt(r)
    return model


def model_in_two_blocks(scene):
    """A Model of ``scene`` whose scatters run in two blocks of the slab partition on any
    thread count (``REACTOR_DESIGNER_SCATTER_BLOCKS=2`` while it is built), so that the plain
    adds of a block pass and the one-thread pass of the parcels past a block both run."""
    import os

    from solver.model import Model
    old = os.environ.get("REACTOR_DESIGNER_SCATTER_BLOCKS")
    os.environ["REACTOR_DESIGNER_SCATTER_BLOCKS"] = "2"
    try:
        return Model(scene)
    finally:
        if old is None:
            del os.environ["REACTOR_DESIGNER_SCATTER_BLOCKS"]
        else:
            os.environ["REACTOR_DESIGNER_SCATTER_BLOCKS"] = old
