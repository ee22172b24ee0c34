"""The one reader of a run directory: every file a run wrote, read back and checked.

The renderer, the crack analytics, ``envelope``, ``table2``, ``resume`` and the Python API read
run directories through this module only, so that a run written by any version of taichi-gcm is
read one way, and a damaged one is refused one way: a ``taichi_gcm.errors.RunDirError`` whose
single line names the file and what is wrong with it (missing, not JSON, cut mid-row, a missing
column, a value that is not a number). Formats: ``taichi_gcm.rundir.formats`` and docs/render.md.

- ``result.json``: ``read_result`` (a dict; ``geometry_of`` its specimen outline);
- ``history.csv``: ``read_history`` (every column of its header, by name; the
  ``HISTORY_BASE_COLUMNS`` required, as runs of every version write them); ``peak_step``;
- ``cracks.csv``: ``read_cracks`` (``Cracks``);
- ``membrane.csv`` / ``energy.csv``, where the run has them: ``read_membrane``, ``read_energy``;
- ``particles.npz``, ``snapshots/``, ``checkpoints/``: ``read_particles``, ``list_snapshots``,
  ``read_snapshot``, ``list_checkpoints`` (``taichi_gcm.rundir.states``; re-exported here).

NumPy only: no Taichi (the renderer and the analysis read run directories without it), no
lab-test knowledge (callers above pass the test names they accept).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taichi_gcm.errors import RunDirNotFoundError, RunFileError, RunFileNotFoundError
from taichi_gcm.rundir.formats import (CRACK_COLUMNS, CRACK_MODES, ENERGY_COLUMNS, ENERGY_FILE,
                                       HISTORY_BASE_COLUMNS, MEMBRANE_FILE)
from taichi_gcm.rundir.states import (PARTICLE_KEYS, SNAPSHOT_KEYS, list_checkpoints, list_snapshots,  # noqa: F401
                                      read_particles, read_snapshot, require_file, require_run_dir)

RESULT_FILE, HISTORY_FILE, CRACKS_FILE = "result.json", "history.csv", "cracks.csv"


# ---------------------------------------------------------------------- result.json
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


def read_result(run_dir: str | Path, tests=None, geometry: bool = False, keys=()) -> dict:
    """``result.json`` as a dict: a JSON object with a ``"test"`` name (one of ``tests`` when
    given: the lab tests the caller knows); with ``geometry`` its ``"geometry"`` is checked too
    (``geometry_of``); ``keys``: the keys the caller needs (a result written by another
    version may lack some: refused naming them). Any other key is the caller's to read."""
    path = require_file(run_dir, RESULT_FILE)
    try:
        result = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RunFileError(f"{path}: not valid JSON ({_json_why(exc)})") from None
    except OSError as exc:
        raise RunFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not isinstance(result, dict):
        raise RunFileError(f"{path}: expected a JSON object, got {type(result).__name__}")
    test = result.get("test")
    if tests is not None and test not in tests:
        raise RunFileError(f"{path}: 'test' must be {', '.join(tests)}, got {test!r}")
    if not isinstance(test, str) or not test:
        raise RunFileError(f"{path}: not a taichi-gcm result (no 'test' name, got {test!r})")
    missing = [k for k in keys if k not in result]
    if missing:
        prov = result.get("provenance")
        version = prov.get("taichi_gcm") if isinstance(prov, dict) else None
        raise RunFileError(f"{path}: a {test} result without {', '.join(map(repr, missing))} (written by "
                           f"taichi-gcm {version or 'of an unknown version'})")
    if geometry:
        geometry_of(result, path)
    return result


def finished_runs(paths) -> list[Path]:
    """The finished run directories among ``paths``: each a run directory (it holds result.json)
    or a directory of runs (a `table2`, `study` or `calibrate` output: every ``*/result.json``
    in it, sorted). A path that is neither: ``RunDirNotFoundError`` naming it."""
    out = []
    for p in map(Path, paths):
        if (p / RESULT_FILE).is_file():
            out.append(p)
        elif p.is_dir():
            found = sorted(r.parent for r in p.glob(f"*/{RESULT_FILE}"))
            if not found:
                raise RunDirNotFoundError(f"{p}: neither a run directory (no {RESULT_FILE}) nor a directory of "
                                          "finished runs")
            out += found
        else:
            raise RunDirNotFoundError(f"{p}: no such run directory")
    return out


def _json_why(exc: Exception) -> str:
    if isinstance(exc, json.JSONDecodeError):
        return f"{exc.msg} at line {exc.lineno}, column {exc.colno}"
    return "not UTF-8 text"


def geometry_of(result: dict, source: str | Path = RESULT_FILE) -> Geometry:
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
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
            raise RunFileError(f"{source}: geometry '{key}' must be a positive number [m], got {value!r}")
        values.append(float(value))
    return Geometry(kind, values[0], values[1])


