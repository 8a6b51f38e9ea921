"""Shared test set-up: Taichi on the CPU (f64 by default), its kernel cache kept up to date."""
import os
import pathlib
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
if not SHARED.exists():  # a clone that carries shared/ inside
    SHARED = ROOT / "shared"


@pytest.fixture(autouse=True)
def taichi_cpu():
    """Taichi on the CPU for every test; finalised after a test that took long (it compiled).

    Taichi reads its kernel-cache index when it starts and writes the kernels it compiled,
    and the index, only when finalised; a kernel compiled in this process is not found again
    by the next model's instance of it. Finalising after each test of more than a few seconds
    lets the later tests (and the next run, and CI) load what it compiled, and a suite stopped
    part-way keeps what it finished. (Re-initialising costs about 0.2 s.)"""
    import solver.runtime
    threads = int(os.environ.get("REACTOR_DESIGNER_THREADS", "2"))
    solver.runtime.init("cpu", threads=threads)
    t0 = time.perf_counter()
    yield
    if time.perf_counter() - t0 > 3.0:
        solver.runtime.reset()
        solver.runtime.init("cpu", threads=threads)   # initialised for module fixtures too


@pytest.fixture(scope="session")
def shared_dir():
    return SHARED
