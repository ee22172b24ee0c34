"""The stability cases' shared pieces: materials, the closed-form stiffness and critical step
of a bonded pair, dead-load settling, result rows."""
from __future__ import annotations

import time

import numpy as np

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import GcmError
from taichi_gcm.labtests import UNIAXIAL
from taichi_gcm.engine.layouts import parse_layout
from taichi_gcm.materials import Material, parameter_set
from taichi_gcm.engine.model import DYNAMIC, QUASI_STATIC
from taichi_gcm.verification.pair import make_pair
from taichi_gcm.engine.solver import Solver

A1 = parameter_set("GCM-A1")
ELASTIC = A1.with_(sigma_t=1e15, tau=1e15, name="elastic")
R = 1e-3
MODES = (QUASI_STATIC, DYNAMIC)
QS_RATE = UNIAXIAL.rate                    # the paper's platen rate, m per quasi-static step


# ---------------------------------------------------------------- closed forms


def _skew(r):
    return np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def pair_stiffness(material: Material, layout="gcm5", ra=R, rb=R, d0=2 * R) -> np.ndarray:
    """6x6 stiffness of particle B (translation, rotation about its centre) bonded to a
    fixed A along x: ``sum_j G_j^T K_j G_j`` with ``K_j = kn_j nn + ks_j (I - nn)`` and
    ``G_j = [I, -skew(r_j)]``, ``r_j = x_j - x_B`` (eq. 5-6, 19). Small-strain, stress-free."""
    lay = parse_layout(layout) if isinstance(layout, str) else layout
    rbond = min(ra, rb)
    kn = material.E_compression * np.pi * rbond ** 2 / d0
    ks = material.eta * kn
    n, s, t = np.eye(3)
    d_b = d0 - (ra - 0.5 * (ra + rb - d0))
    Kmat = np.zeros((6, 6))
    for sj, tj, w in lay:
        rj = -d_b * n + rbond * (sj * s + tj * t)
        Kj = w * (kn * np.outer(n, n) + ks * (np.eye(3) - np.outer(n, n)))
        G = np.hstack([np.eye(3), -_skew(rj)])
        Kmat += G.T @ Kj @ G
    return Kmat


def pair_critical_dt(material: Material, layout="gcm5", ra=R, rb=R, d0=2 * R) -> float:
    """Exact critical step ``2 / omega_max`` of the centred differences for the pair of
    ``pair_stiffness`` with B's real mass and moment of inertia."""
    m = material.density * 4.0 / 3.0 * np.pi * rb ** 3
    s = 1.0 / np.sqrt([m, m, m, 0.4 * m * rb ** 2, 0.4 * m * rb ** 2, 0.4 * m * rb ** 2])
    lam = np.linalg.eigvalsh(s[:, None] * pair_stiffness(material, layout, ra, rb, d0) * s[None, :])
    return float(2.0 / np.sqrt(lam.max()))


# ---------------------------------------------------------------- helpers
def _row(check, value, limit, ok, outcome=None, note=""):
    return dict(check=check, value=float(value), limit=float(limit), ok=bool(ok),
                outcome=outcome or ("stable, correct" if ok else "WRONG"), note=note)


def _caught(exc_type, fn, needle):
    """Run ``fn``; the row is ok if it raises ``exc_type`` whose message contains ``needle``."""
    t = time.time()
    try:
        fn()
    except exc_type as exc:
        ok = needle in str(exc)
        return _row(f"{exc_type.__name__} naming '{needle}'", time.time() - t, 0, ok,
                    outcome=f"caught: {exc_type.__name__}" if ok else "wrong message", note=str(exc)[:300])
    except GcmError as exc:
        return _row(f"{exc_type.__name__} naming '{needle}'", 0, 0, False, outcome=f"wrong error {type(exc).__name__}",
                    note=str(exc)[:300])
    return _row(f"{exc_type.__name__} naming '{needle}'", 0, 0, False, outcome="NOT CAUGHT")


