"""Taichi runtime set-up: one ``ti.init`` per process, CPU or CUDA, with the offline cache.

``init(arch)`` is idempotent: calling it again with the same arch does nothing, so every
entry point (CLI, tests, benchmarks) can call it. Changing arch re-initialises Taichi, which
drops all fields (only done between independent runs).
"""
from __future__ import annotations

import ast
import atexit
import inspect
import os
import textwrap
import weakref

import taichi as ti

_state: dict = {"arch": None}

# A parallel loop on Taichi's CPU backend costs a dispatch to the thread pool, about 0.1 ms on
# the 2-core CI machines (measured: 110-140 us for a loop over 864 cells whatever the thread
# count, 15-20 us for the same loop serialised, most of it the Python launch). The cells of a
# small grid (the tests, a lab bed, the coarse levels of the multigrid) are done sooner on one
# thread; above this many cells the pool pays for itself.
SERIAL_LOOP_CELLS = 16384
# A scatter of parcels to the grid adds with atomics; in a parallel loop on the CPU an f64
# atomic add is a compare-and-swap loop (measured 4-6 ns each on the CI machines, 130 ns for
# 32 adds per parcel on 2 threads), in a serialised loop Taichi makes it a plain add (30 ns for
# the same 32): below this many threads the scatter is faster on one thread.
PARALLEL_SCATTER_THREADS = 8


def init(arch: str = "cpu", threads: int | None = None, device_memory_GB: float | None = None,
         debug: bool = False, kernel_profiler: bool = False) -> str:
    """Initialise Taichi for ``arch`` ("cpu" or "gpu"); returns the arch in use.

    ``kernel_profiler``: Taichi's kernel profiler on (``ti.profiler``); kernels compiled with
    it are cached apart from those without.

    The kernel cache lives in ``$REACTOR_DESIGNER_CACHE`` (default ``~/.cache/reactor-designer/taichi``)
    so that repeated runs and CI skip recompilation.
    """
    arch = arch.lower()
    if arch not in ("cpu", "gpu", "cuda"):
        raise ValueError(f"arch: {arch!r} is not cpu or gpu")
    key = (arch, threads, device_memory_GB, debug, kernel_profiler)
    if _state["arch"] == key:
        return arch
    cache = cache_dir()
    # Taichi's default keeps only 100 MB of compiled kernels and evicts the least recently
    # used quarter beyond that; one test suite compiles ~200 MB, so the default made every
    # CI run recompile from cold (45 min instead of minutes). Keep the whole cache.
    kwargs = dict(default_fp=ti.f64, default_ip=ti.i32, offline_cache=True,
                  offline_cache_file_path=cache, offline_cache_cleaning_policy="never",
                  offline_cache_max_size_of_files=2**31 - 1, log_level=ti.WARN, debug=debug,
                  kernel_profiler=kernel_profiler)
    if arch == "cpu":
        kwargs["arch"] = ti.cpu
        if threads:
            kwargs["cpu_max_num_threads"] = int(threads)
    else:
        kwargs["arch"] = ti.cuda
        if device_memory_GB:
            kwargs["device_memory_GB"] = float(device_memory_GB)
    _short_source_positions(not debug)
    _memoise_kernel_sources()
    ti.init(**kwargs)
    _state["arch"] = key
    if not _state.get("atexit"):
        # Taichi writes its offline-cache index when the program is finalised, which does not
        # happen at every interpreter exit (a test session's kernels were found unindexed):
        # finalise explicitly, so the next run finds every kernel compiled in this one
        atexit.register(reset)
        _state["atexit"] = True
    return arch


