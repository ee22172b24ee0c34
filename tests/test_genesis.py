"""Genesis of the tiny test specimens: reproducibility, geometry, stress, floaters, bonds.

The checks recompute what they test from the arrays (brute-force pair distances, wall
overlaps) rather than trusting genesis_stats, which is itself compared against them.
"""
import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import Delaunay
from scipy.spatial.distance import pdist, squareform

from taichi_gcm.cli import genesis as genesis_cli
from taichi_gcm.genesis import pipeline as genesis
from taichi_gcm.genesis.assembly import Assembly, vessel_of, vessel_volume
from taichi_gcm.genesis.specimen import resolve_assembly_spec

YADE_SPECIMEN = Path("/work/shared/peers/yade/specimen_7800.npz")
MAX_OVERLAP = 1e-3        # deepest pair overlap allowed after relaxation, fraction of the mean radius
STRESS_TOL = 0.05         # mean wall stress within 5% of the target (the servo stops at 2%)
COMPONENT_TOL = 0.25      # side and end wall stresses each within 25% (small specimens)


def _timed(name):
    start = time.process_time()      # CPU time: robust to other jobs on the machine
    a = genesis.generate(resolve_assembly_spec(name))
    a.meta["test_cpu_s"] = time.process_time() - start
    return a


@pytest.fixture(scope="module")
def tiny():
    return _timed("tiny")


@pytest.fixture(scope="module")
def disc():
    return _timed("tiny-disc")


@pytest.fixture(params=["tiny", "disc"])
def assembly(request, tiny, disc):
    return {"tiny": tiny, "disc": disc}[request.param]


def _gaps(a):
    """Brute-force pair gaps (N, N) [m], diagonal +inf."""
    d = squareform(pdist(a.x))
    g = d - a.r[:, None] - a.r[None, :]
    np.fill_diagonal(g, np.inf)
    return d, g


def _wall_overlaps(a):
    """Overlap [m] of each sphere with the side and the two end walls (N, 3), >= 0."""
    axis, centre, radius, half = vessel_of(a.geometry)
    rel = a.x - centre
    s = rel[:, axis]
    rho = np.linalg.norm(np.delete(rel, axis, axis=1), axis=1)
    return np.maximum(np.stack([rho + a.r - radius, a.r - (s + half), a.r - (half - s)], axis=1), 0.0)


def test_reproducible_with_same_seed_and_different_with_another(tiny):
    spec = resolve_assembly_spec("tiny")
    again = genesis.generate(spec)
    assert np.array_equal(again.x, tiny.x) and np.array_equal(again.r, tiny.r)
    assert np.array_equal(again.edges, tiny.edges)
    other = genesis.generate(dataclasses.replace(spec, seed=spec.seed + 1))
    assert other.n_particles != tiny.n_particles or not np.allclose(other.x, tiny.x)


def test_genesis_is_fast(tiny, disc):
    # CPU time (2.3-2.6 s warm here, ~5 s with the kernels' first load); Taichi's worker
    # threads spin and count CPU time when other jobs share the cores (5.2 s seen at load 4)
    for a in (tiny, disc):
        assert a.meta["test_cpu_s"] < 8.0


def test_particle_count_and_geometry(tiny, disc):
    assert abs(tiny.n_particles - resolve_assembly_spec("tiny").particle_count()) <= 3
    assert tiny.geometry["kind"] == "cylinder" and disc.geometry["kind"] == "disc"
    # cylinder: base at z = 0, axis through x = y = 0
    assert tiny.x[:, 2].min() - tiny.r[np.argmin(tiny.x[:, 2])] == pytest.approx(0.0, abs=1e-6)
    assert np.abs(tiny.x[:, :2].mean(axis=0)).max() < 1e-3
    # disc: axis y, faces at y = +-t/2, centre (0, 0, D/2)
    D, t = disc.geometry["diameter"], disc.geometry["thickness"]
    slack = genesis.OUTSIDE_TOL * disc.r      # the walls are pressed by 0.1 MPa
    assert np.all(np.abs(disc.x[:, 1]) + disc.r <= t / 2 + slack)
    assert np.all(np.hypot(disc.x[:, 0], disc.x[:, 2] - D / 2) + disc.r <= D / 2 + slack)
    assert np.abs(disc.x[:, 1]).max() + disc.r.max() > 0.4 * t     # and the disc is filled


def test_no_particle_outside_the_vessel(assembly):
    worst = _wall_overlaps(assembly).max(axis=1) / assembly.r
    assert worst.max() < genesis.OUTSIDE_TOL
    assert genesis.genesis_stats(assembly)["outside"] == 0


