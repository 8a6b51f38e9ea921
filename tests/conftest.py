"""Shared test set-up: Taichi on the CPU (f64 by default), its kernel cache kept up to date."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
if not SHARED.exists():  # a clone that carries shared/ inside
    SHARED = ROOT / "shared"


def _threads() -> int:
    return int(os.environ.get("REACTOR_DESIGNER_THREADS", "2"))


def _fields_allocated() -> tuple:
    """Taichi's program and how many fields it has allocated since it was initialised."""
    from taichi.lang import impl
    rt = impl.get_runtime()
    return id(rt.prog), len(rt.global_vars)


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
def taichi_cpu():
    """Taichi on the CPU for every test; finalised after a test that allocated fields.

    Taichi reads its kernel-cache index when it starts and writes the kernels it compiled,
    and the index, only when finalised; a kernel compiled in this process is not found again
    by the next model's instance of it. Finalising after each test that allocated fields
    lets the later tests (and the next run, and CI) load what it compiled, a suite stopped
    part-way keeps what it finished, and the next test starts from no fields: the cache keys
    of a test do not depend on how long the tests before it took. (Re-initialising costs
    about 0.2 s.) A module fixture's model is built before its module's first test and
    stays alive as long as the tests using it allocate nothing of their own."""
    import solver.runtime
    threads = _threads()
    solver.runtime.init("cpu", threads=threads)
    before = _fields_allocated()
    yield
    if solver.runtime.current() is None or _fields_allocated() != before:
        solver.runtime.reset()
        solver.runtime.init("cpu", threads=threads)   # initialised for module fixtures too


@pytest.fixture(scope="session")
def shared_dir():
    return SHARED
