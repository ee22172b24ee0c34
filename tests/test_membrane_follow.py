"""The triaxial membrane that follows the specimen (issue 16 item 2): after a tiny triaxial
test has been compressed, each panel spans its level's share of the current platen gap, is
as wide as its distance from the axis asks, and its servo holds the confinement on its
contacted area (closed forms from the panels' positions); a fixed membrane keeps the
panels as built and the nominal targets. The Model is never written."""
import math

import numpy as np
import pytest

from taichi_gcm.engine import columns
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.solver import Solver
from taichi_gcm.runner.driver import FOLLOW_VMAX_RATES, Driver
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.run import run_lab_test
from taichi_gcm.runner.scene import build_scene, closing_half_width, contacted_area
from taichi_gcm.rundir.formats import MEMBRANE_FILE, membrane_columns
from taichi_gcm.rundir.writer import HistoryWriter

SIGMA3 = 10e6
# a short isotropic stage (loose tolerance), then 0.5 % axial strain of the 20 mm tiny cylinder
LOAD = dict(rate=1e-7, confinement=SIGMA3, max_steps=1000, record_every=100, iso_tolerance=0.5,
            max_rate_multiple=1e9)


class Quiet:
    def show(self, *args, **kwargs):
        pass


def compress(tiny, membrane):
    sc = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"))
    built = sc.model.nd["wall_const"].to_numpy().copy()
    sv = Solver(sc.model, sync_every=100)
    Driver(sc, sv, LoadSettings(membrane=membrane, **LOAD), HistoryWriter(None), Quiet(), {"signal": None}).run()
    return sc, sv, built


@pytest.fixture(scope="module")
def follow(tiny):
    return compress(tiny, "follow")


@pytest.fixture(scope="module")
def fixed(tiny):
    return compress(tiny, "fixed")


def panels(sc, sv):
    w = sv.state.wall_positions()
    n = sc.model.host["wall_n"][sc.membrane]
    rho = -np.einsum("ij,ij->i", w[sc.membrane], n)
    target = sv.state.numpy("wall_load")[sc.membrane, columns.WL_TARGET]
    return w[sc.bottom, 2], w[sc.top, 2], w[sc.membrane], rho, sv.wall_extents()[sc.membrane], target


def test_following_panels_span_their_levels_share_of_the_gap(follow):
    sc, sv, built = follow
    z_bot, z_top, w, rho, ext, target = panels(sc, sv)
    gap = z_top - z_bot
    assert 1 - gap / sc.height0 > 0.004                                  # compressed by ~0.5 %
    h = gap / sc.membrane_levels
    j = sc.panel_level
    assert w[:, 2] == pytest.approx(z_bot + (j + 0.5) * h, rel=1e-12, abs=1e-15)
    # the z-extent without the edge overlap is exactly the level's share of the gap
    assert w[:, 2] - ext[:, 0] / 1.02 == pytest.approx(z_bot + j * h, rel=1e-12, abs=1e-15)
    assert w[:, 2] + ext[:, 0] / 1.02 == pytest.approx(z_bot + (j + 1) * h, rel=1e-12, abs=1e-15)
    # wide enough to reach the corners with both neighbours in the ring (panels at different
    # distances from the axis by now)
    n_s, step = sc.membrane_sectors, 2 * math.pi / sc.membrane_sectors
    ring = rho.reshape(-1, n_s)
    corner = [(np.roll(ring, k, axis=1) - ring * math.cos(step)) / math.sin(step) for k in (1, -1)]
    need = np.maximum(ring * math.tan(math.pi / n_s), np.maximum(*corner)).ravel()
    assert ext[:, 1] == pytest.approx(need * 1.15, rel=1e-12)
    # the panels may move FOLLOW_VMAX_RATES platen rates per step (built: 2e-8 m per step)
    vmax = sv.model_arrays["wall_const"].to_numpy()[sc.membrane, columns.WC_VMAX]
    assert np.all(vmax == FOLLOW_VMAX_RATES * LOAD["rate"]) and np.all(built[sc.membrane, columns.WC_VMAX] == 2e-8)
    # the top ring came down with the platen; the panels did move radially (servo)
    top_ring = j == sc.membrane_levels - 1
    assert np.all(sc.model.host["wall_x"][sc.membrane][top_ring, 2] - w[top_ring, 2] > 0.8 * (sc.height0 - gap))
    assert np.ptp(rho) > 0


def test_a_ring_of_panels_closes_around_an_uneven_bulge():
    n_s = 16
    step = 2 * math.pi / n_s
    rho = np.full((1, n_s), 8e-3)
    assert closing_half_width(rho) == pytest.approx(8e-3 * math.tan(math.pi / n_s), rel=1e-14)
    rho[0, 5] = 7.5e-3                                    # one panel pushed in, one pushed out
    rho[0, 9] = 9.0e-3
    half = closing_half_width(rho)[0]
    theta = step * (np.arange(n_s) + 0.5)
    out = np.stack([np.cos(theta), np.sin(theta)], 1)
    tangent = np.stack([-np.sin(theta), np.cos(theta)], 1)
    for i in range(n_s):
        for side, j in ((1, (i + 1) % n_s), (-1, (i - 1) % n_s)):
            edge = rho[0, i] * out[i] + side * half[i] * tangent[i]
            assert edge @ out[j] >= rho[0, j] - 1e-15      # the edge reaches the neighbour's plane
    assert half[5] > 1.5 * 8e-3 * math.tan(math.pi / n_s) and half[9] == pytest.approx(9e-3 * math.tan(math.pi / n_s))


