"""Unbonded contacts: the grid search against brute force, Coulomb sliding, shear
history across rebuilds, and bonded pairs kept out."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.engine.solver import Solver

A1 = parameter_set("GCM-A1")


def brute_pairs(x, r, skin, bonds=()):
    bonded = {tuple(sorted(map(int, b))) for b in bonds}
    out = []
    for i in range(len(x)):
        d = np.linalg.norm(x[i + 1:] - x[i], axis=1) - r[i] - r[i + 1:]
        for j in np.flatnonzero(d < skin) + i + 1:
            if (i, int(j)) not in bonded:
                out.append((i, int(j)))
    return np.array(sorted(out), int).reshape(-1, 2)


def scene(x, r, bonds=None, skin=2e-4, mode="quasi-static", alpha=0.7, dt_safety=0.5, **kw):
    b = ModelBuilder()
    b.add_particles(x, r, **kw)
    if bonds is not None and len(bonds):
        b.add_bonds(bonds, A1)
    return Solver(b.finalize(mode=mode, alpha=alpha, contacts=True, contact_material=A1, skin=skin,
                             external_forces=True, dt_safety=dt_safety))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_search_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 400
    r = rng.uniform(0.2e-3, 2e-3, n)                  # radius ratio 1:10
    x = rng.uniform(0, 0.02, (n, 3))
    x[:20] += rng.choice([-1, 1], (20, 1)) * 0.03     # some particles far outside the grid box
    bonds = np.array([[i, i + 1] for i in range(0, 100, 2)])
    sv = scene(x, r, bonds)
    sv.rebuild_contacts(bounds=([0.0, 0.0, 0.0], [0.02, 0.02, 0.02]))
    got = sv.candidate_pairs()
    want = brute_pairs(x, r, 2e-4, bonds)
    assert len(want) > 50
    assert np.all(np.diff(got[:, 0]) >= 0)            # grouped by particle i, in order
    assert np.array_equal(np.unique(got, axis=0), want)   # exactly the brute-force pairs


@pytest.mark.parametrize("layout_mu", [0.3, 0.6])
def test_sliding_particle_obeys_coulomb(layout_mu):
    """A particle pressed into a large fixed sphere (a nearly flat support) and slid
    sideways at constant speed: the tangential reaction grows elastically (Ks) and then
    stays at mu times the normal reaction (Coulomb's F = mu N)."""
    mat = A1.with_(mu=layout_mu)
    R, RB = 1e-3, 0.2
    overlap = 2e-7
    x = np.array([[0.0, 0.0, -RB], [0.0, 0.0, R - overlap]])
    b = ModelBuilder()
    b.add_particles(x, [RB, R], kind=[1, 1], velocity=[[0, 0, 0], [2e-9, 0, 0]])
    sv = Solver(b.finalize(mode="quasi-static", contacts=True, contact_material=mat, skin=1e-4))
    kn = mat.E_compression * np.pi * R ** 2 / (R + RB)
    ks = mat.eta * kn
    history = []
    for _ in range(100):
        sv.step(10)
        F = sv.state.forces()[1]                         # reaction on the slider
        history.append((sv.state.step * 2e-9, -F[0], F[2]))
    h = np.array(history)
    N = kn * overlap
    assert h[-1, 2] == pytest.approx(N, rel=1e-4)        # flat support: N unchanged
    slip = mat.mu * N / ks                               # displacement at which it slides
    stick = h[h[:, 0] < 0.8 * slip]
    assert len(stick) > 3 and np.allclose(stick[:, 1], ks * (stick[:, 0] - 2e-9), rtol=1e-3)
    slide = h[h[:, 0] > 1.2 * slip]
    assert len(slide) > 10 and np.allclose(slide[:, 1], mat.mu * slide[:, 2], rtol=1e-4)


def test_shear_history_survives_a_rebuild():
    """Forcing extra rebuilds must not change a sliding contact's history."""
    R = 1e-3
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2 * R - 1e-6]])
    runs = []
    for extra in (False, True):
        sv = scene(x, R, kind=[1, 1], velocity=[[0, 0, 0], [1e-9, 0, 0]])
        for _ in range(10):
            sv.step(20)
            if extra:
                sv.rebuild_contacts()
        runs.append(sv.state.numpy("contact_vec")[:1].copy())
    assert np.abs(runs[0][0, 1]).max() > 0           # a shear force exists
    assert np.array_equal(runs[0], runs[1])


