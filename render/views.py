"""Off-screen pyvista scene pieces shared by crack maps and animations.

- ``pyvista_offscreen()`` imports pyvista lazily, after choosing VTK's EGL window when
  there is no X display: the VTK >= 9.4 wheels pick X, then EGL, then OSMesa at run
  time, and without an X server the X attempt prints a warning (and segfaults if
  libX11 itself is absent), so we go straight to EGL (``docs/render.md``).
- ``new_plotter`` makes an off-screen plotter with anti-aliasing off, so that unlit
  crack discs keep their exact mode colour (``render.style``).
- ``add_outline`` / ``add_cracks`` / ``add_legend`` / ``add_scale_bar`` build the
  layers; ``set_view`` places a parallel-projection camera for a named view and
  returns the pixel scale the scale bar needs.

Views (camera direction from the specimen centre; the specimen axis is z for a
cylinder, y for a Brazilian disc):
front (0,-1,0), side (1,0,0), top (0,0,1), iso (1,-1,0.8), cut = front with the
y < 0 half removed (cracks and outline), so interior cracks are seen on the cut face.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from taichi_gcm.labtests import LAB_TESTS

from . import style
from .errors import RenderArgumentError
from .meshes import circle_points, disc_polygons
from taichi_gcm.rundir.formats import CRACK_MODES
from taichi_gcm.rundir.reader import Cracks, Geometry

if TYPE_CHECKING:  # pragma: no cover
    import pyvista

VIEWS = ("front", "side", "top", "iso", "cut")
_VIEW_DIRECTIONS = {
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "iso": ((1.0, -1.0, 0.8), (0.0, 0.0, 1.0)),
    "cut": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
}
CUT_NORMAL = np.array([0.0, 1.0, 0.0])
"""The cut view keeps what lies on this side of the plane through the specimen centre."""
_SCALE_BAR_MM = (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)


def pyvista_offscreen():
    """Import and return ``pyvista``, set up for off-screen rendering without a display.

    With no ``DISPLAY`` (and no explicit ``VTK_DEFAULT_OPENGL_WINDOW``) it selects
    ``vtkEGLRenderWindow``; it never changes pyvista's global theme.
    """
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista

    return pyvista


def check_size(size) -> tuple[int, int]:
    """``size`` (width, height) in pixels as two ints in 16..8192, else ``RenderArgumentError``."""
    try:
        width, height = (int(s) for s in size)
    except (TypeError, ValueError):
        raise RenderArgumentError(f"image size must be (width, height), got {size!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise RenderArgumentError(f"image size {width}x{height} is outside 16..8192 pixels")
    return width, height


def new_plotter(size: tuple[int, int]) -> "pyvista.Plotter":
    """An off-screen plotter of ``size`` (width, height) px, white, anti-aliasing off."""
    pv = pyvista_offscreen()
    plotter = pv.Plotter(off_screen=True, window_size=list(size), lighting="light kit")
    plotter.disable_anti_aliasing()
    plotter.set_background(style.rgb_float(style.BACKGROUND_RGB))
    return plotter


def _solid(geometry: Geometry, resolution: int = 96) -> "pyvista.PolyData":
    pv = pyvista_offscreen()
    return pv.Cylinder(center=geometry.center, direction=geometry.axis, radius=geometry.radius,
                       height=geometry.length, resolution=resolution, capping=True)


def rim_points(geometry: Geometry, n: int = 96) -> np.ndarray:
    """Points (2n, 3) [m] on the two circular rims of the specimen."""
    half = 0.5 * geometry.length * geometry.axis
    return np.vstack([circle_points(geometry.center + s * half, geometry.axis, geometry.radius, n)
                      for s in (-1.0, 1.0)])


def add_outline(plotter, geometry: Geometry, cut: bool = False) -> None:
    """Draw the faint translucent specimen surface and its opaque rim edges.

    With ``cut`` only the half on the ``CUT_NORMAL`` side is drawn, plus the outline of
    the section on the cut plane.
    """
    pv = pyvista_offscreen()
    color = style.rgb_float(style.OUTLINE_RGB)
    surface = _solid(geometry)
    half = 0.5 * geometry.length * geometry.axis
    rims = []
    for s in (-1.0, 1.0):
        ring = circle_points(geometry.center + s * half, geometry.axis, geometry.radius, 96)
        rims.append(pv.lines_from_points(np.vstack([ring, ring[:1]])))
    if cut:
        surface = surface.clip(normal=-CUT_NORMAL, origin=geometry.center, invert=True)
        rims = [r.clip(normal=-CUT_NORMAL, origin=geometry.center, invert=True) for r in rims]
        section = _solid(geometry).slice(normal=CUT_NORMAL, origin=geometry.center)
        rims.append(section)
    plotter.add_mesh(surface, color=color, opacity=style.OUTLINE_OPACITY, lighting=False,
                     name="outline_surface", silhouette=dict(color=color, line_width=1.5), render=False)
    for i, rim in enumerate(rims):
        if rim.n_points:
            plotter.add_mesh(rim, color=color, line_width=1.5, lighting=False, name=f"outline_edge_{i}",
                             render=False)


def crack_disc_mesh(cracks: Cracks, sides: int = style.DISC_SIDES) -> "pyvista.PolyData":
    """All crack discs as one PolyData (one polygon per crack, cell array ``mode`` (K,) int8).

    Each disc lies on its bond plane (normal ``cracks.normal``) with radius ``cracks.disc_radius`` (the point's share of the bond area).
    """
    pv = pyvista_offscreen()
    points, faces = disc_polygons(cracks.position, cracks.unit_normal, cracks.disc_radius, sides)
    mesh = pv.PolyData(points, faces)
    mesh.cell_data["mode"] = cracks.mode
    return mesh


def add_cracks(plotter, cracks: Cracks) -> dict:
    """Add one unlit actor per crack mode (all discs of a mode in one mesh); returns
    ``{mode name: actor}`` for the modes that have cracks."""
    actors = {}
    for i, name in enumerate(CRACK_MODES):
        subset = cracks.select(cracks.mode == i)
        if len(subset) == 0:
            continue
        actors[name] = plotter.add_mesh(
            crack_disc_mesh(subset), color=style.rgb_float(style.MODE_RGB[name]), lighting=False,
            name=f"cracks_{name}", render=False)
    return actors


def font_size(size: tuple[int, int]) -> int:
    """Legend font size [pt] for an image ``size`` (width, height) px."""
    return int(max(9, round(min(size[0] * 0.75, size[1]) / 45)))


def add_legend(plotter, cracks: Cracks, size: tuple[int, int], title: str = "",
               counts: dict | None = None) -> None:
    """Title and per-mode counts ("tension: 123" in the tension colour...) at the upper
    left; "no cracks" when there are none. ``counts`` overrides the counts shown."""
    for name in ("legend_none", *(f"legend_{m}" for m in CRACK_MODES)):
        plotter.remove_actor(name, render=False)
    fs = font_size(size)
    line = int(fs * 1.9)
    x, y = int(0.02 * size[0]) + 4, size[1] - int(0.02 * size[1]) - line
    text = style.rgb_float(style.TEXT_RGB)
    if title:
        plotter.add_text(title, position=(x, y), font_size=fs, color=text, name="legend_title", render=False)
        y -= line
    counts = counts if counts is not None else {m: cracks.count(m) for m in CRACK_MODES}
    if sum(counts.values()) == 0:
        plotter.add_text("no cracks", position=(x, y), font_size=fs, color=text, name="legend_none",
                         render=False)
        return
    for mode in CRACK_MODES:
        plotter.add_text(f"{mode}: {counts[mode]}", position=(x, y), font_size=fs,
                         color=style.rgb_float(style.MODE_RGB[mode]), name=f"legend_{mode}", render=False)
        y -= line


def set_view(plotter, geometry: Geometry, view: str, size: tuple[int, int],
             margin: float = 1.3) -> float:
    """Place a parallel-projection camera for ``view`` so the specimen fits the image.

    Returns the image scale in pixels per metre (valid for lengths perpendicular to the
    view direction).
    """
    if view not in _VIEW_DIRECTIONS:
        raise RenderArgumentError(f"unknown view {view!r}; choose from {', '.join(VIEWS)}")
    direction, up = (np.asarray(a, dtype=float) for a in _VIEW_DIRECTIONS[view])
    direction /= np.linalg.norm(direction)
    up = up - up.dot(direction) * direction
    up /= np.linalg.norm(up)
    right = np.cross(-direction, up)
    rims = rim_points(geometry)
    rel = rims - geometry.center
    width = np.ptp(rel @ right)
    height = np.ptp(rel @ up)
    aspect = size[0] / size[1]
    scale = margin * max(0.5 * height, 0.5 * width / aspect)
    focus = geometry.center + 0.5 * (np.max(rel @ right) + np.min(rel @ right)) * right \
        + 0.5 * (np.max(rel @ up) + np.min(rel @ up)) * up
    distance = 10.0 * max(geometry.diameter, geometry.length)
    plotter.enable_parallel_projection()
    plotter.camera_position = [tuple(focus + distance * direction), tuple(focus), tuple(up)]
    plotter.camera.parallel_scale = scale
    plotter.camera.clipping_range = (0.01 * distance, 3.0 * distance)
    return 0.5 * size[1] / scale


def scale_bar_length(diameter: float) -> float:
    """A round scale-bar length [m]: the largest of 1-2-5 x 10^k mm not over 0.3 D."""
    target_mm = 0.3 * diameter * 1e3
    fitting = [mm for mm in _SCALE_BAR_MM if mm <= target_mm]
    return (fitting[-1] if fitting else _SCALE_BAR_MM[0]) * 1e-3


def add_scale_bar(plotter, pixels_per_m: float, length_m: float, size: tuple[int, int]) -> None:
    """A horizontal 2-D bar of ``length_m`` [m] at the lower left, labelled in mm."""
    pv = pyvista_offscreen()
    import vtk

    length_px = length_m * pixels_per_m
    x0 = int(0.04 * size[0]) + 4
    x1 = x0 + length_px
    y = int(0.06 * size[1])
    tick = max(3, int(0.01 * size[1]))
    pts = np.array([[x0, y, 0], [x1, y, 0], [x0, y - tick, 0], [x0, y + tick, 0],
                    [x1, y - tick, 0], [x1, y + tick, 0]], dtype=float)
    poly = pv.PolyData(pts, lines=np.array([2, 0, 1, 2, 2, 3, 2, 4, 5]))
    mapper = vtk.vtkPolyDataMapper2D()
    mapper.SetInputData(poly)
    actor = vtk.vtkActor2D()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(style.rgb_float(style.TEXT_RGB))
    actor.GetProperty().SetLineWidth(max(2.0, size[1] / 300))
    plotter.add_actor(actor, name="scale_bar", reset_camera=False, render=False)
    mm = length_m * 1e3
    label = f"{mm:g} mm"
    fs = font_size(size)
    plotter.add_text(label, position=(int(x0), y + tick + 4), font_size=fs,
                     color=style.rgb_float(style.TEXT_RGB), name="scale_label", render=False)


def run_title(result: dict) -> str:
    """One-line title of a run, e.g. "uniaxial GCM-A1 coarse, peak 152.3 MPa"."""
    parts = [str(result.get(k)) for k in ("test", "params", "assembly") if result.get(k)]
    title = " ".join(parts)
    lab = LAB_TESTS[result["test"]]
    value = result.get(lab.strength_key)
    if isinstance(value, (int, float)) and np.isfinite(value):
        title += f", {lab.strength_label} {value:.1f} MPa"
    confinement = result.get("confinement_MPa")
    if lab.membrane and isinstance(confinement, (int, float)):
        title += f", sigma_3 {confinement:g} MPa"
    return title


def cut_mask(cracks: Cracks, geometry: Geometry) -> np.ndarray:
    """(K,) bool: cracks on the kept (``CUT_NORMAL``) side of the cut plane through the centre."""
    return (cracks.position - geometry.center) @ CUT_NORMAL >= 0.0