def final_step(result: dict, history: dict | None = None) -> int:
    """Step of the final state: ``result["steps"]``, else the last history step, else 0."""
    steps = result.get("steps")
    if isinstance(steps, (int, float)) and np.isfinite(steps):
        return int(steps)
    if history is not None and history["step"].size:
        return int(history["step"][-1])
    return 0


# ---------------------------------------------------------------------- CSV files
def read_csv(path: Path, columns: tuple[str, ...], text_columns: tuple[str, ...] = (),
             finite: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Every column of a run's CSV file (header line, one row per line, each line ended) as a
    dict of (S,) arrays keyed by the header's names, float64 (``text_columns``: strings).
    ``columns`` must all be in the header, in any order; ``finite`` (default: ``columns``) must
    hold no NaN or Inf. A missing column, a row of another length (a file cut mid-row), a
    value that is not a number: ``RunFileError`` naming the file, the line and the column."""
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError:
        raise RunFileError(f"{path}: not a text CSV file") from None
    except OSError as exc:
        raise RunFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if not text.strip():
        raise RunFileError(f"{path}: the file is empty (not even a header line)")
    all_lines = text.splitlines(keepends=True)
    header = all_lines[0].strip()
    names = [h.strip() for h in header.split(",")]
    missing = [c for c in columns if c not in names]
    if missing:
        raise RunFileError(f"{path}: header lacks column(s) {', '.join(missing)} (header: {header!r})")
    if len(set(names)) != len(names):
        raise RunFileError(f"{path}: header names a column twice (header: {header!r})")
    if not text.endswith("\n"):                    # taichi-gcm ends every row with a line end
        raise RunFileError(f"{path}: the last line (line {len(all_lines)}) has no line end: the file was "
                           "cut mid-row")
    dtype = [(n, "U16" if n in text_columns else "f8") for n in names]
    lines = [ln for ln in all_lines[1:] if ln.strip()]
    try:
        table = np.loadtxt(lines, delimiter=",", dtype=dtype, ndmin=1) if lines else np.zeros(0, dtype=dtype)
    except ValueError:
        raise RunFileError(f"{path}: unreadable row: {_bad_row(all_lines, names, text_columns)}") from None
    out = {n: table[n] for n in names}
    for c in columns if finite is None else finite:
        if c not in text_columns and not np.all(np.isfinite(out[c])):
            raise RunFileError(f"{path}: column {c} has NaN or Inf values (line {_first_bad(out[c], lines, all_lines)})")
    return out


def _bad_row(all_lines: list[str], names: list[str], text_columns) -> str:
    """Where and why a CSV body does not parse, in the file's terms (line and column)."""
    for number, line in enumerate(all_lines[1:], start=2):
        if not line.strip():
            continue
        values = line.strip().split(",")
        if len(values) != len(names):
            return f"line {number} has {len(values)} values, the header {len(names)}"
        for name, value in zip(names, values):
            if name in text_columns:
                continue
            try:
                float(value)
            except ValueError:
                return f"line {number}, column {name}: {value.strip()!r} is not a number"
    return "a value is not a number"


def _first_bad(values: np.ndarray, lines: list[str], all_lines: list[str]) -> int:
    row = int(np.argmin(np.isfinite(values)))
    return all_lines.index(lines[row], 1) + 1


def read_history(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``history.csv`` as {column: (S,) float64 array}, every column of its header (runs of
    earlier versions have fewer of ``formats.HISTORY_COLUMNS``; read by name). The
    ``HISTORY_BASE_COLUMNS`` must be there, finite, with at least one row."""
    path = require_file(run_dir, HISTORY_FILE)
    hist = read_csv(path, HISTORY_BASE_COLUMNS)
    if hist["step"].size == 0:
        raise RunFileError(f"{path}: no data rows")
    return hist


def peak_step(run_dir: str | Path, column: str, history: dict | None = None) -> int:
    """The step of the largest value of history column ``column`` (a test's loading curve:
    ``LabTest.curve``), the first such row on a tie."""
    hist = read_history(run_dir) if history is None else history
    if column not in hist:
        raise RunFileError(f"{Path(run_dir) / HISTORY_FILE}: no column {column}")
    return int(hist["step"][int(np.argmax(hist[column]))])


def read_membrane(run_dir: str | Path, missing_ok: bool = False) -> dict[str, np.ndarray] | None:
    """``membrane.csv`` (runs with a confining membrane): step, axial_strain and one
    ``ring_<j>`` column per ring of panels; None when absent and ``missing_ok``."""
    path = Path(require_run_dir(run_dir)) / MEMBRANE_FILE
    if missing_ok and not path.is_file():
        return None
    table = read_csv(require_file(run_dir, MEMBRANE_FILE), ("step", "axial_strain"))
    if not any(n.startswith("ring_") for n in table):
        raise RunFileError(f"{path}: no ring_<j> column")
    return table


def read_energy(run_dir: str | Path, missing_ok: bool = False) -> dict[str, np.ndarray] | None:
    """``energy.csv`` (runs with --energy): ``ENERGY_COLUMNS`` [J]; None when absent and ``missing_ok``."""
    path = Path(require_run_dir(run_dir)) / ENERGY_FILE
    if missing_ok and not path.is_file():
        return None
    return read_csv(require_file(run_dir, ENERGY_FILE), ENERGY_COLUMNS, finite=("step", "axial_strain"))


# ---------------------------------------------------------------------- cracks.csv
@dataclass(frozen=True)
class Cracks:
    """The crack log: one entry per cracked bond point, in file order (sorted by step).

    bond, point, step: (K,) int64. mode: (K,) int8, 0 tension / 1 shear (index into
    ``CRACK_MODES``). position: (K, 3) [m]. normal: (K, 3) the bond plane's unit normal as
    the file holds it (9 digits; ``unit_normal`` rescales it to length 1). rb: (K,) bond
    radius [m]. disc_scale: a point's disc radius over rb, sqrt(1 / points per bond), so each
    disc has its point's share of the bond area (1 where the run does not say how many
    points a bond has).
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

    @property
    def unit_normal(self) -> np.ndarray:
        """(K, 3) ``normal`` scaled to length 1 (zero normals are refused on reading)."""
        return self.normal / np.linalg.norm(self.normal, axis=1)[:, None]

    def __len__(self) -> int:
        return int(self.step.shape[0])

    def select(self, mask: np.ndarray) -> "Cracks":
        """A new ``Cracks`` holding the rows where ``mask`` (K,) bool (or an index array) is set."""
        rows = {f: getattr(self, f)[mask] for f in self.__dataclass_fields__ if f != "disc_scale"}
        return Cracks(**rows, disc_scale=self.disc_scale)

    def count(self, mode: str) -> int:
        """Number of cracked points of ``mode`` ("tension" or "shear")."""
        return int(np.count_nonzero(self.mode == CRACK_MODES.index(mode)))


def read_cracks(run_dir: str | Path) -> Cracks:
    """``cracks.csv`` as ``Cracks`` (an intact run has a header-only file: zero rows)."""
    path = require_file(run_dir, CRACKS_FILE)
    table = read_csv(path, CRACK_COLUMNS, text_columns=("mode",))
    mode_text = np.char.strip(table["mode"])
    mode = np.full(mode_text.shape, -1, dtype=np.int8)
    for i, name in enumerate(CRACK_MODES):
        mode[mode_text == name] = i
    if np.any(mode < 0):
        row = int(np.argmax(mode < 0))
        raise RunFileError(f"{path}: mode must be tension or shear, got {str(mode_text[row])!r} (row {row + 2})")
    normal = np.stack([table["nx"], table["ny"], table["nz"]], axis=1)
    norm = np.linalg.norm(normal, axis=1)
    if np.any(norm < 1e-12):
        raise RunFileError(f"{path}: a crack has a zero normal (row {int(np.argmin(norm)) + 2})")
    if np.any(table["rb"] <= 0):
        raise RunFileError(f"{path}: bond radius rb must be positive (row {int(np.argmin(table['rb'] > 0)) + 2})")
    step = table["step"].astype(np.int64)
    if np.any(np.diff(step) < 0):
        raise RunFileError(f"{path}: rows are not sorted by step")
    return Cracks(bond=table["bond"].astype(np.int64), point=table["point"].astype(np.int64), mode=mode,
                  step=step, position=np.stack([table["x"], table["y"], table["z"]], axis=1),
                  normal=normal, rb=table["rb"].astype(float), disc_scale=_disc_scale(run_dir))


def _disc_scale(run_dir) -> float:
    """sqrt(1 / points_per_bond) from result.json, 1 when it is absent or unreadable (a run
    still being written has no result.json yet)."""
    try:
        points = int(json.loads((Path(run_dir) / RESULT_FILE).read_text()).get("points_per_bond", 1))
    except (OSError, ValueError, TypeError, AttributeError):
        return 1.0
    return float(np.sqrt(1.0 / points)) if points >= 1 else 1.0


# ---------------------------------------------------------------------- a whole run
def read_run(run_dir: str | Path) -> dict:
    """{"result", "history", "cracks", "particles"} of a finished run directory (what the
    crack analytics read)."""
    return dict(result=read_result(run_dir, geometry=True), history=read_history(run_dir),
                cracks=read_cracks(run_dir), particles=read_particles(run_dir))


__all__ = ["CRACKS_FILE", "Cracks", "Geometry", "HISTORY_FILE", "PARTICLE_KEYS", "RESULT_FILE", "RunDirNotFoundError",
           "RunFileError", "RunFileNotFoundError", "SNAPSHOT_KEYS", "final_step", "finished_runs", "geometry_of", "list_checkpoints",
           "list_snapshots", "peak_step", "read_cracks", "read_csv", "read_energy", "read_history", "read_membrane",
           "read_particles", "read_result", "read_run", "read_snapshot", "require_file", "require_run_dir"]