def _short_source_positions(on: bool) -> None:
    """Taichi's front end formats, for every AST node of every kernel it builds (and it
    builds each kernel of each new solver object, cached or not, to find its cache key), the
    node's source lines with a caret hint wrapped to 80 columns, for error messages: 25 % of
    building a model (measured with py-spy on the solids-flow test scene, warm cache). With
    ``on``, the position is file, line, function and the source line (what an error message
    needs); ``debug=True`` keeps Taichi's full hint."""
    try:
        from taichi.lang.ast import ast_transformer_utils as atu
        ctx = atu.ASTTransformerContext
        ctx.get_pos_info
    except (ImportError, AttributeError):    # another Taichi version: leave its front end as it is
        return
    if "_full_get_pos_info" not in _state:
        _state["_full_get_pos_info"] = ctx.get_pos_info
    if not on:
        ctx.get_pos_info = _state["_full_get_pos_info"]
        return

    def get_pos_info(self, node):
        k = node.lineno - 1
        line = self.src[k] if 0 <= k < len(self.src) else ""
        return f'File "{self.file}", line {node.lineno + self.lineno_offset}, in {self.func.func.__name__}:\n{line}\n'
    ctx.get_pos_info = get_pos_info


def _memoise_kernel_sources() -> None:
    """Taichi's front end reads a function's source afresh (``inspect.getsourcelines``, which
    tokenises the whole block, then ``textwrap.fill`` of every line) each time it builds a
    kernel and each time a ``ti.func`` is inlined into one: about 1600 times for one model,
    the same few hundred functions over and over, a third of building a model's kernels
    (measured with cProfile on the tiny test scene, warm cache). Read each function's source
    once per process; the tree is still parsed afresh for each use (the transformer writes
    into it), so the kernels built, and their cache keys, are the same. Only for the Taichi
    version whose front end this was checked against (1.7); another leaves it as it is."""
    if _state.get("_sources_memoised"):
        return
    _state["_sources_memoised"] = True
    try:
        from taichi.lang import kernel_impl as ki
        original = ki._get_tree_and_ctx
        parameters = list(inspect.signature(original).parameters)
        ki.getsourcefile, ki.getsourcelines, ki._get_global_vars, ki.ASTTransformerContext
    except (ImportError, AttributeError, TypeError, ValueError):
        return
    if ti.__version__[:2] != (1, 7) or parameters != [
            "self", "excluded_parameters", "is_kernel", "arg_features", "args", "ast_builder",
            "is_real_function"]:
        return
    sources = weakref.WeakKeyDictionary()     # function -> its source; dies with the function

    def _get_tree_and_ctx(self, excluded_parameters=(), is_kernel=True, arg_features=None,
                          args=None, ast_builder=None, is_real_function=False):
        known = sources.get(self.func)
        if known is None:
            file = ki.getsourcefile(self.func)
            src, start_lineno = ki.getsourcelines(self.func)
            src = [textwrap.fill(line, tabsize=4, width=9999) for line in src]
            known = sources[self.func] = (file, src, start_lineno, textwrap.dedent("\n".join(src)))
        file, src, start_lineno, text = known
        tree = ast.parse(text)
        tree.body[0].decorator_list = []
        global_vars = ki._get_global_vars(self.func)
        if is_kernel or is_real_function:
            for i in self.template_slot_locations:     # template arguments become globals
                global_vars[self.arguments[i].name] = args[i]
        return tree, ki.ASTTransformerContext(
            excluded_parameters=excluded_parameters, is_kernel=is_kernel, func=self,
            arg_features=arg_features, global_vars=global_vars, argument_data=args, src=src,
            start_lineno=start_lineno, file=file, ast_builder=ast_builder,
            is_real_function=is_real_function)
    ki._get_tree_and_ctx = _get_tree_and_ctx


def cache_dir() -> str:
    """Where compiled kernels are cached: ``$REACTOR_DESIGNER_CACHE`` or
    ``~/.cache/reactor-designer/taichi``."""
    return os.environ.get("REACTOR_DESIGNER_CACHE",
                          os.path.join(os.path.expanduser("~"), ".cache", "reactor-designer", "taichi"))


