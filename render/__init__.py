"""Rendering of taichi-gcm runs: crack maps, plots, animations and ParaView files.

A separate layer on top of the engine: it only reads what a run wrote to its run
directory (``result.json``, ``history.csv``, ``cracks.csv``, ``particles.npz``,
``snapshots/``) and the engine never imports it. Everything renders off-screen
(pyvista with VTK's EGL window, matplotlib's Agg canvas). pyvista and matplotlib are
imported inside the functions that need them, so ``import taichi_gcm.render`` is fast.

Public API (see ``docs/render.md``):

- ``render_crack_map(run_dir, out_png, view="iso", size=(1200, 900), cut=False)``
- ``render_crack_views(run_dir, out_dir=None, views=VIEWS, size=(1200, 900))``
- ``plot_run(run_dir, out_dir=None)``, ``plot_stress_strain``, ``plot_crack_counts``,
  ``plot_load_displacement``, ``plot_envelope(points, fit, out_png, paper=None, rock=None)``,
  ``fit_mohr_coulomb``, ``envelope_points``
- ``animate_cracks(run_dir, out_path=None, frames=30, view="iso", size=(1200, 600), fps=8)``
- ``write_vtk(run_dir, out_dir=None)``
- ``render_failure(run_dir, out_dir=None, friction_angle=None)`` (all failure pictures and
  failure.json), ``render_crack_steps``, ``render_fracture_planes``, ``render_failure_panel``;
  plots in ``render.failure_plots`` (docs/failure.md)
- errors: ``RenderInputError`` and its subclasses, the run directory's ``RunDirNotFoundError``,
  ``RunFileNotFoundError``, ``RunFileError`` (from ``taichi_gcm.errors``); colours: ``TENSION_RGB``, ``SHEAR_RGB``.
"""

from .animate import animate_cracks
from .crack_map import render_crack_map, render_crack_views
from .errors import (
    RenderArgumentError, RenderDependencyError, RenderInputError, RunDirNotFoundError, RunFileError,
    RunFileNotFoundError,
)
from .failure import render_crack_steps, render_failure, render_failure_panel, render_fracture_planes
from .plots import (
    envelope_points, fit_mohr_coulomb, plot_crack_counts, plot_envelope, plot_load_displacement, plot_run,
    plot_stress_strain,
)
from taichi_gcm.render.views import VIEWS
from .style import SHEAR_RGB, TENSION_RGB
from .vtk_out import write_vtk

__all__ = [
    "VIEWS", "SHEAR_RGB", "TENSION_RGB",
    "render_crack_map", "render_crack_views", "animate_cracks", "write_vtk",
    "plot_run", "plot_stress_strain", "plot_crack_counts", "plot_load_displacement", "plot_envelope",
    "fit_mohr_coulomb", "envelope_points",
    "render_failure", "render_crack_steps", "render_fracture_planes", "render_failure_panel",
    "RenderInputError", "RunDirNotFoundError", "RunFileNotFoundError", "RunFileError",
    "RenderArgumentError", "RenderDependencyError",
]
