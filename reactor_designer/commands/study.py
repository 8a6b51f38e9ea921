"""``reactor-designer study`` (see contract.md and reactor_designer/study.py)."""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

__all__ = ["register"]


def register(app):
    from ..cli import fail

    @app.command("study")
    def study_cmd(
        study: Path = typer.Argument(..., help="A study file (e.g. plants/studies/fcc_regenerator_scaleup.yaml)."),
        out: Path = typer.Option(..., "--out", help="Output folder; rerun with the same folder to resume."),
        workers: Optional[int] = typer.Option(None, "--workers", help="Cases at once (default: one per core)."),
        scheduler: Optional[str] = typer.Option(None, "--scheduler",
                                                help="A Dask scheduler address (tcp://host:8786, tls://...), or "
                                                     "'local' for a Dask cluster of this machine on loopback."),
        tls_ca_file: Optional[str] = typer.Option(None, "--tls-ca-file", help="TLS: the CA certificate."),
        tls_cert: Optional[str] = typer.Option(None, "--tls-cert", help="TLS: this client's certificate."),
        tls_key: Optional[str] = typer.Option(None, "--tls-key", help="TLS: this client's private key."),
        quiet: bool = typer.Option(False, "--quiet", help="No progress display."),
    ) -> None:
        """Run a study's cases (resumable); writes DIR/study.csv, DIR/study.xlsx, DIR/plots/ and DIR/<case>/."""
        from ..study import StudyError, run_study, security_from
        try:
            sec = security_from(tls_ca_file, tls_cert, tls_key)
            status = run_study(study, out, workers=workers, scheduler=scheduler, security=sec, progress=not quiet)
        except StudyError as exc:
            fail(str(exc).splitlines())
        counts = {}
        for st in status.values():
            counts[st["status"]] = counts.get(st["status"], 0) + 1
        typer.echo(f"study: {', '.join(f'{n} {k}' for k, n in sorted(counts.items()))} -> {out}/study.csv")
        if any(st["status"] != "done" for st in status.values()):
            raise typer.Exit(4)
