"""``reactor-designer bed-support`` (reactor_designer/bed_support.py): whether a drag law can
hold the plant's bed at its superficial velocity, and at what density."""
from __future__ import annotations

from typing import List, Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import SET_HELP, fail, load_or_fail, quantities_or_fail

    @app.command("bed-support")
    def bed_support_cmd(
        plant: str = typer.Argument(..., help="A plant or template name (see `list`) or a path to a plant file."),
        drag: Optional[List[str]] = typer.Option(None, "--drag", help="Drag law (repeatable; default: the plant's)."),
        velocity: Optional[str] = typer.Option(None, "--velocity", help="Superficial velocity with its unit "
                                                                        "(\"0.9 m/s\"); default: the plant's bottom "
                                                                        "inlets at the bed's temperature."),
        set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
    ) -> None:
        """Support of a uniform bed by the drag (drag over buoyant weight, from no solids to close pack):
        the solids fraction it holds, or why it holds none (over-supported, or packed)."""
        from ..bed_support import BedSupportError, describe, support
        p = load_or_fail(plant, set_)
        u = quantities_or_fail(velocity, "velocity", "--velocity")
        if u is not None and len(u) != 1:
            fail(f"--velocity: {velocity!r} must be one velocity, e.g. \"0.9 m/s\"")
        try:
            res = support(p, drag or None, u[0] if u else None)
        except BedSupportError as exc:
            fail(str(exc))
        g = res["gas"]
        typer.echo(f"{p.name}: {g['superficial_velocity_m_s']:.4g} m/s superficial ({', '.join(g['inlets'])}, "
                   f"{g['mass_flow_kg_s']:.4g} kg/s over {g['flow_area_m2']:.4g} m^2), gas {g['gas_density_kg_m3']:.4g} "
                   f"kg/m^3 and {g['viscosity_Pa_s']:.4g} Pa s at {g['temperature_K']:.5g} K and "
                   f"{g['pressure_Pa'] / 1000:.5g} kPa; {g['material']} d32 {g['sauter_diameter_m'] * 1e6:.4g} um, "
                   f"{g['solids_density_kg_m3']:.5g} kg/m^3; close pack {g['close_pack']:.3g}; filter "
                   f"{g['filter_size_m']:.3g} m")
        for row in res["laws"]:
            typer.echo("  " + describe(row))
        last = res["laws"][-1]
        typer.echo(f"verdict={last['verdict']}")
