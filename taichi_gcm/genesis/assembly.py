"""A packed, bonded particle assembly: the output of specimen genesis (SPEC section 4).

An :class:`Assembly` holds what the engine needs to build a bonded-particle model:
sphere centres ``x`` and radii ``r`` (SI, metres), the bonded pairs ``edges`` (Delaunay
tetrahedron edges after the sliver filter, SPEC section 2; the engine makes them
stress-free, taking ``d0`` from the geometry), the specimen ``geometry`` and the genesis
statistics ``meta``.

Geometry convention
    cylinder: axis z, base at z = 0, top at z = H, axis through x = y = 0.
    disc:     axis y, faces at y = -t/2 and y = +t/2, centre at (0, 0, D/2), so that
              platens at z = 0 and z = D load it diametrically (Brazilian test).

File format: ``.npz`` with arrays ``x``, ``r``, ``edges``, the JSON strings ``geometry``
and ``meta``, and ``format = "taichi-gcm-assembly-1"``. :meth:`Assembly.load` also reads
the YADE peer's specimen files (keys ``x, r, edges, diameter, height, ...``).
"""
from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay

from taichi_gcm.errors import GcmError, InputError

FORMAT = "taichi-gcm-assembly-1"

_KINDS = ("cylinder", "disc")


def vessel_of(geometry: dict):
    """(axis index, centre (3,), radius, half-length) of the geometry's cylindrical vessel [m].

    A cylinder specimen is a vessel with axis z; a Brazilian disc is a short vessel with
    axis y centred at (0, 0, D/2).
    """
    kind = geometry.get("kind")
    D = float(geometry["diameter"])
    if kind == "cylinder":
        H = float(geometry["height"])
        return 2, np.array([0.0, 0.0, 0.5 * H]), 0.5 * D, 0.5 * H
    if kind == "disc":
        t = float(geometry["thickness"])
        return 1, np.array([0.0, 0.0, 0.5 * D]), 0.5 * D, 0.5 * t
    raise InputError(f"geometry kind must be one of {_KINDS}, got {kind!r}")


def check_geometry(geometry) -> dict:
    """``geometry`` if it is a dict of a known kind with finite, positive sizes [m];
    InputError naming the key otherwise (a NaN height would fail only at the crack map)."""
    if not isinstance(geometry, dict):
        raise InputError(f"geometry must be a JSON object, got {type(geometry).__name__}")
    kind = geometry.get("kind")
    if kind not in _KINDS:
        raise InputError(f"geometry kind must be one of {_KINDS}, got {kind!r}")
    for key in ("diameter", "height" if kind == "cylinder" else "thickness"):
        value = geometry.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise InputError(f"geometry {key} of the {kind} must be a number [m], got {value!r}")
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"geometry {key} of the {kind} must be finite and > 0 [m], got {value!r}")
    return geometry


def _check_separate(x: np.ndarray, r: np.ndarray) -> None:
    """Refuse particles whose centres coincide (closer than 1e-6 of the smaller radius)."""
    from scipy.spatial import cKDTree
    tol = 1e-6 * float(r.min())
    pairs = cKDTree(x).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        i, j = sorted(int(v) for v in pairs[0])
        raise InputError(f"assembly: coincident particles: {i} and {j} have the same centre "
                         f"{x[i].tolist()} (remove the duplicate)")


def vessel_volume(geometry: dict) -> float:
    """Volume of the specimen [m3]."""
    _, _, radius, half = vessel_of(geometry)
    return float(np.pi * radius**2 * 2.0 * half)


def wall_gaps(geometry: dict, x: np.ndarray, r: np.ndarray):
    """Gaps [m] between each sphere and the vessel's side wall and two end walls.

    Returns ``(g_side, g_low, g_high, radial)``: the three gaps (N,) (negative = overlap)
    and the radial vector (N, 3) from the axis to the centre (zero along the axis).
    """
    axis, centre, radius, half = vessel_of(geometry)
    rel = x - centre
    s = rel[:, axis]
    radial = rel.copy()
    radial[:, axis] = 0.0
    rho = np.sqrt(np.einsum("ij,ij->i", radial, radial))
    return radius - rho - r, (s + half) - r, (half - s) - r, radial


