"""``reactor-designer accuracy`` and ``reactor-designer estimate`` (contract.md; the
ladder in reactor_designer/accuracy.py, the forecast in reactor_designer/estimate.py)."""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

__all__ = ["register"]


def _pairs(items, what: str) -> dict:
    from ..cli import fail
    out = {}
    for item in items or []:
        if "=" not in item:
            fail(f"{what}: {item!r} must be NAME=VALUE (e.g. pressure_drop_Pa=0.03)")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _factors(items) -> dict:
    from ..cli import fail
    out = {}
    for knob, text in _pairs(items, "--factors").items():
        try:
            out[knob] = tuple(float(x) for x in text.split(","))
        except ValueError:
            fail(f"--factors {knob}={text!r}: must be numbers separated by commas (e.g. parcels=2,4,8)")
    return out


def register(app):
    from ..cli import SET_HELP, fail, overrides_or_fail, time_or_fail

    @app.command("accuracy")
    def accuracy_cmd(
        plant: str = typer.Argument(..., help="A plant name (see `list`) or a path to a plant file."),
        out: Path = typer.Option(..., "--out", help="Output folder; rerun with the same folder to resume."),
        budget: float = typer.Option(3600.0, "--budget", help="Wall seconds for the whole ladder, reference included."),
        tolerance: Optional[List[str]] = typer.Option(None, "--tolerance", metavar="Q=REL",
                                                      help="Relative tolerance of a quantity for the verdict "
                                                           "(pressure_drop_Pa, bed_height_m, axial_profile, "
                                                           "gas_temperature_K, solids_temperature_K, flue, "
                                                           "flue_<species>). Repeatable."),
        knobs: str = typer.Option("parcels,dt,cells,solids_model", "--knobs",
                                  help="The knobs to turn, comma-separated."),
        factors: Optional[List[str]] = typer.Option(None, "--factors", metavar="KNOB=F1,F2",
                                                    help="Coarsening factors of a knob (default parcels=2,4,8 "
                                                         "dt=2,4 cells=1.5,2). Repeatable."),
        end_time: Optional[str] = typer.Option(None, "--end-time", help="Each rung's end time: seconds (5) or with a "
                                                                         "unit (\"500 ms\"); default: the plant's."),
        reference: Optional[Path] = typer.Option(None, "--reference", help="A stored reference (JSON) instead of running one; "
                                                          "'shipped': the one plants/references/ holds for the plant."),
        store_reference: Optional[Path] = typer.Option(None, "--store-reference",
                                                       help="Write the reference run as a stored reference file."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
        threads: Optional[int] = typer.Option(None, "--threads", help="CPU threads per rung."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress lines."),
    ) -> None:
        """Accuracy-cost ladder: one knob at a time from a reference; DIR/accuracy.csv, DIR/accuracy.png, DIR/verdict.json."""
        import shlex
        import sys

        from ..accuracy import REFERENCE, AccuracyError, run_ladder
        from ..accuracy_report import write_reference
        overrides = overrides_or_fail(set_)
        end_time = time_or_fail(end_time, "--end-time")
        if reference is not None and store_reference is not None:
            fail("--reference and --store-reference: a stored reference is read or written, not both")
        try:
            res = run_ladder(plant, out, budget_s=budget, tolerance=_pairs(tolerance, "--tolerance"),
                             knobs=[k.strip() for k in knobs.split(",") if k.strip()], factors=_factors(factors),
                             overrides=overrides, end_time_s=end_time, reference_file=reference, threads=threads,
                             echo=None if quiet else (lambda m: typer.echo(m, err=True)))
        except AccuracyError as exc:
            fail(str(exc).splitlines())
        if store_reference is not None:
            cmd = "reactor-designer " + " ".join(shlex.quote(a) for a in sys.argv[1:])
            write_reference(out / REFERENCE, store_reference, cmd)
            typer.echo(f"stored reference -> {store_reference}")
        done = sum(1 for r in res["table"] if r["status"] == "done")
        typer.echo(f"accuracy: {done} of {len(res['table'])} rungs run -> {out}/accuracy.csv, {out}/accuracy.png")
        for f in res["flags"]:
            typer.echo(f"flag: {f}")
        typer.echo(f"verdict: {res['verdict']['text']}")

    @app.command("estimate")
    def estimate_cmd(
        plant: Optional[str] = typer.Argument(None, help="A plant name (see `list`) or a path to a plant file."),
        study: Optional[Path] = typer.Option(None, "--study", help="A study file instead of a plant: forecast each "
                                                                   "case and the batch."),
        workers: Optional[int] = typer.Option(None, "--workers", help="With --study: cases at once, as `study "
                                                                      "--workers` (default: one per core)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
        end_time: Optional[str] = typer.Option(None, "--end-time", help="The run's end time: seconds (5) or with a unit "
                                                                         "(\"500 ms\"); default: the plant's."),
        calibration: Optional[float] = typer.Option(None, "--calibration",
                                                    help="Simulated seconds of the calibration (default: a tenth of "
                                                         "the end time, 2 to 20 output intervals)."),
        threads: Optional[int] = typer.Option(None, "--threads", help="CPU threads, as the run will use."),
        no_pictures: bool = typer.Option(False, "--no-pictures", help="As the run will: without plots/ and vtk/."),
    ) -> None:
        """Forecast a run's (or a study batch's) wall time, memory and disk from short calibrations on this machine."""
        from ..estimate import EstimateError, estimate_run
        from ..templates import PlantError, parse_set
        if (plant is None) == (study is None):
            fail("give a PLANT or --study STUDY (one of them)")
        if study is not None:
            if set_ or end_time is not None or threads is not None or no_pictures:
                fail("--study: the study file sets the cases' overrides, end time, threads (cores // --workers) and "
                     "pictures; --set, --end-time, --threads and --no-pictures apply to a PLANT")
            _estimate_study(study, workers, calibration)
            return
        end_time = time_or_fail(end_time, "--end-time")
        try:
            overrides = parse_set(set_ or [])
            e = estimate_run(plant, overrides, end_time_s=end_time, calibration_s=calibration, threads=threads,
                             pictures=not no_pictures)
        except PlantError as exc:
            fail(exc)
        except EstimateError as exc:
            fail(str(exc))
        typer.echo(f"{e['plant']}: calibrated on {e['calibration_s']:.4g} s simulated in {e['calibration_wall_s']:.1f} s wall "
                   f"({e['wall_per_sim_s']:.4g} wall s per simulated s, {e['fixed_s']:.1f} s fixed)")
        if e["compiled"]:
            typer.echo(f"  the calibration compiled kernels ({e['compiled']} cache files): a second, warm start "
                       f"timed the fixed cost, {e['fixed_s']:.1f} s")
        typer.echo(f"  run to {e['end_time_s']:.4g} s: wall {e['wall_time_s'] / 3600:.3g} h, memory "
                   f"{e['memory_bytes'] / 2 ** 30:.3g} GiB, disk {e['disk_bytes'] / 2 ** 30:.3g} GiB")
        typer.echo(f"  record it: reactor-designer run {plant} --forecast {e['wall_time_s']:.0f} ...")
        typer.echo(f"wall_time_s={e['wall_time_s']:.6g}")


def _estimate_study(study, workers, calibration):
    from ..cli import fail
    from ..estimate import EstimateError, estimate_study
    try:
        e = estimate_study(study, workers=workers, calibration_s=calibration,
                           echo=lambda m: typer.echo(m, err=True))
    except EstimateError as exc:
        fail(str(exc).splitlines())
    for r in e["cases"]:
        reps = f" x {r['replicates']} seeds" if r["replicates"] > 1 else ""
        typer.echo(f"  {r['case']}: wall {r['wall_time_s'] / 3600:.3g} h{reps} ({r['wall_per_sim_s']:.4g} wall s per "
                   f"simulated s to {r['end_time_s']:.4g} s), memory {r['memory_bytes'] / 2 ** 30:.3g} GiB, "
                   f"disk {r['disk_bytes'] / 2 ** 30:.3g} GiB")
    typer.echo(f"{e['study']}: {len(e['cases'])} cases on {e['workers']} workers ({e['threads_per_case']} threads "
               f"each): wall {e['wall_time_s'] / 3600:.3g} h, memory {e['memory_bytes'] / 2 ** 30:.3g} GiB at once, "
               f"disk {e['disk_bytes'] / 2 ** 30:.3g} GiB")
    typer.echo(f"wall_time_s={e['wall_time_s']:.6g}")
