"""ParaView output: particles, bonds and walls as VTK PolyData, with a ``.pvd`` series.

For the final state (``particles.npz``) and each snapshot (``snapshots/step_*.npz``)
three XML PolyData files are written, named by step:

- ``particles_XXXXXXXX.vtp`` -- one vertex per particle at its current position, point
  arrays ``radius`` (N,) [m], ``displacement`` (N, 3) = x - x_initial [m],
  ``velocity`` (N, 3) [m/s], ``angular_velocity`` (N, 3) [rad/s] and ``damage`` (N,),
  the cracked fraction of the bond points of all bonds of the particle (0 for a
  particle without bonds). Use ParaView's "Point Gaussian" representation with
  ``radius`` as the scale array to see spheres.
- ``bonds_XXXXXXXX.vtp`` -- one line per bond between its particles' current
  positions, cell arrays ``n_intact``, ``n_cracked``, ``n_tension``, ``n_shear`` (M,)
  counts of the bond's points in each state.
- ``walls_XXXXXXXX.vtp`` -- one small square per wall in its plane, cell arrays
  ``wall_kind`` (W,) (0 platen, 1 membrane panel) and ``wall_normal`` (W, 3).
- ``cracks_XXXXXXXX.vtp`` -- the crack points of ``cracks.csv`` logged up to the
  state's step, as a point cloud (one vertex per cracked bond point at its position),
  point arrays ``mode`` (K,) int (0 tension, 1 shear), ``step`` (K,) the step it
  cracked, ``bond`` (K,), ``rb`` (K,) bond radius [m] and ``normal`` (K, 3) unit
  normal of the bond plane (absent while there are no cracks: VTK has no empty
  vectors through pyvista).

``crack_growth.pvd`` lists them as a time series (time = step; part 0 particles,
part 1 bonds, part 2 walls, part 3 cracks); ParaView opens it as a multiblock over
time. A run writes the intermediate states with ``taichi-gcm run --snapshot-every N``.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from taichi_gcm.engine.schema import POINT_CRACKED

from . import views
from .meshes import segment_lines, square_quads
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.rundir.reader import (
    Cracks, final_step, geometry_of, list_snapshots, read_cracks, read_particles, read_result, read_snapshot,
    require_run_dir,
)

PVD_NAME = "crack_growth.pvd"
PARTS = ("particles", "bonds", "walls", "cracks")


def is_crack(point_state: np.ndarray) -> np.ndarray:
    """Which points are cracks (POINT_CRACKED), of an (M, P) point-state array."""
    return np.isin(point_state, POINT_CRACKED)


def particle_damage(bonds: np.ndarray, point_state: np.ndarray, n_particles: int) -> np.ndarray:
    """(N,) cracked fraction of each particle's bond points.

    bonds: (M, 2) particle indices; point_state: (M, P) int (engine.schema POINT_*: 1 tension
    and 2 shear cracks; 0 intact, 3 slit (unbonded from the start) and 4 softening are no cracks).
    """
    cracked = np.count_nonzero(is_crack(point_state), axis=1).astype(float)
    per_bond = float(point_state.shape[1])
    num = np.bincount(bonds.ravel(), weights=np.repeat(cracked, 2), minlength=n_particles)
    den = np.bincount(bonds.ravel(), minlength=n_particles) * per_bond
    return np.divide(num, den, out=np.zeros(n_particles), where=den > 0)


def _wall_half_size(kind: np.ndarray, geometry) -> np.ndarray:
    """(W,) half side [m]: platens span the specimen; membrane panels tile its side."""
    half = np.full(kind.shape, 0.6 * geometry.diameter)
    n_panels = int(np.count_nonzero(kind == 1))
    if n_panels:
        area = np.pi * geometry.diameter * geometry.length / n_panels
        half[kind == 1] = 0.5 * np.sqrt(area)
    return half


def state_meshes(state: dict, x_initial: np.ndarray, bonds: np.ndarray, geometry) -> dict:
    """The three PolyData (``PARTS``) of one state.

    state: arrays x, r, v, w (N, ...), point_state (M, P), wall_point, wall_normal
    (W, 3), wall_kind (W,); x_initial (N, 3) [m]; bonds (M, 2).
    """
    pv = views.pyvista_offscreen()
    x = np.asarray(state["x"], dtype=float)
    particles = pv.PolyData(x)
    particles.point_data["radius"] = np.asarray(state["r"], dtype=float)
    particles.point_data["displacement"] = x - x_initial
    particles.point_data["velocity"] = np.asarray(state["v"], dtype=float)
    particles.point_data["angular_velocity"] = np.asarray(state["w"], dtype=float)
    ps = np.asarray(state["point_state"])
    particles.point_data["damage"] = particle_damage(bonds, ps, x.shape[0])

    bond_mesh = pv.PolyData(x, lines=segment_lines(bonds)) if bonds.size else pv.PolyData(x)
    if bonds.size:
        n_cracked = np.count_nonzero(is_crack(ps), axis=1)
        bond_mesh.cell_data["n_intact"] = (ps.shape[1] - n_cracked).astype(np.int32)
        bond_mesh.cell_data["n_cracked"] = n_cracked.astype(np.int32)
        bond_mesh.cell_data["n_tension"] = np.count_nonzero(ps == 1, axis=1).astype(np.int32)
        bond_mesh.cell_data["n_shear"] = np.count_nonzero(ps == 2, axis=1).astype(np.int32)

    kind = np.asarray(state["wall_kind"]).astype(np.int32)
    normal = np.asarray(state["wall_normal"], dtype=float)
    points, faces = square_quads(state["wall_point"], normal, _wall_half_size(kind, geometry))
    walls = pv.PolyData(points, faces) if kind.size else pv.PolyData()
    if kind.size:
        walls.cell_data["wall_kind"] = kind
        walls.cell_data["wall_normal"] = normal
    return {"particles": particles, "bonds": bond_mesh, "walls": walls}


def crack_points(cracks: Cracks, step: int):
    """PolyData point cloud of the cracks logged at or before ``step``: one vertex per
    cracked bond point, point arrays mode (0 tension, 1 shear), step, bond, normal, rb."""
    pv = views.pyvista_offscreen()
    upto = cracks.select(cracks.step <= step)
    cloud = pv.PolyData(np.asarray(upto.position, dtype=float).reshape(-1, 3))
    cloud.point_data["mode"] = upto.mode.astype(np.int32)
    cloud.point_data["step"] = upto.step.astype(np.int64)
    cloud.point_data["bond"] = upto.bond.astype(np.int64)
    cloud.point_data["rb"] = upto.rb.astype(float)
    if len(upto):                                    # pyvista refuses an empty (0, 3) array
        cloud.point_data["normal"] = np.asarray(upto.unit_normal, dtype=float)
    return cloud


def write_pvd(path: Path, entries: list[tuple[int, int, str]]) -> Path:
    """Write a ParaView collection file listing ``entries`` [(step, part, relative file)]."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{step}" group="" part="{part}" file={quoteattr(name)}/>'
              for step, part, name in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))
    return path


