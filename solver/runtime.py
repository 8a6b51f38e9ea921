"""Taichi runtime set-up: one ``ti.init`` per process, CPU or CUDA, with the offline cache.

``init(arch)`` is idempotent: calling it again with the same arch does nothing, so every
entry point (CLI, tests, benchmarks) can call it. Changing arch re-initialises Taichi, which
drops all fields (only done between independent runs).
"""
from __future__ import annotations

import os

import taichi as ti

_state: dict = {"arch": None}


def init(arch: str = "cpu", threads: int | None = None, device_memory_GB: float | None = None,
         debug: bool = False) -> str:
    """Initialise Taichi for ``arch`` ("cpu" or "gpu"); returns the arch in use.

    The kernel cache lives in ``$REACTOR_DESIGNER_CACHE`` (default ``~/.cache/reactor-designer/taichi``)
    so that repeated runs and CI skip recompilation.
    """
    arch = arch.lower()
    if arch not in ("cpu", "gpu", "cuda"):
        raise ValueError(f"arch: {arch!r} is not cpu or gpu")
    key = (arch, threads, device_memory_GB, debug)
    if _state["arch"] == key:
        return arch
    cache = os.environ.get("REACTOR_DESIGNER_CACHE",
                           os.path.join(os.path.expanduser("~"), ".cache", "reactor-designer", "taichi"))
    # Taichi's default keeps only 100 MB of compiled kernels and evicts the least recently
    # used quarter beyond that; one test suite compiles ~200 MB, so the default made every
    # CI run recompile from cold (45 min instead of minutes). Keep the whole cache.
    kwargs = dict(default_fp=ti.f64, default_ip=ti.i32, offline_cache=True,
                  offline_cache_file_path=cache, offline_cache_cleaning_policy="never",
                  offline_cache_max_size_of_files=2**31 - 1, log_level=ti.WARN, debug=debug)
    if arch == "cpu":
        kwargs["arch"] = ti.cpu
        if threads:
            kwargs["cpu_max_num_threads"] = int(threads)
    else:
        kwargs["arch"] = ti.cuda
        if device_memory_GB:
            kwargs["device_memory_GB"] = float(device_memory_GB)
    ti.init(**kwargs)
    _state["arch"] = key
    return arch


def current() -> dict | None:
    """The Taichi set-up in use ({"arch", "threads", "device_memory_GB", "debug"}), or None."""
    key = _state["arch"]
    if key is None:
        return None
    return dict(zip(("arch", "threads", "device_memory_GB", "debug"), key))
