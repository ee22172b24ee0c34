"""Plots of the failure process (issue 16), matplotlib Agg, from ``taichi_gcm.analysis``:

- ``plot_failure_curves``: stress against axial strain with sigma_ci, sigma_cd and the peak
  marked; beneath, the crack rate (cracked points per 100 steps) and the energy budget (platen
  work, elastic, dissipated), on the same strain axis.
- ``plot_damage_slices``: the fraction of cracked bond points per cell of three mid-plane slabs
  (x-z, y-z, x-y) at the peak and at the end.
- ``plot_rose``: rose diagrams of the crack normals: their angle to the loading axis (beside
  the isotropic expectation) and their azimuth about it.
- ``plot_magnitude_frequency``: N(>= M) of the events' size magnitudes with the fitted
  Gutenberg-Richter line of slope -b.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from taichi_gcm.analysis import bond_centres, energy_budget, shape_of

from .plots import STRAIN_UNIT, _figure, _save
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.rundir.reader import read_cracks, read_history, read_particles, read_result

DAMAGE_CMAP = "inferno_r"


def plot_failure_curves(history: dict, report: dict, out_png, title: str = "", radius: float = 0.0) -> Path:
    """Stress-strain with sigma_ci / sigma_cd / peak, crack rate, and energy against axial
    strain (10^-3). ``report``: ``analysis.crack_analytics`` of the run; ``radius`` [m] of the
    platen section whose confinement load is not the deviator's work. Returns the PNG."""
    fig = _figure((6.4, 8.0))
    ax, rate_ax, en_ax = fig.subplots(3, 1, sharex=True, height_ratios=(1.3, 1, 1))
    x = history["axial_strain"] / STRAIN_UNIT
    q = history["axial_stress_MPa"] - history["confinement_MPa"]
    th = report["thresholds"]
    ax.plot(x, q, color="#202020", lw=1.6, label="deviator")
    ax.plot(history["volumetric_strain"] / STRAIN_UNIT, q, color="#8a3fb0", lw=1.2, label="vs volumetric strain")
    for key, label, color in (("sigma_ci", r"$\sigma_{ci}$", "#2a9d4a"), ("sigma_cd", r"$\sigma_{cd}$", "#d07a10")):
        value = th.get(f"{key}_MPa")
        if value is not None:
            ax.axhline(value, color=color, lw=1.0, ls="--",
                       label=f"{label} {value:.0f} MPa ({th[f'{key}_over_peak']:.2f} $q_u$)")
    ax.axhline(th["q_peak_MPa"], color="0.5", lw=0.8, ls=":", label=f"$q_u$ {th['q_peak_MPa']:.0f} MPa")
    ax.set_ylabel("deviator (MPa)")
    ax.legend(fontsize=7, loc="lower right")
    steps = history["step"]
    n = history["cracks_tension"] + history["cracks_shear"]
    rate = np.diff(n) / np.maximum(np.diff(steps), 1) * 100.0
    rate_ax.step(x[1:], rate, where="pre", color="#c02020", lw=1.2)
    rate_ax.set_ylabel("cracks / 100 steps")
    net = history["load_N"] - history["confinement_MPa"] * 1e6 * np.pi * radius ** 2
    e = energy_budget(net, history["platen_disp_m"], report["peak"]["record"])
    for key, label, color in (("work_J", "platen work", "#202020"), ("elastic_J", "elastic (F$^2$/2k)", "#2a6fd0"),
                              ("dissipated_J", "dissipated", "#c02020")):
        en_ax.plot(x, e[key], color=color, lw=1.3, label=label)
    en_ax.set_ylabel("energy (J)")
    en_ax.set_xlabel("strain (10$^{-3}$, compression positive)")
    en_ax.legend(fontsize=7, loc="upper left")
    peak = report["peak"]["record"]
    ax.set_xlim(min(0.0, float(np.min(history["volumetric_strain"][: peak + 1])) / STRAIN_UNIT) - 0.2,
                float(np.max(x)) * 1.05 + 0.05)
    for a in (ax, rate_ax, en_ax):
        a.axvline(history["axial_strain"][report["peak"]["record"]] / STRAIN_UNIT, color="0.7", lw=0.8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, out_png)


