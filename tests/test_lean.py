"""A scene allocates only what it uses: no membrane or servo in a Brazilian run, no
contact lists where contacts are off, optional particle rows only when used, a crack log
that does not grow while nothing breaks, and memory per bond point set by the layout."""
import numpy as np
import pytest

from taichi_gcm.engine import columns
from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.materials import parameter_set
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.run import run_lab_test
from taichi_gcm.verification.cube import lattice_cube
from taichi_gcm.runner.scene import build_scene
from taichi_gcm.engine.solver import Solver
from taichi_gcm.verification.suite import memory_layout

A1 = parameter_set("GCM-A1")
ELASTIC = A1.with_(sigma_t=1e15, tau=1e15)


def test_brazilian_run_has_no_membrane_and_no_servo(tiny_disc, tiny):
    sc = build_scene("brazilian", tiny_disc.x, tiny_disc.r, tiny_disc.edges, tiny_disc.geometry, A1)
    res = run_lab_test(sc, LoadSettings(rate=1e-8, max_steps=200))
    feat, alloc = res["compiled_features"], res["allocated"]
    assert feat["servo"] is False and feat["membrane_panels"] == 0 and feat["walls"] is True and feat["n_walls"] == 2
    assert feat == dict(sc.model.features.as_dict(), serial=feat["serial"], parallel_walls=False, n_walls=2,
                        membrane_panels=0, storage=feat["storage"])
    # every wall array holds the two platens only: 3 vec3 rows of f64 per wall
    assert alloc["state.wall"] == 2 * 3 * 3 * 8 and alloc["model.wall_geom"] == 2 * 3 * 3 * 8
    tri = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, A1)
    assert tri.model.servo and tri.model.n_walls == 2 + len(tri.membrane) > 2
    assert tri.model.memory_bytes()["wall_geom"] == tri.model.n_walls * 72


def _cube(layout="gcm5", contacts=False, walls=False, external=False, material=ELASTIC):
    x, r, edges = lattice_cube(4, seed=1)
    b = ModelBuilder()
    b.add_particles(x, r, velocity=np.random.default_rng(1).normal(size=x.shape) * 1e-3)
    b.add_bonds(edges, material, layout=layout)
    if walls:
        b.add_wall((0, 0, -2e-3), (0, 0, 1))
    return Solver(b.finalize(mode="dynamic", contacts=contacts, external_forces=external))


def test_disabled_features_get_placeholders_only():
    plain = _cube()
    st = plain.state.nd
    N = plain.model.n_particles
    assert st["particle"].shape[1] == columns.P_XREF                     # 5 rows: no rebuild ref, no applied force
    for name in ("contact_pair", "contact_vec", "contact_start", "wall_lists"):
        assert st[name].shape[0] <= 3, name
    full = _cube(contacts=True, walls=True, external=True)
    assert full.state.nd["particle"].shape[1] == columns.P_FEXT + 1
    assert full.state.nd["contact_start"].shape[0] == N + 1
    assert full.state.nd["wall_lists"].shape[0] > N


def test_crack_log_does_not_grow_while_nothing_breaks():
    sv = _cube()
    cap = sv.state.nd["log"].shape[0]
    sv.step(400)
    assert sum(sv.crack_counts()) == 0 and sv.state.nd["log"].shape[0] == cap
    weak = _cube(material=A1.with_(sigma_t=1e3, tau=1e3))
    cap = weak.state.nd["log"].shape[0]
    weak.step(400)
    assert sum(weak.crack_counts()) > cap // 2 and weak.state.nd["log"].shape[0] > cap


def test_memory_per_bond_point_matches_the_layout():
    """Measured over scenes (regression of the allocated bytes): a bond point costs what
    its arrays hold (U, Fs_s, Fs_t in f64; state and crack step in i32) and the layout's
    point count enters only through it."""
    mem = memory_layout()
    assert mem["fit_max_error_bytes"] < 1e-6
    sv = _cube("rings(2,6)")
    M, P = sv.model.n_bonds, sv.model.n_points
    st = sv.state.memory_bytes()
    expected = (st["point_f"] + st["point_int"]) / (M * P)
    assert mem["per_bond_point"] == pytest.approx(expected, abs=1e-6) == pytest.approx(3 * 8 + 2 * 4)
    a, b = _cube("pcm"), _cube("gcm5")
    total = lambda s: sum(v for k, v in {**s.model.memory_bytes(), **s.state.memory_bytes()}.items()  # noqa: E731
                          if k != "log")
    assert total(b) - total(a) == pytest.approx(a.model.n_bonds * 4 * mem["per_bond_point"] + 4 * 24)
