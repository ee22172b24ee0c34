"""Reading the states a run directory holds: ``particles.npz`` (the initial and final state),
``snapshots/step_XXXXXXXX.npz`` (intermediate states) and the listing of ``checkpoints/``.

Part of the run directory's reader (``taichi_gcm.rundir.reader`` re-exports it): NumPy only,
no Taichi. Each array file is checked (archive readable, arrays present, shapes consistent)
and refused with a ``RunFileError`` naming the file, never with a NumPy or zip traceback. A
checkpoint's contents are read by ``taichi_gcm.rundir.checkpoint`` (it rebuilds a solver,
hence Taichi); here they are only listed.
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np

from taichi_gcm.errors import RunDirNotFoundError, RunFileError, RunFileNotFoundError
from taichi_gcm.rundir.formats import CHECKPOINT_DIR, SNAPSHOT_DIR

PARTICLES_FILE = "particles.npz"
PARTICLE_KEYS = (
    "x_initial", "x", "r", "v", "w", "bonds", "point_state",
    "wall_point", "wall_normal", "wall_kind",
)
SNAPSHOT_KEYS = tuple(k for k in PARTICLE_KEYS if k not in ("x_initial", "bonds"))
_SNAPSHOT_RE = re.compile(r"^step_(\d+)\.npz$")
CHECKPOINT_RE = re.compile(r"^ckpt-(\d{10})\.ckpt$")


def require_run_dir(run_dir: str | Path) -> Path:
    """The run directory as a ``Path``; ``RunDirNotFoundError`` if it is not a directory."""
    path = Path(run_dir)
    if not path.is_dir():
        raise RunDirNotFoundError(f"run directory not found: {path}")
    return path


def require_file(run_dir: str | Path, name: str) -> Path:
    """``run_dir / name``; ``RunFileNotFoundError`` naming it if the run has no such file."""
    path = require_run_dir(run_dir) / name
    if not path.is_file():
        raise RunFileNotFoundError(f"{path}: missing (the run directory has no {name})")
    return path


def _load_npz(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise RunFileError(f"{path}: a single array, not an .npz archive of named arrays")
            missing = [k for k in keys if k not in data.files]
            if missing:
                raise RunFileError(f"{path}: missing array(s) {', '.join(missing)}")
            return {k: np.asarray(data[k]) for k in keys}
    except RunFileError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError):
        raise RunFileError(f"{path}: not a readable .npz archive (damaged, cut short, or not written "
                           "by taichi-gcm)") from None


def _check_shapes(path: Path, arrays: dict, n_bonds: int | None) -> None:
    """Shapes: x, v, w (N,3); r (N,); point_state (M,P); walls (W,3), (W,3), (W,)."""
    n = arrays["x"].shape[0] if arrays["x"].ndim else 0
    expect = {"x": (n, 3), "r": (n,), "v": (n, 3), "w": (n, 3)}
    if "x_initial" in arrays:
        expect["x_initial"] = (n, 3)
    if n_bonds is not None and "bonds" in arrays:
        expect["bonds"] = (n_bonds, 2)
    for key, shape in expect.items():
        if arrays[key].shape != shape:
            raise RunFileError(f"{path}: '{key}' has shape {arrays[key].shape}, expected {shape}")
    ps = arrays["point_state"]
    if ps.ndim != 2 or (n_bonds is not None and ps.shape[0] != n_bonds):
        raise RunFileError(f"{path}: 'point_state' has shape {ps.shape}, expected ({n_bonds}, P)")
    n_walls = arrays["wall_kind"].shape[0] if arrays["wall_kind"].ndim else -1
    for key, shape in (("wall_point", (n_walls, 3)), ("wall_normal", (n_walls, 3)),
                       ("wall_kind", (n_walls,))):
        if arrays[key].shape != shape:
            raise RunFileError(f"{path}: '{key}' has shape {arrays[key].shape}, expected {shape}")


def read_particles(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``particles.npz`` as a dict keyed by ``PARTICLE_KEYS`` (shapes checked).

    x_initial, x, v, w: (N, 3) [m, m, m/s, rad/s]; r: (N,) [m]; bonds: (M, 2) int64;
    point_state: (M, P) int8 (0 intact, 1 tension crack, 2 shear crack); wall_point,
    wall_normal: (W, 3) [m, unit inward]; wall_kind: (W,) int (0 platen, 1 membrane).
    """
    path = require_file(run_dir, PARTICLES_FILE)
    arrays = _load_npz(path, PARTICLE_KEYS)
    bonds = arrays["bonds"]
    if bonds.ndim != 2 or bonds.shape[1] != 2:
        raise RunFileError(f"{path}: 'bonds' has shape {bonds.shape}, expected (M, 2)")
    _check_shapes(path, arrays, bonds.shape[0])
    n = arrays["x"].shape[0]
    if bonds.size and (bonds.min() < 0 or bonds.max() >= n):
        raise RunFileError(f"{path}: 'bonds' refers to particles outside 0..{n - 1}")
    arrays["bonds"] = bonds.astype(np.int64)
    return arrays


def list_snapshots(run_dir: str | Path) -> list[tuple[int, Path]]:
    """(step, path) of every ``snapshots/step_XXXXXXXX.npz``, sorted by step (may be empty)."""
    snap_dir = require_run_dir(run_dir) / SNAPSHOT_DIR
    if not snap_dir.is_dir():
        return []
    found = []
    for path in snap_dir.iterdir():
        match = _SNAPSHOT_RE.match(path.name)
        if match and path.is_file():
            found.append((int(match.group(1)), path))
    return sorted(found)


def read_snapshot(path: str | Path, n_bonds: int | None = None,
                  n_particles: int | None = None) -> dict[str, np.ndarray]:
    """One snapshot ``.npz`` as a dict keyed by ``SNAPSHOT_KEYS``; ``n_bonds`` and
    ``n_particles`` (from particles.npz) check point_state and x."""
    path = Path(path)
    if not path.is_file():
        raise RunFileNotFoundError(f"{path}: missing snapshot file")
    arrays = _load_npz(path, SNAPSHOT_KEYS)
    if n_particles is not None and arrays["x"].shape != (n_particles, 3):
        raise RunFileError(f"{path}: 'x' has shape {arrays['x'].shape}, expected ({n_particles}, 3)"
                           " as in particles.npz")
    _check_shapes(path, arrays, n_bonds)
    return arrays


def checkpoint_files(ckpt_dir: str | Path) -> list[tuple[int, Path]]:
    """(step, path) of the checkpoint files ``ckpt-<step, 10 digits>.ckpt`` in ``ckpt_dir``,
    newest first (the order a resume tries them in); empty when there is no such folder."""
    ckpt_dir = Path(ckpt_dir)
    if not ckpt_dir.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in ckpt_dir.iterdir() if (m := CHECKPOINT_RE.match(p.name)) and p.is_file()]
    return sorted(found, reverse=True)


def list_checkpoints(run_dir: str | Path) -> list[tuple[int, Path]]:
    """(step, path) of the checkpoints in ``run_dir/checkpoints``, newest first (may be empty)."""
    return checkpoint_files(require_run_dir(run_dir) / CHECKPOINT_DIR)
