"""Matplotlib plots of a run's history and of the strength envelope over runs.

All figures are drawn with matplotlib's Agg canvas directly (``Figure`` +
``FigureCanvasAgg``, never ``pyplot``), so nothing here touches the global backend or
needs a display. Strains are compression positive, as in ``history.csv``; they are
plotted in units of 10^-3.

- ``plot_stress_strain``: axial stress against axial, lateral and volumetric strain.
- ``plot_crack_counts``: cumulative tension / shear / total cracked bond points against
  axial strain (platen displacement for a Brazilian test), with the stress curve faint.
- ``plot_load_displacement``: Brazilian platen force against platen displacement.
- ``plot_envelope``: triaxial peaks (sigma_3, sigma_1) with the Mohr-Coulomb line
  sigma_1 = q + N sigma_3, N = (1 + sin phi) / (1 - sin phi), q = 2 c sqrt(N), and
  optional reference lines (the paper's, the rock's).
- ``plot_run``: the plots that apply to one run directory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from taichi_gcm.labtests import LAB_TESTS

from . import style
from taichi_gcm.errors import RunFileError
from taichi_gcm.rundir.reader import read_history, read_result, require_run_dir

from .errors import RenderArgumentError

STRAIN_UNIT = 1e-3
"""Strain axes are in units of 10^-3."""
_LINE = {"axial": "#202020", "lateral": "#2a9d4a", "volumetric": "#8a3fb0"}


def _figure(size_in=(6.4, 4.8)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size_in, dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, out_png: str | Path) -> Path:
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png)
    return out_png


def _color(name: str):
    return style.rgb_float(style.MODE_RGB[name])


def draw_stress_strain(ax, history: Mapping[str, np.ndarray], title: str = "") -> None:
    """Draw axial stress [MPa] against the three strains (x 10^-3) on matplotlib ``ax``."""
    stress = history["axial_stress_MPa"]
    for key, label in (("axial", "axial strain"), ("lateral", "lateral strain"),
                       ("volumetric", "volumetric strain")):
        ax.plot(history[f"{key}_strain"] / STRAIN_UNIT, stress, color=_LINE[key], label=label, lw=1.6)
    i = int(np.argmax(stress))
    ax.plot(history["axial_strain"][i] / STRAIN_UNIT, stress[i], "o", color=_LINE["axial"], ms=5)
    ax.annotate(f"peak {stress[i]:.1f} MPa", (history["axial_strain"][i] / STRAIN_UNIT, stress[i]),
                textcoords="offset points", xytext=(0, 8), ha="center", fontsize=8)
    ax.axvline(0.0, color="0.7", lw=0.8)
    ax.set_xlabel("strain (10$^{-3}$, compression positive)")
    ax.set_ylabel("axial stress (MPa)")
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)


def plot_stress_strain(history: Mapping[str, np.ndarray], out_png: str | Path, title: str = "") -> Path:
    """Stress-strain curves to ``out_png``.

    history: ``rundir.reader.read_history`` columns, (S,) arrays (strains [-], stress [MPa]).
    Returns the PNG path.
    """
    fig = _figure()
    draw_stress_strain(fig.add_subplot(), history, title)
    return _save(fig, out_png)


def plot_crack_counts(history: Mapping[str, np.ndarray], out_png: str | Path, title: str = "",
                      brazilian: bool = False) -> Path:
    """Cumulative cracked bond points by mode against axial strain (or, with
    ``brazilian``, platen displacement [mm]) to ``out_png``; the stress (or load) curve
    is drawn faint on a second axis. Returns the PNG path."""
    fig = _figure()
    ax = fig.add_subplot()
    if brazilian:
        x, xlabel = history["platen_disp_m"] * 1e3, "platen displacement (mm)"
        y2, y2label = history["load_N"] * 1e-3, "load (kN)"
    else:
        x, xlabel = history["axial_strain"] / STRAIN_UNIT, "axial strain (10$^{-3}$)"
        y2, y2label = history["axial_stress_MPa"], "axial stress (MPa)"
    tension, shear = history["cracks_tension"], history["cracks_shear"]
    ax.plot(x, tension, color=_color("tension"), lw=1.8, label=f"tension ({int(tension[-1])})")
    ax.plot(x, shear, color=_color("shear"), lw=1.8, label=f"shear ({int(shear[-1])})")
    total = tension + shear
    ax.plot(x, total, color="0.15", lw=1.2, ls="--", label=f"total ({int(total[-1])})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("cracked bond points")
    ax.legend(loc="upper left", fontsize=8)
    twin = ax.twinx()
    twin.plot(x, y2, color="0.6", lw=1.0)
    twin.set_ylabel(y2label, color="0.5")
    twin.tick_params(axis="y", colors="0.5")
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, out_png)


def plot_load_displacement(history: Mapping[str, np.ndarray], out_png: str | Path, title: str = "",
                           sigma_t_MPa: float | None = None) -> Path:
    """Brazilian platen force [kN] against platen displacement [mm] to ``out_png``,
    peak marked (labelled with ``sigma_t_MPa`` when given). Returns the PNG path."""
    fig = _figure()
    ax = fig.add_subplot()
    disp, load = history["platen_disp_m"] * 1e3, history["load_N"] * 1e-3
    ax.plot(disp, load, color=_LINE["axial"], lw=1.6)
    i = int(np.argmax(load))
    label = f"peak {load[i]:.2f} kN"
    if sigma_t_MPa is not None and np.isfinite(sigma_t_MPa):
        label += f", $\\sigma_t$ = {sigma_t_MPa:.2f} MPa"
    ax.plot(disp[i], load[i], "o", color=_LINE["axial"], ms=5)
    ax.annotate(label, (disp[i], load[i]), textcoords="offset points", xytext=(0, 8), ha="center",
                fontsize=8)
    ax.set_xlabel("platen displacement (mm)")
    ax.set_ylabel("platen load (kN)")
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, out_png)


def mohr_coulomb(spec) -> tuple[float, float]:
    """A Mohr-Coulomb line as (q [MPa], N [-]) with sigma_1 = q + N sigma_3.

    spec: a 2-sequence ``(q, N)``; a mapping ``{"q": MPa, "N": -}``; or a mapping
    ``{"phi": degrees, "c": MPa}`` (friction angle, cohesion), converted with
    N = (1 + sin phi) / (1 - sin phi), q = 2 c cos phi / (1 - sin phi) = 2 c sqrt(N).
    """
    if isinstance(spec, Mapping):
        if "q" in spec and "N" in spec:
            q, n = float(spec["q"]), float(spec["N"])
        elif "phi" in spec and "c" in spec:
            s = np.sin(np.radians(float(spec["phi"])))
            if not -1.0 < s < 1.0:
                raise RenderArgumentError(f"friction angle must be in (-90, 90) degrees, got {spec['phi']}")
            n = (1.0 + s) / (1.0 - s)
            q = 2.0 * float(spec["c"]) * np.sqrt(n)
        else:
            raise RenderArgumentError(f"Mohr-Coulomb line needs keys q, N or phi, c; got {sorted(spec)}")
    else:
        try:
            q, n = (float(v) for v in spec)
        except (TypeError, ValueError):
            raise RenderArgumentError(
                f"Mohr-Coulomb line must be (q, N) or a mapping, got {spec!r}") from None
    return q, n


def friction_cohesion(q: float, n: float) -> tuple[float, float]:
    """(phi [deg], c [MPa]) of the line sigma_1 = q + N sigma_3 (N > 0)."""
    from taichi_gcm.labtests.measure import friction_cohesion as phi_c
    return phi_c(q, n)


def fit_mohr_coulomb(points) -> tuple[float, float]:
    """Least-squares (q [MPa], N [-]) of sigma_1 = q + N sigma_3 through ``points``
    (n, 2) = (sigma_3, sigma_1) [MPa] (``taichi_gcm.labtests.measure.mohr_coulomb``); needs two
    distinct sigma_3 and a positive slope."""
    from taichi_gcm.errors import GcmError
    from taichi_gcm.labtests.measure import mohr_coulomb as fit
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    try:
        line = fit(pts[:, 0], pts[:, 1])
    except GcmError as e:
        raise RenderArgumentError(str(e)) from None
    return line["q"], line["N"]


def envelope_points(run_dirs: Sequence[str | Path]) -> np.ndarray:
    """(n, 2) array of (confinement_MPa, peak_MPa) from the result.json of each
    uniaxial/triaxial run in ``run_dirs`` (sorted by confinement)."""
    pts = []
    for run_dir in run_dirs:
        result = read_result(run_dir, LAB_TESTS, geometry=True)
        if not LAB_TESTS[result["test"]].envelope:
            continue
        try:
            pts.append((float(result.get("confinement_MPa") or 0.0), float(result["peak_MPa"])))
        except (KeyError, TypeError, ValueError):
            raise RunFileError(f"{Path(run_dir) / 'result.json'}: needs numeric peak_MPa") from None
    return np.array(sorted(pts), dtype=float).reshape(-1, 2)


def plot_envelope(points, fit, out_png: str | Path, paper=None, rock=None) -> Path:
    """Strength envelope to ``out_png``: peaks and Mohr-Coulomb lines in the
    (sigma_3, sigma_1) plane.

    points: (n, 2) peaks (sigma_3, sigma_1) [MPa].
    fit: the fitted line, anything ``mohr_coulomb`` accepts, or None to fit ``points``.
    paper, rock: optional reference lines (same forms), drawn dashed / dotted.
    Returns the PNG path.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if pts.shape[0] == 0:
        raise RenderArgumentError("plot_envelope needs at least one (sigma_3, sigma_1) point")
    fit = fit_mohr_coulomb(pts) if fit is None else mohr_coulomb(fit)
    fig = _figure()
    ax = fig.add_subplot()
    s3 = np.linspace(min(0.0, pts[:, 0].min()), max(1.0, pts[:, 0].max()) * 1.15, 50)
    lines = [("fit", fit, "-", "#c0392b"), ("paper", paper, "--", "0.35"), ("rock", rock, ":", "0.1")]
    for label, spec, ls, color in lines:
        if spec is None:
            continue
        q, n = mohr_coulomb(spec)
        phi, c = friction_cohesion(q, n)
        ax.plot(s3, q + n * s3, ls=ls, color=color, lw=1.5,
                label=f"{label}: $\\sigma_1$ = {q:.1f} + {n:.2f} $\\sigma_3$ "
                      f"($\\phi$ = {phi:.1f}$^\\circ$, c = {c:.1f} MPa)")
    ax.plot(pts[:, 0], pts[:, 1], "o", color="#202020", ms=6, label="peaks")
    ax.set_xlabel("$\\sigma_3$ confinement (MPa)")
    ax.set_ylabel("$\\sigma_1$ peak (MPa)")
    ax.legend(loc="upper left", fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, out_png)


def _title(result: dict) -> str:
    parts = [str(result.get(k)) for k in ("test", "params", "assembly") if result.get(k)]
    return " ".join(parts)


def plot_run(run_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """The plots that apply to one run, into ``out_dir`` (default: the run directory).

    uniaxial / triaxial: ``stress_strain.png``, ``crack_counts.png``;
    brazilian: ``load_displacement.png``, ``crack_counts.png``. Returns the PNG paths.
    """
    run_dir = require_run_dir(run_dir)
    out_dir = Path(out_dir) if out_dir is not None else run_dir
    result = read_result(run_dir, LAB_TESTS, geometry=True)
    history = read_history(run_dir)
    title = _title(result)
    if LAB_TESTS[result["test"]].plot == "load_displacement":
        sigma_t = result.get("sigma_t_MPa")
        sigma_t = float(sigma_t) if isinstance(sigma_t, (int, float)) else None
        return [plot_load_displacement(history, out_dir / "load_displacement.png", title, sigma_t),
                plot_crack_counts(history, out_dir / "crack_counts.png", title, brazilian=True)]
    return [plot_stress_strain(history, out_dir / "stress_strain.png", title),
            plot_crack_counts(history, out_dir / "crack_counts.png", title)]
