"""Stability cases of statics: a bonded pair and small clusters under dead loads against the
closed-form ``u = K^-1 P`` and Clapeyron, over moduli, radius ratios and bond lengths."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import BlowUpError, InputError
from taichi_gcm.engine.model import DYNAMIC, QUASI_STATIC
from taichi_gcm.genesis.assembly import delaunay_edges
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver
from taichi_gcm.verification.common import ELASTIC, R, _row, _caught, _pair, _settle, _pair_dead_load, _dead_load, _equilibrium_rows


def case_moduli(mode, size="small"):
    moduli = (1e6, 1e9, 1e13) if size == "small" else tuple(10.0 ** k for k in range(6, 14))
    errors = [_pair_dead_load(ELASTIC.with_(E_tension=E, E_compression=E), mode)[0] for E in moduli]
    rows = [_row(f"pair |u - K^-1 P| / |K^-1 P|, max over E_c = {moduli[0]:.0e}..{moduli[-1]:.0e} Pa",
                 max(errors), 1e-4, max(errors) < 1e-4)]
    if size != "small" and mode == QUASI_STATIC:
        # one cube whose bond moduli span 1e6..1e13 Pa (quasi-static mass scaling per particle)
        x, r, edges = lattice_cube(4, seed=4)
        mats = [ELASTIC.with_(E_tension=E, E_compression=E) for E in 10 ** np.random.default_rng(4).uniform(6, 13, len(edges))]
        fixed = x[:, 2] < 0.5 * R
        loads = np.zeros_like(x)
        loads[x[:, 2] > x[:, 2].max() - 0.5 * R] = [0.0, 0.0, -1e-6]
        rows += _equilibrium_rows(_dead_load(x, r, edges, mats, mode, fixed, loads, cap=40000))
    return rows


def _ratio_cluster(ratio=10.0, seed=5):
    """One large sphere (ratio * R) in a shell of small ones (R) plus a second shell."""
    rng = np.random.default_rng(seed)
    big = ratio * R
    pts = [np.zeros(3)]
    for shell, count in ((big + R, 60), (big + 3 * R, 80)):
        v = rng.normal(size=(count, 3))
        pts += list(shell * v / np.linalg.norm(v, axis=1, keepdims=True))
    x = np.array(pts)
    r = np.full(len(x), R)
    r[0] = big
    return x, r, delaunay_edges(x)


def case_radius_ratio(mode, size="small"):
    # chain R, 10R, R, 10R, R along x, the first fixed: springs in series
    radii = np.array([R, 10 * R, R, 10 * R, R])
    xs = np.concatenate([[0.0], np.cumsum(radii[:-1] + radii[1:])])
    b = ModelBuilder()
    b.add_particles(np.stack([xs, 0 * xs, 0 * xs], 1), radii, kind=[1, 0, 0, 0, 0])
    b.add_bonds([[i, i + 1] for i in range(4)], ELASTIC, layout="gcm5")
    sv = Solver(b.finalize(mode=mode, alpha=0.7, external_forces=True), sync_every=100)
    kn = [ELASTIC.E_compression * np.pi * min(radii[i], radii[i + 1]) ** 2 / (xs[i + 1] - xs[i]) for i in range(4)]
    force = 1e-6 * kn[0] * 2 * R
    sv.state.set_external_force([4], [[force, 0.0, 0.0]])
    _settle(sv, 30000 if mode == DYNAMIC else 8000, tol=1e-9)
    u = sv.state.positions()[:, 0] - xs
    exact = force * np.cumsum([0.0] + [1 / k for k in kn])
    err = np.abs(u - exact).max() / exact[-1]
    rows = [_row("1:10 chain: |u - F sum 1/Kn| / u_end", err, 1e-4, err < 1e-4, note=f"{sv.state.step} steps")]
    if size != "small":
        x, r, edges = _ratio_cluster()
        fixed = x[:, 2] < -8 * R
        loads = np.zeros_like(x)
        loads[x[:, 2] > 9 * R] = [1e-6, 0.0, -2e-6]
        rows += _equilibrium_rows(_dead_load(x, r, edges, ELASTIC, mode, fixed, loads, cap=40000))
    return rows


def case_near_coincident(mode, size="small"):
    rows = []
    for rb in (R, 0.5 * R):
        err, steps = _pair_dead_load(ELASTIC, mode, rb=rb, d0=1e-3 * min(R, rb))
        rows.append(_row(f"d0 = 1e-3 Rb, R_B/R_A = {rb / R:g}: |u - K^-1 P| / |K^-1 P|", err, 1e-4, err < 1e-4,
                         note=f"{steps} steps"))

    def crush():                                      # 3x the force that closes the gap
        sv = _pair(ELASTIC, mode, d0=1e-3 * R)
        sv.state.set_external_force([1], [[-3e-3 * ELASTIC.E_compression * np.pi * R ** 2 / 1e-3, 1e-6, 0.0]])
        sv.step(1000)
    rows.append(_caught(BlowUpError, crush, "pushed through each other"))
    rows.append(_caught(InputError, lambda: _pair(ELASTIC, mode, d0=1e-7 * R), "centres coincide"))
    return rows


def case_long_edges(mode, size="small"):
    err, steps = _pair_dead_load(ELASTIC, mode, rb=0.6 * R, d0=3 * 1.6 * R)
    rows = [_row("d0 = 3 (R_A + R_B): |u - K^-1 P| / |K^-1 P|", err, 1e-4, err < 1e-4, note=f"{steps} steps")]
    if size != "small":
        # a cube whose Delaunay bonds are joined by bonds to second and third neighbours
        x, r, edges = lattice_cube(4, seed=6)
        d = np.linalg.norm(x[:, None] - x[None], axis=2)
        i, j = np.nonzero(np.triu((d > 3.5 * R) & (d < 6.5 * R)))
        extra = np.stack([i, j], 1)[np.random.default_rng(6).random(len(i)) < 0.3]
        have = {tuple(e) for e in edges}
        edges = np.concatenate([edges, [e for e in extra if tuple(e) not in have]])
        fixed = x[:, 2] < 0.5 * R
        loads = np.zeros_like(x)
        loads[x[:, 2] > x[:, 2].max() - 0.5 * R] = [2e-6, 0.0, -1e-6]
        rows += _equilibrium_rows(_dead_load(x, r, edges, ELASTIC, mode, fixed, loads, cap=40000))
    return rows
