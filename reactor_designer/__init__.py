"""reactor-designer: design numbers for gas-solid fluidized-bed reactors.

Entry points: ``load_plant(name_or_path, overrides={})`` (a validated plant, SI values) and
``build_scene(plant)`` (the solver's ``Scene``); ``run(plant, out_dir, end_time_s=None)``
comes with the run command.
"""
__version__ = "0.1.0"

from .templates import PlantError, Problem, list_plants, load_plant, plant_from_dict  # noqa: E402

__all__ = ["__version__", "PlantError", "Problem", "load_plant", "plant_from_dict", "list_plants", "build_scene", "run"]


def build_scene(plant):
    """The solver Scene of a validated plant (see ``reactor_designer.build``)."""
    from .build import build_scene as _build
    return _build(plant)


def run(plant, out_dir, end_time_s=None, **kwargs):
    """Run a plant (a name, a path or a loaded plant) into ``out_dir``; returns the summary dict.

    Keywords as ``reactor-designer run`` (``overrides``, ``seed``, ``replicates``, ``init_from``,
    ``arch``, ``threads``, ``resume``, ``progress``); see ``reactor_designer.runner.run_plant``.
    """
    from .runner import run_plant
    return run_plant(plant, out_dir, end_time_s, **kwargs)
