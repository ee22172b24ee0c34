"""Stability cases of dynamics: undamped oscillation, unbonded particles, fragments,
the exact critical time step."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import BlowUpError
from taichi_gcm.engine.model import DYNAMIC, QUASI_STATIC
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver
from taichi_gcm.verification.common import A1, ELASTIC, R, pair_stiffness, pair_critical_dt, _row, _caught, _pair


def case_zero_damping(mode, size="small"):
    """alpha = 0 pair under a dead load from rest: per mode the centred differences give
    ``e_n = -c (cos n phi + tan(phi/2) sin n phi)``, so the mass-weighted deviation from the
    static solution never exceeds ``sqrt(sum c_k^2 / cos^2(phi_k/2))`` and averages to 0."""
    sv = _pair(ELASTIC, mode, alpha=0.0)
    m = sv.model
    Kmat = pair_stiffness(ELASTIC)
    load = np.array([1.0, 0.5, 0.3]) * 1e-6 * Kmat[0, 0] * 2 * R
    sv.state.set_external_force([1], [load])
    if mode == QUASI_STATIC:                          # the scaled masses of eq. 17 (alpha = 0)
        c = m.host["bond_const"][0]
        mass = np.array([0.25 * c[columns.BC_KT]] * 3 + [0.25 * c[columns.BC_KTH_B]] * 3)
    else:
        mass = np.array([m.host["mass"][1]] * 3 + [m.host["inertia"][1]] * 3)
    s = 1.0 / np.sqrt(mass)
    lam, vec = np.linalg.eigh(s[:, None] * Kmat * s[None, :])
    phi = np.arccos(1.0 - lam * m.dt ** 2 / 2.0)
    u_s = np.linalg.solve(Kmat, np.concatenate([load, np.zeros(3)]))
    coef = vec.T @ (np.sqrt(mass) * u_s)
    bound = np.sqrt(np.sum(coef ** 2 / np.cos(phi / 2) ** 2))
    n_steps = int(min(20000, 40 * 2 * np.pi / phi.min()))
    positions = []
    sv.sync_every = 1
    for _ in range(n_steps):
        sv.step(1)
        positions.append(sv.state.positions()[1] - [2 * R, 0.0, 0.0])
    u = np.array(positions)
    dev = np.sqrt(np.sum(mass[:3] * (u - u_s[:3]) ** 2, axis=1))
    # the translation part of the mass-weighted deviation is bounded by the full one
    mean_err = np.linalg.norm(u.mean(0) - u_s[:3]) / np.linalg.norm(u_s[:3])
    return [_row("undamped: max |M^1/2 (u - u_s)| / closed-form envelope", dev.max() / bound, 1.0 + 1e-6,
                 dev.max() <= bound * (1 + 1e-6) and dev.max() > 0.5 * np.sqrt(np.sum(mass[:3] * u_s[:3] ** 2)),
                 note=f"{n_steps} steps, envelope {bound:.3g}"),
            _row("undamped: |time average - K^-1 P| / |K^-1 P|", mean_err, 0.05, mean_err < 0.05)]


def case_unbonded(mode, size="small"):
    n_side = 3 if size == "small" else 5
    x, r, edges = lattice_cube(n_side, seed=9)
    fixed = x[:, 2] < 0.5 * R
    loads = np.zeros_like(x)
    loads[x[:, 2] > x[:, 2].max() - 0.5 * R] = [1e-3, 0.0, -1e-3]
    runs = []
    for extra in (False, True):
        b = ModelBuilder()
        b.add_particles(x, r, kind=fixed.astype(np.int32))
        if extra:
            b.add_particles([[0.0, 0.0, 50 * R]], 0.7 * R, velocity=[1e-9, 2e-9, 0.0])
        b.add_bonds(edges, ELASTIC, layout="gcm5")
        sv = Solver(b.finalize(mode=mode, alpha=0.7, external_forces=True), sync_every=100)
        sv.state.set_external_force(np.flatnonzero(loads[:, 2]), loads[loads[:, 2] != 0])
        sv.step(1000)
        runs.append(sv)
    free_flight = runs[1].state.positions()[-1]
    t = runs[1].state.step * runs[1].model.dt
    flight_err = np.abs(free_flight - ([0.0, 0.0, 50 * R] + np.array([1e-9, 2e-9, 0.0]) * t)).max() / (2e-9 * t)
    same = np.abs(runs[1].state.positions()[:-1] - runs[0].state.positions()).max()
    rows = [_row("unbonded particle: free flight |x - (x0 + v t)| / |v t|", flight_err, 1e-9, flight_err < 1e-9),
            _row("specimen unchanged by it: max |x - x(without)| [m]", same, 0.0, same == 0.0)]
    if mode == QUASI_STATIC:
        def push():
            b = ModelBuilder()
            b.add_particles(x, r, kind=fixed.astype(np.int32))
            b.add_particles([[0.0, 0.0, 50 * R]], R)
            b.add_bonds(edges, ELASTIC)
            sv = Solver(b.finalize(mode=mode, external_forces=True))
            sv.state.set_external_force([len(x)], [[0.0, 0.0, 1e-3]])
            sv.step(200)
        rows.append(_caught(BlowUpError, push, "no bond, contact or wall to resist it"))
    return rows


def _fragments_count(sv):
    """Connected pieces through bonds that still have an intact point."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    m = sv.model
    intact = np.any(sv.state.numpy("point_int")[: m.n_bonds, :, columns.PI_STATE] == schema.POINT_INTACT, axis=1)
    e = m.host["bonds"][intact]
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(m.n_particles,) * 2)
    return connected_components(g, directed=False)[0]


