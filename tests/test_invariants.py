"""Invariants of the integrator: momentum, energy, stable time step, repeatability."""
import numpy as np
import pytest

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.errors import BlowUpError
from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver

# strong enough that nothing cracks: a purely elastic cluster
ELASTIC = parameter_set("GCM-A1").with_(sigma_t=1e15, tau=1e15, name="elastic")


def free_cluster(material=ELASTIC, layout="gcm5", n_side=3, dt=None, dt_safety=0.1, seed=3, spin=True):
    x, r, edges = lattice_cube(n_side, seed=seed)
    rng = np.random.default_rng(seed)
    b = ModelBuilder()
    b.add_particles(x, r, velocity=rng.normal(size=x.shape) * 1e-3)
    b.add_bonds(edges, material, layout=layout, seed=seed)
    model = b.finalize(mode="dynamic", alpha=0.0, dt=dt, dt_safety=dt_safety)
    sv = Solver(model)
    if spin:
        sv.state.set_spin(np.arange(len(x)), rng.normal(size=x.shape) * 1.0)
    return sv


def momenta(sv):
    m, inertia = sv.model.host["mass"], sv.model.host["inertia"]
    x, v, w = sv.state.positions(), sv.state.velocities(), sv.state.spins()
    p = (m[:, None] * v).sum(0)
    L = (np.cross(x, m[:, None] * v) + inertia[:, None] * w).sum(0)
    return p, L


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_free_cluster_conserves_linear_and_angular_momentum(layout):
    # cracking allowed (weak material): internal forces must still balance exactly
    weak = parameter_set("GCM-A1").with_(sigma_t=1e3, tau=1e3)
    sv = free_cluster(weak, layout)
    p0, L0 = momenta(sv)
    sv.step(3000)
    p1, L1 = momenta(sv)
    m = sv.model.host["mass"]
    p_scale = np.sum(m) * 1e-3
    L_scale = np.sum(m) * 1e-3 * 6e-3
    assert sum(sv.crack_counts()) > 0
    assert np.linalg.norm(p1 - p0) < 1e-12 * p_scale
    assert np.linalg.norm(L1 - L0) < 1e-12 * L_scale


def total_energy(sv):
    """Kinetic + elastic energy at the current (integer) step: the kinetic part uses the
    mean of the half-step velocities on either side (one step is taken)."""
    m, inertia = sv.model.host["mass"], sv.model.host["inertia"]
    v0, w0, pe = sv.state.velocities(), sv.state.spins(), sv.elastic_energy()
    sv.step(1)
    v, w = 0.5 * (v0 + sv.state.velocities()), 0.5 * (w0 + sv.state.spins())
    return pe + 0.5 * np.sum(m * np.sum(v ** 2, 1)) + 0.5 * np.sum(inertia * np.sum(w ** 2, 1)), pe


def test_undamped_energy_stays_bounded():
    """Centred differences conserve a shadow energy: the total oscillates at O(dt^2) and
    does not drift. Bound: 0.5% of the initial energy at dt = 0.1 of the critical step,
    over ~100 periods of the fastest mode."""
    sv = free_cluster(dt_safety=0.1)
    e0, _ = total_energy(sv)
    period = np.pi * sv.model.info["critical_dt"]               # fastest mode, 2 pi / omega
    energies, elastic = [], []
    for _ in range(100):
        sv.step(int(period / sv.model.dt))
        e, pe = total_energy(sv)
        energies.append(e)
        elastic.append(pe)
    energies = np.array(energies)
    assert max(elastic) > 0.2 * e0                               # energy really moves around
    assert np.max(np.abs(energies - e0)) < 0.005 * e0


def test_automatic_time_step_keeps_stiff_bonds_stable():
    stiff = ELASTIC.with_(E_tension=5e13, E_compression=5e13)
    sv = free_cluster(stiff, dt_safety=0.5)
    e0 = sv.kinetic_energy() + sv.elastic_energy()
    sv.step(5000)
    assert sv.kinetic_energy() + sv.elastic_energy() < 1.05 * e0


