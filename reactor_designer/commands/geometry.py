"""``reactor-designer geometry``: the solver's view of a plant's vessel, to check by eye."""
from pathlib import Path
from typing import List, Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import SET_HELP, fail

    @app.command("geometry")
    def geometry_cmd(
        plant: str = typer.Argument(..., help="A plant name (see `list`) or a path to a plant file."),
        out: Path = typer.Option(Path("."), "--out", help="Folder for mask_xz.png and mask_yz.png."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
    ) -> None:
        """Grid, vessel mask and boundary patches as the solver sees them (volumes, areas, PNG slices)."""
        from solver.grid import INLET, build_geometry, plot_mask_slice
        from solver.scene import SceneError

        from .. import load_plant
        from ..build import build_scene
        from ..templates import PlantError, parse_set
        try:
            p = load_plant(plant, parse_set(set_ or []))
            scene = build_scene(p)
            geo = build_geometry(scene)
        except (PlantError, SceneError) as exc:
            fail(exc)
        g = scene.grid
        typer.echo(f"grid {g.shape[0]} x {g.shape[1]} x {g.shape[2]} cells of "
                   f"{' x '.join(f'{h * 1e3:g}' for h in g.cell_size)} mm, {int(geo.fluid.sum())} gas cells")
        analytic = scene.vessel.volume()
        typer.echo(f"vessel volume {geo.fluid_volume_m3:.6g} m3 on the grid, {analytic:.6g} m3 analytic "
                   f"({100 * (geo.fluid_volume_m3 / analytic - 1):+.2f} %)")
        for patch in geo.patches:
            kind = "inlet" if patch.kind == INLET else "outlet"
            typer.echo(f"{kind} {patch.name}: {patch.n_faces} faces, {patch.area_m2:.6g} m2")
        out.mkdir(parents=True, exist_ok=True)
        for axis, name in ((1, "mask_xz.png"), (0, "mask_yz.png")):
            plot_mask_slice(geo, axis=axis, path=out / name)
            typer.echo(f"wrote {out / name}")