def test_following_servo_targets_are_the_confinement_on_the_contacted_area(follow):
    sc, sv, _ = follow
    z_bot, z_top, w, rho, ext, target = panels(sc, sv)
    area = 2 * math.pi * rho / sc.membrane_sectors * (z_top - z_bot) / sc.membrane_levels
    assert target == pytest.approx(SIGMA3 * area, rel=1e-12)
    n = sc.model.host["wall_n"][sc.membrane]
    assert contacted_area(sc, w, n, ext[:, 0], z_bot, z_top) == pytest.approx(area, rel=1e-12)


def test_the_model_keeps_the_walls_it_was_built_with(follow):
    sc, sv, built = follow
    assert np.array_equal(sc.model.nd["wall_const"].to_numpy(), built)
    assert not np.array_equal(sv.wall_extents()[sc.membrane], built[sc.membrane][:, [columns.WC_HALF1, columns.WC_HALF2]])


def test_a_fixed_membrane_keeps_its_panels_and_nominal_targets(fixed):
    sc, sv, built = fixed
    z_bot, z_top, w, rho, ext, target = panels(sc, sv)
    assert 1 - (z_top - z_bot) / sc.height0 > 0.004
    assert np.array_equal(w[:, 2], sc.model.host["wall_x"][sc.membrane, 2])
    assert np.array_equal(ext, built[sc.membrane][:, [columns.WC_HALF1, columns.WC_HALF2]])
    assert np.array_equal(sv.model_arrays["wall_const"].to_numpy(), built)
    assert np.array_equal(target, SIGMA3 * sc.panel_area)
    # the top ring now presses on less than its nominal height
    n = sc.model.host["wall_n"][sc.membrane]
    top_ring = sc.panel_level == sc.membrane_levels - 1
    area = contacted_area(sc, w, n, ext[:, 0], z_bot, z_top)
    assert np.all(area[top_ring] < 0.99 * 2 * math.pi * rho[top_ring] / sc.membrane_sectors
                  * sc.height0 / sc.membrane_levels)


def test_membrane_csv_has_one_held_over_target_column_per_ring(tiny, tmp_path):
    sc = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"))
    run_lab_test(sc, LoadSettings(**dict(LOAD, max_steps=300)), tmp_path)
    lines = (tmp_path / MEMBRANE_FILE).read_text().splitlines()
    assert lines[0] == ",".join(membrane_columns(sc.membrane_levels))
    history = (tmp_path / "history.csv").read_text().splitlines()
    assert len(lines) == len(history) and len(lines) > 2
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert np.array_equal(rows[:, 0], [float(ln.split(",")[0]) for ln in history[1:]])
    assert np.all(np.abs(rows[:, 2:] - 1.0) < 0.5)                     # held, roughly, at this rate


def test_wall_geometry_lists_stay_valid_and_checkpoint_exactly(tiny):
    from taichi_gcm.rundir import checkpoint as C
    sc = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"))
    sv = Solver(sc.model, sync_every=100)
    sv.state.set_servo(sc.membrane, SIGMA3 * sc.panel_area, 0.3)
    sv.step(100)
    skin = sc.model.info["skin"]
    ext = sv.wall_extents()[sc.membrane]
    before = sv.rebuilds
    assert not sv.set_wall_geometry(sc.membrane, half1=0.9 * ext[:, 0])          # shrinking: lists kept
    assert sv.set_wall_geometry(sc.membrane, half2=ext[:, 1] + 0.1 * skin)       # growing: rebuilt (once)
    assert not sv.set_wall_geometry(sc.membrane, half2=ext[:, 1] + 0.4 * skin)   # within the growth allowance
    w = sv.state.wall_positions()[sc.membrane]
    assert sv.set_wall_geometry(sc.membrane, w + [0.0, 0.0, 0.6 * skin])         # moved past half the skin
    assert sv.rebuilds == before + 2
    assert sv.state.wall_positions()[sc.membrane] == pytest.approx(w + [0.0, 0.0, 0.6 * skin], rel=1e-15)
    arrays, meta = C.solver_arrays(sv)
    other = Solver(sc.model, sync_every=100)
    C.restore_solver(other, C.Checkpoint(None, dict(solver=meta), arrays))
    assert np.array_equal(other.wall_extents(), sv.wall_extents())
    sv.step(200)
    other.step(200)
    assert np.array_equal(other.state.positions(), sv.state.positions())
    assert np.array_equal(other.state.wall_forces(), sv.state.wall_forces())
