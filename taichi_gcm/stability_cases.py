"""The stability cases: stiff and extreme cases in quasi-static and dynamic mode (issue 6).

Each case either runs stably and gives the correct answer, checked against a closed
form or an invariant, or stops at once with a clear error (``InputError`` before
stepping, ``BlowUpError`` at run time) whose message says what is wrong. Every run has
a step cap, so nothing can hang. The checks:

* ``moduli``          E_c 1e6..1e13 Pa: a pair under a dead load settles to the closed-form
                      small-strain solution ``u = K^-1 P`` (K: the bond's 6x6 stiffness).
* ``radius_ratio``    a 1:10 chain (springs in series) and a 1:10 cluster (equilibrium,
                      reactions = load, Clapeyron ``P.u = 2 E_el``).
* ``near_coincident`` d0 = 1e-3 Rb: ``u = K^-1 P``; crushed through -> BlowUpError;
                      d0 = 1e-7 Rb -> InputError.
* ``long_edges``      d0 = 3 (R_A + R_B): ``u = K^-1 P``; a cube with long bonds: Clapeyron.
* ``confinement``     200 MPa through six servo walls: every wall within 2% of target.
* ``zero_damping``    alpha = 0: the undamped oscillation stays inside the closed-form
                      envelope of the centred-difference scheme and averages to ``K^-1 P``.
* ``fast_rate``       100x the default platen rate: stable, and once held the stress settles
                      to the slow-rate stress at the same strain (within 1%).
* ``unbonded``        a particle with no bonds flies exactly straight and leaves the specimen
                      bit-for-bit unchanged; an applied force on it in quasi-static mode ->
                      BlowUpError.
* ``fragments``       dynamic: an exploding weak cube breaks into free fragments with linear
                      momentum conserved and no energy created; quasi-static: a bar pulled
                      apart carries no tension once broken.
* ``critical_step``   dynamic: a pair at 0.98 and 1.02 of its exact critical step (2/omega_max
                      from K and the masses): bounded below, BlowUpError above.

Each ``case_*(mode, size)`` returns result rows; ``CASES`` names them. The suite that runs
and reports them is ``taichi_gcm.stability``.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import kernels as K
from .builder import ModelBuilder
from .errors import BlowUpError, GcmError, InputError
from .layouts import parse_layout
from .materials import Material, parameter_set
from .model import DYNAMIC, QUASI_STATIC
from .scenes.cube import delaunay_edges, lattice_cube
from .solver import Solver

A1 = parameter_set("GCM-A1")
ELASTIC = A1.with_(sigma_t=1e15, tau=1e15, name="elastic")
R = 1e-3
MODES = (QUASI_STATIC, DYNAMIC)
QS_RATE = 0.25e-8                          # the paper's platen rate, m per quasi-static step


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
    b = ModelBuilder()
    b.add_particles([[0.0, 0.0, 0.0], [d0, 0.0, 0.0]], [ra, rb], kind=[1, 0])
    b.add_bonds([[0, 1]], material, layout=layout, seed=1)
    return Solver(b.finalize(mode=mode, alpha=alpha, dt=dt, external_forces=True, **fin), sync_every=100)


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


def _servo_box(mode, n_side, stress, material=A1, vmax_per_step=1e-7, steps=3000):
    """A bonded cube inside six servo walls driven to ``stress`` [Pa] on each face.
    Returns the largest relative error of the six wall forces over the last records."""
    x, r, edges = lattice_cube(n_side, seed=7)
    lo, hi = (x - r[:, None]).min(0), (x + r[:, None]).max(0)
    area = np.prod(hi - lo) / (hi - lo)                 # face areas for normals x, y, z
    b = ModelBuilder()
    b.add_particles(x, r)
    b.add_bonds(edges, material, layout="gcm5")
    walls, targets = [], []
    for ax in range(3):
        for side, p in ((1.0, lo), (-1.0, hi)):
            nrm = np.zeros(3)
            nrm[ax] = side
            walls.append(b.add_wall(p, nrm, vmax=vmax_per_step))
            targets.append(stress * area[ax])
    sv = Solver(b.finalize(mode=mode, alpha=0.7, servo=True, contacts=True), sync_every=100)
    sv.state.set_servo(walls, targets, 0.3)
    errs = []
    for _ in range(steps // 100):
        sv.step(100)
        errs.append(np.abs(sv.state.wall_forces() / np.array(targets) - 1.0).max())
    return float(max(errs[-5:])), sv


def case_confinement(mode, size="small"):
    err, sv = _servo_box(mode, 4 if size == "small" else 6, 200e6)
    rows = [_row("200 MPa on six servo walls: max |F/F_target - 1| (last 5 records)", err, 0.02, err < 0.02,
                 note=f"{sv.state.step} steps, cracks {sum(sv.crack_counts())}")]
    if size != "small" and mode == QUASI_STATIC:
        rows.append(_lab_triaxial_200())
    return rows


def _lab_triaxial_200():
    """The lab triaxial scene on the tiny specimen at 200 MPa: membrane confinement held
    within 2% over the loading stage (before the peak)."""
    from .labrun import load_assembly
    from .protocol import LoadSettings, run_lab_test
    from .scenes.labtest import build_scene
    import tempfile
    asm = load_assembly("tiny")
    sc = build_scene("triaxial", asm.x, asm.r, asm.edges, asm.geometry, A1)
    with tempfile.TemporaryDirectory() as tmp:
        run_lab_test(sc, LoadSettings(rate=1e-8, confinement=200e6, max_steps=3000), tmp)
        import csv
        with open(Path(tmp) / "history.csv") as fh:
            conf = np.array([float(row["confinement_MPa"]) for row in csv.DictReader(fh)])
    err = float(np.abs(conf / 200.0 - 1.0).max())
    return _row("lab triaxial (tiny) 200 MPa: membrane confinement error during loading", err, 0.02, err < 0.02)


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
        mass = np.array([0.25 * c[K.BC_KT]] * 3 + [0.25 * c[K.BC_KTH_B]] * 3)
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


def _cube_compression(mode, rate_per_step, n_side, strain):
    """A cube between a fixed bottom layer and a top layer moving down at ``rate_per_step``
    until ``strain``; then held until it settles. Returns (stress while moving at the end,
    settled stress, peak kinetic-energy ratio, steps)."""
    x, r, edges = lattice_cube(n_side, seed=8)
    z = x[:, 2]
    bottom, top = z < 0.5 * R, z > z.max() - 0.5 * R
    height = float(z[top].mean() - z[bottom].mean())
    b = ModelBuilder()
    b.add_particles(x, r, kind=(bottom | top).astype(np.int32))
    b.add_bonds(edges, ELASTIC, layout="gcm5", seed=8)
    sv = Solver(b.finalize(mode=mode, alpha=0.7), sync_every=50)
    dt = sv.model.dt
    n_move = int(round(strain * height / rate_per_step))
    top_i = np.flatnonzero(top)
    sv.state.set_velocity(top_i, np.tile([0.0, 0.0, -rate_per_step / dt], (len(top_i), 1)))
    area = (n_side * 2 * R) ** 2
    stress = lambda: sv.state.forces()[top, 2].sum() / area      # noqa: E731  (bonds push the top up)
    done = 0
    while done < n_move:
        k = min(50, n_move - done)
        sv.step(k)
        done += k
    moving = stress()
    sv.state.set_velocity(top_i, np.zeros((len(top_i), 3)))
    _settle(sv, sv.state.step + 20000, chunk=100, tol=1e-8)
    return moving, stress(), sv.state.step


def case_fast_rate(mode, size="small"):
    n_side = 4 if size == "small" else 6
    strain = 1e-3
    _, slow, steps_slow = _cube_compression(mode, QS_RATE, n_side, strain)
    moving, fast, steps_fast = _cube_compression(mode, 100 * QS_RATE, n_side, strain)
    err = abs(fast - slow) / slow
    rows = [_row("100x rate, held: |settled stress - slow-rate stress| / slow", err, 0.01, err < 0.01,
                 note=f"stress while moving {moving / slow:.2f} x slow; {steps_fast} vs {steps_slow} steps")]
    if size != "small" and mode == QUASI_STATIC:
        rows.append(_lab_fast_uniaxial())
    return rows


def _lab_fast_uniaxial():
    """The lab uniaxial test on the tiny specimen at 100x the default rate: refused before
    any step with an error naming the rate (its results depend on the rate: E +11%, peak +15%
    against 4x when forced), and, forced, it runs to the peak without a blow-up."""
    from .errors import InputError
    from .labrun import load_assembly
    from .protocol import LoadSettings, run_lab_test
    from .scenes.labtest import build_scene
    asm = load_assembly("tiny")
    try:
        LoadSettings(rate=100 * QS_RATE).validate("uniaxial", asm.geometry)
        refused = ""
    except InputError as exc:
        refused = str(exc)
    res = {}
    for factor in (4, 100):
        sc = build_scene("uniaxial", asm.x, asm.r, asm.edges, asm.geometry, A1)
        res[factor] = run_lab_test(sc, LoadSettings(rate=factor * QS_RATE, record_every=max(1, 400 // factor),
                                                    max_rate_multiple=1e9))
    err = abs(res[100]["E_GPa"] / res[4]["E_GPa"] - 1.0)
    ok = "allow-fast-rate" in refused and math.isfinite(err) and err < 1.0
    return _row("lab uniaxial (tiny) at 100x rate: refused; forced: no blow-up, |E / E(4x) - 1| < 1", err, 1.0, ok,
                outcome="refused with a clear error" if ok else "WRONG",
                note=(f"refused: {refused[:60]}...; forced: " if refused else "NOT refused; ")
                     + f"E {res[100]['E_GPa']:.1f} vs {res[4]['E_GPa']:.1f} GPa, peak "
                     f"{res[100]['peak_MPa']:.0f} vs {res[4]['peak_MPa']:.0f} MPa")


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
    intact = np.any(sv.state.numpy("point_int")[: m.n_bonds, :, K.PI_STATE] == K.POINT_INTACT, axis=1)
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


CASES = {"moduli": case_moduli, "radius_ratio": case_radius_ratio, "near_coincident": case_near_coincident,
         "long_edges": case_long_edges, "confinement": case_confinement, "zero_damping": case_zero_damping,
         "fast_rate": case_fast_rate, "unbonded": case_unbonded, "fragments": case_fragments,
         "critical_step": case_critical_step}
