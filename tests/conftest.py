"""Shared test set-up: Taichi on the CPU once per session, f64 by default."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
if not SHARED.exists():  # a clone that carries shared/ inside
    SHARED = ROOT / "shared"


@pytest.fixture(scope="module", autouse=True)
def taichi_cpu():
    """Taichi on the CPU for each test module, finalised after it: finalising writes the
    kernel-cache index, so a suite that is stopped part-way still leaves the modules it
    finished compiled for the next run (CI needs a warm cache to finish in time)."""
    import solver.runtime
    solver.runtime.init("cpu", threads=int(os.environ.get("REACTOR_DESIGNER_THREADS", "2")))
    yield
    solver.runtime.reset()


@pytest.fixture(scope="session")
def shared_dir():
    return SHARED
