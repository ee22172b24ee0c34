"""Stability cases of loading: six servo walls at 200 MPa, the lab triaxial at 200 MPa,
and a platen at 100x the paper's rate (cube and lab uniaxial)."""
from __future__ import annotations

import math

import numpy as np

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.engine.model import QUASI_STATIC
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver
from taichi_gcm.verification.common import A1, ELASTIC, R, QS_RATE, _row, _settle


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
    from taichi_gcm.runner.request import load_assembly
    from taichi_gcm.labtests.loading import LoadSettings
    from taichi_gcm.runner.run import run_lab_test
    from taichi_gcm.runner.scene import build_scene
    import tempfile
    asm = load_assembly("tiny")
    sc = build_scene("triaxial", asm.x, asm.r, asm.edges, asm.geometry, A1)
    with tempfile.TemporaryDirectory() as tmp:
        run_lab_test(sc, LoadSettings(rate=1e-8, confinement=200e6, max_steps=3000), tmp)
        from taichi_gcm.rundir.reader import read_history
        conf = read_history(tmp)["confinement_MPa"]
    err = float(np.abs(conf / 200.0 - 1.0).max())
    return _row("lab triaxial (tiny) 200 MPa: membrane confinement error during loading", err, 0.02, err < 0.02)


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
    from taichi_gcm.errors import InputError
    from taichi_gcm.runner.request import load_assembly
    from taichi_gcm.labtests.loading import LoadSettings
    from taichi_gcm.runner.run import run_lab_test
    from taichi_gcm.runner.scene import build_scene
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
