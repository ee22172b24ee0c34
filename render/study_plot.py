"""Error against run time of a ``taichi-gcm study`` (study.json, ``studies.study_report``).

Four log-log panels: the numerical error of E, q_u and sigma_t against wall time, one curve per
numerical knob (fixed rates, each rate control, damping), each against the converged reference
of the base model (the slowest fixed rate); and, apart, the model difference of each layout
(and resolution) against the finest layout studied: a model choice, not a numerical error.
An error of 0 (the reference itself) is drawn at the axis floor.
"""
from __future__ import annotations

import math
from pathlib import Path

PANEL_METRICS = ("E_GPa", "qu_MPa", "sigma_t_MPa")
NAMES = dict(E_GPa="E", qu_MPa="q_u", sigma_t_MPa="sigma_t")
MARKERS = dict(E_GPa="o", qu_MPa="s", sigma_t_MPa="^")
FLOOR_PCT = 0.01            # an error of 0 is drawn here [%]
BOUND_PCT = 2.0             # the study's tolerance (study_report.recommend)


def _series(row: dict) -> str | None:
    """The curve a numerical row belongs to (None: a duplicate of a fixed-rate row)."""
    control = row["setting"].get("rate_control", "fixed")
    if row["knob"] == "rate":
        return "rate, fixed"
    if row["knob"] == "rate_control":
        return None if control == "fixed" else f"rate, {control}"
    if row["knob"] == "alpha":
        return "damping alpha" if control == "fixed" else f"damping alpha, {control}"
    return row["knob"]


def _point_label(row: dict) -> str:
    st = row["setting"]
    if row["setting"] == row.get("own_reference"):
        return "reference " + _point_label(dict(row, own_reference=None))
    if row["knob"] == "alpha":
        return f"{st['alpha']:g}"
    if row["knob"] in ("layout", "resolution"):
        return st["layout"] if row["knob"] == "layout" else st["assembly"]
    return f"x{st['rate']:g}"


def _pct(value) -> float:
    return max(FLOOR_PCT, 100.0 * (value or 0.0))


def _short(setting: dict | None) -> str:
    if not setting:
        return "none"
    control = setting.get("rate_control", "fixed")
    return (f"{setting['layout']}, x{setting['rate']:g}" + ("" if control == "fixed" else f" {control}")
            + f", alpha {setting['alpha']:g}")


def _order(name: str) -> tuple:
    return (not name.startswith("rate, fixed"), not name.startswith("rate"), name)


def _tick(value, _pos) -> str:
    """Wall-time ticks of a log axis labelled at 1, 2 and 5 times a power of ten."""
    mantissa = value / 10 ** math.floor(math.log10(value))
    return f"{value:g}" if any(math.isclose(mantissa, m, rel_tol=1e-6) for m in (1, 2, 5)) else ""


def _axes(ax, title: str) -> None:
    from matplotlib.ticker import FuncFormatter
    ax.axhline(BOUND_PCT, color="grey", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(_tick))
        axis.set_minor_formatter(FuncFormatter(_tick))
    ax.set_xlabel("wall time per setting [s] (uniaxial + Brazilian)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)


def plot_study(study: dict, out_png) -> Path:
    """study.json (a dict, as ``run_study`` / ``study_report.reanalyse`` return it) -> PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    rows = [r for r in study["rows"] if r.get("supported") and r.get("error_vs_own_reference")]
    numerical, seen = [], set()
    for r in rows:                                   # each setting once: the base rate is every knob's
        key = tuple(sorted(r["setting"].items()))
        if r.get("error_kind") == "numerical" and _series(r) and key not in seen:
            seen.add(key)
            numerical.append(r)
    model = [r for r in rows if r.get("error_kind") == "model choice"]
    refs = study.get("references", {})
    converged = next((r for r in study["rows"] if r.get("supported") and r["setting"] == refs.get("numerical")), None)
    fig = Figure(figsize=(11, 8.5))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2).ravel()
    series = sorted({_series(r) for r in numerical}, key=_order)
    for ax, metric in zip(axes, PANEL_METRICS):
        for i, name in enumerate(series):
            mine = sorted((r for r in numerical if _series(r) == name), key=lambda r: r["wall_s"])
            xs = [r["wall_s"] for r in mine]
            ys = [_pct(r["error_vs_own_reference"][metric]) for r in mine]
            ax.plot(xs, ys, "o-", color=f"C{i}", label=name)
            for r, x, y in zip(mine, xs, ys):
                ax.annotate(_point_label(r), (x, y), textcoords="offset points", xytext=(3, 3), fontsize=7,
                            color=f"C{i}")
        if converged is not None:
            ax.plot([converged["wall_s"]], [FLOOR_PCT], "k*", ms=10, label="converged reference")
        _axes(ax, f"{NAMES[metric]}: numerical error against {_short(refs.get('numerical'))}")
        ax.set_ylabel(f"error of {NAMES[metric]} [%] (0 drawn at {FLOOR_PCT:g}%)")
        if series or converged is not None:
            ax.legend(fontsize=8)
    ax = axes[3]
    for i, r in enumerate(sorted(model, key=lambda r: r["wall_s"])):
        for metric in PANEL_METRICS:
            ax.plot([r["wall_s"]], [_pct(r["error_vs_own_reference"][metric])], MARKERS[metric], color=f"C{i}")
        ax.annotate(_point_label(r), (r["wall_s"], _pct(r["error_vs_own_reference"]["qu_MPa"])),
                    textcoords="offset points", xytext=(4, -10), fontsize=7, color=f"C{i}")
    for metric in PANEL_METRICS:                     # the markers' key, colours name the layouts
        ax.plot([], [], MARKERS[metric], color="k", label=NAMES[metric])
    if model:                                        # a decade at least, so the wall-time ticks show
        walls = [r["wall_s"] for r in model]
        centre = math.sqrt(min(walls) * max(walls))
        half = max(math.sqrt(10.0), 1.3 * math.sqrt(max(walls) / min(walls)))
        ax.set_xlim(centre / half, centre * half)
    own = model[0]["own_reference"] if model else None
    _axes(ax, f"model choice, not a numerical error: layout against {own['layout'] if own else 'none'} "
              f"(same rate)")
    ax.set_ylabel(f"model difference [%] (0 drawn at {FLOOR_PCT:g}%)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(out_png)
    fig.savefig(out, dpi=100)
    return out
