"""Tests of the render layer (``render/``) on synthetic run directories.

The engine is not run: ``make_run`` writes result.json, history.csv, cracks.csv,
particles.npz and snapshots in the documented format, with cracks placed where a test
wants them, so each image/plot/VTK property can be checked against what was written.
Everything renders off-screen (EGL, no display).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

D, H, T = 0.05, 0.10, 0.025  # cylinder diameter/height, Brazilian disc thickness [m]
P = 4  # points per bond
HISTORY_HEADER = ("step,axial_strain,lateral_strain,volumetric_strain,axial_stress_MPa,"
                  "confinement_MPa,cracks_tension,cracks_shear,platen_disp_m,load_N")
CRACK_HEADER = "bond,point,mode,step,x,y,z,nx,ny,nz,rb"


def random_in_specimen(rng, n, kind="cylinder", r_max=None, y_range=None):
    """(n, 3) points uniformly in the specimen (optionally radius <= r_max, y in y_range)."""
    r_max = 0.5 * D if r_max is None else r_max
    out = np.zeros((0, 3))
    while out.shape[0] < n:
        if kind == "cylinder":
            p = rng.uniform([-r_max, -r_max, 0.05 * H], [r_max, r_max, 0.95 * H], (4 * n + 8, 3))
            keep = np.hypot(p[:, 0], p[:, 1]) <= r_max
        else:
            p = rng.uniform([-r_max, -0.45 * T, 0.5 * D - r_max], [r_max, 0.45 * T, 0.5 * D + r_max],
                            (4 * n + 8, 3))
            keep = np.hypot(p[:, 0], p[:, 2] - 0.5 * D) <= r_max
        if y_range is not None:
            keep &= (p[:, 1] >= y_range[0]) & (p[:, 1] <= y_range[1])
        out = np.vstack([out, p[keep]])
    return out[:n]


def make_run(root: Path, *, test="uniaxial", tension=0, shear=0, rb=8e-4, normals=None,
             n_particles=300, snapshots=(), steps=5000, seed=0) -> Path:
    """Write a synthetic run directory under ``root`` and return it.

    tension, shear: a crack count (random positions in the specimen) or an (n, 3)
    array of positions [m]. normals: None (random) or one (3,) normal for every crack.
    snapshots: steps at which to write snapshots/step_XXXXXXXX.npz.
    rb: the drawn disc radius; the file's bond radius is rb * sqrt(P), since a point's
    disc has 1/P of its bond's area.
    """
    rng = np.random.default_rng(seed)
    kind = "disc" if test == "brazilian" else "cylinder"
    root.mkdir(parents=True, exist_ok=True)

    x0 = random_in_specimen(rng, n_particles, kind)
    dist = np.linalg.norm(x0[:, None] - x0[None], axis=2)
    i, j = np.nonzero(np.triu(dist < 0.012, k=1))
    bonds = np.stack([i, j], axis=1).astype(np.int64)
    m = bonds.shape[0]

    pos = []
    modes = []
    for mode, spec in (("tension", tension), ("shear", shear)):
        p = random_in_specimen(rng, spec, kind) if np.isscalar(spec) else np.asarray(spec, float)
        pos.append(p)
        modes += [mode] * p.shape[0]
    pos = np.vstack(pos) if pos else np.zeros((0, 3))
    k = pos.shape[0]
    if normals is None:
        nrm = rng.normal(size=(k, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    else:
        nrm = np.tile(np.asarray(normals, float) / np.linalg.norm(normals), (k, 1))
    crack_step = np.sort(rng.integers(1, steps + 1, k))
    order = rng.permutation(k)  # mix modes in time; rows stay sorted by step
    pos, nrm, modes = pos[order], nrm[order], np.array(modes, dtype=object)[order]
    bond = rng.integers(0, m, k)
    point = rng.integers(0, P, k)
    rows = [CRACK_HEADER] + [
        f"{bond[q]},{point[q]},{modes[q]},{crack_step[q]},{pos[q, 0]:.6e},{pos[q, 1]:.6e},"
        f"{pos[q, 2]:.6e},{nrm[q, 0]:.6f},{nrm[q, 1]:.6f},{nrm[q, 2]:.6f},{rb * np.sqrt(P):.6e}"
        for q in range(k)]
    (root / "cracks.csv").write_text("\n".join(rows) + "\n")

    point_state = np.zeros((m, P), np.int8)

    s = np.linspace(0, steps, 51).astype(int)
    eps = s / steps * 3e-3
    stress = 150.0 * np.sin(np.pi * 0.6 * s / steps) / np.sin(np.pi * 0.6 * 0.8333)
    n_t = np.searchsorted(crack_step[modes == "tension"], s, side="right")
    n_s = np.searchsorted(crack_step[modes == "shear"], s, side="right")
    conf = 10.0 if test == "triaxial" else 0.0
    load = stress * 1e6 * (np.pi * D * T / 2 if test == "brazilian" else np.pi * D * D / 4)
    hist = [HISTORY_HEADER] + [
        f"{s[q]},{eps[q]:.6e},{-0.25 * eps[q]:.6e},{0.5 * eps[q]:.6e},{stress[q]:.4f},{conf},"
        f"{n_t[q]},{n_s[q]},{eps[q] * H:.6e},{load[q]:.4f}" for q in range(s.size)]
    (root / "history.csv").write_text("\n".join(hist) + "\n")

    geometry = ({"kind": "disc", "diameter": D, "thickness": T} if kind == "disc"
                else {"kind": "cylinder", "diameter": D, "height": H})
    result = {
        "test": test, "params": "GCM-A1", "assembly": "coarse", "n_particles": n_particles,
        "n_bonds": int(m), "points_per_bond": P, "E_GPa": 40.0, "nu": 0.25,
        "peak_MPa": float(stress.max()), "sigma_t_MPa": 9.5 if test == "brazilian" else None,
        "confinement_MPa": conf, "steps": steps, "wall_s": 12.0,
        "cracks_tension": int(np.sum(modes == "tension")),
        "cracks_shear": int(np.sum(modes == "shear")), "geometry": geometry,
    }
    (root / "result.json").write_text(json.dumps(result))

    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    wall_point = np.vstack([[0, 0, 0], [0, 0, H],
                            np.stack([0.5 * D * np.cos(angles), 0.5 * D * np.sin(angles),
                                      np.full(8, 0.5 * H)], axis=1)])
    wall_normal = np.vstack([[0, 0, 1], [0, 0, -1],
                             -np.stack([np.cos(angles), np.sin(angles), np.zeros(8)], axis=1)])
    wall_kind = np.array([0, 0] + [1] * 8)

    def state(t):
        x = x0 + t * rng.normal(scale=1e-5, size=x0.shape)
        ps = np.zeros_like(point_state)
        done = crack_step <= t * steps
        ps[bond[done], point[done]] = np.where(modes[done] == "tension", 1, 2)
        return dict(x=x, r=np.full(n_particles, 1.5e-3), v=np.full((n_particles, 3), 1e-3 * t),
                    w=np.zeros((n_particles, 3)), point_state=ps, wall_point=wall_point,
                    wall_normal=wall_normal, wall_kind=wall_kind)

    np.savez(root / "particles.npz", x_initial=x0, bonds=bonds, **state(1.0))
    if snapshots:
        (root / "snapshots").mkdir(exist_ok=True)
        for st in snapshots:
            np.savez(root / "snapshots" / f"step_{st:08d}.npz", **state(st / steps))
    return root


# ---------------------------------------------------------------------------- helpers

def read_png(path) -> np.ndarray:
    import imageio.v3 as iio

    return np.asarray(iio.imread(path))[..., :3]


def count_color(img: np.ndarray, rgb) -> int:
    """Pixels within render.style.COLOR_TOLERANCE of ``rgb`` in every channel."""
    from taichi_gcm.render.style import COLOR_TOLERANCE

    return int(np.count_nonzero(np.abs(img.astype(int) - np.array(rgb)).max(axis=2) <= COLOR_TOLERANCE))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Synthetic runs shared by the tests of this module (read-only)."""
    root = tmp_path_factory.mktemp("runs")
    return {
        "fractured": make_run(root / "fractured", tension=400, shear=200, snapshots=(1000, 3000), seed=1),
        "intact": make_run(root / "intact", seed=2),
        "tension": make_run(root / "tension", tension=500, seed=3),
        "shear": make_run(root / "shear", shear=500, seed=4),
        "brazilian": make_run(root / "brazilian", test="brazilian", tension=300, shear=60, seed=5),
    }


