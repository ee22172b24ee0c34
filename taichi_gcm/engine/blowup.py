"""What a blow-up was and its likely cause, for the error the Solver raises.

The step kernel flags the first unstable step, its particle and the kind (schema.BLOW_*:
NaN/Inf, runaway motion, a bond whose normal turned by more than 60 degrees in one step,
an applied force nothing resists); ``blowup_error`` turns the flags into a BlowUpError that
names the step and the particle, says what happened and what to change."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.model import Model, State
from taichi_gcm.errors import BlowUpError


def blowup_error(model: Model, state: State, flags: np.ndarray) -> BlowUpError:
    """The error of the blow-up ``flags`` record (the flags array read back after a chunk)."""
    m = model
    i = int(flags[columns.FL_BLOW_PARTICLE])
    blow = int(flags[columns.FL_BLOW_KIND])
    kind = "NaN/Inf in its position or spin" if blow == schema.BLOW_NAN else \
        f"runaway motion (moved more than {m.max_move:g} of its radius in one step)"
    if blow == schema.BLOW_BOND:
        kind, hint = crushed_bond(m, state, i)
    elif blow == schema.BLOW_UNRESISTED:
        kind = "an applied force but no bond, contact or wall to resist it"
        hint = ("there is no quasi-static equilibrium: remove the force, bond or support the particle, "
                "or run it in dynamic mode")
    elif m.quasi_static:
        hint = ("quasi-static mass scaling should be unconditionally stable: check for bad stiffness "
                "input (negative/huge moduli), a loading rate or applied force that crushes the specimen, "
                "or near-coincident particles")
    else:
        hint = (f"dt = {m.dt:.3g} s against a critical step of about {m.info['critical_dt']:.3g} s: "
                "lower the time step (dt_safety) or stiffness, "
                "or the load if it far exceeds what the bonds can carry")
    return BlowUpError(f"blow-up at step {int(flags[columns.FL_BLOW_STEP])}: particle {i} "
                       f"(x0 = {np.round(m.host['x0'][i], 6).tolist()} m, r = {m.host['r'][i]:.3g} m) "
                       f"has {kind}; likely cause: {hint}")


def crushed_bond(model: Model, state: State, i: int):
    """(what, hint) for a bond of particle ``i`` whose normal turned too far in a step: the
    one of its bonds whose centre distance shrank most against the distance it was made at."""
    m = model
    bonds = m.host["bonds"]
    mine = np.flatnonzero((bonds[:, 0] == i) | (bonds[:, 1] == i))
    x, x0 = state.positions(), m.host["x0"]
    d = np.linalg.norm(x[bonds[mine, 1]] - x[bonds[mine, 0]], axis=1)
    d0 = np.linalg.norm(x0[bonds[mine, 1]] - x0[bonds[mine, 0]], axis=1)
    k = int(np.argmin(d / d0))
    e = int(mine[k])
    what = (f"a bond (bond {e}, particles {int(bonds[e, 0])}-{int(bonds[e, 1])}, centre distance "
            f"{d[k]:.3g} m, made at {d0[k]:.3g} m) whose normal turned by more than 60 degrees in one step")
    hint = ("the centres were pushed through each other: the load is far beyond what the bond's "
            "stiffness can carry (raise E_c, lower the load, confinement or rate), or the two "
            "particles are near-coincident (merge them or do not bond them)")
    return what, hint