def _energy(sv):
    """Kinetic (mean of the half-step velocities around the current step) + bond elastic
    energy [J]; takes one step. Unbonded-contact springs are not counted (a lower value)."""
    m = sv.model
    free = m.host["kind"] == 0
    v0, w0, pe = sv.state.velocities(), sv.state.spins(), sv.elastic_energy()
    sv.step(1)
    v, w = 0.5 * (v0 + sv.state.velocities()), 0.5 * (w0 + sv.state.spins())
    return pe + 0.5 * np.sum((m.host["mass"] * np.sum(v ** 2, 1))[free]) + \
        0.5 * np.sum((m.host["inertia"] * np.sum(w ** 2, 1))[free])


def case_fragments(mode, size="small"):
    n_side = 4 if size == "small" else 6
    weak = A1.with_(sigma_t=2e6, tau=3e6, name="weak")
    x, r, edges = lattice_cube(n_side, seed=10)
    if mode == DYNAMIC:
        centre = x.mean(0)
        b = ModelBuilder()
        b.add_particles(x, r, velocity=(x - centre) * 300.0)       # 300 /s outward: ~1 m/s
        b.add_bonds(edges, weak, layout="gcm5", seed=10)
        sv = Solver(b.finalize(mode=mode, alpha=0.0, contacts=True, dt_safety=0.2), sync_every=100)
        mass = sv.model.host["mass"]
        p0 = (mass[:, None] * sv.state.velocities()).sum(0)
        p_scale = np.sum(mass * np.linalg.norm(sv.state.velocities(), axis=1))
        e0 = _energy(sv)
        e_max = e0
        for _ in range(20):
            sv.step(99)
            e_max = max(e_max, _energy(sv))
        p1 = (mass[:, None] * sv.state.velocities()).sum(0)
        dp = np.linalg.norm(p1 - p0) / p_scale
        pieces = _fragments_count(sv)
        rel = sv.state.positions() - centre
        radial = np.sum(rel * sv.state.velocities(), 1) / np.linalg.norm(rel, axis=1)
        spread = np.linalg.norm(rel, axis=1).mean() / np.linalg.norm(x - centre, axis=1).mean()
        return [_row("fragments: pieces >= 2, flying outward", pieces, 2, pieces >= 2 and radial.mean() > 0 and spread > 1,
                     note=f"{pieces} pieces, mean radius x{spread:.3f}, mean radial speed {radial.mean():.2g} m/s, "
                          f"cracks {sum(sv.crack_counts())}"),
                _row("fragments: |p - p0| / sum m|v|", dp, 1e-12, dp < 1e-12),
                _row("fragments: max (E_kin + E_el) / E0 (no energy created)", e_max / e0, 1.0 + 1e-2,
                     e_max / e0 < 1.0 + 1e-2)]
    # quasi-static: a bar pulled apart by its top layer until it breaks
    z = x[:, 2]
    bottom, top = z < 0.5 * R, z > z.max() - 0.5 * R
    v = np.zeros_like(x)
    v[top, 2] = 2e-10 if size == "small" else 1e-9           # small: breaks after ~400 steps
    b = ModelBuilder()
    b.add_particles(x, r, kind=(bottom | top).astype(np.int32), velocity=v)
    b.add_bonds(edges, weak, layout="gcm5", seed=10)
    sv = Solver(b.finalize(mode=mode, alpha=0.7, contacts=True), sync_every=20)
    peak, force = 0.0, 0.0
    for _ in range(200 if size == "small" else 1000):
        sv.step(20)
        force = sv.state.forces()[top, 2].sum()             # bond pull on the top layer (< 0)
        peak = max(peak, -force)
        if peak > 0 and -force < 1e-9 * peak and _fragments_count(sv) >= 2:
            break
    pieces = _fragments_count(sv)
    residual = max(-force, 0.0) / peak if peak > 0 else np.inf
    return [_row("pulled apart: tension left after breaking / peak", residual, 1e-9,
                 residual < 1e-9 and pieces >= 2, note=f"{pieces} pieces after {sv.state.step} steps")]