def test_bonded_pairs_never_get_an_unbonded_contact():
    x, r, edges = lattice_cube(4, jitter=0.0)
    x = x * 0.999                                      # every lattice neighbour overlaps
    sv = scene(x, r, edges)
    pairs = {tuple(p) for p in sv.candidate_pairs().tolist()}
    assert not pairs & {tuple(sorted(e)) for e in edges.tolist()}
    assert pairs == {tuple(p) for p in brute_pairs(x, r, 2e-4, edges).tolist()}


def test_free_particles_collide_and_rebound_symmetrically():
    R = 1e-3
    x = np.array([[0.0, 0.0, 0.0], [2.1 * R, 0.0, 0.0]])
    sv = scene(x, R, mode="dynamic", alpha=0.0, dt_safety=0.05, skin=2e-5,
               velocity=[[1.0, 0, 0], [-1.0, 0, 0]])
    sv.step(12000)
    v = sv.state.velocities()
    # elastic frictionless head-on impact: the velocities swap; the explicit onset of a
    # linear contact gains O(dt / contact time) energy: ~60 steps per contact here
    assert v[0, 0] == pytest.approx(-1.0, rel=2e-3) and v[1, 0] == pytest.approx(1.0, rel=2e-3)
    assert sv.rebuilds >= 2 and sv.overruns == 0


def _candidates_after_shifts(order, x, r, shifts):
    """Candidate pairs of one scene after rebuilds on grids whose origin is shifted by each
    of ``shifts`` (fractions of the box)."""
    b = ModelBuilder()
    b.add_particles(x, r)
    sv = Solver(b.finalize(contacts=True, contact_material=A1, skin=2e-4, contact_order=order))
    lo, hi = x.min(0), x.max(0)
    out = []
    for f in shifts:
        sv.rebuild_contacts(bounds=(lo - f * (hi - lo), hi))
        out.append(sv.candidate_pairs().copy())
    return out


def test_index_order_sorts_each_particles_candidates_whatever_the_grid():
    """'index': every particle's candidates by partner index on any grid, the same list;
    'grid' (the runs before session 10): the cell-scan order, which a shifted grid changes
    (the case the sort is for: a batch's grid is not its scenes')."""
    rng = np.random.default_rng(5)
    n = 500
    r = rng.uniform(0.5e-3, 1.5e-3, n)
    x = rng.uniform(0, 0.02, (n, 3))
    shifts = (0.0, 0.13, 0.37, 1.1)
    index = _candidates_after_shifts("index", x, r, shifts)
    grid = _candidates_after_shifts("grid", x, r, shifts)
    assert len(index[0]) > 200
    for got in index:
        assert np.array_equal(got, index[0])
        assert np.array_equal(got, np.unique(got, axis=0))         # (i, j) sorted lexicographically
    assert all(np.array_equal(np.unique(g, axis=0), index[0]) for g in grid)    # the same pairs
    assert any(not np.array_equal(g, grid[0]) for g in grid[1:])              # in another order


def test_a_run_in_index_order_does_not_depend_on_the_skin():
    """Unbonded particles pushed apart by their overlaps, with two search skins (other
    candidates, other rebuild steps): in index order the same bits, step for step; a
    candidate that does not touch adds exactly zero."""
    rng = np.random.default_rng(3)
    x, r, _ = lattice_cube(6, jitter=0.0)
    x = x * 0.995 + rng.normal(0.0, 0.005 * r.mean(), x.shape)      # every lattice neighbour overlaps
    runs = []
    for skin in (0.05 * r.mean(), 0.4 * r.mean()):
        b = ModelBuilder()
        b.add_particles(x, r)
        sv = Solver(b.finalize(contacts=True, contact_material=A1, skin=skin), sync_every=10)
        sv.step(400)
        runs.append((sv.state.numpy("particle").copy(), sv.rebuilds, sv.state.positions()))
    assert runs[0][1] > runs[1][1] >= 1                             # other rebuilds ...
    assert np.array_equal(runs[0][0], runs[1][0])                   # ... the same bits
    assert np.abs(runs[0][2] - x).max() > 0.1 * r.mean()            # the particles moved
