"""Shared test set-up: Taichi on the CPU (f64 by default), its kernel cache kept up to date."""
import os
import pathlib
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
if not SHARED.exists():  # a clone that carries shared/ inside
    SHARED = ROOT / "shared"


def _threads() -> int:
    return int(os.environ.get("REACTOR_DESIGNER_THREADS", "2"))


@pytest.fixture(autouse=True, scope="module")
def taichi_fresh_per_module():
    """Every test module starts from a fresh Taichi, so that the fields each test allocates,
    and with them the layout Taichi's kernel-cache keys depend on, are those of its own
    module alone, whatever ran before it in this process (the test files are shared out to
    two worker processes in an order that varies from run to run: ``pytest-xdist``)."""
    import solver.runtime
    solver.runtime.reset()
    solver.runtime.init("cpu", threads=_threads())
    yield


@pytest.fixture(autouse=True)
def taichi_cpu(request):
    """Taichi on the CPU for every test; finalised after a test that took long (it compiled).

    Taichi reads its kernel-cache index when it starts and writes the kernels it compiled,
    and the index, only when finalised; a kernel compiled in this process is not found again
    by the next model's instance of it. Finalising after each test of more than a few seconds
    lets the later tests (and the next run, and CI) load what it compiled, and a suite stopped
    part-way keeps what it finished. (Re-initialising costs about 0.2 s.) A module that sets
    ``SHARES_ONE_MODEL = True`` keeps one model over its tests (a model's kernels cost ~10 s
    to load): Taichi is finalised when the next module starts."""
    import solver.runtime
    threads = _threads()
    solver.runtime.init("cpu", threads=threads)
    t0 = time.perf_counter()
    yield
    if time.perf_counter() - t0 > 3.0 and not getattr(request.module, "SHARES_ONE_MODEL", False):
        solver.runtime.reset()
        solver.runtime.init("cpu", threads=threads)   # initialised for module fixtures too


@pytest.fixture
def fresh_taichi():
    """Start this test from a fresh Taichi whatever the test before it did: the one before
    may take about 3 s, so that whether it was finalised, and with it the field layout this
    test's cached kernels were compiled for, would vary from run to run."""
    import solver.runtime
    solver.runtime.reset()
    solver.runtime.init("cpu", threads=_threads())
    yield


@pytest.fixture(scope="session")
def shared_dir():
    return SHARED