# ------------------------------------------------------------------- package / meshes

def test_import_render_does_not_load_pyvista_or_matplotlib():
    import subprocess
    import sys

    code = ("import sys, taichi_gcm.render; heavy = [m for m in ('pyvista', 'vtk', 'vtkmodules', 'matplotlib') "
            "if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    assert out.stdout.strip() == ""


def test_disc_polygons_lie_on_their_planes_at_the_bond_radius():
    from taichi_gcm.render.meshes import disc_polygons

    rng = np.random.default_rng(0)
    n, sides = 1000, 10
    center = rng.normal(size=(n, 3))
    normal = rng.normal(size=(n, 3))
    normal[0] = (1.0, 0.0, 0.0)  # the helper-axis switch
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    radius = rng.uniform(1e-4, 1e-3, n)
    points, faces = disc_polygons(center, normal, radius, sides)
    rel = points.reshape(n, sides, 3) - center[:, None]
    assert points.shape == (n * sides, 3) and faces.shape == (n * (sides + 1),)
    np.testing.assert_allclose(np.einsum("nsk,nk->ns", rel, normal), 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(rel, axis=2), radius[:, None] * np.ones(sides), rtol=1e-9)
    assert np.all(faces.reshape(n, sides + 1)[:, 0] == sides)
    assert faces.reshape(n, sides + 1)[-1, -1] == n * sides - 1


# ----------------------------------------------------------------------- crack maps

def test_fractured_map_has_size_is_not_blank_and_differs_from_intact(runs, tmp_path):
    from taichi_gcm.render import SHEAR_RGB, TENSION_RGB, render_crack_map

    size = (640, 480)
    fractured = render_crack_map(runs["fractured"], tmp_path / "f.png", size=size)
    intact = render_crack_map(runs["intact"], tmp_path / "i.png", size=size)
    assert fractured == tmp_path / "f.png" and fractured.is_file() and intact.is_file()
    img_f, img_i = read_png(fractured), read_png(intact)
    assert img_f.shape == (480, 640, 3) and img_i.shape == (480, 640, 3)
    assert img_f.std() > 10.0
    assert np.count_nonzero(img_i.min(axis=2) < 200) > 500  # the outline and "no cracks" are drawn
    assert np.abs(img_f.astype(int) - img_i).mean() > 1.0
    assert count_color(img_f, TENSION_RGB) > 1000 and count_color(img_f, SHEAR_RGB) > 300
    assert count_color(img_i, TENSION_RGB) == 0 and count_color(img_i, SHEAR_RGB) == 0


@pytest.mark.parametrize("only, other", [("tension", "shear"), ("shear", "tension")])
def test_pixel_colours_match_crack_modes(runs, tmp_path, only, other):
    from taichi_gcm.render import SHEAR_RGB, TENSION_RGB, render_crack_map

    assert TENSION_RGB[0] > 150 > TENSION_RGB[2] and SHEAR_RGB[2] > 150 > SHEAR_RGB[0]  # red / blue
    expected = {"tension": TENSION_RGB, "shear": SHEAR_RGB}
    img = read_png(render_crack_map(runs[only], tmp_path / "m.png", view="front", size=(480, 480)))
    n_only, n_other = count_color(img, expected[only]), count_color(img, expected[other])
    assert n_only > 2000
    assert n_other < 0.05 * n_only  # only the legend entry "other: 0" has that colour


def test_cut_view_shows_interior_cracks_hidden_in_the_front_view(tmp_path):
    from taichi_gcm.render import SHEAR_RGB, TENSION_RGB, render_crack_map

    rng = np.random.default_rng(7)
    # a dense sheet of shear cracks near the front face (y < 0) hides the core from the front
    sheet = np.stack([rng.uniform(-0.019, 0.019, 1500), np.full(1500, -0.015),
                      rng.uniform(0.005, 0.095, 1500)], axis=1)
    core = random_in_specimen(rng, 300, r_max=0.01, y_range=(0.0005, 0.003))
    run = make_run(tmp_path / "run", tension=core, shear=sheet, normals=(0, 1, 0), rb=2e-3)
    front = read_png(render_crack_map(run, tmp_path / "front.png", view="front", size=(480, 600)))
    cut = read_png(render_crack_map(run, tmp_path / "cut.png", view="cut", size=(480, 600)))
    assert count_color(front, SHEAR_RGB) > 20000
    assert count_color(cut, TENSION_RGB) > 5000
    assert count_color(front, TENSION_RGB) < 0.1 * count_color(cut, TENSION_RGB)
    assert count_color(cut, SHEAR_RGB) < 0.1 * count_color(front, SHEAR_RGB)


def test_render_crack_views_writes_the_five_views(runs, tmp_path):
    from taichi_gcm.render import VIEWS, render_crack_views

    paths = render_crack_views(runs["fractured"], tmp_path, size=(320, 240))
    assert [p.name for p in paths] == [f"crack_{v}.png" for v in VIEWS]
    images = [read_png(p) for p in paths]
    assert all(img.shape == (240, 320, 3) for img in images)
    for a in range(len(images)):
        for b in range(a + 1, len(images)):
            assert np.abs(images[a].astype(int) - images[b]).mean() > 0.5, (paths[a].name, paths[b].name)


def test_brazilian_disc_renders_in_each_view(runs, tmp_path):
    from taichi_gcm.render import TENSION_RGB, render_crack_views

    paths = render_crack_views(runs["brazilian"], tmp_path, views=["front", "side"], size=(320, 320))
    front, side = (read_png(p) for p in paths)
    assert count_color(front, TENSION_RGB) > 500
    # the disc (D = 2 t) is wider seen along its axis than edge-on
    def width(img):  # of the non-white columns between the legend and the scale bar
        band = img[int(0.3 * img.shape[0]):int(0.85 * img.shape[0])]
        cols = np.nonzero((band.min(axis=2) < 230).any(axis=0))[0]
        return cols.max() - cols.min()
    assert width(front) > 1.5 * width(side)


def test_fifty_thousand_cracks_render_in_under_ten_seconds(tmp_path):
    from taichi_gcm.render import render_crack_map

    run = make_run(tmp_path / "big", tension=35000, shear=15000, n_particles=60, seed=9)
    start = time.perf_counter()
    out = render_crack_map(run, tmp_path / "big.png", size=(1200, 900))
    elapsed = time.perf_counter() - start
    assert out.is_file() and read_png(out).shape == (900, 1200, 3)
    assert elapsed < 10.0, f"50,000 cracks took {elapsed:.1f} s"


# ----------------------------------------------------------------------------- plots

def test_plot_run_writes_the_applicable_plots(runs, tmp_path):
    from taichi_gcm.render import plot_run

    compression = plot_run(runs["fractured"], tmp_path / "u")
    brazilian = plot_run(runs["brazilian"], tmp_path / "b")
    assert [p.name for p in compression] == ["stress_strain.png", "crack_counts.png"]
    assert [p.name for p in brazilian] == ["load_displacement.png", "crack_counts.png"]
    for path in compression + brazilian:
        assert read_png(path).std() > 5.0


def test_mohr_coulomb_forms_and_fit():
    from taichi_gcm.render.plots import fit_mohr_coulomb, friction_cohesion, mohr_coulomb

    q, n = mohr_coulomb({"phi": 30.0, "c": 10.0})
    assert n == pytest.approx(3.0) and q == pytest.approx(20.0 * np.sqrt(3.0))
    assert friction_cohesion(q, n) == pytest.approx((30.0, 10.0))
    assert mohr_coulomb((100.0, 4.0)) == (100.0, 4.0)
    s3 = np.array([0.0, 5.0, 10.0, 20.0])
    assert fit_mohr_coulomb(np.stack([s3, 120.0 + 5.0 * s3], axis=1)) == pytest.approx((120.0, 5.0))


def test_plot_envelope_with_reference_lines(tmp_path, runs):
    from taichi_gcm.render import envelope_points, plot_envelope

    pts = envelope_points([runs["fractured"], runs["tension"], runs["brazilian"]])
    assert pts.shape == (2, 2)  # the Brazilian run has no place on the envelope
    peaks = np.array([[0.0, 150.0], [10.0, 205.0], [20.0, 262.0]])
    out = plot_envelope(peaks, None, tmp_path / "env.png", paper=(148.0, 5.5), rock={"phi": 45.0, "c": 30.0})
    assert read_png(out).std() > 5.0


# ------------------------------------------------------------------------- animation

def test_gif_has_the_requested_frames_and_cracks_grow(runs, tmp_path):
    import imageio.v3 as iio

    from taichi_gcm.render import TENSION_RGB, animate_cracks

    out = animate_cracks(runs["fractured"], tmp_path / "growth.gif", frames=6, size=(400, 200))
    frames = np.asarray(iio.imread(out, index=None))[..., :3]
    assert frames.shape == (6, 200, 400, 3)
    view = frames[:, :, : int(0.6 * 400)]  # the 3-D part of each frame
    red = [count_color(f, TENSION_RGB) for f in view]
    assert red[0] < red[-1] and red[-1] > 200


def test_mp4_without_imageio_ffmpeg_is_a_clear_error(runs, tmp_path):
    from taichi_gcm.render import RenderDependencyError, animate_cracks
    from taichi_gcm.render.animate import mp4_available

    if mp4_available():
        pytest.skip("imageio-ffmpeg is installed")
    with pytest.raises(RenderDependencyError, match="imageio-ffmpeg"):
        animate_cracks(runs["fractured"], tmp_path / "growth.mp4", frames=3)


# ------------------------------------------------------------------------------- VTK

def test_particle_damage_is_the_cracked_fraction_of_bond_points():
    from taichi_gcm.render.vtk_out import particle_damage

    bonds = np.array([[0, 1], [1, 2]])
    point_state = np.array([[1, 0, 0, 0], [2, 2, 1, 0]], dtype=np.int8)
    np.testing.assert_allclose(particle_damage(bonds, point_state, 4), [1 / 4, 4 / 8, 3 / 4, 0.0])


def test_vtk_files_load_back_with_arrays_and_counts(runs, tmp_path):
    import pyvista as pv

    from taichi_gcm.render import write_vtk
    from taichi_gcm.rundir.reader import read_particles, read_snapshot

    pvd = write_vtk(runs["fractured"], tmp_path / "vtk")
    final = read_particles(runs["fractured"])
    n, m, w = final["x"].shape[0], final["bonds"].shape[0], final["wall_kind"].shape[0]

    particles = pv.read(tmp_path / "vtk" / "particles_00005000.vtp")
    assert particles.n_points == n
    for name in ("radius", "displacement", "velocity", "angular_velocity", "damage"):
        assert name in particles.point_data
    np.testing.assert_allclose(particles.point_data["displacement"], final["x"] - final["x_initial"])
    assert 0.0 <= particles.point_data["damage"].min() and particles.point_data["damage"].max() <= 1.0

    bonds = pv.read(tmp_path / "vtk" / "bonds_00005000.vtp")
    assert bonds.n_cells == m
    np.testing.assert_array_equal(bonds.cell_data["n_intact"] + bonds.cell_data["n_cracked"], P)
    assert bonds.cell_data["n_cracked"].sum() == np.count_nonzero(final["point_state"])
    assert bonds.cell_data["n_tension"].sum() == np.count_nonzero(final["point_state"] == 1)

    walls = pv.read(tmp_path / "vtk" / "walls_00005000.vtp")
    assert walls.n_cells == w
    np.testing.assert_array_equal(walls.cell_data["wall_kind"], final["wall_kind"])

    snap = read_snapshot(runs["fractured"] / "snapshots" / "step_00001000.npz")
    early = pv.read(tmp_path / "vtk" / "bonds_00001000.vtp")
    assert early.cell_data["n_cracked"].sum() == np.count_nonzero(snap["point_state"])
    assert early.cell_data["n_cracked"].sum() < bonds.cell_data["n_cracked"].sum()
    assert pvd == tmp_path / "vtk" / "crack_growth.pvd"


def test_vtk_crack_points_are_the_cracks_logged_up_to_each_state(runs, tmp_path):
    import pyvista as pv

    from taichi_gcm.render import write_vtk
    from taichi_gcm.rundir.reader import read_cracks

    write_vtk(runs["fractured"], tmp_path / "vtk")
    cracks = read_cracks(runs["fractured"])
    counts = []
    for step in (1000, 3000, 5000):
        cloud = pv.read(tmp_path / "vtk" / f"cracks_{step:08d}.vtp")
        upto = cracks.select(cracks.step <= step)
        assert cloud.n_points == len(upto) and cloud.n_cells == len(upto)   # one vertex per point
        np.testing.assert_array_equal(cloud.point_data["step"], upto.step)
        np.testing.assert_array_equal(cloud.point_data["mode"], upto.mode)
        np.testing.assert_allclose(cloud.points, upto.position)
        counts.append(cloud.n_points)
    assert counts[0] < counts[1] < counts[2] == len(cracks)


def test_pvd_lists_every_snapshot_and_the_final_state(tmp_path):
    import pyvista as pv

    from taichi_gcm.render import write_vtk

    run = make_run(tmp_path / "run", tension=50, shear=20, snapshots=(500, 2500, 5000), n_particles=80)
    pvd = write_vtk(run)
    assert pvd == run / "vtk" / "crack_growth.pvd"
    text = pvd.read_text()
    for step in (500, 2500, 5000):  # the snapshot at the final step is not listed twice
        for part in ("particles", "bonds", "walls", "cracks"):
            assert text.count(f'file="{part}_{step:08d}.vtp"') == 1
            assert (run / "vtk" / f"{part}_{step:08d}.vtp").is_file()
    reader = pv.get_reader(pvd)
    assert list(reader.time_values) == [500.0, 2500.0, 5000.0]
    reader.set_active_time_value(2500.0)
    block = reader.read()
    assert block.n_blocks == 4 and block[0].n_points == 80


# ---------------------------------------------------------------------- bad input / CLI

def test_missing_run_dir_and_files_name_the_path(tmp_path, runs):
    from taichi_gcm.render import RunDirNotFoundError, RunFileNotFoundError, render_crack_map, write_vtk

    with pytest.raises(RunDirNotFoundError, match="nowhere") as info:
        render_crack_map(tmp_path / "nowhere", tmp_path / "x.png")
    assert isinstance(info.value, FileNotFoundError)
    run = make_run(tmp_path / "run", tension=5)
    (run / "cracks.csv").unlink()
    with pytest.raises(RunFileNotFoundError, match="cracks.csv"):
        render_crack_map(run, tmp_path / "x.png")
    (run / "particles.npz").unlink()
    with pytest.raises(RunFileNotFoundError, match="particles.npz"):
        write_vtk(run)


@pytest.mark.parametrize("name, content, pattern", [
    ("result.json", "{not json", "result.json: not valid JSON"),
    ("result.json", json.dumps({"test": "uniaxial", "geometry": {"kind": "cube"}}), "kind"),
    ("result.json", json.dumps({"test": "uniaxial", "geometry": {"kind": "cylinder", "diameter": 0.05}}),
     "height"),
    ("cracks.csv", "bond,point,mode,step,x,y,z\n", "cracks.csv: header lacks column.*nx"),
    ("cracks.csv", CRACK_HEADER + "\n0,0,crushing,5,0,0,0.05,0,0,1,1e-3\n", "mode must be tension or shear"),
    ("cracks.csv", CRACK_HEADER + "\n0,0,tension,5,zero,0,0.05,0,0,1,1e-3\n", "cracks.csv: unreadable row"),
    ("cracks.csv", CRACK_HEADER + "\n0,0,tension,5,0,0,0.05,0,0,0,1e-3\n", "zero normal"),
])
def test_garbled_files_raise_value_errors_naming_the_file(tmp_path, name, content, pattern):
    from taichi_gcm.render import RunFileError, render_crack_map

    run = make_run(tmp_path / "run", tension=5)
    (run / name).write_text(content)
    with pytest.raises(RunFileError, match=pattern) as info:
        render_crack_map(run, tmp_path / "x.png", size=(64, 64))
    assert isinstance(info.value, ValueError)


def test_garbled_history_and_particles_name_the_file(tmp_path):
    from taichi_gcm.render import RunFileError, plot_run, write_vtk

    run = make_run(tmp_path / "run", tension=5)
    (run / "history.csv").write_text(HISTORY_HEADER + "\n1,2,3\n")
    with pytest.raises(RunFileError, match="history.csv"):
        plot_run(run)
    (run / "particles.npz").write_bytes(b"not a zip archive")
    with pytest.raises(RunFileError, match="particles.npz"):
        write_vtk(run)
    np.savez(run / "particles.npz", x=np.zeros((3, 3)))
    with pytest.raises(RunFileError, match="particles.npz: missing array.*x_initial"):
        write_vtk(run)


def test_bad_arguments_raise_render_argument_error(runs, tmp_path):
    from taichi_gcm.render import RenderArgumentError, animate_cracks, render_crack_map, render_crack_views

    with pytest.raises(RenderArgumentError, match="unknown view"):
        render_crack_map(runs["fractured"], tmp_path / "x.png", view="bottom")
    with pytest.raises(RenderArgumentError, match="size"):
        render_crack_map(runs["fractured"], tmp_path / "x.png", size=(0, 10))
    with pytest.raises(RenderArgumentError, match="unknown view"):
        render_crack_views(runs["fractured"], tmp_path, views=["iso", "diagonal"])
    with pytest.raises(RenderArgumentError, match="frames"):
        animate_cracks(runs["fractured"], tmp_path / "a.gif", frames=1)


def test_cli_default_writes_all_views_and_plots(runs, tmp_path, capsys):
    from taichi_gcm.cli.render import main

    assert main([str(runs["brazilian"]), "--out", str(tmp_path), "--size", "200x150"]) == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted([f"crack_{v}.png" for v in ("front", "side", "top", "iso", "cut")]
                           + ["load_displacement.png", "crack_counts.png"])
    assert read_png(tmp_path / "crack_iso.png").shape == (150, 200, 3)
    assert len(capsys.readouterr().out.splitlines()) == 7


def test_cli_selected_outputs(runs, tmp_path):
    from taichi_gcm.cli.render import main

    assert main([str(runs["fractured"]), "--views", "front,cut", "--size", "160x120", "--vtk",
                 "--animate", "--frames", "3", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "crack_front.png").is_file() and (tmp_path / "crack_cut.png").is_file()
    assert not (tmp_path / "crack_iso.png").exists() and not (tmp_path / "stress_strain.png").exists()
    assert (tmp_path / "crack_growth.gif").is_file()
    assert (tmp_path / "vtk" / "crack_growth.pvd").is_file()


def test_cli_bad_input_raises_errors_for_exit_code_2(tmp_path, runs):
    import subprocess
    import sys

    from taichi_gcm.render import RenderArgumentError, RunDirNotFoundError
    from taichi_gcm.cli.render import main

    with pytest.raises(RunDirNotFoundError):
        main([str(tmp_path / "missing")])
    with pytest.raises(RenderArgumentError, match="--size"):
        main([str(runs["fractured"]), "--size", "big"])
    with pytest.raises(RenderArgumentError, match="--views"):
        main([str(runs["fractured"]), "--views", "front,underneath"])
    proc = subprocess.run([sys.executable, "-m", "taichi_gcm", "render", str(tmp_path / "missing")], capture_output=True,
                          text=True, cwd=Path(__file__).resolve().parents[1])
    assert proc.returncode == 2 and "run directory not found" in proc.stderr


def test_crack_discs_have_their_points_share_of_the_bond_area(tmp_path):
    from taichi_gcm.rundir.reader import read_cracks
    run = make_run(tmp_path / "run", tension=20, rb=1e-3)
    cracks = read_cracks(run)
    assert np.allclose(cracks.rb, 1e-3 * np.sqrt(P), rtol=1e-5)
    assert np.allclose(P * np.pi * cracks.disc_radius ** 2, np.pi * cracks.rb ** 2, rtol=1e-5)
    assert len(cracks.select(cracks.mode == 0)) == 20 and cracks.select(cracks.mode == 0).disc_scale == cracks.disc_scale


def test_crack_map_until_the_peak_draws_only_the_cracks_formed_by_then(runs, tmp_path):
    from taichi_gcm.render import TENSION_RGB, render_crack_map
    from taichi_gcm.render.errors import RenderArgumentError
    from taichi_gcm.labtests import LAB_TESTS
    from taichi_gcm.rundir.reader import read_cracks, read_history, peak_step

    run = runs["fractured"]
    hist = read_history(run)
    peak = peak_step(run, LAB_TESTS["uniaxial"].curve)
    assert hist["axial_stress_MPa"][hist["step"] == peak][0] == hist["axial_stress_MPa"].max()
    assert 0 < peak < hist["step"].max()                              # the synthetic run peaks at 83%
    cracks = read_cracks(run)
    assert 0 < np.count_nonzero(cracks.step <= peak) < len(cracks)
    size = (480, 480)
    pixels = {until: count_color(read_png(render_crack_map(run, tmp_path / f"{until}.png", view="front",
                                                           size=size, until=until)), TENSION_RGB)
              for until in (None, "peak", 0)}
    assert pixels[None] > pixels["peak"] > pixels[0] >= 0
    assert pixels[0] < 0.02 * pixels[None]                            # "no cracks": only the outline
    for bad in ("end", -5, 1.5, True):
        with pytest.raises(RenderArgumentError, match="until must be 'peak' or a step number"):
            render_crack_map(run, tmp_path / "bad.png", until=bad)


def test_cli_until_writes_peak_views(runs, tmp_path, capsys):
    from taichi_gcm.cli.render import main
    assert main([str(runs["fractured"]), "--views", "iso,cut", "--until", "peak", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "crack_iso_peak.png").is_file() and (tmp_path / "crack_cut_peak.png").is_file()
