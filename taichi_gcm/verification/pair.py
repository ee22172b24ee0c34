"""Two bonded particles: the closed-form checks of the 3D-GCM bond.

Particle A sits at the origin, B on the x axis at ``d0``; both are prescribed
(kinematically driven) unless ``free_b``. Tests move or spin them and read the bond's
force and moments.
"""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import Material
from taichi_gcm.engine.model import QUASI_STATIC
from taichi_gcm.engine.solver import Solver


def make_pair(material: Material, layout="gcm5", radius_a=1e-3, radius_b=1e-3, d0=None,
              free_b=False, mode=QUASI_STATIC, seed=0, sync_every=200, cracked_contact="bond",
              **finalize) -> Solver:
    """A Solver over two bonded spheres (A at the origin, B at (d0, 0, 0)); A is
    prescribed, B too unless ``free_b``; ``cracked_contact`` goes to add_bonds,
    ``finalize`` to ModelBuilder.finalize."""
    d0 = radius_a + radius_b if d0 is None else d0
    builder = ModelBuilder()
    builder.add_particles([[0.0, 0.0, 0.0], [d0, 0.0, 0.0]], [radius_a, radius_b],
                          kind=[1, 0 if free_b else 1])
    builder.add_bonds([[0, 1]], material, layout=layout, seed=seed, cracked_contact=cracked_contact)
    return Solver(builder.finalize(mode=mode, **finalize), sync_every=sync_every)


def drive(solver: Solver, n_steps: int, v_a=None, v_b=None, w_a=None, w_b=None) -> None:
    """Move A and B at constant velocity / spin for ``n_steps`` (per step: dt = 1 in
    quasi-static mode), then stop them."""
    st = solver.state
    zero = np.zeros(3)
    st.set_velocity([0, 1], [zero if v_a is None else v_a, zero if v_b is None else v_b])
    st.set_spin([0, 1], [zero if w_a is None else w_a, zero if w_b is None else w_b])
    solver.step(n_steps)
    st.set_velocity([0, 1], [zero, zero])
    st.set_spin([0, 1], [zero, zero])