def test_overlaps_are_small_after_relaxation(assembly):
    _, g = _gaps(assembly)
    assert -g.min() < MAX_OVERLAP * assembly.r.mean()


def test_porosity_near_target(assembly):
    """Step 1 counts N for the target porosity; the final porosity is that of a jammed
    packing in the vessel (wall effects make it higher in small specimens)."""
    stats = genesis.genesis_stats(assembly)
    solid = np.sum(4.0 / 3.0 * math.pi * assembly.r**3) / vessel_volume(assembly.geometry)
    assert stats["porosity"] == pytest.approx(1.0 - solid)
    target = assembly.meta["target_porosity"]
    assert target <= stats["porosity"] < target + 0.15


def test_isotropic_stress_reached(assembly):
    """Wall stress recomputed from the final wall overlaps (kw = E pi R)."""
    E = assembly.meta["contact_modulus"]
    ov = _wall_overlaps(assembly)
    _, _, radius, half = vessel_of(assembly.geometry)
    force = E * math.pi * assembly.r[:, None] * ov
    side = force[:, 0].sum() / (2 * math.pi * radius * 2 * half)
    end = 0.5 * (force[:, 1].sum() + force[:, 2].sum()) / (math.pi * radius**2)
    target = assembly.meta["isotropic_stress_target"]
    assert (2 * side + end) / 3 == pytest.approx(target, rel=STRESS_TOL)
    assert side == pytest.approx(target, rel=COMPONENT_TOL)
    assert end == pytest.approx(target, rel=COMPONENT_TOL)
    assert genesis.wall_stress(assembly, E)[0] == pytest.approx((2 * side + end) / 3)


def test_no_floaters(assembly):
    tol = genesis.CONTACT_TOL * assembly.r.mean()
    _, g = _gaps(assembly)
    contacts = np.count_nonzero(g <= tol, axis=1)
    walls = np.count_nonzero(_wall_gap(assembly) <= tol, axis=1)
    assert np.all(contacts + walls >= genesis.MIN_CONTACTS)
    stats = genesis.genesis_stats(assembly)
    assert stats["floaters"] == 0
    assert stats["contacts_per_particle"] == pytest.approx(np.count_nonzero(g <= tol) / assembly.n_particles)


def _wall_gap(a):
    """Gap [m] of each sphere to the side and end walls (N, 3), negative = overlap."""
    axis, centre, radius, half = vessel_of(a.geometry)
    rel = a.x - centre
    s = rel[:, axis]
    rho = np.linalg.norm(np.delete(rel, axis, axis=1), axis=1)
    return -np.stack([rho + a.r - radius, a.r - (s + half), a.r - (half - s)], axis=1)


def test_every_particle_is_bonded_and_edges_are_well_formed(assembly):
    e = assembly.edges
    assert e.dtype == np.int64 and e.shape[1] == 2
    assert np.all(e[:, 0] < e[:, 1])
    assert len(np.unique(e[:, 0] * assembly.n_particles + e[:, 1])) == len(e)
    assert np.bincount(e.ravel(), minlength=assembly.n_particles).min() >= 1


def test_every_edge_passes_the_sliver_filter(assembly):
    x, r, e = assembly.x, assembly.r, assembly.edges
    d = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
    gap = d - r[e[:, 0]] - r[e[:, 1]]
    assert np.all(gap <= genesis.SLIVER_GAP_RATIO * np.minimum(r[e[:, 0]], r[e[:, 1]]) * (1 + 1e-12))
    # bonds are Delaunay edges (or touching pairs), and every dropped edge failed the rule
    tri = Delaunay(x).simplices
    raw = np.sort(tri[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2), axis=1)
    raw = np.unique(raw, axis=0)
    key = lambda a: a[:, 0] * len(r) + a[:, 1]  # noqa: E731
    _, g = _gaps(assembly)
    touching = np.argwhere(np.triu(g <= genesis.CONTACT_TOL * r.mean(), 1))
    assert np.all(np.isin(key(e), np.union1d(key(raw), key(touching))))
    assert np.all(np.isin(key(touching), key(e)))   # every contact is bonded
    dropped = raw[~np.isin(key(raw), key(e))]
    dgap = np.linalg.norm(x[dropped[:, 1]] - x[dropped[:, 0]], axis=1) - r[dropped].sum(axis=1)
    assert np.all(dgap > genesis.SLIVER_GAP_RATIO * r[dropped].min(axis=1))
    assert assembly.meta["n_dropped_edges"] == len(dropped)


