"""Checkpoints of a lab-test run: the whole state at a synchronisation point, written
atomically, read back exactly, refused when foreign, old or damaged.

File layout (``RUN_DIR/checkpoints/ckpt-<step, 10 digits>.ckpt``)::

    offset  size  what
    0       8     magic b"TGCMCKPT"
    8       4     format version, uint32 little endian (FORMAT_VERSION)
    12      8     payload length in bytes, uint64 little endian
    20      32    SHA-256 of the payload
    52      ...   payload: an uncompressed .npz (NumPy zip, no pickles)

The payload holds one JSON string ``meta`` (kind, step, the run's recipe: request,
material, scene and load settings, labels; the driver's scalars; the history rows so
far; solver counters; a digest of every Model array) and the arrays: ``state/<name>``
for every State ndarray (exact shapes, so capacities and lists continue unchanged),
``solver/reconstructed`` (crack events rebuilt after a log overflow), ``solver/wall_const``,
``solver/wall_followed``, ``solver/wall_reach`` (only where the host moved or resized walls:
``Solver.wall_geometry``), ``driver/<name>``
(reference positions of the protocol) and ``assembly/x|r|edges`` (the specimen the
Model is rebuilt from; the rebuilt Model's arrays must match the stored digests).

A checkpoint is taken only where the solver has just synchronised (at a measurement),
so a resumed run executes exactly the same kernel launches as an uninterrupted one.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import struct
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import taichi as ti

from taichi_gcm.errors import InputError
from taichi_gcm.engine import schema
from taichi_gcm.engine.model import State, to_nd
from taichi_gcm.genesis.assembly import Assembly
from taichi_gcm.rundir.formats import CHECKPOINT_DIR
from taichi_gcm.rundir.states import CHECKPOINT_RE, checkpoint_files  # noqa: F401  (the one listing of checkpoints/)
from taichi_gcm.rundir.writer import HISTORY_COLUMNS, atomic_write
from taichi_gcm.engine.crack_log import CRACK_DTYPE

MAGIC = b"TGCMCKPT"
FORMAT_VERSION = 1
KIND = "taichi-gcm lab-test checkpoint"
HEADER = struct.Struct("<8sIQ32s")               # magic, version, payload length, sha256
KEEP = 2                                         # checkpoints kept in a run directory
CKPT_DIR = CHECKPOINT_DIR
WALL_GEOMETRY = ("wall_const", "wall_followed", "wall_reach")   # Solver.wall_geometry()
_TI_DTYPES = {np.dtype(np.float64): ti.f64, np.dtype(np.float32): ti.f32,
              np.dtype(np.int32): ti.i32, np.dtype(np.int64): ti.i64}


class CheckpointError(InputError):
    """A checkpoint file that cannot be used (foreign, other version, truncated, corrupt)."""


@dataclass
class Checkpoint:
    """A checkpoint read back: its file, the JSON ``meta`` and the arrays by name."""

    path: Path
    meta: dict
    arrays: dict

    @property
    def step(self) -> int:
        return int(self.meta["step"])


# ---------------------------------------------------------------------- file format
def encode(meta: dict, arrays: dict) -> bytes:
    """The bytes of a checkpoint file holding ``meta`` (JSON-able) and ``arrays``."""
    buf = io.BytesIO()
    meta = dict(meta, kind=KIND, format_version=FORMAT_VERSION)
    np.savez(buf, meta=np.array(json.dumps(meta, default=_json_default)), **arrays)
    payload = buf.getvalue()
    return HEADER.pack(MAGIC, FORMAT_VERSION, len(payload), hashlib.sha256(payload).digest()) + payload


def decode(data: bytes, path) -> Checkpoint:
    """Check magic, version, length and checksum; return the Checkpoint or raise
    CheckpointError saying what is wrong with ``path``."""
    path = Path(path)
    if len(data) < HEADER.size:
        raise CheckpointError(f"{path}: {len(data)} bytes, too short to be a taichi-gcm checkpoint")
    magic, version, length, digest = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise CheckpointError(f"{path}: not a taichi-gcm checkpoint (starts with {data[:8]!r})")
    if version != FORMAT_VERSION:
        raise CheckpointError(f"{path}: checkpoint format version {version}; this taichi-gcm reads version "
                              f"{FORMAT_VERSION} only (resume it with the version that wrote it)")
    payload = data[HEADER.size:]
    if len(payload) != length:
        raise CheckpointError(f"{path}: truncated checkpoint ({len(payload)} of {length} payload bytes)")
    if hashlib.sha256(payload).digest() != digest:
        raise CheckpointError(f"{path}: corrupt checkpoint (SHA-256 checksum mismatch)")
    try:
        with np.load(io.BytesIO(payload), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta")))
    except (ValueError, KeyError, OSError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint payload ({exc})") from None
    if meta.get("kind") != KIND:
        raise CheckpointError(f"{path}: checkpoint of kind {meta.get('kind')!r}, expected {KIND!r}")
    return Checkpoint(path, meta, arrays)


def read(path) -> Checkpoint:
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot read checkpoint ({exc.strerror})") from None
    return decode(data, path)


def _json_default(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON-serialisable in a checkpoint: {type(value).__name__}")


# ---------------------------------------------------------------------- run directory
def load_latest(ckpt_dir, driver_scalars=()) -> tuple[Checkpoint, list[str]]:
    """The newest checkpoint that reads back intact (``validate``: with the driver scalars a
    resume needs), and why each newer one was skipped."""
    files = checkpoint_files(ckpt_dir)
    if not files:
        raise CheckpointError(f"{ckpt_dir}: no checkpoint files (ckpt-*.ckpt); was the run started with "
                              "--checkpoint-every N?")
    skipped = []
    for _, path in files:
        try:
            ckpt = read(path)
            validate(ckpt, driver_scalars)
            return ckpt, skipped
        except CheckpointError as exc:
            skipped.append(str(exc))
    raise CheckpointError(f"{ckpt_dir}: no usable checkpoint: " + "; ".join(skipped))


_RECIPE_KEYS = {"test": str, "material": dict, "scene": dict, "load": dict, "label": dict, "geometry": dict}
_SOLVER_KEYS = ("step", "rebuilds", "overruns", "sync_every")


def validate(ckpt: Checkpoint, driver_scalars=()) -> Checkpoint:
    """Check everything a resume reads from ``ckpt`` (keys, types, array names, dtypes and
    shapes, the stored assembly, the driver's ``driver_scalars``: the runner's
    ``Driver.required_scalars()``) before the run directory is touched; CheckpointError
    ("incomplete checkpoint: ...") naming the file otherwise. A checksum proves the bytes
    are the ones written, not that the writer wrote all a resume needs."""

    def bad(why):
        return CheckpointError(f"{ckpt.path}: incomplete checkpoint: {why}")

    def whole(where, value, lo=0):
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise bad(f"{where} must be a whole number >= {lo}, got {value!r}")

    meta, arrays = ckpt.meta, ckpt.arrays
    for key, kind in (("step", int), ("every", int), ("recipe", dict), ("model_digest", dict), ("solver", dict),
                      ("driver", dict), ("history", list)):
        if key not in meta:
            raise bad(f"meta lacks {key!r}")
        if not isinstance(meta[key], kind) or isinstance(meta[key], bool):
            raise bad(f"meta {key!r} must be of type {kind.__name__}, got {type(meta[key]).__name__}")
    whole("meta 'step'", meta["step"])
    whole("meta 'every'", meta["every"], 1)
    recipe = meta["recipe"]
    for key, kind in _RECIPE_KEYS.items():
        if not isinstance(recipe.get(key), kind):
            raise bad(f"recipe {key!r} missing or not a {kind.__name__}")
    solver = meta["solver"]
    for key in _SOLVER_KEYS:
        whole(f"solver {key!r}", solver.get(key), 1 if key == "sync_every" else 0)
    if solver["step"] != meta["step"]:
        raise bad(f"solver step {solver['step']} differs from the checkpoint's step {meta['step']}")
    layout = solver.get("state_layout")
    if not isinstance(layout, dict) or not layout:
        raise bad("solver 'state_layout' missing or empty")
    for name in layout:
        a = arrays.get(f"state/{name}")
        if a is None:
            raise bad(f"array 'state/{name}' missing")
        if a.dtype not in _TI_DTYPES:
            raise bad(f"array 'state/{name}' has unsupported dtype {a.dtype}")
    rec = arrays.get("solver/reconstructed")
    if rec is None or rec.dtype != CRACK_DTYPE:
        raise bad("array 'solver/reconstructed' missing or of another dtype")
    missing = [k for k in driver_scalars if k not in meta["driver"]]
    if missing:
        raise bad(f"driver lacks {', '.join(map(repr, missing))}")
    for k in meta.get("driver_arrays", []):
        if f"driver/{k}" not in arrays:
            raise bad(f"array 'driver/{k}' missing")
    for i, row in enumerate(meta["history"]):
        if not isinstance(row, list) or len(row) != len(HISTORY_COLUMNS) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in row):
            raise bad(f"history row {i} is not {len(HISTORY_COLUMNS)} numbers")
    if not isinstance(meta.get("elapsed_s", 0.0), (int, float)):
        raise bad("meta 'elapsed_s' is not a number")
    names = [f"assembly/{k}" for k in ("x", "r", "edges")]
    if any(k not in arrays for k in names):
        raise bad(f"array(s) {', '.join(k for k in names if k not in arrays)} missing")
    try:
        Assembly(*(arrays[k] for k in names), recipe["geometry"])
    except InputError as exc:
        raise bad(f"stored {exc}") from None
    return ckpt


def clear(ckpt_dir, temporaries_only: bool = False) -> None:
    """Remove the checkpoints, resume log and half-written temporaries of an earlier run
    (only the temporaries a kill during a write left behind, with ``temporaries_only``)."""
    ckpt_dir = Path(ckpt_dir)
    if not ckpt_dir.is_dir():
        return
    for p in ckpt_dir.iterdir():
        temporary = p.name.startswith(".ckpt-") and p.name.endswith(".tmp")
        if temporary or (not temporaries_only and (CHECKPOINT_RE.match(p.name) or p.name == "resume.log")):
            p.unlink(missing_ok=True)


# ---------------------------------------------------------------------- engine state
def model_digest(model) -> dict:
    """SHA-256 of every Model array (with shape and dtype), the Model's scalars and its
    compiled features (features.Features, the record the kernels are specialised on)."""
    out = {}
    for name, nd in sorted(model.nd.items()):
        a = np.ascontiguousarray(nd.to_numpy())
        h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
        out[name] = h.hexdigest()
    out["scalars"] = [model.mode, float(model.dt), float(model.alpha), float(model.max_move), model.n_particles,
                      model.n_bonds, model.n_points, model.n_walls]
    out["features"] = model.features.as_dict()
    return out


def solver_arrays(solver) -> tuple[dict, dict]:
    """(arrays, meta) of a Solver's State and counters, to store."""
    arrays, layout = {}, {}
    for name, nd in solver.state.nd.items():
        a = nd.to_numpy()
        arrays[f"state/{name}"] = a
        layout[name] = int(schema.vector_width(name) > 0)  # trailing axis a Taichi vector (schema.py)
    arrays["solver/reconstructed"] = solver.reconstructed
    # walls the host moved or resized (a membrane that follows the specimen); none otherwise
    arrays.update({f"solver/{k}": v for k, v in solver.wall_geometry().items()})
    meta = dict(step=int(solver.state.step), rebuilds=int(solver.rebuilds), overruns=int(solver.overruns),
                sync_every=int(solver.sync_every), state_layout=layout)
    return arrays, meta


