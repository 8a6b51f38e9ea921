"""``reactor-designer fluidization-curve`` (reactor_designer/fluidization.py): pressure drop
against superficial velocity from packed to bubbling, and u_mf."""
from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import List, Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import SET_HELP, fail, overrides_or_fail, quantities_or_fail

    @app.command("fluidization-curve")
    def fluidization_cmd(
        plant: str = typer.Argument(..., help="A plant name (see `list`) or a path to a plant file."),
        out: Path = typer.Option(..., "--out", help="Output folder; rerun with the same folder to resume."),
        velocities: Optional[str] = typer.Option(None, "--velocities",
                                                 help="Superficial velocities, increasing, comma-separated with units "
                                                      "(\"0.01 m/s,0.02 m/s,0.05 m/s\"); default 0.25, 0.5, 0.75, "
                                                      "1.5, 2 and 3 times Ergun's u_mf at close pack."),
        hold: Optional[str] = typer.Option(None, "--hold", help="How long each velocity is held (\"2 s\", the "
                                                                "default); its second half is averaged."),
        inlet: Optional[str] = typer.Option(None, "--inlet", help="The gas inlet to vary (default: the one given "
                                                                  "by superficial_velocity)."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
        threads: Optional[int] = typer.Option(None, "--threads", help="CPU threads."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress lines."),
    ) -> None:
        """Fluidization curve and u_mf: DIR/curve.csv, curve.xlsx, curve.png, summary.json (one resumable run in DIR/run)."""
        from ..fluidization import FluidizationError, fluidization_curve
        overrides = overrides_or_fail(set_)
        v = quantities_or_fail(velocities, "velocity", "--velocities")
        h = quantities_or_fail(hold, "time", "--hold")
        if h is not None and len(h) != 1:
            fail(f"--hold: {hold!r} must be one time, e.g. \"2 s\"")
        if threads is not None and threads < 1:
            fail(f"--threads: {threads} must be >= 1")
        cmd = "reactor-designer " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        try:
            res = fluidization_curve(plant, out, velocities=v, hold_s=h[0] if h else None, overrides=overrides,
                                     inlet=inlet, threads=threads, command=cmd,
                                     echo=None if quiet else (lambda m: typer.echo(m, err=True)))
        except FluidizationError as exc:
            fail(str(exc))
        for r in res["points"]:
            typer.echo(f"  {r['superficial_velocity_m_s']:.4g} m/s: {r['pressure_drop_Pa']:.1f} "
                       f"± {r['pressure_drop_Pa_uncertainty']:.1f} Pa ({r['branch']}; Ergun {r['ergun_pressure_drop_Pa']:.1f} Pa)")
        typer.echo(f"bed weight per area {res['weight_per_area_Pa']:.1f} Pa; fluidized plateau {res['plateau_Pa']:.1f} "
                   f"± {res['plateau_uncertainty_Pa']:.1f} Pa ({100 * (res['plateau_to_weight'] - 1):+.1f} %); "
                   f"fixed bed {res['ergun_ratio']:.3f} x Ergun")
        typer.echo(f"u_mf {res['u_mf_m_s']:.4g} ± {res['u_mf_uncertainty_m_s']:.2g} m/s (Ergun {res['ergun_u_mf_m_s']:.4g}, "
                   f"Wen-Yu {res['wen_yu_u_mf_m_s']:.4g}) -> {out}/curve.csv, curve.xlsx, curve.png, summary.json")
        for w in res["warnings"]:
            typer.echo(f"warning: {w}")
        typer.echo(f"u_mf_m_s={res['u_mf_m_s']:.6g}")
