"""Tests of the failure pictures (``render/failure.py``, ``render/failure_plots.py``) on
synthetic run directories (``test_render.make_run``) whose crack log is replaced by one with
a known structure: pixel counts of the colours each picture must show."""
from __future__ import annotations

import json

import numpy as np
import pytest
from test_render import CRACK_HEADER, D, H, P, count_color, make_run, read_png

from taichi_gcm.render.style import COLOR_TOLERANCE

VIRIDIS_FIRST, VIRIDIS_LAST = (68, 1, 84), (253, 231, 37)


def write_cracks(run, bond, point, step, pos, normal, rb=8e-4 * np.sqrt(P)):
    """Replace ``run``'s cracks.csv (rows sorted by step) and its result's crack counts."""
    order = np.argsort(step, kind="stable")
    rows = [CRACK_HEADER] + [
        f"{bond[q]},{point[q]},tension,{step[q]},{pos[q, 0]:.6e},{pos[q, 1]:.6e},{pos[q, 2]:.6e},"
        f"{normal[q, 0]:.6f},{normal[q, 1]:.6f},{normal[q, 2]:.6f},{rb:.6e}" for q in order]
    (run / "cracks.csv").write_text("\n".join(rows) + "\n")
    result = json.loads((run / "result.json").read_text())
    result.update(cracks_tension=len(step), cracks_shear=0)
    (run / "result.json").write_text(json.dumps(result))


def n_bonds(run):
    return int(np.load(run / "particles.npz")["bonds"].shape[0])


@pytest.fixture(scope="module")
def plane_run(tmp_path_factory):
    """900 bonds with all P points cracked on the plane dipping 60 deg through the centre."""
    rng = np.random.default_rng(3)
    run = make_run(tmp_path_factory.mktemp("failure") / "plane", n_particles=400)
    k = 900
    assert n_bonds(run) >= k
    n = np.array([np.sin(np.radians(60.0)), 0.0, np.cos(np.radians(60.0))])
    u, v = np.array([0.0, 1.0, 0.0]), np.cross(n, [0.0, 1.0, 0.0])
    centre = np.array([0.0, 0.0, 0.5 * H])
    pts = centre + rng.uniform(-0.5 * D, 0.5 * D, (6 * k, 1)) * u + rng.uniform(-H, H, (6 * k, 1)) * v
    pts = pts[(np.hypot(pts[:, 0], pts[:, 1]) < 0.48 * D) & (pts[:, 2] > 0.02 * H) & (pts[:, 2] < 0.98 * H)][:k]
    pos = np.repeat(pts, P, axis=0)
    write_cracks(run, np.repeat(np.arange(k), P), np.tile(np.arange(P), k),
                 np.repeat(rng.integers(1000, 5000, k), P), pos, np.tile(n, (k * P, 1)))
    return run