def test_time_step_above_critical_is_caught():
    probe = free_cluster()
    crit = probe.model.info["critical_dt"]
    sv = free_cluster(dt=3.0 * crit)
    with pytest.raises(BlowUpError, match=r"blow-up at step \d+: particle \d+"):
        sv.step(5000)


def test_runs_are_bit_for_bit_repeatable_in_parallel():
    weak = parameter_set("GCM-A1").with_(sigma_t=1e3, tau=1e3)
    runs = []
    for _ in range(2):
        x, r, edges = lattice_cube(7, seed=5)
        rng = np.random.default_rng(5)
        b = ModelBuilder()
        b.add_particles(x, r, velocity=rng.normal(size=x.shape) * 1e-3)
        b.add_bonds(edges, weak, layout="gcm5")
        sv = Solver(b.finalize(mode="dynamic", alpha=0.7), serial=False)
        sv.step(400)
        runs.append((sv.state.numpy("particle"), sv.state.numpy("point_f"), sv.cracks()))
    assert len(runs[0][2]) > 0
    assert runs[0][2]["approx"].any()           # the log overflowed: recovered events are repeatable too
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert np.array_equal(runs[0][2], runs[1][2])


def test_bond_frame_update_is_the_exact_rotation():
    """laws.rotate_frame (minimal rotation n_old -> n_new, twist, Newton renormalisation)
    against the reference: Rodrigues of the SPEC, re-projection and exact normalisation;
    small and large turns and twists (Taylor and trigonometric branches), and a stored
    axis that is not of unit length (renormalised exactly)."""
    import taichi as ti
    from taichi_gcm.engine import backend
    from taichi_gcm.engine import bonds, laws
    from taichi_gcm.engine.fields import nd_f2
    backend.ensure_init()

    @ti.kernel
    def frames(inp: nd_f2, out: nd_f2):
        for k in range(inp.shape[0]):
            n_old = ti.Vector([inp[k, 0], inp[k, 1], inp[k, 2]], ti.f64)
            n_new = ti.Vector([inp[k, 3], inp[k, 4], inp[k, 5]], ti.f64)
            s = ti.Vector([inp[k, 6], inp[k, 7], inp[k, 8]], ti.f64)
            r = laws.rotate_frame(n_old, n_new, s, inp[k, 9])
            for c in ti.static(range(3)):
                out[k, c] = r[c]

    rng = np.random.default_rng(5)
    rows = []
    for turn, twist, length in [(1e-7, 1e-8, 1.0), (1e-3, 5e-4, 1.0), (0.3, 0.2, 1.0), (0.9, 2.5, 1.0),
                                (1e-5, -3e-3, 1.0), (0.1, 0.01, 1.3)] * 20:
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        b = a + turn * rng.normal(size=3)
        b /= np.linalg.norm(b)
        if a @ b < bonds.BOND_TURN_COS:
            continue
        s = rng.normal(size=3)
        s -= (s @ a) * a
        s *= length / np.linalg.norm(s)
        rows.append(np.r_[a, b, s, twist])
    inp = np.array(rows)
    nd_in, nd_out = ti.ndarray(ti.f64, inp.shape), ti.ndarray(ti.f64, (len(inp), 3))
    nd_in.from_numpy(inp)
    frames(nd_in, nd_out)
    got = nd_out.to_numpy()
    for row, g in zip(inp, got):
        a, b, s, tw = row[:3], row[3:6], row[6:9], row[9]
        c, k = a @ b, np.cross(a, b)
        v = c * s + np.cross(k, s) + (k @ s) / (1 + c) * k            # Rodrigues
        v = v * np.cos(tw) + np.cross(b, v) * np.sin(tw) + b * (b @ v) * (1 - np.cos(tw))
        v -= (v @ b) * b
        v /= np.linalg.norm(v)
        assert np.abs(g - v).max() < 1e-13, (row, g, v)
        assert abs(g @ b) < 1e-14 and abs(np.linalg.norm(g) - 1.0) < 1e-14
