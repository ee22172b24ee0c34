"""Crack-growth animation: GIF (or MP4 when ``imageio-ffmpeg`` is installed).

Each frame shows the cracks logged up to that frame's step (``cracks.csv`` is sorted
by step, so "cumulative up to step s" is a prefix of the log) on the crack-map scene of
``render.views``, next to a side panel with the stress-strain curve (load-displacement
for a Brazilian test) and the current point marked. A thin bar along the bottom edge
shows progress through the test.

Speed: the disc polygons of all cracks are built once (one vectorised call per mode);
a frame takes a prefix slice of those arrays, and the matplotlib panel only moves its
marker, so a frame costs one VTK render and one Agg draw.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from taichi_gcm.labtests import LAB_TESTS

from . import style, views
from .errors import RenderArgumentError, RenderDependencyError
from .meshes import disc_polygons
from .plots import STRAIN_UNIT
from taichi_gcm.rundir.formats import CRACK_MODES
from taichi_gcm.rundir.reader import Cracks, geometry_of, read_cracks, read_history, read_result, require_run_dir


def frame_steps(history_steps: np.ndarray, frames: int) -> np.ndarray:
    """(frames,) int steps evenly spaced from the first to the last history step."""
    return np.rint(np.linspace(history_steps[0], history_steps[-1], frames)).astype(np.int64)


class _GrowingDiscs:
    """Disc polygons of one mode built once; ``prefix(k)`` is the mesh of the first k."""

    def __init__(self, cracks: Cracks, sides: int = style.DISC_SIDES):
        self.sides = sides
        self.steps = cracks.step
        self.points, self.faces = disc_polygons(cracks.position, cracks.unit_normal, cracks.disc_radius, sides)

    def count_at(self, step: int) -> int:
        return int(np.searchsorted(self.steps, step, side="right"))

    def prefix(self, k: int):
        pv = views.pyvista_offscreen()
        return pv.PolyData(self.points[: k * self.sides], self.faces[: k * (self.sides + 1)])


class _CurvePanel:
    """A matplotlib side panel of (w, h) px with the run's curve and a movable marker."""

    def __init__(self, history: dict, brazilian: bool, size: tuple[int, int], title: str = ""):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100, layout="constrained")
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.fig.add_subplot()
        self.steps = history["step"]
        if brazilian:
            self.x, self.y = history["platen_disp_m"] * 1e3, history["load_N"] * 1e-3
            ax.set_xlabel("platen displacement (mm)")
            ax.set_ylabel("load (kN)")
        else:
            self.x, self.y = history["axial_strain"] / STRAIN_UNIT, history["axial_stress_MPa"]
            ax.plot(history["lateral_strain"] / STRAIN_UNIT, self.y, color="#2a9d4a", lw=1.0,
                    label="lateral")
            ax.plot(history["volumetric_strain"] / STRAIN_UNIT, self.y, color="#8a3fb0", lw=1.0,
                    label="volumetric")
            ax.set_xlabel("strain (10$^{-3}$)")
            ax.set_ylabel("axial stress (MPa)")
        ax.plot(self.x, self.y, color="#202020", lw=1.4, label="axial" if not brazilian else None)
        if not brazilian:
            ax.legend(loc="lower right", fontsize=7)
        if title:
            ax.set_title(title, fontsize=8)
        (self.marker,) = ax.plot([self.x[0]], [self.y[0]], "o", ms=8, mec="black", zorder=5,
                                 color=style.rgb_float(style.TENSION_RGB), animated=True)
        self.ax = ax
        with warnings.catch_warnings():  # tiny panels: constrained layout gives up, harmlessly
            warnings.filterwarnings("ignore", message="constrained_layout not applied")
            self.canvas.draw()  # everything but the (animated) marker, once
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def image(self, step: int) -> np.ndarray:
        """The panel as an (h, w, 3) uint8 image with the marker at ``step``."""
        self.marker.set_data([np.interp(step, self.steps, self.x)], [np.interp(step, self.steps, self.y)])
        self.canvas.restore_region(self.background)
        self.ax.draw_artist(self.marker)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def _writer_kwargs(out_path: Path, fps: float) -> dict:
    suffix = out_path.suffix.lower()
    if suffix == ".gif":
        return {"duration": int(round(1000.0 / fps)), "loop": 0}
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise RenderDependencyError(
                f"{out_path}: MP4 needs the optional package imageio-ffmpeg; write a .gif instead") from None
        return {"fps": fps, "macro_block_size": 1}
    raise RenderArgumentError(f"{out_path}: animation must be .gif or .mp4")


