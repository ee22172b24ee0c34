"""Quasi-static mass scaling (eq. 17-18): unconditionally stable at dt = 1 and
converging to the static solution, even with stiffness ratios of 1e6 between bonds."""
import numpy as np
import pytest

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.cube import compression_cube
from taichi_gcm.engine.solver import Solver

ELASTIC = parameter_set("GCM-A1").with_(sigma_t=1e15, tau=1e15, name="elastic")
R = 1e-3


def chain(n, moduli, layout="gcm5"):
    """Particles on the x axis, particle 0 fixed, bond i with modulus moduli[i % len]."""
    x = np.zeros((n, 3))
    x[:, 0] = np.arange(n) * 2 * R
    b = ModelBuilder()
    b.add_particles(x, R, kind=[1] + [0] * (n - 1))
    for i in range(n - 1):
        E = moduli[i % len(moduli)]
        b.add_bonds([[i, i + 1]], ELASTIC.with_(E_tension=E, E_compression=E), layout=layout)
    return Solver(b.finalize(mode="quasi-static", alpha=0.7, external_forces=True))


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_stiff_soft_chain_converges_to_the_static_solution(layout):
    moduli = [5e13, 5e7]                                   # ratio 1e6
    n = 7
    sv = chain(n, moduli, layout)
    force = 1e-4                                           # N: the soft bonds stretch ~1e-6 m
    sv.state.set_external_force([n - 1], [[force, 0, 0]])
    kn = [moduli[i % 2] * np.pi * R ** 2 / (2 * R) for i in range(n - 1)]
    u_exact = force * np.cumsum([0.0] + [1 / k for k in kn])   # springs in series
    errors = []
    for _ in range(10):
        sv.step(4000)
        u = sv.state.positions()[:, 0] - np.arange(n) * 2 * R
        errors.append(np.abs(u - u_exact).max() / u_exact[-1])
    F = sv.state.bond_forces(n - 1)[0]
    # stiff particles are 1e6 times heavier than the soft springs need: the slowest mode
    # takes ~sqrt(1e6) steps per radian, so convergence takes tens of thousands of steps
    assert errors[-1] < 0.01 and errors[-1] < errors[0] / 20
    assert np.allclose(-F[1::2, 0], force, rtol=0.02)      # soft bonds carry the load
    assert np.abs(sv.state.positions()[:, 1:]).max() < 1e-6 * u_exact[-1]


def test_cube_with_random_stiffness_contrast_is_stable_and_static():
    """A bonded cube with bond moduli spread over 6 decades, compressed by prescribed
    boundary layers then held: it settles (kinetic energy decays) and every interior
    particle ends in force balance."""
    rng = np.random.default_rng(2)
    model, bottom, top, h = compression_cube(ELASTIC, n_side=4, rate=1e-9)
    # rebuild with per-bond moduli spread log-uniformly over 1e7..1e13 Pa
    x, r, edges = model.host["x0"], model.host["r"], model.host["bonds"]
    b = ModelBuilder()
    kind = model.host["kind"]
    b.add_particles(x, r, kind=kind, velocity=model.host["v0"])
    for e, E in zip(edges, 10 ** rng.uniform(7, 13, len(edges))):
        b.add_bonds([e], ELASTIC.with_(E_tension=E, E_compression=E), layout="gcm5")
    sv = Solver(b.finalize(mode="quasi-static"))
    sv.step(200)
    sv.state.set_velocity(top, np.zeros((len(top), 3)))
    sv.step(20000)
    f = np.linalg.norm(sv.state.forces(), axis=1)
    free = kind == 0
    scale = np.abs(sv.state.forces()[top, 2]).sum() / len(top)
    assert scale > 0
    assert np.max(f[free]) < 1e-3 * scale
    assert np.abs(sv.state.velocities()[free]).max() < 1e-6 * 200 * 1e-9
