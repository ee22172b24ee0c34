"""The step kernel of the 3D-GCM engine (paper sections 2.1-2.3, SPEC sections 2-3).

A step is one kernel launch (``advance``) of three phases:

* ``integrate_phase`` (integrate.py): wall reactions (deterministic per-wall sums,
  walls.py), then per particle a gather of its bonds' and contacts' forces through CSR
  incidence lists (no float atomics, so a run is bit-for-bit repeatable), wall contacts,
  the mass scaling of eqs. 17-18, local non-viscous damping (eqs. 1-3) and the
  centred-difference update; then the walls move (servo, walls.py);
* ``bond_phase`` (bonds.py): per bond, the 3D-GCM contact (eqs. 4-13): frame update,
  local-point kinematics, the bond law (``Features.bond_law``), and the bond's resultant
  force and the moments on both particles (SPEC §1: moments derived from the point forces);
* ``contact_phase`` (contacts.py): unbonded frictional contacts of the candidate pairs
  found by the grid search.

The laws the phases call are in laws/; this module composes the phases into the kernel.
The arrays are declared in schema.py (columns, units). The hot arrays arrive as
``ti.ndarray``s (one compiled kernel serves every scene) or as Taichi fields
(``make_advance(fields.FIELD_HOT)``); the others are always ndarrays. The one static
template argument, ``features`` (features.Features), compiles out what a scene does not
use (point count, bond law, quasi-static or dynamic masses, walls, servo, unbonded
contacts, applied forces). ``step_args`` assembles the arguments by name; the kernel packs
them into two records by name (fields.StepModel, StepState) for its phases.
"""
import inspect

import taichi as ti

from taichi_gcm.engine.bonds import bond_phase
from taichi_gcm.engine.contacts import contact_phase
from taichi_gcm.engine.fields import STORAGES, StepModel, StepState, f64, nd_f, nd_f2, nd_i, nd_i2, nd_v3_2
from taichi_gcm.engine.integrate import integrate_phase


def make_advance(hot):
    """The step kernel with the hot arrays (schema.HOT_MODEL, HOT_STATE) annotated by
    ``hot`` (fields.ND_HOT: ndarrays, compiled once; fields.FIELD_HOT: Taichi fields,
    compiled per set of field shapes)."""

    @ti.kernel
    def advance(
            # model (inputs)
            bond_ab: hot.i2, bond_const: hot.f2, layout: hot.f2, particle_const: hot.f2,
            particle_kind: hot.i, csr: hot.i, wall_geom: nd_v3_2, wall_const: nd_f2, contact_const: nd_f,
            dt: f64, alpha: f64, max_move: f64, step: ti.i32, features: ti.template(),
            # state (read and written)
            particle: hot.v3_2, bond_vec: hot.v3_2, point_f: hot.f3, point_int: hot.i3,
            wall: nd_v3_2, wall_load: nd_f2, flags: nd_i, log: nd_f2,
            contact_pair: nd_i2, contact_vec: nd_v3_2, contact_csr: nd_i, wall_lists: nd_i):
        """One whole step: integrate with the forces of the current configuration (bond
        forces computed at the end of the previous step, wall contacts now), move the walls,
        then compute the bond forces of the new configuration from the velocities that moved
        the particles there (so a bond's increments always match the motion exactly).
        ``features.serial`` runs every loop on one thread (small scenes: a parallel loop
        costs ~0.1 ms to dispatch here, more than a few thousand bonds take to compute)."""
        model = ti.static(StepModel(bond_ab=bond_ab, bond_const=bond_const, layout=layout,
                                    particle_const=particle_const, particle_kind=particle_kind, csr=csr,
                                    wall_geom=wall_geom, wall_const=wall_const, contact_const=contact_const))
        state = ti.static(StepState(particle=particle, bond_vec=bond_vec, point_f=point_f, point_int=point_int,
                                    wall=wall, wall_load=wall_load, flags=flags, log=log,
                                    contact_pair=contact_pair, contact_vec=contact_vec, contact_csr=contact_csr,
                                    wall_lists=wall_lists))
        integrate_phase(model, state, dt, alpha, max_move, step, features)
        if ti.static(features.bonds):
            bond_phase(model, state, dt, step + 1, features)
        if ti.static(features.contacts):
            contact_phase(contact_pair, contact_const, particle_const, particle, dt, features.serial,
                          features.energy, flags, contact_vec)
    return advance


ADVANCE = {name: make_advance(hot) for name, hot in STORAGES.items()}
ADVANCE_PARAMS = tuple(inspect.signature(ADVANCE["ndarray"]).parameters)
STEP_AT = ADVANCE_PARAMS.index("step")        # the one argument that changes between launches


def step_args(named: dict) -> list:
    """The step kernel's arguments, in its order, from ``named`` (every parameter by name:
    the Model's and State's arrays, dt, alpha, max_move, step, features)."""
    return [named[name] for name in ADVANCE_PARAMS]
