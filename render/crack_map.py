"""Crack maps: PNG images of every cracked bond point of a run, off-screen.

Each cracked bond point (a row of ``cracks.csv``) is drawn as a small flat disc on its
bond (contact) plane -- centred at the point, oriented by the plane's unit normal,
radius = rb * sqrt(1 / points per bond), the point's share of the bond area -- coloured by mode (``render.style.TENSION_RGB`` red,
``SHEAR_RGB`` blue), unlit so each disc shows its exact colour. All discs of a mode are
one mesh built by ``render.meshes.disc_polygons`` in a single vectorised call. They sit
inside a faint translucent outline of the specimen (cylinder or Brazilian disc, from
``result.json["geometry"]``), with a title, a legend with the count of each mode (or
"no cracks") and a scale bar. The views are those of ``render.views.VIEWS``; ``cut``
removes the front half (y < 0) so cracks inside the specimen are visible; ``until``
("peak" or a step) draws only the cracks formed up to then: a specimen taken to 70%
post-peak is cracked nearly everywhere, the pattern at the peak shows where it failed.
"""

from __future__ import annotations

from pathlib import Path

from . import views
from .views import VIEWS, check_size
from .errors import RenderArgumentError
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.rundir.reader import geometry_of, peak_step, read_cracks, read_result, require_run_dir


def until_step(run_dir: Path, result: dict, until) -> tuple[int | None, str]:
    """(last step drawn or None for all, title suffix) of an ``until`` argument: None,
    "peak" or a step number (int >= 0)."""
    if until is None:
        return None, ""
    if until == "peak":
        return peak_step(run_dir, LAB_TESTS[result["test"]].curve), " - to peak"
    if isinstance(until, str) and until.isdigit():
        until = int(until)
    if not isinstance(until, int) or isinstance(until, bool) or until < 0:
        raise RenderArgumentError(f"until must be 'peak' or a step number >= 0, got {until!r}")
    return until, f" - to step {until}"


def _render_jobs(run_dir: Path, jobs: list[tuple[str, bool, Path]],
                 size: tuple[int, int], until=None) -> list[Path]:
    """Render ``jobs`` [(view, cut, out_png)] of one run; one plotter serves all jobs
    with the same ``cut``, only the camera and scale bar change between them."""
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    cracks = read_cracks(run_dir)
    last, suffix = until_step(run_dir, result, until)
    if last is not None:
        cracks = cracks.select(cracks.step <= last)
    title = views.run_title(result) + suffix
    bar = views.scale_bar_length(geometry.diameter)
    for cut in (False, True):
        todo = [(view, out_png) for view, c, out_png in jobs if c == cut]
        if not todo:
            continue
        shown = cracks.select(views.cut_mask(cracks, geometry)) if cut else cracks
        plotter = views.new_plotter(size)
        try:
            views.add_outline(plotter, geometry, cut=cut)
            views.add_cracks(plotter, shown)
            views.add_legend(plotter, shown, size, title=f"{title} - cut y >= 0" if cut else title)
            for view, out_png in todo:
                ppm = views.set_view(plotter, geometry, view, size)
                views.add_scale_bar(plotter, ppm, bar, size)
                out_png.parent.mkdir(parents=True, exist_ok=True)
                plotter.render()
                plotter.screenshot(str(out_png))
        finally:
            plotter.close()
    return [out_png for _, _, out_png in jobs]


def render_crack_map(run_dir: str | Path, out_png: str | Path, view: str = "iso",
                     size: tuple[int, int] = (1200, 900), cut: bool = False, until=None) -> Path:
    """Render the crack map of one run to a PNG.

    run_dir: a run directory (needs result.json and cracks.csv).
    out_png: the image to write (parent folders are created).
    view: "front", "side", "top", "iso" or "cut" (see ``render.views``).
    size: (width, height) in pixels.
    cut: remove the y < 0 half of the specimen and its cracks (``view="cut"`` implies
    it; with another view it cuts and keeps that camera).
    until: None (every crack), "peak" (cracks up to the peak of the stress or load
    history) or a step number (cracks up to that step).
    Returns the PNG path.
    """
    run_dir = require_run_dir(run_dir)
    size = views.check_size(size)
    if view not in views.VIEWS:
        raise RenderArgumentError(f"unknown view {view!r}; choose from {', '.join(views.VIEWS)}")
    return _render_jobs(run_dir, [(view, cut or view == "cut", Path(out_png))], size, until)[0]


def render_crack_views(run_dir: str | Path, out_dir: str | Path | None = None,
                       views: tuple[str, ...] | list[str] = views.VIEWS,
                       size: tuple[int, int] = (1200, 900), until=None) -> list[Path]:
    """Render ``crack_<view>.png`` for each of ``views`` (default front, side, top, iso,
    cut) into ``out_dir`` (default: the run directory); with ``until`` (see
    ``render_crack_map``) ``crack_<view>_peak.png`` / ``crack_<view>_step<N>.png``.
    Returns the PNG paths in ``views`` order."""
    run_dir = require_run_dir(run_dir)
    size = check_size(size)                  # (the argument ``views`` hides the module here)
    bad = [v for v in views if v not in VIEWS]
    if bad or not views:
        raise RenderArgumentError(
            f"unknown view(s) {', '.join(bad) or '(none given)'}; choose from {', '.join(VIEWS)}")
    out_dir = Path(out_dir) if out_dir is not None else run_dir
    tag = "" if until is None else "_peak" if until == "peak" else f"_step{until}"
    jobs = [(v, v == "cut", out_dir / f"crack_{v}{tag}.png") for v in dict.fromkeys(views)]
    return _render_jobs(run_dir, jobs, size, until)