def write_vtk(run_dir: str | Path, out_dir: str | Path | None = None) -> Path:
    """Write particles/bonds/walls/cracks ``.vtp`` files for every snapshot and the final
    state, and the ``crack_growth.pvd`` series listing them, into ``out_dir`` (default
    ``RUN_DIR/vtk``). A snapshot at the final step is replaced by the final state.
    Returns the ``.pvd`` path."""
    run_dir = require_run_dir(run_dir)
    out_dir = Path(out_dir) if out_dir is not None else run_dir / "vtk"
    out_dir.mkdir(parents=True, exist_ok=True)
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    final = read_particles(run_dir)
    x_initial, bonds = final["x_initial"], final["bonds"]
    last = final_step(result)
    cracks = read_cracks(run_dir)

    states: list[tuple[int, dict | Path]] = [(s, p) for s, p in list_snapshots(run_dir) if s != last]
    states.append((last, final))
    entries = []
    for step, state in sorted(states, key=lambda item: item[0]):
        if isinstance(state, Path):
            state = read_snapshot(state, n_bonds=bonds.shape[0], n_particles=x_initial.shape[0])
        meshes = dict(state_meshes(state, x_initial, bonds, geometry), cracks=crack_points(cracks, step))
        for part, (name, mesh) in enumerate(meshes.items()):
            file_name = f"{name}_{step:08d}.vtp"
            mesh.save(out_dir / file_name)
            entries.append((step, part, file_name))
    return write_pvd(out_dir / PVD_NAME, entries)

