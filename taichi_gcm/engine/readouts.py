"""Host-side read-outs of a run's state (Solver's reading methods): the local points'
positions, the kinetic and elastic energies with the real masses, the unbonded candidate
pairs and contacts in touch, the crack counts. Each reads the State's arrays back to NumPy
(a host synchronisation); none changes the state."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.model import Model, State


def point_positions(model: Model, state: State):
    """Current local-point positions (M,P,3) and bond normals (M,3) [m], from the host."""
    m, st = model, state
    x = st.positions()
    a, b = m.host["bonds"][:, 0], m.host["bonds"][:, 1]
    r = m.host["r"]
    dvec = x[b] - x[a]
    d = np.linalg.norm(dvec, axis=1)
    n = dvec / d[:, None]
    s = st.numpy("bond_vec")[: m.n_bonds, columns.B_S]
    t = np.cross(n, s)
    x0 = x[a] + (r[a] - 0.5 * (r[a] + r[b] - d))[:, None] * n
    rb = m.host["bond_const"][:, columns.BC_RB]
    lay = m.host["layout"]
    xj = x0[:, None, :] + rb[:, None, None] * (lay[None, :, 0, None] * s[:, None, :] + lay[None, :, 1, None] * t[:, None, :])
    return xj, n


def candidate_pairs(state: State) -> np.ndarray:
    """The current candidate pairs (C,2), i < j, in particle order."""
    n = int(state.nd["flags"].to_numpy()[columns.FL_N_CONTACTS])
    return state.nd["contact_pair"].to_numpy()[:n]


def contacts_in_touch(state: State) -> int:
    """Unbonded pairs touching at the current step."""
    n = int(state.nd["flags"].to_numpy()[columns.FL_N_CONTACTS])
    cv = state.nd["contact_vec"].to_numpy()[:n]
    return int(np.count_nonzero(np.any(cv[:, columns.CV_N] != 0, axis=1)))


def crack_counts(state: State) -> tuple[int, int]:
    """(tension, shear) cracks so far."""
    flags = state.nd["flags"].to_numpy()
    return int(flags[columns.FL_TENSION]), int(flags[columns.FL_SHEAR])


def kinetic_energy(model: Model, state: State) -> float:
    """Translational + rotational kinetic energy with the real masses [J] (half-step velocities)."""
    m = model
    v, w = state.velocities(), state.spins()
    free = m.host["kind"] == 0
    return float(0.5 * np.sum(m.host["mass"][free] * np.sum(v[free] ** 2, 1))
                 + 0.5 * np.sum(m.host["inertia"][free] * np.sum(w[free] ** 2, 1)))


def elastic_energy(model: Model, state: State) -> float:
    """Energy stored in the bond points' springs [J]: normal ``kn U^2 / 2`` (a cracked
    point stores none in tension: it carries no tensile force) and shear ``|Fs|^2 / 2 ks``."""
    m = model
    if not m.n_bonds:
        return 0.0
    c, lay = m.host["bond_const"], m.host["layout"]
    pf = state.numpy("point_f")[: m.n_bonds]
    U, fs = pf[..., columns.PT_U], pf[..., columns.PT_FS:]
    intact = state.numpy("point_int")[: m.n_bonds, :, columns.PI_STATE] == schema.POINT_INTACT
    U = np.where(intact | (U > 0), U, 0.0)
    w = lay[None, :, 2]
    kn = np.where(U < 0, c[:, columns.BC_KN_T, None], c[:, columns.BC_KN, None]) * w
    ks = c[:, columns.BC_KS, None] * w
    return float(0.5 * np.sum(kn * U ** 2) + 0.5 * np.sum(np.sum(fs ** 2, -1) / ks))
