"""The ``reactor-designer`` command line (typer). Thin: parse, call, print.

Commands here: ``list`` and ``validate``. Every module in ``reactor_designer/commands/``
that defines ``register(app)`` is imported at start-up and adds its own commands (run,
bench, report, ...), so new commands need no change to this file.

Errors: bad input prints one line per problem (``file: field.path: "value" why``) and exits
1; anything unexpected prints one line and exits 2. No tracebacks (set
``REACTOR_DESIGNER_DEBUG=1`` to see them).
"""
from __future__ import annotations

import functools
import importlib
import os
import pkgutil
import sys
from typing import List, Optional

import typer

from .templates import PlantError, list_plants, load_plant, parse_set

def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"error: {exc.__class__.__name__}: {msg}" if msg else f"error: {exc.__class__.__name__}"


class GuardedTyper(typer.Typer):
    """A Typer whose commands never show a traceback: PlantError -> its problems, exit 1;
    any other exception -> one line, exit 2 (``REACTOR_DESIGNER_DEBUG=1`` re-raises)."""

    def command(self, *args, **kwargs):
        decorator = super().command(*args, **kwargs)

        def wrap(func):
            @functools.wraps(func)
            def guarded(*a, **kw):
                try:
                    return func(*a, **kw)
                except (typer.Exit, typer.Abort, SystemExit, KeyboardInterrupt):
                    raise
                except PlantError as exc:
                    fail(exc)
                except Exception as exc:
                    if getattr(exc, "exit_code", None) is not None and exc.__class__.__module__.startswith("click"):
                        raise
                    if os.environ.get("REACTOR_DESIGNER_DEBUG"):
                        raise
                    fail(_one_line(exc), code=2)
            decorator(guarded)
            return func

        return wrap


app = GuardedTyper(
    name="reactor-designer",
    help="Reduced-order design tool for gas-solid fluidized-bed reactors.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

SET_HELP = ('Override a plant field: dotted path, list items by name, value with units, e.g. '
            '--set gas_inlets.air_grid.superficial_velocity="0.6 m/s". Repeatable.')


def fail(problems: PlantError | list[str] | str, code: int = 1) -> None:
    """Print problems to stderr, one per line, and exit with ``code``."""
    if isinstance(problems, PlantError):
        lines = [str(p) for p in problems.problems] or ["invalid plant"]
    elif isinstance(problems, str):
        lines = [problems]
    else:
        lines = list(problems)
    for line in lines:
        typer.echo(line, err=True)
    raise typer.Exit(code)


def overrides_or_fail(sets: Optional[List[str]] = None) -> dict:
    """``--set KEY=VALUE`` items as overrides for commands: on a malformed item print the
    problem and exit 1."""
    try:
        return parse_set(sets or [])
    except PlantError as exc:
        fail(exc)


def quantities_or_fail(text: Optional[str], kind: str, option: str) -> Optional[List[float]]:
    """A comma-separated list of quantities with units (``"0.5 m/s,0.9 m/s"``) in SI, or
    None for None; on an item without a unit, or of another kind, print it and exit 1."""
    from .units import UnitError, to_si
    if text is None:
        return None
    out = []
    for item in [x.strip() for x in text.split(",") if x.strip()]:
        try:
            out.append(to_si(item, kind))
        except UnitError as exc:
            fail(f"{option}: {item!r} {exc}")
    return out


def time_or_fail(text: Optional[str], option: str) -> Optional[float]:
    """A simulated time for a command-line option: a plain number of seconds (``5``) or a
    time with its unit (``"500 ms"``, ``"2 min"``), in s; None for None. Anything else is
    printed with the option and exits 1. (Whether the time is positive the run, the ladder
    and the estimate check themselves, for their Python callers too.)"""
    from .units import UnitError, to_si
    if text is None:
        return None
    raw = str(text).strip()
    try:
        return float(raw)
    except ValueError:
        try:
            return to_si(raw, "time")
        except UnitError as exc:
            fail(f"{option}: {raw!r} {exc} (give seconds, e.g. 5, or a time with its unit, e.g. \"500 ms\")")


def load_or_fail(plant: str, sets: Optional[List[str]] = None):
    """``load_plant`` for commands: on bad input print the problems and exit 1."""
    try:
        return load_plant(plant, parse_set(sets or []))
    except PlantError as exc:
        fail(exc)


@app.command("list")
def list_cmd() -> None:
    """Every template and plant: name, kind and one-line description."""
    rows = list_plants()
    width = max([len(r["name"]) for r in rows] + [4])
    kw = max([len(r["kind"]) for r in rows] + [4])
    for title, tmpl in (("templates", True), ("plants", False)):
        typer.echo(f"{title}:")
        for r in (r for r in rows if r["template"] == tmpl):
            desc = r["description"] if r["error"] is None else f"(unreadable: {r['error']})"
            typer.echo(f"  {r['name']:<{width}}  {r['kind']:<{kw}}  {desc}")


@app.command("validate")
def validate_cmd(
    plant: str = typer.Argument(..., help="A plant or template name (see `list`) or a path to a plant file."),
    set_: Optional[List[str]] = typer.Option(None, "--set", help=SET_HELP, metavar="KEY=VALUE"),
) -> None:
    """Check a plant file (with overrides): exit 0 and print "valid", else one line per problem and exit 1."""
    p = load_or_fail(plant, set_)
    for w in p.warnings:
        typer.echo(f"warning: {w}", err=True)
    typer.echo(f"{p.name}: valid")


def _register_commands() -> None:
    from . import commands
    for mod in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if mod.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{mod.name}")
        register = getattr(module, "register", None)
        if callable(register):
            register(app)


_register_commands()


def main(argv: Optional[List[str]] = None) -> None:
    """Console entry point: run the app, turning any unexpected exception into one line and exit 2."""
    try:
        app(args=argv, standalone_mode=True)
    except SystemExit:
        raise
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except PlantError as exc:
        for p in exc.problems:
            typer.echo(str(p), err=True)
        sys.exit(1)
    except Exception as exc:  # the CLI boundary: no tracebacks for users
        if os.environ.get("REACTOR_DESIGNER_DEBUG"):
            raise
        typer.echo(_one_line(exc), err=True)
        sys.exit(2)
