"""Pictures of how a specimen failed (issue 16): 3-D views drawn from the crack log and the
crack analytics (``taichi_gcm.analysis``, imported when needed: it loads SciPy), off-screen
with pyvista.

- ``render_crack_steps``: every crack disc coloured by the step it formed (viridis, a colour
  bar in steps), in the cut view by default, so the order of cracking reads off the colours.
- ``render_fracture_planes``: the fully cracked bonds as grey points and each detected
  macro-fracture plane as a translucent patch (the convex hull of its members in the plane),
  with its dip and concentration in the legend.
- ``render_failure_panel``: the cut view at 50% and 90% of the peak (before it), at the peak,
  and at the end, side by side in one PNG.
- ``render_failure``: all the failure pictures and plots of a run and ``failure.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from taichi_gcm.labtests import LAB_TESTS

from . import style, views
from taichi_gcm.rundir.reader import geometry_of, read_cracks, read_history, read_result, require_run_dir

STEP_CMAP = "viridis"
"""Colormap of the crack-formation step (dark: early, yellow: late)."""
PLANE_RGB = ((230, 120, 20), (20, 160, 160), (170, 40, 170), (120, 170, 30), (60, 60, 200), (200, 60, 90))
"""Colours of the detected planes, largest first."""
PLANE_OPACITY = 0.45
POINT_RGB = (110, 110, 110)


def _shot(plotter, geometry, view, size, out_png=None):
    ppm = views.set_view(plotter, geometry, view, size)
    views.add_scale_bar(plotter, ppm, views.scale_bar_length(geometry.diameter), size)
    plotter.render()
    if out_png is None:
        return plotter.screenshot(return_img=True)
    Path(out_png).parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(out_png))
    return Path(out_png)


def _title_text(plotter, text: str, size) -> None:
    fs = max(8, int(0.7 * views.font_size(size)))
    lines = text.count("\n") + 1
    plotter.add_text(text, position=(int(0.02 * size[0]) + 4, size[1] - int(0.02 * size[1]) - lines * int(fs * 1.9)),
                     font_size=fs, color=style.rgb_float(style.TEXT_RGB), name="legend_title", render=False)


def render_crack_steps(run_dir, out_png, view: str = "cut", size=(1200, 900)) -> Path:
    """Every crack disc coloured by its formation step (``STEP_CMAP``, colour bar in steps);
    ``view`` as in ``render.views.VIEWS`` ("cut" removes the y < 0 half). Returns the PNG."""
    run_dir = require_run_dir(run_dir)
    size = views.check_size(size)
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    cracks = read_cracks(run_dir)
    if view == "cut":
        cracks = cracks.select(views.cut_mask(cracks, geometry))
    plotter = views.new_plotter(size)
    try:
        views.add_outline(plotter, geometry, cut=view == "cut")
        if len(cracks):
            mesh = views.crack_disc_mesh(cracks)
            mesh.cell_data["step"] = cracks.step.astype(float)
            plotter.add_mesh(mesh, scalars="step", cmap=STEP_CMAP, lighting=False, name="cracks_step",
                             render=False, scalar_bar_args=dict(title="step formed", color="black",
                                                                vertical=True, position_x=0.86, fmt="%.0f",
                                                                position_y=0.2, height=0.6, width=0.05))
        _title_text(plotter, f"{views.run_title(result)}\n{len(cracks)} cracks coloured by the step they formed"
                             + (" (cut y >= 0)" if view == "cut" else ""), size)
        return _shot(plotter, geometry, "front" if view == "cut" else view, size, out_png)
    finally:
        plotter.close()


def _hull_polygon(points: np.ndarray, centroid: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(n, 3) [m] vertices of the convex hull of ``points`` projected on their plane."""
    from scipy.spatial import ConvexHull

    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    uv = np.column_stack([(points - centroid) @ u, (points - centroid) @ v])
    hull = ConvexHull(uv).vertices
    return centroid + uv[hull, :1] * u + uv[hull, 1:] * v


def plane_patches(fractures: dict) -> list:
    """One pyvista polygon per detected plane of ``analysis`` macro_fractures (details=True)."""
    pv = views.pyvista_offscreen()
    pts = np.asarray(fractures["bond_centres"])
    patches = []
    for plane in fractures["planes"]:
        poly = _hull_polygon(pts[plane["members"]], np.asarray(plane["centroid_m"]), np.asarray(plane["normal"]))
        patches.append(pv.PolyData(poly, faces=np.concatenate([[len(poly)], np.arange(len(poly))])))
    return patches


