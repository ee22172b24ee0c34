"""Crack analytics: what the crack log says about how a specimen failed (issue 16).

NumPy and SciPy only, no Taichi, no renderer: the engine may call it at the end of a run, the
renderer draws from it. See ``docs/failure.md``.

- ``analyse_run(run_dir, friction_angle=None, details=False, **options) -> dict``
- ``crack_analytics(cracks, history, geometry, n_bonds, n_points, test=..., ...) -> dict``
  with sections peak, bonds, thresholds, energy, orientation, events, macro_fractures.
- the pieces: ``bond_accounting``, ``stress_thresholds``, ``crack_initiation``, ``crack_damage``,
  ``energy_budget``, ``fabric_tensor``, ``crack_density_tensor``, ``orientation_statistics``,
  ``cluster_events``, ``event_catalogue``, ``b_value``, ``fit_size_distribution``, ``fit_plane``,
  ``detect_planes``, ``macro_fractures``. The run directory is read by ``taichi_gcm.rundir.reader``.
"""
from taichi_gcm.analysis.bonds import bond_accounting, bond_centres, regions
from taichi_gcm.analysis.events import b_value, b_value_of_sizes, cluster_events, event_catalogue, event_table, fit_size_distribution
from taichi_gcm.analysis.orientation import angle_histogram, crack_density_tensor, fabric_tensor, orientation_statistics, principal
from taichi_gcm.analysis.planes import detect_planes, fit_plane, macro_fractures, plane_angles
from taichi_gcm.analysis.report import DEFAULTS, analyse_run, compact, crack_analytics, fully_cracked_centres
from taichi_gcm.analysis.shape import LOAD_AXIS, Shape, shape_of
from taichi_gcm.analysis.thresholds import crack_damage, crack_initiation, energy_budget, stress_thresholds

__all__ = [
    "DEFAULTS", "LOAD_AXIS", "Shape", "analyse_run", "angle_histogram", "b_value", "b_value_of_sizes",
    "bond_accounting", "bond_centres", "cluster_events", "compact", "crack_analytics", "crack_damage",
    "crack_density_tensor", "crack_initiation", "detect_planes", "energy_budget", "event_catalogue", "event_table",
    "fabric_tensor", "fit_plane", "fit_size_distribution", "fully_cracked_centres",
    "macro_fractures", "orientation_statistics", "plane_angles", "principal", "regions",
    "shape_of", "stress_thresholds",
]
