"""Reading and validating what a taichi-gcm run wrote to its run directory.

The engine writes (see ``docs/render.md`` for the full format):

- ``result.json``   -- test kind, material set, counts, strengths and ``geometry``;
- ``history.csv``   -- one row per recorded step (strains compression positive);
- ``cracks.csv``    -- one row per cracked bond point, sorted by step, bond, point;
- ``particles.npz`` -- initial and final particle state, bonds, bond-point state, walls;
- ``snapshots/step_XXXXXXXX.npz`` -- optional intermediate states.

Each loader checks what it reads and raises a ``render.errors`` exception that names
the offending file, so a garbled run fails with one clear line instead of a traceback
from deep inside VTK or matplotlib. Nothing here imports pyvista or matplotlib.
"""

from __future__ import annotations

import json
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.rundir.formats import CRACK_COLUMNS, CRACK_MODES, HISTORY_BASE_COLUMNS, HISTORY_COLUMNS  # noqa: F401

from .errors import RunDirNotFoundError, RunFileError, RunFileNotFoundError

PARTICLE_KEYS = (
    "x_initial", "x", "r", "v", "w", "bonds", "point_state",
    "wall_point", "wall_normal", "wall_kind",
)
SNAPSHOT_KEYS = tuple(k for k in PARTICLE_KEYS if k not in ("x_initial", "bonds"))
_SNAPSHOT_RE = re.compile(r"^step_(\d+)\.npz$")