def test_make_bonds_drops_slivers_and_rescues_lonely_particles():
    """A cubic lattice of touching spheres plus one sphere far off the lattice."""
    grid = np.stack(np.meshgrid(*[np.arange(3)] * 3, indexing="ij"), -1).reshape(-1, 3) * 2e-3
    x = np.vstack([grid, [[2e-3, 2e-3, 20e-3]]]) + np.random.default_rng(0).normal(0, 1e-9, (28, 3))
    r = np.full(28, 1e-3)
    edges, report = genesis.make_bonds(x, r)
    assert report["n_rescued_particles"] == 1        # the far sphere keeps its shortest edge
    far = edges[(edges == 27).any(axis=1)]
    assert len(far) == 1
    lattice = edges[~(edges == 27).any(axis=1)]
    d = np.linalg.norm(x[lattice[:, 1]] - x[lattice[:, 0]], axis=1)
    assert np.count_nonzero(d < 2.0001e-3) == 54      # all lattice contacts kept
    assert report["n_dropped_edges"] > 0


def test_stats_table_and_cli(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TAICHI_GCM_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "tiny-disc.npz"
    assert genesis_cli.run("tiny-disc", seed=None, no_cache=False, out=str(out)) == 0
    text = capsys.readouterr().out
    assert "cache miss" in text and "bonds_per_particle" in text and "floaters" in text
    loaded = Assembly.load(out)
    assert genesis_cli.run(str(out), seed=None, no_cache=False, out=None) == 0
    table = capsys.readouterr().out.splitlines()
    assert any(line.split()[:2] == ["N", str(loaded.n_particles)] for line in table if line.strip())
    assert loaded.geometry["kind"] == "disc"
    with pytest.raises(genesis.InputError, match="seed"):
        genesis_cli.run("tiny", seed=-1, no_cache=True, out=None)


def test_cache_hit_on_second_call(tmp_path, monkeypatch, tiny):
    monkeypatch.setenv("TAICHI_GCM_CACHE", str(tmp_path))
    assert genesis.default_cache_dir() == tmp_path
    spec = resolve_assembly_spec("tiny")
    lines = []
    first = genesis.make_assembly(spec, log=lines.append)
    assert any("cache miss" in line for line in lines)
    files = list(tmp_path.glob("tiny-*.npz"))
    assert len(files) == 1 and not list(tmp_path.glob("*.tmp"))
    lines.clear()
    second = genesis.make_assembly(spec, log=lines.append)
    assert any("cache hit" in line for line in lines)
    for a in (first, second):
        assert np.array_equal(a.x, tiny.x) and np.array_equal(a.edges, tiny.edges)
    # another seed is another cache entry; use_cache=False neither reads nor writes
    assert genesis.cache_key(spec) != genesis.cache_key(dataclasses.replace(spec, seed=9))
    lines.clear()
    genesis.make_assembly(spec, use_cache=False, log=lines.append)
    assert not any("cache hit" in line for line in lines) and len(list(tmp_path.glob("*.npz"))) == 1


def test_corrupt_cache_file_is_regenerated(tmp_path, disc):
    spec = resolve_assembly_spec("tiny-disc")
    path = tmp_path / f"{spec.name}-{genesis.cache_key(spec)[:16]}.npz"
    path.write_bytes(b"garbage")
    lines = []
    a = genesis.make_assembly(spec, cache_dir=tmp_path, log=lines.append)
    assert any("unreadable cache" in line for line in lines)
    assert np.array_equal(a.x, disc.x)
    assert Assembly.load(path).n_particles == disc.n_particles


def test_stats_agree_with_brute_force(tiny):
    stats = genesis.genesis_stats(tiny)
    d, g = _gaps(tiny)
    assert stats["N"] == tiny.n_particles and stats["bonds"] == tiny.n_bonds
    assert stats["bonds_per_particle"] == pytest.approx(2 * tiny.n_bonds / tiny.n_particles)
    assert stats["max_overlap_over_rmean"] == pytest.approx(max(-g.min(), 0) / tiny.r.mean())
    e = tiny.edges
    assert stats["max_d_over_rsum_bonded"] == pytest.approx((d[e[:, 0], e[:, 1]] / tiny.r[e].sum(1)).max())


@pytest.mark.skipif(not YADE_SPECIMEN.is_file(), reason="YADE peer specimen not present")
def test_stats_of_the_yade_peer_specimen():
    stats = genesis.genesis_stats(Assembly.load(YADE_SPECIMEN))
    assert stats["N"] == 7800 and stats["bonds"] == 55551
    assert stats["max_d_over_rsum_bonded"] > 30          # the raw Delaunay's slivers (SPEC section 2)
    assert stats["max_overlap_over_rmean"] > 0.1         # its residual overlaps