def render_fracture_planes(run_dir, out_png, report: dict | None = None, which: str = "post_peak",
                           view: str = "iso", size=(1200, 900)) -> Path:
    """The fully cracked bonds (grey points) and the planes the analytics found through them
    (``which``: "post_peak" or "final", see ``analysis.report``) as translucent patches, with
    each plane's dip and concentration in the legend. ``report``: an ``analyse_run(...,
    details=True)`` result (computed when None). Returns the PNG."""
    run_dir = require_run_dir(run_dir)
    size = views.check_size(size)
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    if report is None:
        from taichi_gcm.analysis import analyse_run
        report = analyse_run(run_dir, details=True)
    fractures = report["macro_fractures"][which]
    pv = views.pyvista_offscreen()
    plotter = views.new_plotter(size)
    try:
        views.add_outline(plotter, geometry)
        pts = np.asarray(fractures["bond_centres"])
        if len(pts):
            plotter.add_mesh(pv.PolyData(pts), color=style.rgb_float(POINT_RGB), point_size=3,
                             render_points_as_spheres=False, lighting=False, name="full_bonds", render=False)
        fs = max(8, int(0.7 * views.font_size(size)))
        y = size[1] - int(0.02 * size[1]) - 4 * int(fs * 1.9)
        for i, (plane, patch) in enumerate(zip(fractures["planes"], plane_patches(fractures))):
            rgb = style.rgb_float(PLANE_RGB[i % len(PLANE_RGB)])
            plotter.add_mesh(patch, color=rgb, opacity=PLANE_OPACITY, lighting=False, name=f"plane_{i}",
                             render=False)
            plotter.add_text(f"dip {plane['dip_deg']:.0f} deg, {plane['size']} bonds, x{plane['concentration']:.1f}",
                             position=(int(0.02 * size[0]) + 4, y), font_size=fs, color=rgb, name=f"plane_label_{i}",
                             render=False)
            y -= int(fs * 1.9)
        _title_text(plotter, f"{views.run_title(result)}\nplanes through the bonds fully cracked "
                             f"{'after the peak' if which == 'post_peak' else 'at the end'}", size)
        return _shot(plotter, geometry, view, size, out_png)
    finally:
        plotter.close()


def panel_steps(history: dict, curve: str) -> list[tuple[str, int]]:
    """(label, step) of the panel: first records at >= 50% and >= 90% of the peak of ``curve``
    before it, the peak, and the last record."""
    y, steps = history[curve], history["step"]
    peak = int(np.argmax(y))
    out = []
    for frac in (0.5, 0.9):
        i = int(np.nonzero(y[: peak + 1] >= frac * y[peak])[0][0])
        out.append((f"{frac:.0%} of peak", int(steps[i])))
    return out + [("peak", int(steps[peak])), ("end (post-peak)", int(steps[-1]))]


def render_failure_panel(run_dir, out_png, size=(500, 700), view: str = "cut") -> Path:
    """Cut-view crack maps (tension red, shear blue) at 50% and 90% of the peak, at the peak and
    at the end, side by side; ``size`` is one panel's. Returns the PNG."""
    import imageio.v3 as iio

    run_dir = require_run_dir(run_dir)
    size = views.check_size(size)
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    cracks = read_cracks(run_dir)
    history = read_history(run_dir)
    cut = view == "cut"
    if cut:
        cracks = cracks.select(views.cut_mask(cracks, geometry))
    images = []
    for label, step in panel_steps(history, LAB_TESTS[result["test"]].curve):
        shown = cracks.select(cracks.step <= step)
        plotter = views.new_plotter(size)
        try:
            views.add_outline(plotter, geometry, cut=cut)
            views.add_cracks(plotter, shown)
            views.add_legend(plotter, shown, size, title=f"{label}, step {step}")
            images.append(_shot(plotter, geometry, "front" if cut else view, size)[..., :3])
        finally:
            plotter.close()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out_png, np.concatenate(images, axis=1))
    return out_png


def render_failure(run_dir, out_dir=None, friction_angle: float | None = None, size=(1200, 900)) -> list[Path]:
    """Every failure picture of a run into ``out_dir`` (default: the run directory):
    failure_steps.png, failure_planes.png, failure_panel.png (``render.failure``),
    failure_curves.png, failure_damage.png, failure_rose.png, failure_mf.png
    (``render.failure_plots``), and failure.json (the compact analytics). Returns the paths."""
    from taichi_gcm.analysis import analyse_run, compact

    from . import failure_plots as fp

    run_dir = require_run_dir(run_dir)
    out_dir = Path(out_dir) if out_dir is not None else run_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    report = analyse_run(run_dir, friction_angle=friction_angle, details=True)
    written = [render_crack_steps(run_dir, out_dir / "failure_steps.png", size=size),
               render_fracture_planes(run_dir, out_dir / "failure_planes.png", report, size=size),
               render_failure_panel(run_dir, out_dir / "failure_panel.png"),
               *fp.plot_failure(run_dir, out_dir, report)]
    path = out_dir / "failure.json"
    path.write_text(json.dumps(compact(report), indent=1, allow_nan=False) + "\n")
    return written + [path]