def test_cracks_coloured_by_step_show_early_below_and_late_above(tmp_path):
    from taichi_gcm.render import render_crack_steps

    rng = np.random.default_rng(1)
    run = make_run(tmp_path / "steps")
    k = 400
    pos = np.column_stack([rng.uniform(-0.3 * D, 0.3 * D, (k, 2)), rng.uniform(0.05 * H, 0.45 * H, k)])
    pos[k // 2:, 2] += 0.5 * H                         # the second half in the upper half ...
    step = np.concatenate([rng.integers(100, 200, k // 2), rng.integers(4800, 5000, k // 2)])  # ... later
    normal = np.tile([0.0, 1.0, 0.0], (k, 1))           # facing the front camera
    write_cracks(run, rng.integers(0, n_bonds(run), k), rng.integers(0, P, k), step, pos, normal)
    img = read_png(render_crack_steps(run, tmp_path / "steps.png", view="front", size=(600, 800)))
    plot = img[int(0.12 * img.shape[0]):, : int(0.8 * img.shape[1])]   # no title, no colour bar
    mid = img.shape[0] // 2 - int(0.12 * img.shape[0])
    top, bottom = plot[:mid], plot[mid:]
    assert count_color(bottom, VIRIDIS_FIRST) > 500 and count_color(top, VIRIDIS_FIRST) < 50
    assert count_color(top, VIRIDIS_LAST) > 500 and count_color(bottom, VIRIDIS_LAST) < 50


def test_the_detected_plane_is_drawn_as_a_patch(plane_run, tmp_path):
    from taichi_gcm.analysis import analyse_run
    from taichi_gcm.render import render_fracture_planes
    from taichi_gcm.render.failure import PLANE_OPACITY, PLANE_RGB

    report = analyse_run(plane_run, details=True)
    planes = report["macro_fractures"]["final"]["planes"]
    assert planes and planes[0]["dip_deg"] == pytest.approx(60.0, abs=1.0) and planes[0]["localised"]
    img = read_png(render_fracture_planes(plane_run, tmp_path / "planes.png", report, which="final",
                                          view="side", size=(600, 800)))     # the plane faces +x
    tint = PLANE_OPACITY * np.array(PLANE_RGB[0]) + (1 - PLANE_OPACITY) * 255.0
    patch = count_color(img, tint)
    assert patch > 5000
    # no fully cracked bond: no plane, no patch (one point per bond)
    rng = np.random.default_rng(2)
    run = make_run(tmp_path / "none")
    k = 300
    write_cracks(run, np.arange(k), np.zeros(k, int), np.sort(rng.integers(1, 5000, k)),
                 rng.uniform([-0.01, -0.01, 0.01], [0.01, 0.01, 0.09], (k, 3)), np.tile([0, 0, 1.0], (k, 1)))
    img = read_png(render_fracture_planes(run, tmp_path / "none.png", which="final", view="side",
                                          size=(600, 800)))
    assert count_color(img, tint) < 0.01 * patch


def test_damage_slices_are_the_cracked_fraction_per_cell():
    from taichi_gcm.analysis import shape_of
    from taichi_gcm.render.failure_plots import damage_slices

    rng = np.random.default_rng(0)
    shape = shape_of(dict(kind="cylinder", diameter=0.02, height=0.04))
    centres = np.column_stack([rng.uniform(-0.007, 0.007, (20000, 2)), rng.uniform(0.0, 0.04, 20000)])
    half = np.nonzero(centres[:, 0] > 0)[0]
    crack_bond = np.repeat(half, 3)                      # every point of the x > 0 bonds (P = 3)
    xz = damage_slices(centres, 3, crack_bond, shape, cell=0.002, half_width=0.002)[0]
    frac, x = xz["fraction"], np.arange(-0.02, 0.02 + 0.002, 0.002)[:-1] + 0.001
    cols = ~np.all(np.isnan(frac), axis=0)
    assert np.all(frac[:, cols & (x > 0.0011)][~np.isnan(frac[:, cols & (x > 0.0011)])] == 1.0)
    assert np.all(frac[:, cols & (x < -0.0011)][~np.isnan(frac[:, cols & (x < -0.0011)])] == 0.0)
    assert np.all(np.isnan(frac[:, np.abs(x) > 0.008]))  # outside the bonds: no cell


def test_failure_panel_has_four_panels_with_growing_cracks(tmp_path):
    from taichi_gcm.render import TENSION_RGB, render_failure_panel

    run = make_run(tmp_path / "panel", tension=3000)
    img = read_png(render_failure_panel(run, tmp_path / "panel.png", size=(300, 400)))
    assert img.shape[:2] == (400, 1200)
    red = [count_color(img[:, i * 300:(i + 1) * 300], TENSION_RGB) for i in range(4)]
    assert red[0] < red[1] < red[2] <= red[3] and red[3] > 1000


def test_cli_failure_writes_the_pictures_and_the_analytics(plane_run, tmp_path, capsys):
    from taichi_gcm.cli.render import main

    assert main([str(plane_run), "--failure", "--friction-angle", "30", "--size", "600x450",
                 "--out", str(tmp_path / "out")]) == 0
    names = {"failure_steps.png", "failure_planes.png", "failure_panel.png", "failure_curves.png",
             "failure_damage.png", "failure_rose.png", "failure_mf.png", "failure.json"}
    assert {p.name for p in (tmp_path / "out").iterdir()} == names
    printed = capsys.readouterr().out.split()
    assert len(printed) == len(names)
    report = json.loads((tmp_path / "out" / "failure.json").read_text())
    assert report["macro_fractures"]["final"]["mohr_coulomb_dip_deg"] == 60.0
    for name in names - {"failure.json"}:
        img = read_png(tmp_path / "out" / name)
        assert np.count_nonzero(np.abs(img.astype(int) - 255).max(axis=2) > COLOR_TOLERANCE) > 1000, name
