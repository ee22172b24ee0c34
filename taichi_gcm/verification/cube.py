"""A small bonded cube: a jittered lattice of spheres bonded along Delaunay edges.

Used for the invariants (a free cluster), mass-scaling checks, and the end-to-end cube
compression between two prescribed-velocity boundary layers of particles (the engine
core's own loading, before walls and genesis).
"""
from __future__ import annotations

import numpy as np

from taichi_gcm.genesis.assembly import lattice_cube  # noqa: F401  (the cube's lattice, re-exported)
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import Material
from taichi_gcm.engine.model import QUASI_STATIC


def check_cube(n_side, layout: str = "gcm5", out_dir=None) -> None:
    """The cube command's inputs before any work: 2 <= n_side, n_side^3 at most the
    specimens' particle limit and within memory, a known layout, a writable --out."""
    from taichi_gcm.errors import InputError
    from taichi_gcm.engine.layouts import parse_layout
    from taichi_gcm.engine.memory import BONDS_PER_PARTICLE_BOUND, check_scene_memory
    from taichi_gcm.genesis.specimen import MAX_PARTICLES
    if isinstance(n_side, bool) or not isinstance(n_side, int) or n_side < 2:
        raise InputError(f"--n-side must be a whole number >= 2 (a bottom and a top layer), got {n_side!r}")
    if n_side ** 3 > MAX_PARTICLES:
        raise InputError(f"--n-side {n_side} makes {n_side ** 3:,} particles, more than {MAX_PARTICLES:,}")
    try:
        points = len(parse_layout(layout))
    except InputError as exc:
        raise InputError(f"--layout: {exc}") from None
    n = n_side ** 3
    check_scene_memory(f"--n-side {n_side}", n, BONDS_PER_PARTICLE_BOUND * n, points, bonds_estimated=True)
    if out_dir is not None:
        from taichi_gcm.rundir.paths import out_problem
        why = out_problem(out_dir, "dir")
        if why is not None:
            raise InputError(f"--out {out_dir}: {why}")


def compression_cube(material: Material, n_side: int = 6, radius: float = 1e-3, rate: float = 1e-8,
                     layout: str = "gcm5", mode: str = QUASI_STATIC, seed: int = 0, **finalize):
    """A cube whose bottom particle layer is fixed and top layer moves down at ``rate``
    (m per step in quasi-static mode). Returns (model, bottom_index, top_index, height)."""
    x, r, edges = lattice_cube(n_side, radius, seed=seed)
    z = x[:, 2]
    bottom = z < 0.5 * radius
    top = z > z.max() - 0.5 * radius
    kind = (bottom | top).astype(np.int32)
    v = np.zeros_like(x)
    v[top, 2] = -rate
    builder = ModelBuilder()
    builder.add_particles(x, r, kind=kind, velocity=v)
    builder.add_bonds(edges, material, layout=layout, seed=seed)
    model = builder.finalize(mode=mode, **finalize)
    return model, np.flatnonzero(bottom), np.flatnonzero(top), float(z[top].mean() - z[bottom].mean())


def run_cube_compression(material: Material, n_side: int = 6, steps: int = 2000, rate: float = 1e-8,
                         layout: str = "gcm5", record_every: int = 100, out_dir=None) -> dict:
    """Compress a bonded cube between its boundary layers; returns the stress-strain
    history ((S, 3): step, strain, stress [Pa]) and the apparent modulus (a least-squares
    slope), and writes history.csv (the lab tests' columns, ``runformat.HISTORY_COLUMNS``;
    lateral strain not measured: 0) and result.json to ``out_dir`` if given."""
    from pathlib import Path

    from taichi_gcm.engine.solver import Solver
    from taichi_gcm.rundir.writer import HistoryWriter, write_json
    model, bottom, top, height = compression_cube(material, n_side=n_side, rate=rate, layout=layout)
    sv = Solver(model, sync_every=record_every)
    area = (n_side * 2 * model.host["r"][0]) ** 2
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    history = HistoryWriter(out / "history.csv" if out is not None else None)
    for _ in range(max(1, steps // record_every)):
        sv.step(record_every)
        f = sv.state.forces()
        load = 0.5 * (f[top, 2].sum() - f[bottom, 2].sum())                 # compression > 0
        disp = sv.state.step * rate
        ten, she = sv.crack_counts()
        history.add((sv.state.step, disp / height, 0.0, disp / height, load / area / 1e6, 0.0, ten, she, disp,
                     float(load)))
    history.close()
    rows = np.stack([history.column("step"), history.column("axial_strain"),
                     history.column("axial_stress_MPa") * 1e6], axis=1)
    modulus = float(np.polyfit(rows[:, 1], rows[:, 2], 1)[0])
    result = dict(test="cube", n_particles=model.n_particles, n_bonds=model.n_bonds,
                  points_per_bond=model.n_points, steps=int(sv.state.step), apparent_modulus_GPa=modulus / 1e9,
                  final_stress_MPa=float(rows[-1, 2] / 1e6), cracks=list(sv.crack_counts()))
    if out is not None:
        write_json(out / "result.json", result)
    result["history"] = rows
    return result
