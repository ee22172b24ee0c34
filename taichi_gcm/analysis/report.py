"""One call that measures the failure process of a run: ``crack_analytics`` on arrays,
``analyse_run`` on a run directory. Each section comes from its module (bonds,
thresholds, orientation, events, planes); the default linking lengths are in particle radii.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from taichi_gcm.labtests import lab_test
from taichi_gcm.rundir.reader import read_run

from taichi_gcm.analysis import bonds as B
from taichi_gcm.analysis.events import event_catalogue, fit_size_distribution
from taichi_gcm.analysis.orientation import orientation_statistics
from taichi_gcm.analysis.planes import macro_fractures
from taichi_gcm.analysis.shape import LOAD_AXIS, Shape, shape_of
from taichi_gcm.analysis.thresholds import energy_budget, stress_thresholds

CRACK_FIELDS = ("bond", "point", "mode", "step", "position", "normal", "rb")
DEFAULTS = dict(ci_fraction=0.01, event_radii=2.0, event_steps=10, plane_link_radii=2.0,
                plane_tol_radii=1.5, plane_min_size=20, plane_min_fraction=0.02, surface_radii=2.0,
                min_events=30)
"""Default options: sigma_ci's count fraction; events linked within event_radii particle
radii and event_steps steps (a signal crosses about one contact per step in the mass-scaled
quasi-static scheme, so a cascade over a few particles takes a few steps); planes linked at plane_link_radii radii, inliers
within plane_tol_radii radii, at least max(plane_min_size, plane_min_fraction x fully cracked
bonds) each; the surface layer surface_radii radii deep; b-value fits on >= min_events."""


def _arrays(cracks) -> dict:
    """The crack log as a dict of arrays, from a dict (``rundir.writer.crack_log``) or an object
    with those attributes (``taichi_gcm.rundir.reader.Cracks``, read from cracks.csv)."""
    get = cracks.get if isinstance(cracks, dict) else (lambda k: getattr(cracks, k))
    return {k: np.asarray(get(k)) for k in CRACK_FIELDS}


def _select(c: dict, mask: np.ndarray) -> dict:
    return {k: v[mask] for k, v in c.items()}


def fully_cracked_centres(c: dict, n_points: int, after: int | None = None) -> np.ndarray:
    """(F, 3) [m] mean crack position of each bond with all ``n_points`` points in the log ``c``
    (with ``after``: only those whose last point cracked after that step)."""
    if len(c["bond"]) == 0:
        return np.zeros((0, 3))
    _, inverse, counts = np.unique(c["bond"], return_inverse=True, return_counts=True)
    sums = np.stack([np.bincount(inverse, c["position"][:, i]) for i in range(3)], axis=1)
    last = np.zeros(counts.size, np.int64)
    np.maximum.at(last, inverse, c["step"])
    full = (counts >= n_points) & (last > after if after is not None else True)
    return sums[full] / counts[full, None]


def _fractures(c: dict, n_points: int, peak_step: int, shape: Shape, r_mean: float, opt: dict,
               friction_angle: float | None) -> dict:
    """``planes.macro_fractures`` of every fully cracked bond (final) and of those completed
    after the peak (post_peak: where the specimen broke once it had passed its strength)."""
    out = {}
    for name, after in (("final", None), ("post_peak", peak_step)):
        pts = fully_cracked_centres(c, n_points, after)
        min_size = max(opt["plane_min_size"], int(opt["plane_min_fraction"] * len(pts)))
        out[name] = macro_fractures(pts, shape, LOAD_AXIS, opt["plane_link_radii"] * r_mean,
                                    opt["plane_tol_radii"] * r_mean, min_size, friction_angle)
        out[name]["bond_centres"] = pts
    return out


def _bonds(c, n_bonds, n_points, centres, shape, depth):
    return B.bond_accounting(c["bond"], c["point"], n_bonds, n_points, centres, shape, depth)


def _energy(history: dict, shape: Shape, confinement: np.ndarray, peak: int) -> dict:
    """Energy budget of the platen (``thresholds.energy_budget``) at the peak and the end [J]."""
    net = history["load_N"] - confinement * 1e6 * np.pi * shape.radius ** 2
    e = energy_budget(net, history["platen_disp_m"], peak)
    pick = (lambda a, i: float(a[i]))
    return dict(stiffness_N_per_m=e["stiffness_N_per_m"],
                **{f"{k}_{w}": pick(e[k], i) for k in ("work_J", "elastic_J", "dissipated_J")
                   for w, i in (("peak", peak), ("final", -1))})


def crack_analytics(cracks, history: dict, geometry, n_bonds: int, n_points: int, test: str = "uniaxial",
                    friction_angle: float | None = None, bond_centres: np.ndarray | None = None,
                    particle_radius: float | None = None, details: bool = False, **options) -> dict:
    """The failure process of one run, as a plain dict of sections.

    cracks: the crack log (``rundir.writer.crack_log`` dict or ``rundir.reader.Cracks``);
    history: ``history.csv`` columns, (S,) arrays; geometry: result.json's ``geometry`` (or a
    ``Shape``); n_bonds M, n_points P per bond; test: its kind (the peak is the maximum of its
    ``LabTest.curve``); friction_angle: phi [deg] for the Mohr-Coulomb plane angle;
    bond_centres (M, 3) [m] for the region counts; particle_radius: mean particle radius [m]
    (default: the mean bond radius) that scales the linking lengths; options: ``DEFAULTS``.
    Sections: peak, bonds (at the peak and the end), thresholds, energy, orientation (peak,
    end), events, macro_fractures. ``details`` keeps the per-event table, the fully cracked bonds'
    centres and each plane's member indices into them (arrays, for pictures); otherwise the
    result is small and JSON-ready.
    """
    t0 = time.perf_counter()
    opt = {**DEFAULTS, **options}
    c = _arrays(cracks)
    shape = geometry if isinstance(geometry, Shape) else shape_of(geometry)
    r_mean = float(particle_radius) if particle_radius else float(np.mean(c["rb"])) if len(c["rb"]) else 1e-3
    steps = np.asarray(history["step"])
    peak = int(np.argmax(history[lab_test(test).curve]))
    peak_step = int(steps[peak])
    at_peak = c["step"] <= peak_step
    q = history["axial_stress_MPa"] - history["confinement_MPa"]
    record = float(np.median(np.diff(steps))) if steps.size > 1 else 1.0
    disc = c["rb"] * np.sqrt(1.0 / n_points)
    depth = opt["surface_radii"] * r_mean
    out = dict(
        peak=dict(record=peak, step=peak_step, cracks=int(at_peak.sum()), cracks_final=int(len(c["step"])),
                  axial_strain=float(history["axial_strain"][peak])),
        bonds=dict(peak=_bonds(_select(c, at_peak), n_bonds, n_points, bond_centres, shape, depth),
                   final=_bonds(c, n_bonds, n_points, bond_centres, shape, depth)),
        thresholds=stress_thresholds(q, history["volumetric_strain"], history["lateral_strain"],
                              history["cracks_tension"] + history["cracks_shear"], peak, opt["ci_fraction"]),
        energy=_energy(history, shape, history["confinement_MPa"], peak),
        orientation=dict(peak=orientation_statistics(c["normal"][at_peak], disc[at_peak], shape.volume, LOAD_AXIS,
                                          c["mode"][at_peak]),
                         final=orientation_statistics(c["normal"], disc, shape.volume, LOAD_AXIS, c["mode"])),
        events=event_catalogue(c["position"], c["step"], np.pi * disc ** 2, opt["event_radii"] * r_mean,
                      opt["event_steps"], opt["min_events"]),
        macro_fractures=_fractures(c, n_points, peak_step, shape, r_mean, opt, friction_angle),
        settings=dict(opt, particle_radius_m=r_mean, record_interval=record, loading_axis=LOAD_AXIS),
    )
    ev = out["events"]
    pre = ev["table"]["first_step"] <= peak_step
    ev["gutenberg_richter_pre_peak"] = ev["gutenberg_richter"] if pre.all() else \
        fit_size_distribution(ev["table"]["size"][pre], opt["min_events"])
    out["analysis_s"] = time.perf_counter() - t0
    return out if details else compact(out)


def compact(report: dict) -> dict:
    """``report`` without its large arrays (the event table, plane members), NumPy values as
    plain lists and floats, NaN and Inf as None: small and strict-JSON-ready."""
    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items() if k not in ("table", "members", "bond_centres")}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, np.ndarray):
            return clean(v.tolist())
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not np.isfinite(v):
            return None
        return v
    return clean(report)


def analyse_run(run_dir: str | Path, friction_angle: float | None = None, details: bool = False,
                **options) -> dict:
    """``crack_analytics`` of a finished run directory (result.json, history.csv, cracks.csv,
    particles.npz): bond centres and the mean particle radius from particles.npz."""
    run = read_run(run_dir)
    res, p = run["result"], run["particles"]
    centres = B.bond_centres(p["x_initial"], p["r"], p["bonds"])
    return crack_analytics(run["cracks"], run["history"], res["geometry"], int(p["bonds"].shape[0]),
                           int(res.get("points_per_bond", 1)), test=res["test"], friction_angle=friction_angle,
                           bond_centres=centres, particle_radius=float(np.mean(p["r"])), details=details,
                           **options)