def _pair(material, mode, layout="gcm5", ra=R, rb=R, d0=2 * R, alpha=0.7, dt=None, **fin):
    """The pair scene (verification.pair.make_pair) with B free and applied forces on."""
    return make_pair(material, layout, ra, rb, d0, free_b=True, mode=mode, seed=1, sync_every=100, alpha=alpha,
                     dt=dt, external_forces=True, **fin)


def _settle(sv, cap, chunk=100, tol=1e-10):
    """Step until the free particles' largest displacement in ``chunk`` steps is below
    ``tol`` of their largest displacement from the start, or ``cap`` steps."""
    x0 = sv.model.host["x0"]
    free = sv.model.host["kind"] == 0
    prev = sv.state.positions()
    while sv.state.step < cap:
        sv.step(chunk)
        x = sv.state.positions()
        scale = np.abs(x[free] - x0[free]).max()
        if np.abs(x[free] - prev[free]).max() <= tol * max(scale, 1e-300):
            break
        prev = x
    return sv.state.step


def _pair_dead_load(material, mode, ra=R, rb=R, d0=2 * R, cap=6000):
    """Dead load on B of a pair (A fixed), scaled to a strain of 1e-6 of d0; returns the
    relative error of B's displacement against ``K^-1 P`` and the steps taken."""
    sv = _pair(material, mode, ra=ra, rb=rb, d0=d0)
    Kmat = pair_stiffness(material, "gcm5", ra, rb, d0)
    kn = Kmat[0, 0]
    load = np.array([1.0, 0.5, 0.3]) * 1e-6 * kn * d0
    sv.state.set_external_force([1], [load])
    steps = _settle(sv, cap)
    exact = np.linalg.solve(Kmat, np.concatenate([load, np.zeros(3)]))[:3]
    u = sv.state.positions()[1] - [d0, 0.0, 0.0]
    return float(np.linalg.norm(u - exact) / np.linalg.norm(exact)), steps


def _dead_load(x, r, edges, material, mode, fixed, loads, cap=8000, layout="gcm5"):
    """A bonded set under dead loads ``loads`` (N,3) with ``fixed`` particles held; after
    settling returns (free-particle residual / load, reaction balance, Clapeyron error)."""
    b = ModelBuilder()
    b.add_particles(x, r, kind=fixed.astype(np.int32))
    if isinstance(material, Material):
        b.add_bonds(edges, material, layout=layout, seed=2)
    else:                                                    # one material per bond
        for e, mat in zip(edges, material):
            b.add_bonds([e], mat, layout=layout, seed=2)
    sv = Solver(b.finalize(mode=mode, alpha=0.7, external_forces=True), sync_every=100)
    loaded = np.flatnonzero(np.any(loads != 0, axis=1))
    sv.state.set_external_force(loaded, loads[loaded])
    _settle(sv, cap, tol=1e-9)
    f = sv.state.forces()
    free = ~fixed
    total = np.linalg.norm(loads.sum(0))
    residual = np.abs(f[free] + loads[free]).max() / np.abs(loads).max()
    balance = np.linalg.norm(f[fixed].sum(0) - loads.sum(0)) / total     # supports carry the load
    u = sv.state.positions() - x
    work = float(np.sum(loads * u))
    clapeyron = abs(work - 2.0 * sv.elastic_energy()) / work
    return residual, balance, clapeyron, sv.state.step


def _equilibrium_rows(res, tol=1e-3):
    residual, balance, clap, steps = res
    return [_row("equilibrium: max |f + P| / max |P|", residual, tol, residual < tol, note=f"{steps} steps"),
            _row("support reactions = applied load (relative)", balance, tol, balance < tol),
            _row("Clapeyron |P.u - 2 E_el| / P.u", clap, tol, clap < tol)]


# ---------------------------------------------------------------- cases
