"""Memory per particle, bond and bond point, measured on lattice cubes (the fit that checks
``engine.memory.declared_layout`` against what the Builder really allocates)."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import schema
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.model import QUASI_STATIC
from taichi_gcm.genesis.assembly import lattice_cube

A1 = parameter_set("GCM-A1")
R = 1e-3                      # the cubes' particle radius, m


def _scene_bytes(n_side, layout, contacts=False, walls=False):
    x, r, edges = lattice_cube(n_side, seed=11)
    b = ModelBuilder()
    b.add_particles(x, r)
    b.add_bonds(edges, A1, layout=layout)
    if walls:
        b.add_wall((0, 0, -R), (0, 0, 1))
        b.add_wall((0, 0, x[:, 2].max() + R), (0, 0, -1))
    m = b.finalize(mode=QUASI_STATIC, contacts=contacts)
    st = m.state()
    return m, {**{f"model.{k}": v for k, v in m.memory_bytes().items()},
               **{f"state.{k}": v for k, v in st.memory_bytes().items()}}


def memory_layout() -> dict:
    """Bytes per particle, per bond and per bond point, measured: the allocated arrays of
    cube scenes of three sizes and three layouts (pcm, gcm5, rings(2,6)) are fitted by
    ``bytes = a N + b M + c M P + e P + d`` (least squares; exact when every array is
    linear in the scene's sizes; ``e P`` is the layout table itself). The crack log and the unbonded-contact lists are reported
    apart: their capacities follow the run (cracks, touching pairs), not the scene."""
    rows, targets = [], []
    for n_side in (3, 4, 5):
        for layout in ("pcm", "gcm5", "rings(2,6)"):
            m, mem = _scene_bytes(n_side, layout)
            fixed = sum(v for k, v in mem.items() if k != "state.log")
            rows.append([m.n_particles, m.n_bonds, m.n_bonds * m.n_points, m.n_points, 1.0])
            targets.append(fixed)
    coef, *_ = np.linalg.lstsq(np.array(rows, float), np.array(targets, float), rcond=None)
    fit_error = float(np.abs(np.array(rows) @ coef - targets).max())
    m, plain = _scene_bytes(5, "gcm5")
    _, full = _scene_bytes(5, "gcm5", contacts=True, walls=True)
    extra = {k: full[k] - plain.get(k, 0) for k in full if full[k] != plain.get(k, 0)}
    return dict(per_particle=float(coef[0]), per_bond=float(coef[1]), per_bond_point=float(coef[2]),
                per_layout_point=float(coef[3]), constant=float(coef[4]), fit_max_error_bytes=fit_error,
                log_bytes_per_row=schema.LOG_COLS * 8, log_rows_gcm5_125=int(plain["state.log"] // (schema.LOG_COLS * 8)),
                contacts_and_walls_extra_bytes_per_particle={k: v / m.n_particles for k, v in extra.items()})
