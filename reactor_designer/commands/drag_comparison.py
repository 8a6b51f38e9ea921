"""``reactor-designer drag-comparison`` (reactor_designer/drag_comparison.py): the same plant
under each drag law, with a superficial-velocity sweep."""
from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import List, Optional

import typer

__all__ = ["register"]


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [x.strip() for x in text.split(",") if x.strip()]


def register(app):
    from ..cli import SET_HELP, fail, overrides_or_fail, quantities_or_fail

    @app.command("drag-comparison")
    def drag_comparison_cmd(
        plant: str = typer.Argument(..., help="A plant name (see `list`) or a path to a plant file."),
        out: Path = typer.Option(..., "--out", help="Output folder; rerun with the same folder to resume."),
        models: Optional[str] = typer.Option(None, "--models", help="Drag laws, comma-separated (default: every "
                                                                    "law of the library)."),
        sweep: Optional[str] = typer.Option(None, "--sweep", help="Superficial velocities of the sweep, with units "
                                                                  "(default \"0.5 m/s,0.7 m/s,0.9 m/s,1.2 m/s\"); "
                                                                  "\"none\" for no sweep."),
        sweep_models: Optional[str] = typer.Option(None, "--sweep-models", help="Drag laws of the sweep (default: "
                                                                                "those of --models)."),
        end_time: Optional[str] = typer.Option(None, "--end-time", help="Each run's end time (\"3 s\"); averaged "
                                                                        "from a third of it on unless --set "
                                                                        "numerics.averaging_start is given."),
        inlet: Optional[str] = typer.Option(None, "--inlet", help="The gas inlet whose velocity the sweep varies "
                                                                  "(default: the one given by superficial_velocity)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
        workers: Optional[int] = typer.Option(None, "--workers", help="Runs at once (default: one per core)."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress."),
    ) -> None:
        """Each drag law on the plant: DIR/comparison.csv, comparison.xlsx, profiles.csv, sweep.csv, plots."""
        from ..drag_comparison import DragComparisonError, drag_comparison
        overrides = overrides_or_fail(set_)
        no_sweep = sweep is not None and sweep.strip().lower() == "none"
        sw = [] if no_sweep else quantities_or_fail(sweep, "velocity", "--sweep")
        t_end = quantities_or_fail(end_time, "time", "--end-time")
        if t_end is not None and len(t_end) != 1:
            fail(f"--end-time: {end_time!r} must be one time, e.g. \"3 s\"")
        if workers is not None and workers < 1:
            fail(f"--workers: {workers} must be >= 1")
        cmd = "reactor-designer " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        try:
            res = drag_comparison(plant, out, laws=_names(models), sweep_m_s=sw, sweep_laws=_names(sweep_models),
                                  overrides=overrides, end_time_s=t_end[0] if t_end else None, inlet=inlet,
                                  workers=workers, progress=not quiet, command=cmd,
                                  echo=None if quiet else (lambda m: typer.echo(m, err=True)))
        except DragComparisonError as exc:
            fail(str(exc))
        for r in res["rows"]:
            if r.get("pressure_drop_Pa") is None:
                typer.echo(f"  {r['drag_law']}: {r['status']} {r.get('error') or ''}".rstrip())
                continue
            f = r["dominant_frequency_Hz"]
            typer.echo(f"  {r['drag_law']}: pressure drop {r['pressure_drop_Pa']:.1f} Pa (rows "
                       f"{r['pressure_drop_rows_Pa']:.1f} Pa), {f'{f:.3g} Hz' if f else 'no peak'}, "
                       f"bed expansion {r['bed_expansion']:.3g}, lost {100 * (r['lost_fraction'] or 0):.2g} %")
        for r in res["sweep"]:
            if r["lost_fraction"] is not None:
                typer.echo(f"  sweep {r['drag_law']} at {r['superficial_velocity_m_s']:g} m/s: "
                           f"lost {100 * r['lost_fraction']:.2g} %")
        typer.echo(f"-> {out}/comparison.csv, comparison.xlsx, profiles.csv, sweep.csv, comparison.png, "
                   "profiles.png, sweep.png")
        if res["failed"]:
            fail(f"runs not finished: {', '.join(res['failed'])} (see {out}/cases/study_status.json; rerun to retry)")
        typer.echo(f"laws_compared={len(res['rows'])}")
