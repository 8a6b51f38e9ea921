"""``reactor-designer run`` and ``reactor-designer report`` (see contract.md)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import SET_HELP, fail, overrides_or_fail, time_or_fail

    @app.command("run")
    def run_cmd(
        plant: str = typer.Argument(..., help="A plant name (see `list`) or a path to a plant file."),
        out: Path = typer.Option(..., "--out", help="Output folder (must be new or empty, unless --resume)."),
        end_time: Optional[str] = typer.Option(None, "--end-time", help="Simulated end time: seconds (5) or with a unit "
                                                                         "(\"500 ms\"); default: the plant's."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
        seed: Optional[int] = typer.Option(None, "--seed", help="Seed of the initial parcel placement (numerics.seed)."),
        replicates: int = typer.Option(1, "--replicates", help="Runs with seeds seed, seed+1, ... into DIR/replicate_k."),
        init_from: Optional[Path] = typer.Option(None, "--init-from", help="Start from another run's final state (time reset to 0)."),
        arch: str = typer.Option("cpu", "--arch", help="cpu or gpu."),
        resume: bool = typer.Option(False, "--resume", help="Continue the run in --out from its last checkpoint."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress bar."),
        threads: Optional[int] = typer.Option(None, "--threads", help="CPU threads (1 makes runs bit-reproducible)."),
        no_pictures: bool = typer.Option(False, "--no-pictures", help="Skip DIR/plots/ and DIR/vtk/ (about 5 s)."),
        forecast: Optional[float] = typer.Option(None, "--forecast",
                                                 help="`estimate`'s wall_time_s: its ratio to this run's wall time "
                                                      "goes into summary.json (forecast_ratio)."),
    ) -> None:
        """Run a plant: writes DIR/summary.json, DIR/results.h5, DIR/report.xlsx and checkpoints."""
        import math
        import time
        from ..export import headline_lines
        from ..runner import RunError, RunFailed, RunInterrupted, run_plant
        overrides = overrides_or_fail(set_)
        end_time = time_or_fail(end_time, "--end-time")
        if forecast is not None and not (math.isfinite(forecast) and forecast > 0):
            fail(f"--forecast: {forecast!r} must be a positive number of wall seconds (estimate's wall_time_s)")
        t0 = time.perf_counter()
        try:
            summary = run_plant(plant, out, end_time, overrides=overrides, seed=seed, replicates=replicates,
                                init_from=init_from, arch=arch, threads=threads, resume=resume,
                                progress=not quiet, pictures=not no_pictures)
            if forecast is not None:
                from ..estimate import record_forecast
                summary = record_forecast(out, forecast, time.perf_counter() - t0)
        except RunError as exc:
            fail(str(exc).splitlines())
        except RunFailed as exc:
            fail(f"error: {exc}", code=3)
        except RunInterrupted as exc:
            fail(str(exc), code=130)
        if not quiet:
            typer.echo(f"{summary['plant']}: t = {summary['simulated_time_s']:.4g} s, "
                       f"{summary['wall_time_s']:.1f} s wall -> {out}")
            for line in headline_lines(summary):
                typer.echo(f"  {line}")
            if forecast is not None:
                typer.echo(f"  forecast {forecast:.0f} s, took {summary['run_wall_time_s']:.0f} s "
                           f"(ratio {summary['forecast_ratio']:.3g})")

    @app.command("report")
    def report_cmd(run_dir: Path = typer.Argument(..., help="A run folder (finished or interrupted).")) -> None:
        """Recompute summary.json, report.xlsx, plots/ and vtk/ of a run from its results.h5."""
        from ..export import headline_lines
        from ..runner import RunError, report_dir
        try:
            s = report_dir(run_dir)
        except RunError as exc:
            fail(str(exc))
        typer.echo(f"{s['plant']}: summary.json, report.xlsx, plots/ and vtk/ refreshed in {run_dir}")
        for line in headline_lines(s):
            typer.echo(f"  {line}")