def restore_solver(solver, ckpt: Checkpoint) -> None:
    """Replace ``solver``'s State and counters with the checkpoint's (exact shapes)."""
    meta, arrays = ckpt.meta["solver"], ckpt.arrays
    if int(meta["sync_every"]) != solver.sync_every:
        raise CheckpointError(f"{ckpt.path}: written with sync_every {meta['sync_every']}, "
                              f"the solver has {solver.sync_every}")
    nd = {}
    for name, vec_axes in meta["state_layout"].items():
        a = arrays[f"state/{name}"]
        if a.dtype not in _TI_DTYPES:
            raise CheckpointError(f"{ckpt.path}: state array {name} has unsupported dtype {a.dtype}")
        nd[name] = to_nd(a, _TI_DTYPES[a.dtype], a.shape[-1] if vec_axes else 0)
    rec = arrays["solver/reconstructed"]
    if rec.dtype != CRACK_DTYPE:
        raise CheckpointError(f"{ckpt.path}: reconstructed crack records have dtype {rec.dtype}")
    walls = {k: arrays[f"solver/{k}"] for k in WALL_GEOMETRY if f"solver/{k}" in arrays}
    if walls and len(walls) != len(WALL_GEOMETRY):
        raise CheckpointError(f"{ckpt.path}: incomplete checkpoint: wall geometry arrays "
                              f"{', '.join(sorted(walls))} without the rest of {', '.join(WALL_GEOMETRY)}")
    try:
        solver.restore(State(nd, step=int(meta["step"])), meta["rebuilds"], meta["overruns"], rec, walls=walls)
    except InputError as exc:
        raise CheckpointError(f"{ckpt.path}: {exc}") from None