def case_critical_step(mode, size="small"):
    if mode != DYNAMIC:
        return [_row("quasi-static: dt = 1 with scaled masses (no critical step)", 0, 0, True, outcome="n/a")]
    rows = []
    for layout in ("pcm", "gcm5"):
        crit = pair_critical_dt(ELASTIC, layout)
        for factor in (0.98, 1.02):
            def run(factor=factor, layout=layout):
                sv = _pair(ELASTIC, DYNAMIC, layout=layout, alpha=0.0, dt=factor * crit)
                # a random start in the modes with stiffness (pcm's rolling and twisting
                # about the contact point are free motions, not oscillations)
                mass = np.array([sv.model.host["mass"][1]] * 3 + [sv.model.host["inertia"][1]] * 3)
                sm = 1.0 / np.sqrt(mass)
                lam, vec = np.linalg.eigh(sm[:, None] * pair_stiffness(ELASTIC, layout) * sm[None, :])
                live = vec[:, lam > 1e-9 * lam.max()]
                start = sm * (live @ np.random.default_rng(0).normal(size=live.shape[1])) * 1e-4 * np.sqrt(mass[0])
                sv.state.set_velocity([1], [start[:3]])
                sv.state.set_spin([1], [start[3:]])
                v0 = np.concatenate([sv.state.velocities()[1], sv.state.spins()[1]])
                umax = 0.0
                for _ in range(30):
                    sv.step(100)
                    u = sv.state.positions()[1] - [2 * R, 0.0, 0.0]
                    umax = max(umax, np.sqrt(sv.model.host["mass"][1] * u.dot(u)))
                return umax, v0, sv
            if factor < 1:
                umax, v0, sv = run()
                # from rest at x = 0 with velocity v0 each mode is q_k = a_k dt sin(n phi)/sin(phi):
                # the mass-weighted translation never exceeds sqrt(sum (a_k dt / sin phi_k)^2)
                mass = np.array([sv.model.host["mass"][1]] * 3 + [sv.model.host["inertia"][1]] * 3)
                sm = 1.0 / np.sqrt(mass)
                lam, vec = np.linalg.eigh(sm[:, None] * pair_stiffness(ELASTIC, layout) * sm[None, :])
                live = lam > 1e-9 * lam.max()                 # pcm's free twist moves no centre
                phi = np.arccos(1.0 - lam[live] * sv.model.dt ** 2 / 2.0)
                a = vec[:, live].T @ (np.sqrt(mass) * v0)
                bound = np.sqrt(np.sum((a * sv.model.dt / np.sin(phi)) ** 2))
                rows.append(_row(f"{layout}: dt = 0.98 exact critical, max |m^1/2 u| / envelope", umax / bound,
                                 1.0, umax <= bound * (1 + 1e-6),
                                 note=f"{sv.state.step} steps; automatic dt = "
                                      f"{sv.model.info['critical_dt'] * 0.5 / crit:.2f} of critical"))
            else:
                rows.append(_caught(BlowUpError, run, "blow-up at step"))
    return rows
