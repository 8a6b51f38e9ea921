"""Shared test set-up: Taichi on the CPU once per session, f64 by default."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
if not SHARED.exists():  # a clone that carries shared/ inside
    SHARED = ROOT / "shared"


@pytest.fixture(scope="session", autouse=True)
def taichi_cpu():
    import solver.runtime
    solver.runtime.init("cpu", threads=int(os.environ.get("REACTOR_DESIGNER_THREADS", "2")))
    yield


@pytest.fixture(scope="session")
def shared_dir():
    return SHARED