def reset() -> None:
    """Finalise Taichi (writing the kernel-cache index) and forget the set-up; all fields are
    gone afterwards and the next ``init`` starts afresh."""
    if _state["arch"] is not None:
        ti.reset()
        _state["arch"] = None


def serial_loops(n_items: int) -> bool:
    """Whether a loop over ``n_items`` grid cells should run on one thread.

    True on the CPU backend for at most ``$REACTOR_DESIGNER_SERIAL_CELLS`` items (default
    ``SERIAL_LOOP_CELLS``; 0 turns it off), never on the GPU. The answer is compiled into the
    kernel (``ti.loop_config(serialize=...)``), so it is fixed when the solver objects are built.
    Serial loops also make the grid's sums (residuals, balances) independent of thread timing.
    """
    key = _state["arch"]
    if key is not None and key[0] != "cpu":
        return False
    raw = os.environ.get("REACTOR_DESIGNER_SERIAL_CELLS", str(SERIAL_LOOP_CELLS))
    try:
        limit = int(raw)
    except ValueError:
        raise ValueError(f"REACTOR_DESIGNER_SERIAL_CELLS: {raw!r} is not a whole number of cells "
                         f"(0 keeps every grid loop parallel; default {SERIAL_LOOP_CELLS})") from None
    return int(n_items) <= limit


def outer_axis_loops() -> bool:
    """Whether grid loops run as a parallel loop over the first axis with the other two
    inside (``solver.cell_loops``): on the CPU backend (and before ``init``), not on the GPU."""
    key = _state["arch"]
    return key is None or key[0] == "cpu"


def _threads() -> int:
    """The CPU threads Taichi was given (all cores where ``init`` named none, or before it)."""
    key = _state["arch"]
    return max(1, int((key[1] if key is not None else None) or os.cpu_count() or 1))


def _env_count(name: str, default: int, meaning: str) -> int:
    """A whole number of at least 1 from ``$name``, else ``default``; a clear error otherwise."""
    raw = os.environ.get(name)
    if raw is None:
        return default
    try:
        return max(1, int(raw))
    except ValueError:
        raise ValueError(f"{name}: {raw!r} is not a whole number ({meaning})") from None


def grid_row_chunks() -> int:
    """How many tasks a parallel grid loop on the CPU is cut into (``solver.cell_loops``): two
    per thread, so that a loop whose first axis is short (37 or 40 cells: one Taichi task,
    one thread) keeps every thread busy. ``$REACTOR_DESIGNER_GRID_CHUNKS`` sets it (1: one
    task, the loop over the first axis alone)."""
    return _env_count("REACTOR_DESIGNER_GRID_CHUNKS", 2 * _threads(),
                      "1 runs a grid loop as one task; default two per thread")


def serial_scatter() -> bool:
    """Whether the parcel-to-grid scatters (deposition) should run on one thread: on the CPU
    backend with fewer than ``PARALLEL_SCATTER_THREADS`` threads, never on the GPU."""
    key = _state["arch"]
    if key is None:
        return True
    if key[0] != "cpu":
        return False
    return _threads() < PARALLEL_SCATTER_THREADS


def scatter_blocks() -> int:
    """How many threads a scatter's block passes run on (two blocks a thread, one pass each
    colour), where the scatters would otherwise run on one thread (``serial_scatter``): the
    CPU's threads there, else 1 (``solver.parcels.slab_partition``; 1 keeps the single
    loop: one thread, or atomics).
    ``$REACTOR_DESIGNER_SCATTER_BLOCKS`` sets it (1 turns the partition off)."""
    key = _state["arch"]
    if key is None or not serial_scatter():
        return 1
    return _env_count("REACTOR_DESIGNER_SCATTER_BLOCKS", _threads(), "1 keeps the scatters on one thread")


def current() -> dict | None:
    """The Taichi set-up in use ({"arch", "threads", "device_memory_GB", "debug"}), or None."""
    key = _state["arch"]
    if key is None:
        return None
    return dict(zip(("arch", "threads", "device_memory_GB", "debug"), key))