def damage_slices(centres: np.ndarray, n_points: int, crack_bond: np.ndarray, shape, cell: float,
                  half_width: float) -> list[dict]:
    """Fraction of cracked bond points per square cell of side ``cell`` [m] in the three slabs
    |x - x_c| < half_width (y-z), |y - y_c| < ... (x-z), |z - z_c| < ... (x-y) through the
    specimen centre; a cell with no bond is NaN. Each entry: name, axes, fraction (ny, nx),
    extent [m]. Bonds sit at ``centres`` (M, 3) with ``n_points`` points; ``crack_bond`` (K,)."""
    cracked = np.bincount(crack_bond, minlength=len(centres)).astype(float)
    rel = centres - shape.centre
    span = max(shape.radius, 0.5 * shape.length)
    edges = np.arange(-span, span + cell, cell)
    out = []
    for name, normal_axis, (a, b) in (("x-z (y = 0)", 1, (0, 2)), ("y-z (x = 0)", 0, (1, 2)),
                                     ("x-y (mid-height)", 2, (0, 1))):
        sel = np.abs(rel[:, normal_axis]) < half_width
        total = np.histogram2d(rel[sel, b], rel[sel, a], bins=(edges, edges))[0] * n_points
        hit = np.histogram2d(rel[sel, b], rel[sel, a], bins=(edges, edges), weights=cracked[sel])[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            frac = np.where(total > 0, hit / total, np.nan)
        out.append(dict(name=name, axes="xyz"[a] + "xyz"[b], fraction=frac,
                        extent=(edges[0], edges[-1], edges[0], edges[-1])))
    return out


def plot_damage_slices(run_dir, out_png, report: dict | None = None, title: str = "") -> Path:
    """Damage (cracked fraction of bond points) on the three mid-plane slabs, at the peak (top
    row) and at the end (bottom row); cells about one particle diameter, slabs two thick."""
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    cracks, particles = read_cracks(run_dir), read_particles(run_dir)
    shape = shape_of(result["geometry"])
    centres = bond_centres(particles["x_initial"], particles["r"], particles["bonds"])
    r_mean = float(np.mean(particles["r"]))
    points = int(result.get("points_per_bond", 1))
    peak_step = report["peak"]["step"] if report else int(cracks.step.max(initial=0))
    fig = _figure((9.6, 6.6))
    axes = fig.subplots(2, 3)
    image = None
    for row, (label, keep) in enumerate((("peak", cracks.step <= peak_step), ("end", np.ones(len(cracks), bool)))):
        for ax, sl in zip(axes[row], damage_slices(centres, points, cracks.bond[keep], shape, 2 * r_mean, 2 * r_mean)):
            image = ax.imshow(sl["fraction"], origin="lower", extent=[e * 1e3 for e in sl["extent"]],
                              cmap=DAMAGE_CMAP, vmin=0.0, vmax=1.0, interpolation="nearest")
            ax.set_title(f"{label}: {sl['name']}", fontsize=8)
            ax.set_xlabel(f"{sl['axes'][0]} (mm)", fontsize=7)
            ax.set_ylabel(f"{sl['axes'][1]} (mm)", fontsize=7)
            ax.tick_params(labelsize=6)
    fig.colorbar(image, ax=axes, shrink=0.8, label="cracked fraction of bond points")
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, out_png)


def plot_rose(report: dict, out_png, title: str = "", which: str = "final") -> Path:
    """Rose diagrams of the crack normals (``report["orientation"][which]``): counts per 10 deg
    of the angle to the loading axis (isotropic expectation dashed), and of the azimuth of the
    normals' component normal to the axis (axial data, both directions)."""
    o = report["orientation"][which]
    fig = _figure((8.0, 4.2))
    ax1 = fig.add_subplot(1, 2, 1, projection="polar")
    ax2 = fig.add_subplot(1, 2, 2, projection="polar")
    h = o.get("angle_to_axis")
    if h:
        edges = np.radians(np.asarray(h["edges_deg"]))
        ax1.bar(edges[:-1], h["counts"], width=np.diff(edges), align="edge", color="#c03030", alpha=0.8,
                edgecolor="white")
        ax1.step(np.append(edges[:-1], edges[-1]), np.append(h["isotropic"], h["isotropic"][-1]), where="post",
                 color="0.3", ls="--", lw=1.0)
        ax1.set_thetalim(0, np.pi / 2)
        ax1.set_theta_zero_location("N")
        ax1.set_theta_direction(-1)
    ax1.set_title("normal's angle to the loading axis\n(0 = along it; dashed: isotropic)", fontsize=8)
    az = np.asarray(o.get("azimuth_counts", []))
    if az.size:
        edges = np.radians(np.arange(0, 361, 360 / az.size))
        ax2.bar(edges[:-1], az, width=np.diff(edges), align="edge", color="#3060c0", alpha=0.8, edgecolor="white")
    ax2.set_title("azimuth of the normals about the axis", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, out_png)


def plot_magnitude_frequency(report: dict, out_png, title: str = "") -> Path:
    """N(>= M) of the event magnitudes M = log10(size), with the Gutenberg-Richter fit
    log10 N = a - b M drawn from the completeness magnitude (``report["events"]``, details)."""
    ev = report["events"]
    sizes = np.sort(np.asarray(ev["table"]["size"]))
    fig = _figure()
    ax = fig.add_subplot()
    if sizes.size:
        m = np.log10(np.unique(sizes))
        n_ge = sizes.size - np.searchsorted(sizes, np.unique(sizes), side="left")
        ax.semilogy(m, n_ge, "o", ms=3, color="#202020", label=f"{sizes.size} events")
        gr = ev["gutenberg_richter"]
        if gr.get("b") is not None:
            m_fit = np.linspace(np.log10(gr["s_min"]), m.max(), 20)
            n_fit = gr["n"] * ((10 ** m_fit - 0.5) / (gr["s_min"] - 0.5)) ** -gr["b"]
            ax.semilogy(m_fit, n_fit, color="#c02020", lw=1.5,
                        label=f"b = {gr['b']:.2f} $\\pm$ {gr['sigma']:.2f} (size >= {gr['s_min']}, n = {gr['n']})")
    ax.set_xlabel("magnitude M = log$_{10}$(cracks in the event)")
    ax.set_ylabel("events with magnitude >= M")
    ax.legend(fontsize=8)
    ax.set_title(title or "magnitude-frequency of crack events", fontsize=10)
    return _save(fig, out_png)


def plot_failure(run_dir, out_dir, report: dict) -> list[Path]:
    """failure_curves.png, failure_damage.png, failure_rose.png, failure_mf.png of a run into
    ``out_dir``; ``report``: its ``analyse_run(..., details=True)``."""
    from taichi_gcm.render.views import run_title

    out_dir = Path(out_dir)
    result, history = read_result(run_dir, LAB_TESTS, geometry=True), read_history(run_dir)
    title = run_title(result)
    radius = shape_of(result["geometry"]).radius
    return [plot_failure_curves(history, report, out_dir / "failure_curves.png", title, radius),
            plot_damage_slices(run_dir, out_dir / "failure_damage.png", report, title),
            plot_rose(report, out_dir / "failure_rose.png", title),
            plot_magnitude_frequency(report, out_dir / "failure_mf.png", title)]
