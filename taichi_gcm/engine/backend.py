"""Taichi initialisation: the one place ``ti.init`` is called.

Nothing in taichi-gcm initialises Taichi at import. ``init()`` is called by the
solver on first use (CPU, f64, ``fast_math=False`` so NaN checks survive) or by the
user beforehand to pick another backend. Engine data lives in ``ti.ndarray``s owned
by the Model/State objects of a scene: they are freed with the scene, and the kernels,
which take them as arguments, compile once per process (and are kept in Taichi's
offline cache across processes). A new small scene therefore neither recompiles nor
adds an SNode tree, so many scenes can be built and dropped in one process. Large
scenes move their hot arrays into fields (one SNode tree per Model/State, reused by the
next scene of the same shapes; fields.py "Storage"), which compiles the kernels once
per set of fields.
"""
from __future__ import annotations

import os
import warnings

import taichi as ti

from taichi_gcm.errors import InputError

_ARCHS = {"cpu": "cpu", "x64": "cpu", "cuda": "cuda", "gpu": "gpu", "vulkan": "vulkan"}
_state = {"arch": None, "fp": None, "generation": 0}
# CPU threads at most this many per core the process may run on: beyond, threads only
# contend (a typo such as --threads 10000 would start them all)
MAX_THREADS_PER_CORE = 4


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity; os.cpu_count() where unknown)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_threads(threads, name: str = "--threads") -> int | None:
    """``threads`` (None: the default) if it is a whole number in [1, 4 x usable cores];
    InputError naming ``name`` otherwise."""
    if threads is None:
        return None
    limit = MAX_THREADS_PER_CORE * usable_cores()
    if isinstance(threads, bool) or not isinstance(threads, int):
        raise InputError(f"{name} must be a whole number, got {threads!r}")
    if not 1 <= threads <= limit:
        raise InputError(f"{name} must be in [1, {limit}] ({MAX_THREADS_PER_CORE} x the {usable_cores()} "
                         f"cores this process may use), got {threads}")
    return threads


def env_threads() -> int | None:
    """$TAICHI_GCM_THREADS as a checked thread count (None when unset or empty)."""
    text = os.environ.get("TAICHI_GCM_THREADS", "").strip()
    if not text:
        return None
    try:
        value = int(text)
    except ValueError:
        raise InputError(f"$TAICHI_GCM_THREADS must be a whole number, got {text!r}") from None
    return check_threads(value, "$TAICHI_GCM_THREADS")


def init(arch: str = "cpu", threads: int | None = None, precision: str = "f64",
         debug: bool = False, seed: int = 0) -> str:
    """Initialise Taichi once for this process and return the arch name in use.

    arch      : "cpu" (default), "cuda" or "gpu"
    threads   : CPU threads (default: all cores, or $TAICHI_GCM_THREADS)
    precision : "f64", the only one: every kernel and array is f64 (SPEC section 3:
                positions cannot be f32); "f32" is refused
    A second call with the same arch and precision is a no-op (other threads: a warning,
    the threads stay); with another arch it re-initialises Taichi, which invalidates
    every existing scene.
    """
    if arch not in _ARCHS:
        raise InputError(f"unknown Taichi arch {arch!r}; use one of cpu, cuda, gpu")
    if precision == "f32":
        raise InputError("precision 'f32' is not supported: the engine is f64 (every kernel and array; SPEC "
                         "section 3: a quasi-static step moves a particle below f32's resolution); typed f32 "
                         "storage (e.g. point forces) is future work and must be shown by the error-vs-run-time study")
    if precision != "f64":
        raise InputError(f"unknown precision {precision!r}; the engine is f64")
    threads = env_threads() if threads is None else check_threads(threads)
    if _state["arch"] == arch and _state["fp"] == precision:
        if threads is not None and _ARCHS[arch] == "cpu" and threads != _running_threads():
            warnings.warn(f"Taichi already runs on {_running_threads()} CPU thread(s) in this process; "
                          f"threads={threads} takes effect in a new process", stacklevel=2)
        return arch
    kwargs = dict(arch=getattr(ti, _ARCHS[arch]),
                  default_fp=ti.f64,
                  default_ip=ti.i32, fast_math=False, random_seed=seed,
                  debug=debug, log_level=ti.WARN, offline_cache=True)
    if threads is not None and _ARCHS[arch] == "cpu":
        kwargs["cpu_max_num_threads"] = int(threads)
    if _state["arch"] is not None:
        ti.reset()
    ti.init(**kwargs)
    _state["generation"] += 1
    _state["arch"], _state["fp"] = arch, precision
    return arch


def _running_threads() -> int | None:
    try:
        return int(ti.lang.impl.current_cfg().cpu_max_num_threads)
    except Exception:                                         # pragma: no cover - Taichi internals
        return None


def ensure_init() -> None:
    """Initialise with the defaults unless the user already did."""
    if _state["arch"] is None:
        init()


def generation() -> int:
    """How many times Taichi was initialised in this process (fields of an older one are gone)."""
    return _state["generation"]


def current_arch() -> str | None:
    """The arch given to the last ``init`` (None before the first)."""
    return _state["arch"]


def current_settings() -> dict:
    """The arch and default float precision of the running Taichi (None before init)."""
    return dict(arch=_state["arch"], precision=_state["fp"])