@dataclass(frozen=True)
class Geometry:
    """Specimen outline, from ``result.json["geometry"]``.

    kind: ``"cylinder"`` (axis z, base at z=0, axis through x=y=0) or ``"disc"``
    (Brazilian disc: axis along y, y in [-t/2, t/2], centre (0, 0, D/2)).
    diameter: D [m]. length: cylinder height or disc thickness [m].
    """

    kind: str
    diameter: float
    length: float

    @property
    def radius(self) -> float:
        """Specimen radius D/2 [m]."""
        return 0.5 * self.diameter

    @property
    def center(self) -> np.ndarray:
        """Centre of the specimen, shape (3,) [m]."""
        if self.kind == "cylinder":
            return np.array([0.0, 0.0, 0.5 * self.length])
        return np.array([0.0, 0.0, self.radius])

    @property
    def axis(self) -> np.ndarray:
        """Unit axis of the specimen's circular faces, shape (3,)."""
        return np.array([0.0, 0.0, 1.0]) if self.kind == "cylinder" else np.array([0.0, 1.0, 0.0])

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box, shape (2, 3): [min corner, max corner] [m]."""
        r, h = self.radius, self.length
        if self.kind == "cylinder":
            return np.array([[-r, -r, 0.0], [r, r, h]])
        return np.array([[-r, -0.5 * h, 0.0], [r, 0.5 * h, 2.0 * r]])


@dataclass(frozen=True)
class Cracks:
    """The crack log: one entry per cracked bond point, in file order (sorted by step).

    bond, point, step: (K,) int. mode: (K,) int8, 0 tension / 1 shear (index into
    ``CRACK_MODES``). position: (K, 3) [m]. normal: (K, 3) unit normal of the bond
    plane. rb: (K,) bond radius [m]. disc_scale: a point's disc radius over rb,
    sqrt(1 / points per bond), so each disc has its point's share of the bond area
    (1 where the run does not say how many points a bond has).
    """

    bond: np.ndarray
    point: np.ndarray
    mode: np.ndarray
    step: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    rb: np.ndarray
    disc_scale: float = 1.0

    @property
    def disc_radius(self) -> np.ndarray:
        return self.rb * self.disc_scale

    def __len__(self) -> int:
        return int(self.step.shape[0])

    def select(self, mask: np.ndarray) -> "Cracks":
        """A new ``Cracks`` holding the rows where ``mask`` (K,) bool (or an index array) is set."""
        rows = {f: getattr(self, f)[mask] for f in self.__dataclass_fields__ if f != "disc_scale"}
        return Cracks(**rows, disc_scale=self.disc_scale)

    def count(self, mode: str) -> int:
        """Number of cracked points of ``mode`` ("tension" or "shear")."""
        return int(np.count_nonzero(self.mode == CRACK_MODES.index(mode)))


def require_run_dir(run_dir: str | Path) -> Path:
    """The run directory as a ``Path``; raises ``RunDirNotFoundError`` if it is not a directory."""
    path = Path(run_dir)
    if not path.is_dir():
        raise RunDirNotFoundError(f"run directory not found: {path}")
    return path


def _require_file(run_dir: str | Path, name: str) -> Path:
    path = require_run_dir(run_dir) / name
    if not path.is_file():
        raise RunFileNotFoundError(f"{path}: missing (the run directory has no {name})")
    return path


def load_result(run_dir: str | Path) -> dict:
    """``result.json`` as a dict, with ``"test"`` and ``"geometry"`` checked."""
    path = _require_file(run_dir, "result.json")
    try:
        result = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RunFileError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(result, dict):
        raise RunFileError(f"{path}: expected a JSON object, got {type(result).__name__}")
    if result.get("test") not in LAB_TESTS:
        raise RunFileError(
            f"{path}: 'test' must be {', '.join(LAB_TESTS)}, got {result.get('test')!r}")
    geometry_of(result, path)  # validates
    return result


def geometry_of(result: dict, source: str | Path = "result.json") -> Geometry:
    """The ``Geometry`` described by ``result["geometry"]``; ``source`` names the file in errors."""
    geo = result.get("geometry")
    if not isinstance(geo, dict):
        raise RunFileError(f"{source}: missing 'geometry' object")
    kind = geo.get("kind")
    length_key = {"cylinder": "height", "disc": "thickness"}.get(kind)
    if length_key is None:
        raise RunFileError(f"{source}: geometry 'kind' must be cylinder or disc, got {kind!r}")
    values = []
    for key in ("diameter", length_key):
        value = geo.get(key)
        if not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
            raise RunFileError(f"{source}: geometry '{key}' must be a positive number [m], got {value!r}")
        values.append(float(value))
    return Geometry(kind, values[0], values[1])


def _read_csv(path: Path, columns: tuple[str, ...], text_columns: tuple[str, ...] = ()) -> dict:
    """Columns of a CSV with a header line, as a dict of 1-D arrays keyed by name.

    Columns may come in any order; extra columns are ignored; a missing column is an error.
    """
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RunFileError(f"{path}: not a text CSV file") from None
    except OSError as exc:
        raise RunFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    all_lines = text.splitlines(keepends=True)
    if not text.strip():
        raise RunFileError(f"{path}: the file is empty (not even a header line)")
    header = all_lines[0].strip()
    names = [h.strip() for h in header.split(",")]
    missing = [c for c in columns if c not in names]
    if missing:
        raise RunFileError(f"{path}: header lacks column(s) {', '.join(missing)} (header: {header!r})")
    if not text.endswith("\n"):                    # taichi-gcm ends every row with a line end
        raise RunFileError(f"{path}: the last line (line {len(all_lines)}) has no line end: the file was "
                           "cut mid-row")
    dtype = [(n, "U16" if n in text_columns else "f8") for n in names]
    try:
        lines = [ln for ln in all_lines[1:] if ln.strip()]
        if not lines:
            table = np.zeros(0, dtype=dtype)
        else:
            table = np.loadtxt(lines, delimiter=",", dtype=dtype, ndmin=1)
    except ValueError as exc:
        raise RunFileError(f"{path}: unreadable row ({exc})") from None
    out = {c: table[c] for c in columns}
    for c in columns:
        if c not in text_columns and not np.all(np.isfinite(out[c])):
            raise RunFileError(f"{path}: column {c} has NaN or Inf values")
    return out


def load_history(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``history.csv`` as a dict of (S,) float arrays keyed by ``HISTORY_BASE_COLUMNS`` (what the
    renderer draws; runs written before the later columns read as well)."""
    path = _require_file(run_dir, "history.csv")
    hist = _read_csv(path, HISTORY_BASE_COLUMNS)
    if hist["step"].size == 0:
        raise RunFileError(f"{path}: no data rows")
    return hist


def peak_step(run_dir: str | Path, result: dict | None = None) -> int:
    """The step of the peak of a run: largest value of its test's loading curve
    (``LabTest.curve``: axial stress, or the platen load of the Brazilian test) in
    ``history.csv``, the first such row on a tie."""
    result = load_result(run_dir) if result is None else result
    hist = load_history(run_dir)
    column = LAB_TESTS[result["test"]].curve
    return int(hist["step"][int(np.argmax(hist[column]))])