class Checkpointer:
    """Writes a run's checkpoints every ``every`` steps into ``ckpt_dir``, keeping KEEP.

    ``recipe`` (JSON-able) and ``assembly`` (x, r, edges arrays) are what a resume needs
    to rebuild the Model; they are stored in every file.
    """

    def __init__(self, ckpt_dir, every: int, recipe: dict, assembly: dict):
        if int(every) < 1:
            raise InputError(f"checkpoint interval must be >= 1 step, got {every}")
        self.dir = Path(ckpt_dir)
        self.every = int(every)
        self.recipe = recipe
        self.assembly = {f"assembly/{k}": np.asarray(v) for k, v in assembly.items()}
        self.digest = None
        self.last_bytes = 0
        self.times_s: list[float] = []

    def due(self, step: int) -> bool:
        return step > 0 and step % self.every == 0

    def save(self, solver, driver_meta: dict, driver_arrays: dict, history_rows: list,
             elapsed_s: float) -> Path:
        import time
        t0 = time.perf_counter()
        self.dir.mkdir(parents=True, exist_ok=True)
        if self.digest is None:
            self.digest = model_digest(solver.model)
        arrays, solver_meta = solver_arrays(solver)
        arrays.update(self.assembly)
        arrays.update({f"driver/{k}": np.asarray(v) for k, v in driver_arrays.items() if v is not None})
        meta = dict(step=solver_meta["step"], every=self.every, recipe=self.recipe, model_digest=self.digest,
                    solver=solver_meta, driver=driver_meta, history=history_rows, elapsed_s=elapsed_s,
                    driver_arrays=[k for k, v in driver_arrays.items() if v is not None])
        data = encode(meta, arrays)
        path = self.dir / f"ckpt-{solver_meta['step']:010d}.ckpt"
        atomic_write(path, data)
        for _, old in checkpoint_files(self.dir)[KEEP:]:
            old.unlink(missing_ok=True)
        self.last_bytes = len(data)
        self.times_s.append(time.perf_counter() - t0)
        return path


def check_model(model, ckpt: Checkpoint) -> None:
    """Refuse a resume whose rebuilt Model differs from the one the checkpoint ran."""
    expected = ckpt.meta["model_digest"]
    got = model_digest(model)
    bad = [k for k in sorted(set(expected) | set(got)) if expected.get(k) != got.get(k)]
    if bad:
        raise CheckpointError(f"{ckpt.path}: the Model rebuilt from the checkpoint differs from the one it "
                              f"was written with ({', '.join(bad)}); resume with the taichi-gcm version that "
                              "wrote it")
