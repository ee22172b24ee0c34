"""Provenance of a result: what made it, how it was asked for, and where it ran.

``result.json["provenance"]`` holds the taichi-gcm version (and the git commit when the
package runs from a git checkout of its own source), the Taichi, NumPy and Python
versions, the command line or API call, the Material values used, the arch Taichi
really runs on (``--arch cuda`` on a machine without a GPU falls back to the CPU, and
says so here), the CPU threads, the host, and when the run started. A resumed run keeps
the first segment's provenance and lists each resume under ``resumes``.
"""
from __future__ import annotations

import functools
import platform
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import asdict, is_dataclass
from pathlib import Path

_command: ContextVar = ContextVar("taichi_gcm_command", default=None)


def set_command(command: list[str]):
    """Record ``command`` (e.g. ["taichi-gcm", "run", ...]) as what asks for the runs made
    from now on (the CLI sets it); returns the token for ``reset_command``."""
    return _command.set(list(command))


def reset_command(token) -> None:
    _command.reset(token)


@contextmanager
def invoked_as(command: list[str]):
    """``set_command`` for the ``with`` block."""
    token = set_command(command)
    try:
        yield
    finally:
        reset_command(token)


def command(api_call: str | None = None):
    """The command line set by ``invoked_as``; otherwise the API call and the Python
    process's own command line."""
    cmd = _command.get()
    if cmd is not None:
        return list(cmd)
    return dict(api=api_call, python_argv=list(sys.argv))


def call_repr(function: str, *args, **kwargs) -> str:
    """``function(arg, key=value)`` for the record of an API call."""
    parts = [repr(a) for a in args] + [f"{k}={v!r}" for k, v in kwargs.items()]
    return f"{function}({', '.join(parts)})"


def utc_now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


@functools.lru_cache(maxsize=1)
def software() -> dict:
    """Versions of taichi-gcm (with its git commit, or None) and of what it runs on."""
    import numpy as np
    import taichi as ti
    from taichi_gcm.version import __version__
    commit, dirty = _git()
    version = ti.__version__
    return dict(taichi_gcm=__version__, git_commit=commit, git_dirty=dirty,
                taichi=".".join(map(str, version)) if isinstance(version, tuple) else str(version),
                numpy=np.__version__, python=platform.python_version(), platform=platform.platform())


def _git() -> tuple[str | None, bool | None]:
    """HEAD of the source tree when the package runs from its own git checkout (not an
    installed copy that happens to sit inside some other repository); no git: None."""
    root = Path(__file__).resolve().parents[2]           # taichi_gcm/rundir/provenance.py -> the checkout
    if not (root / ".git").exists() or not (root / "pyproject.toml").is_file():
        return None, None
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head.stdout.strip() or None, (bool(status.stdout.strip()) if status.returncode == 0 else None)


def runtime() -> dict:
    """Where this process runs the engine: the arch Taichi really initialised (after any
    fallback), the one asked for, the precision, the CPU threads and the host."""
    from taichi_gcm.engine.backend import current_settings
    asked = current_settings()
    arch = taichi_arch = threads = None
    try:
        import taichi as ti
        cfg = ti.lang.impl.current_cfg()
        taichi_arch = getattr(cfg.arch, "name", str(cfg.arch))
        arch = "cpu" if taichi_arch in ("x64", "arm64") else taichi_arch
        threads = int(cfg.cpu_max_num_threads) if arch == "cpu" else None
    except Exception:                                         # pragma: no cover - Taichi internals
        pass
    return dict(arch=arch, taichi_arch=taichi_arch, arch_requested=asked["arch"], precision=asked["precision"],
                threads=threads, host=socket.gethostname())


def collect(command, material=None) -> dict:
    """The provenance of a run that starts now (call after Taichi is initialised)."""
    mat = asdict(material) if is_dataclass(material) else (dict(material) if material is not None else None)
    return dict(**software(), command=command, started_utc=utc_now(), material=mat, **runtime())


def resumed(original: dict | None, command, from_step: int) -> dict:
    """The provenance of a resumed run: the first segment's, plus this resume (its own
    command, time, arch, threads and host) appended to ``resumes``."""
    now = dict(command=command, started_utc=utc_now(), from_step=int(from_step), taichi_gcm=software()["taichi_gcm"],
               git_commit=software()["git_commit"], **runtime())
    prov = dict(original) if original else dict(**software(), command=None, started_utc=None, material=None,
                                                **runtime(), note="written before taichi-gcm recorded provenance")
    prov["resumes"] = [*prov.get("resumes", []), now]
    return prov
