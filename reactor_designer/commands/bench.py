"""``reactor-designer bench``: solver throughput; last line ``ns_per_parcel_step=<float>``."""
from __future__ import annotations

from typing import List, Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import fail

    @app.command("bench")
    def bench_cmd(
        model: str = typer.Option("mppic", "--model", help="Solids model: mppic, cghs or dem (dem needs --plant)."),
        parcels: Optional[List[int]] = typer.Option(None, "--parcels", help="Parcel counts (repeatable; default 100000)."),
        plant: Optional[str] = typer.Option(None, "--plant", help="Use a plant's geometry and physics instead of the closed bubbling box."),
        steps: int = typer.Option(20, "--steps", help="Timed steps per repeat."),
        warmup: int = typer.Option(10, "--warmup", help="Untimed steps first (compilation, start-up)."),
        repeats: int = typer.Option(3, "--repeats", help="Timings per size; the median is reported."),
        threads: Optional[int] = typer.Option(None, "--threads", help="CPU threads."),
        arch: str = typer.Option("cpu", "--arch", help="cpu or gpu."),
        tolerance: float = typer.Option(1e-8, "--pressure-tolerance", help="Relative tolerance of the pressure solve (box case)."),
        compare_effects: bool = typer.Option(False, "--compare-effects",
                                             help="With --plant: each size cold flow and with the plant's effects (species + heat_transfer for a cold-flow plant)."),
        sets: Optional[List[str]] = typer.Option(None, "--set", help="With --plant: override KEY=VALUE (repeatable), as for run."),
        floor: bool = typer.Option(True, "--floor/--no-floor",
                                   help="Also time the floor (solver.floor) at each row's parcels per cell."),
    ) -> None:
        """Throughput of whole solver steps on a closed bubbling bed (about 10 parcels per cell).

        Prints a table and, as the last line, ns_per_parcel_step=<median for the last size>.
        """
        from ..bench import MODELS, bench
        ns = list(parcels or [100_000])
        if model not in MODELS:
            fail(f"--model: {model!r} is not available in this version (available: {', '.join(MODELS)})")
        if any(n < 1 for n in ns):
            fail(f"--parcels: {ns} must be positive")
        if steps < 1 or repeats < 1 or warmup < 0:
            fail("--steps, --repeats must be >= 1 and --warmup >= 0")
        if arch not in ("cpu", "gpu"):
            fail(f"--arch: {arch!r} is not cpu or gpu")
        if compare_effects and plant is None:
            fail("--compare-effects: needs --plant (the bubbling box has no gas tables)")
        overrides = None
        if model == "dem" and plant is None:
            fail(f"--model {model}: needs --plant (the bubbling box's parcels hold thousands of particles each; "
                 "e.g. --plant bubbling_bed_pseudo2d --parcels 9240 for real particles)")
        if sets and plant is None:
            fail("--set: needs --plant (the bubbling box is fixed)")
        if plant is not None:
            from ..cli import load_or_fail, parse_set
            overrides = parse_set(sets or [])
            for n in ns:     # each size as it will run: the parcel count decides the parcel size
                load_or_fail(plant, list(sets or []) + [f"numerics.n_parcels={n}", f"physics.solids_model={model}"])
        rows = bench(ns, model=model, plant=plant, steps=steps, warmup=warmup, repeats=repeats, arch=arch,
                     threads=threads, pressure_tolerance=tolerance, echo=typer.echo, compare_effects=compare_effects,
                     floor=floor, overrides=overrides)
        typer.echo(f"ns_per_parcel_step={rows[-1]['ns_per_parcel_step']:.6g}")
