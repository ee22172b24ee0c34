"""Reading a run directory for the crack analytics, with NumPy only.

The engine must not import the renderer (``render/run_io.py`` validates the same files for
pictures), so this is a small loader of its own. Formats: ``taichi_gcm.rundir.formats``
and ``docs/render.md``.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from taichi_gcm.rundir.formats import CRACK_MODES as MODES   # crack mode names; cracks["mode"] holds their index


def _csv_header(text: str, path: Path) -> list[str]:
    if not text.strip():
        raise ValueError(f"{path}: empty file")
    return [h.strip() for h in text.split("\n", 1)[0].split(",")]


def read_history(path: str | Path) -> dict[str, np.ndarray]:
    """``history.csv`` as {column: (S,) float array}."""
    path = Path(path)
    text = path.read_text()
    names = _csv_header(text, path)
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if table.shape[0] and table.shape[1] != len(names):
        raise ValueError(f"{path}: rows have {table.shape[1]} values, header {len(names)}")
    return {n: table[:, i] if table.size else np.zeros(0) for i, n in enumerate(names)}


def read_cracks(path: str | Path) -> dict[str, np.ndarray]:
    """``cracks.csv`` as arrays: bond, point, step (K,) int64; mode (K,) int8 (0 tension,
    1 shear); position, normal (K, 3) [m, unit]; rb (K,) bond radius [m]."""
    path = Path(path)
    text = path.read_text()
    names = _csv_header(text, path)
    body = text.split("\n", 1)[1] if "\n" in text else ""
    for i, mode in enumerate(MODES):
        body = body.replace(f",{mode},", f",{i},")
    rows = [ln for ln in body.splitlines() if ln.strip()]
    table = np.loadtxt(rows, delimiter=",", ndmin=2) if rows else np.zeros((0, len(names)))
    col = {n: table[:, i] for i, n in enumerate(names)}
    return dict(bond=col["bond"].astype(np.int64), point=col["point"].astype(np.int64),
                mode=col["mode"].astype(np.int8), step=col["step"].astype(np.int64),
                position=np.stack([col["x"], col["y"], col["z"]], axis=1),
                normal=np.stack([col["nx"], col["ny"], col["nz"]], axis=1), rb=col["rb"].copy())


def read_particles(path: str | Path) -> dict[str, np.ndarray]:
    """From ``particles.npz``: x_initial (N, 3) [m], r (N,) [m], bonds (M, 2) int64."""
    with np.load(path, allow_pickle=False) as data:
        return dict(x_initial=np.asarray(data["x_initial"], float), r=np.asarray(data["r"], float),
                    bonds=np.asarray(data["bonds"], np.int64))


def load_run(run_dir: str | Path) -> dict:
    """{"result", "history", "cracks", "particles"} of a finished run directory."""
    run_dir = Path(run_dir)
    return dict(result=json.loads((run_dir / "result.json").read_text()),
                history=read_history(run_dir / "history.csv"),
                cracks=read_cracks(run_dir / "cracks.csv"),
                particles=read_particles(run_dir / "particles.npz"))