@dataclass
class Assembly:
    """Particles and bonds of a specimen (SI units).

    x        : (N, 3) float64 sphere centres [m]
    r        : (N,)   float64 radii [m]
    edges    : (M, 2) int64 bonded pairs, i < j, unique, sorted
    geometry : {"kind": "cylinder", "diameter", "height"} or {"kind": "disc", "diameter",
               "thickness"} [m] (plus "axis" and "centre" for information)
    meta     : genesis statistics and provenance (JSON-serialisable)
    """

    x: np.ndarray
    r: np.ndarray
    edges: np.ndarray
    geometry: dict
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        x, r, edges = (np.asarray(a) for a in (self.x, self.r, self.edges))
        if r.ndim != 1:
            raise InputError(f"assembly: r has shape {r.shape}, expected (N,)")
        n = len(r)
        if x.shape != (n, 3):
            raise InputError(f"assembly: x has shape {x.shape}, expected ({n}, 3) for {n} radii")
        if n < 2:
            raise InputError(f"assembly: {n} particle{'' if n == 1 else 's'}; a specimen needs at least 2")
        if edges.size == 0:
            edges = np.zeros((0, 2), np.int64)
        if edges.ndim != 2 or edges.shape[1] != 2:
            raise InputError(f"assembly: edges has shape {edges.shape}, expected (M, 2)")
        if edges.dtype.kind not in "iu":
            if edges.dtype.kind != "f" or not np.all(np.isfinite(edges)) or np.any(edges != np.round(edges)):
                raise InputError(f"assembly: edges must be whole particle indices, got dtype {edges.dtype}")
        for name, a in (("x", x), ("r", r)):
            if a.dtype.kind not in "iuf":
                raise InputError(f"assembly: {name} must be numbers, got dtype {a.dtype}")
        self.x = np.ascontiguousarray(x, dtype=np.float64)
        self.r = np.ascontiguousarray(r, dtype=np.float64)
        self.edges = np.ascontiguousarray(edges, dtype=np.int64)
        bad = ~np.isfinite(self.x).all(axis=1)
        if bad.any():
            raise InputError(f"assembly: positions and radii must be finite: x of particle {int(np.argmax(bad))} "
                             f"is {self.x[int(np.argmax(bad))].tolist()}")
        bad = ~(np.isfinite(self.r) & (self.r > 0))
        if bad.any():
            raise InputError(f"assembly: positions and radii must be finite, radii > 0: r of particle "
                             f"{int(np.argmax(bad))} is {float(self.r[int(np.argmax(bad))])!r}")
        e = self.edges
        if len(e) and (e.min() < 0 or e.max() >= n or np.any(e[:, 0] >= e[:, 1])):
            k = int(np.argmax((e.min(axis=1) < 0) | (e.max(axis=1) >= n) | (e[:, 0] >= e[:, 1])))
            raise InputError(f"assembly: edges must be pairs (i, j) with 0 <= i < j < N = {n}; "
                             f"edge {k} is {e[k].tolist()}")
        if len(e):
            key = e[:, 0] * n + e[:, 1]
            order = np.argsort(key, kind="stable")
            twice = np.nonzero(np.diff(key[order]) == 0)[0]
            if len(twice):
                k = int(order[twice[0] + 1])
                raise InputError(f"assembly: duplicate edges: the pair {e[k].tolist()} is bonded twice "
                                 f"(edges {int(order[twice[0]])} and {k})")
        _check_separate(self.x, self.r)
        check_geometry(self.geometry)
        if not isinstance(self.meta, dict):
            raise InputError(f"assembly: meta must be a JSON object, got {type(self.meta).__name__}")

    @property
    def n_particles(self) -> int:
        return len(self.r)

    @property
    def n_bonds(self) -> int:
        return len(self.edges)

    def save(self, path) -> Path:
        """Write the assembly to ``path`` (.npz) atomically (temp file + os.replace)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, format=np.array(FORMAT), x=self.x, r=self.r, edges=self.edges,
                            geometry=np.array(json.dumps(self.geometry, sort_keys=True)),
                            meta=np.array(json.dumps(_jsonable(self.meta), sort_keys=True)))
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(buffer.getvalue())
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return path

    @classmethod
    def load(cls, path) -> "Assembly":
        """Read a taichi-gcm assembly file, or a YADE peer specimen (.npz).

        A missing, foreign or corrupt file raises InputError naming the file.
        """
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: assembly file not found")
        with open(path, "rb") as fh:
            if fh.read(4) != b"PK\x03\x04":
                raise InputError(f"{path}: not an .npz assembly file (no zip signature)")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise InputError(f"{path}: not a readable .npz assembly file ({exc})") from None
        try:
            if "format" in arrays:
                return cls._from_native(arrays, path)
            if {"x", "r", "edges", "diameter", "height"} <= arrays.keys():
                return cls._from_yade(arrays, path)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
        except (KeyError, ValueError, TypeError) as exc:
            raise InputError(f"{path}: corrupt assembly file ({exc!r})") from None
        raise InputError(f"{path}: not a taichi-gcm assembly (no 'format' key) nor a YADE peer specimen "
                         f"(keys found: {', '.join(sorted(arrays))})")

    @classmethod
    def _from_native(cls, arrays, path):
        fmt = str(arrays["format"])
        if fmt != FORMAT:
            raise InputError(f"unsupported assembly format {fmt!r} (this version reads {FORMAT!r})")
        missing = [k for k in ("x", "r", "edges", "geometry", "meta") if k not in arrays]
        if missing:
            raise InputError(f"missing array(s) {', '.join(missing)} of a {FORMAT} file")
        geometry = json.loads(str(arrays["geometry"]))
        meta = json.loads(str(arrays["meta"]))
        return cls(arrays["x"], arrays["r"], arrays["edges"], geometry, meta)

    @classmethod
    def _from_yade(cls, arrays, path):
        D, H = float(arrays["diameter"]), float(arrays["height"])
        geometry = {"kind": "cylinder", "diameter": D, "height": H, "axis": "z", "centre": [0.0, 0.0, 0.5 * H]}
        meta = {"source": f"YADE peer specimen {path.name}", "edges_rule": "as given (raw Delaunay)"}
        for key in ("seed", "porosity", "dmin", "dmax"):
            if key in arrays:
                meta[key] = arrays[key].item()
        edges = np.asarray(arrays["edges"])
        if edges.ndim == 2 and edges.shape[1] == 2:
            edges = np.sort(edges, axis=1)
        return cls(arrays["x"], arrays["r"], edges, geometry, meta)


def _jsonable(value):
    """Convert NumPy scalars and arrays inside ``value`` to plain Python for JSON."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def delaunay_edges(x):
    """Unique edges (M, 2) int64, i < j, of the Delaunay tetrahedra of the centres x (N, 3),
    sorted (genesis step 5, the cube scene); refuses points Qhull left out (coplanar)."""
    tri = Delaunay(x)
    if len(tri.coplanar):
        raise GcmError(f"Delaunay left {len(tri.coplanar)} particles out of the triangulation (coplanar)")
    e = tri.simplices[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2)
    e = np.sort(e, axis=1).astype(np.int64)
    key = np.unique(e[:, 0] * len(x) + e[:, 1])
    return np.stack([key // len(x), key % len(x)], axis=1)


def lattice_cube(n_side: int, radius: float = 1e-3, jitter: float = 0.05, seed: int = 0):
    """Centres (n^3, 3) of a jittered simple-cubic lattice of spacing 2*radius, equal radii,
    and the Delaunay edges (M,2) of the centres. Jitter (fraction of the radius) breaks
    the lattice's degenerate Delaunay tetrahedra."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) * 2.0 * radius
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    x = x + rng.uniform(-jitter, jitter, x.shape) * radius
    r = np.full(len(x), radius)
    return x, r, delaunay_edges(x)