def mp4_available() -> bool:
    """Whether ``imageio-ffmpeg`` is importable (MP4 output possible)."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def animate_cracks(run_dir: str | Path, out_path: str | Path | None = None, frames: int = 30,
                   view: str = "iso", size: tuple[int, int] = (1200, 600), fps: float = 8.0,
                   cut: bool = False) -> Path:
    """Write the crack-growth animation of one run.

    run_dir: a run directory (needs result.json, history.csv, cracks.csv).
    out_path: ``.gif`` (default ``RUN_DIR/crack_growth.gif``) or ``.mp4`` (needs
    imageio-ffmpeg, else ``RenderDependencyError``).
    frames: number of frames (>= 2), at steps evenly spaced over the history.
    view: crack-map view (``render.views.VIEWS``); size: whole frame (width, height) px,
    about 60 % of the width for the 3-D view and the rest for the curve panel.
    fps: frames per second. cut: remove the y < 0 half (as ``view="cut"``).
    Returns the written path.
    """
    run_dir = require_run_dir(run_dir)
    out_path = Path(out_path) if out_path is not None else run_dir / "crack_growth.gif"
    size = views.check_size(size)
    if not isinstance(frames, (int, np.integer)) or frames < 2:
        raise RenderArgumentError(f"frames must be an integer >= 2, got {frames!r}")
    if not fps > 0:
        raise RenderArgumentError(f"fps must be positive, got {fps!r}")
    if view not in views.VIEWS:
        raise RenderArgumentError(f"unknown view {view!r}; choose from {', '.join(views.VIEWS)}")
    writer_kwargs = _writer_kwargs(out_path, fps)
    cut = cut or view == "cut"

    result = read_result(run_dir, LAB_TESTS, geometry=True)
    geometry = geometry_of(result, run_dir / "result.json")
    history = read_history(run_dir)
    cracks = read_cracks(run_dir)
    if cut:
        cracks = cracks.select(views.cut_mask(cracks, geometry))
    growing = {m: _GrowingDiscs(cracks.select(cracks.mode == i)) for i, m in enumerate(CRACK_MODES)}

    view_size = (max(16, int(round(0.6 * size[0]))), size[1])
    panel = _CurvePanel(history, LAB_TESTS[result["test"]].plot == "load_displacement",
                        (size[0] - view_size[0], size[1]),
                        title=views.run_title(result))
    steps = frame_steps(history["step"], frames)

    images = []
    plotter = views.new_plotter(view_size)
    try:
        views.add_outline(plotter, geometry, cut=cut)
        ppm = views.set_view(plotter, geometry, view, view_size)
        views.add_scale_bar(plotter, ppm, views.scale_bar_length(geometry.diameter), view_size)
        for i, step in enumerate(steps):
            counts = {m: g.count_at(step) for m, g in growing.items()}
            for mode, k in counts.items():
                if k:
                    plotter.add_mesh(growing[mode].prefix(k), color=style.rgb_float(style.MODE_RGB[mode]),
                                     lighting=False, name=f"cracks_{mode}", reset_camera=False, render=False)
            views.add_legend(plotter, cracks, view_size, title=f"step {step}", counts=counts)
            plotter.render()
            frame = np.hstack([plotter.screenshot(return_img=True)[..., :3], panel.image(step)])
            bar = max(2, size[1] // 150)
            frame[-bar:, : int(round((i + 1) / frames * frame.shape[1]))] = style.TEXT_RGB
            images.append(frame)
    finally:
        plotter.close()

    import imageio.v3 as iio

    out_path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out_path, np.stack(images), **writer_kwargs)
    return out_path