def load_cracks(run_dir: str | Path) -> Cracks:
    """``cracks.csv`` as ``Cracks`` (an intact run has a header-only file: zero rows)."""
    path = _require_file(run_dir, "cracks.csv")
    table = _read_csv(path, CRACK_COLUMNS, text_columns=("mode",))
    mode_text = np.char.strip(table["mode"])
    mode = np.full(mode_text.shape, -1, dtype=np.int8)
    for i, name in enumerate(CRACK_MODES):
        mode[mode_text == name] = i
    if np.any(mode < 0):
        bad = mode_text[mode < 0][0]
        raise RunFileError(f"{path}: mode must be tension or shear, got {str(bad)!r}")
    normal = np.stack([table["nx"], table["ny"], table["nz"]], axis=1)
    norm = np.linalg.norm(normal, axis=1)
    if np.any(norm < 1e-12):
        raise RunFileError(f"{path}: a crack has a zero normal (row {int(np.argmin(norm)) + 2})")
    if np.any(table["rb"] <= 0):
        raise RunFileError(f"{path}: bond radius rb must be positive")
    step = table["step"].astype(np.int64)
    if np.any(np.diff(step) < 0):
        raise RunFileError(f"{path}: rows are not sorted by step")
    return Cracks(
        bond=table["bond"].astype(np.int64), point=table["point"].astype(np.int64), mode=mode,
        step=step, position=np.stack([table["x"], table["y"], table["z"]], axis=1),
        normal=normal / norm[:, None], rb=table["rb"].astype(float), disc_scale=_disc_scale(run_dir),
    )


def _disc_scale(run_dir) -> float:
    """sqrt(1 / points_per_bond) from result.json, 1 when it is absent or unreadable."""
    try:
        points = int(json.loads((Path(run_dir) / "result.json").read_text()).get("points_per_bond", 1))
    except (OSError, ValueError, TypeError, AttributeError):
        return 1.0
    return float(np.sqrt(1.0 / points)) if points >= 1 else 1.0


def _load_npz(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in keys if k not in data.files]
            if missing:
                raise RunFileError(f"{path}: missing array(s) {', '.join(missing)}")
            return {k: np.asarray(data[k]) for k in keys}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as exc:
        if isinstance(exc, RunFileError):
            raise
        raise RunFileError(f"{path}: not a readable .npz archive ({exc})") from None


def _check_shapes(path: Path, arrays: dict, n_bonds: int | None) -> None:
    """Shapes: x, v, w (N,3); r (N,); point_state (M,P); walls (W,3), (W,3), (W,)."""
    n = arrays["x"].shape[0]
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
    n_walls = arrays["wall_kind"].shape[0]
    for key, shape in (("wall_point", (n_walls, 3)), ("wall_normal", (n_walls, 3)),
                       ("wall_kind", (n_walls,))):
        if arrays[key].shape != shape:
            raise RunFileError(f"{path}: '{key}' has shape {arrays[key].shape}, expected {shape}")


def load_particles(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``particles.npz`` as a dict keyed by ``PARTICLE_KEYS`` (shapes checked).

    x_initial, x, v, w: (N, 3) [m, m, m/s, rad/s]; r: (N,) [m]; bonds: (M, 2) int;
    point_state: (M, P) int8 (0 intact, 1 tension crack, 2 shear crack); wall_point,
    wall_normal: (W, 3) [m, unit inward]; wall_kind: (W,) int (0 platen, 1 membrane).
    """
    path = _require_file(run_dir, "particles.npz")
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
    snap_dir = require_run_dir(run_dir) / "snapshots"
    if not snap_dir.is_dir():
        return []
    found = []
    for path in snap_dir.iterdir():
        match = _SNAPSHOT_RE.match(path.name)
        if match and path.is_file():
            found.append((int(match.group(1)), path))
    return sorted(found)


def load_snapshot(path: str | Path, n_bonds: int | None = None,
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


def final_step(result: dict, history: dict | None = None) -> int:
    """Step of the final state: ``result["steps"]``, else the last history step, else 0."""
    steps = result.get("steps")
    if isinstance(steps, (int, float)) and np.isfinite(steps):
        return int(steps)
    if history is not None and history["step"].size:
        return int(history["step"][-1])
    return 0
