"""Run-directory files: ``history.csv`` (streamed), ``cracks.csv``, ``particles.npz``,
``result.json`` (written last and atomically, so a directory with a result.json is a
finished run and a crash never leaves a half-written one).

The formats are declared in ``taichi_gcm.rundir.formats`` (what ``render/`` and ``analysis/`` read;
described in docs/render.md, "Outputs").
"""
from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.rundir.formats import CRACK_COLUMNS, CRACK_MODES, HISTORY_BASE_COLUMNS, HISTORY_COLUMNS, SNAPSHOT_DIR

MODE_NAMES = dict(zip((schema.POINT_TENSION, schema.POINT_SHEAR), CRACK_MODES))     # point state -> crack mode


_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same directory and a
    rename, so readers see either the old file or the whole new one."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)            # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    return value


def write_json(path: Path, obj: dict) -> None:
    """Atomic JSON (NaN/inf become null: strict JSON for every reader)."""
    atomic_write(path, (json.dumps(_clean(obj), indent=2, allow_nan=False) + "\n").encode())


class HistoryWriter:
    """Streams rows to a CSV file (``history.csv``: ``HISTORY_COLUMNS``; or another
    ``columns``, e.g. membrane.csv's), flushed at every row so an interrupted run keeps
    what it measured. A history row may stop after ``HISTORY_BASE_COLUMNS`` (a scene that
    measures no more: the cube); the columns after it are written as nan."""

    def __init__(self, path: Path | None, columns: tuple = HISTORY_COLUMNS):
        self.names = tuple(columns)
        self.rows: list[tuple] = []
        self._fh = None
        if path is not None:
            self._fh = open(path, "w", newline="")
            self._csv = csv.writer(self._fh)
            self._csv.writerow(self.names)
            self._fh.flush()

    def _full(self, row) -> tuple:
        row = tuple(row)
        if len(row) == len(self.names):
            return row
        if self.names == HISTORY_COLUMNS and len(row) == len(HISTORY_BASE_COLUMNS):
            return row + (math.nan,) * (len(HISTORY_COLUMNS) - len(HISTORY_BASE_COLUMNS))
        raise ValueError(f"a row of {len(row)} values for {len(self.names)} columns")

    def add(self, row: tuple) -> None:
        row = self._full(row)
        self.rows.append(row)
        if self._fh is not None:
            self._csv.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
            self._fh.flush()

    def add_rows(self, rows) -> None:
        """Append many rows (a resumed run's history so far), one flush."""
        for row in rows:
            row = self._full(row)
            self.rows.append(row)
            if self._fh is not None:
                self._csv.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
        if self._fh is not None:
            self._fh.flush()

    def column(self, name: str) -> np.ndarray:
        i = self.names.index(name)
        return np.array([row[i] for row in self.rows], float)

    def columns(self) -> dict[str, np.ndarray]:
        """Every column, as history.csv's reader gives them ({name: (S,) float array})."""
        return {name: self.column(name) for name in self.names}

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def crack_log(cracks: np.ndarray, bond_radius: np.ndarray) -> dict[str, np.ndarray]:
    """Solver.cracks() as the arrays ``rundir.reader.read_cracks`` gives for cracks.csv: bond,
    point, step, mode (0 tension, 1 shear), position, normal (K, 3), rb (the bond radius)."""
    mode = np.where(cracks["mode"] == schema.POINT_TENSION, 0, 1).astype(np.int8)   # CRACK_MODES' index
    return dict(bond=cracks["bond"].astype(np.int64), point=cracks["point"].astype(np.int64), mode=mode,
                step=cracks["step"].astype(np.int64), position=np.asarray(cracks["x"], float).reshape(-1, 3),
                normal=np.asarray(cracks["n"], float).reshape(-1, 3), rb=bond_radius[cracks["bond"]])


def write_cracks(path: Path, cracks: np.ndarray, bond_radius: np.ndarray) -> None:
    """``cracks.csv`` from Solver.cracks() (sorted by step, bond, point)."""
    lines = [",".join(CRACK_COLUMNS)]
    for c in cracks:
        lines.append(f"{c['bond']},{c['point']},{MODE_NAMES[int(c['mode'])]},{c['step']},"
                     + ",".join(f"{v:.9g}" for v in (*c["x"], *c["n"], bond_radius[c["bond"]])))
    atomic_write(path, ("\n".join(lines) + "\n").encode())


def _state_arrays(solver, wall_kind: np.ndarray) -> dict:
    """The particle, bond-point and wall state of particles.npz and of a snapshot."""
    m, st = solver.model, solver.state
    data = st.numpy("particle")
    pint = st.numpy("point_int")[: m.n_bonds, :, columns.PI_STATE].astype(np.int8)
    walls = st.numpy("wall")[: m.n_walls]
    return dict(x=data[:, columns.P_X], r=m.host["r"], v=data[:, columns.P_V], w=data[:, columns.P_W], point_state=pint,
                wall_point=walls[:, columns.W_X], wall_normal=m.host["wall_n"][: m.n_walls], wall_kind=wall_kind)


def _write_npz(path: Path, arrays: dict) -> None:
    import io
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write(path, buf.getvalue())


def write_particles(path: Path, solver, wall_kind: np.ndarray) -> None:
    """``particles.npz``: the final state for rendering and ParaView output."""
    m = solver.model
    _write_npz(path, dict(x_initial=m.host["x0"], bonds=m.host["bonds"], **_state_arrays(solver, wall_kind)))


class SnapshotWriter:
    """``snapshots/step_XXXXXXXX.npz`` every ``every`` loading steps (from the start of
    loading): particles.npz without x_initial and bonds (x, r, v, w (N, 3|-), point_state
    (M, P) int8, wall_point, wall_normal (W, 3), wall_kind (W,)), named by the solver
    step, compressed; read by rundir.reader.read_snapshot."""

    def __init__(self, run_dir: Path, every: int, wall_kind: np.ndarray):
        self.dir, self.every, self.wall_kind = Path(run_dir) / SNAPSHOT_DIR, int(every), wall_kind

    def due(self, load_steps: int) -> bool:
        return self.every > 0 and load_steps % self.every == 0

    def write(self, solver) -> Path:
        self.dir.mkdir(parents=True, exist_ok=True)
        path = self.dir / f"step_{solver.state.step:08d}.npz"
        _write_npz(path, _state_arrays(solver, self.wall_kind))
        return path


def clear_snapshots(run_dir: Path) -> None:
    """Remove an earlier run's snapshots (a series mixing two runs would mislead)."""
    snap_dir = Path(run_dir) / SNAPSHOT_DIR
    if snap_dir.is_dir():
        for path in snap_dir.glob("step_*.npz"):
            path.unlink()
