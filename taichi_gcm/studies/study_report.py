"""The error-against-run-time study's analysis: each row's error against its own
converged reference, the model choices apart, the recommendations and study.md.

Pure Python on the measured values of study.json's rows (E, nu, q_u, sigma_t, wall time),
so a study is re-analysed (``reanalyse``) without making a run. Two kinds of row:

* **numerical** knobs (loading rate, rate control, damping) change how the same model is
  solved: their error is against the *numerical reference*, the slowest fixed rate at the base
  layout, damping and specimen (``numerical_reference``);
* **model choices** (local-point layout, particle resolution) change the model itself: the
  paper's micro-parameters are calibrated for one layout and one specimen. A layout row's
  *model difference* is against the finest layout studied (most points per bond) at the same
  rate and damping, a resolution row's against the base specimen; they are not numerical errors.

Every row also keeps ``error_vs_reference`` against the study's named reference row (rows[0],
the slowest rate with the finest layout by default): model choice and numerical error together.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from taichi_gcm.labtests.loading import FIXED
from taichi_gcm.rundir.writer import atomic_write, write_json

METRICS = ("E_GPa", "nu", "qu_MPa", "sigma_t_MPa")
NAMES = dict(E_GPa="E", nu="nu", qu_MPa="q_u", sigma_t_MPa="sigma_t")
NUMERICAL_KNOBS = ("rate", "rate_control", "alpha")
MODEL_KNOBS = ("layout", "resolution")
NUMERICAL, MODEL = "numerical", "model choice"
DERIVED = ("error_vs_reference", "error_vs_paper", "error_vs_own_reference", "own_reference", "error_kind",
           "error_vs_slowest_rate")      # the last: study.json before the own references


def _key(setting: dict) -> tuple:
    """A setting's identity; a row written before the rate-control knob ran at the fixed rate."""
    return tuple(sorted(dict(setting, rate_control=setting.get("rate_control", FIXED)).items()))


def _rel(value, ref):
    if value is None or ref is None or not ref or (isinstance(value, float) and math.isnan(value)):
        return None
    return abs(value - ref) / abs(ref)


def _errors(row: dict, ref: dict | None) -> dict | None:
    return None if ref is None else {m: _rel(row[m], ref[m]) for m in METRICS}


def _points(layout: str) -> int:
    from taichi_gcm.engine.layouts import parse_layout
    return len(parse_layout(layout))


def numerical_reference(settings: dict, rows: list) -> dict | None:
    """The slowest fixed-rate row at the base layout, damping and specimen: the converged
    solution of the base model, against which the numerical knobs are measured."""
    base = [r for r in rows if r["supported"] and r["knob"] in ("rate", "rate_control", "reference")
            and r["setting"].get("rate_control", FIXED) == FIXED
            and r["setting"]["layout"] == settings["base_layout"]
            and math.isclose(r["setting"]["alpha"], settings["base_alpha"])
            and r["setting"]["assembly"] == settings["assembly"]]
    return min(base, key=lambda r: r["setting"]["rate"]) if base else None


def _model_reference(settings: dict, row: dict, rows: list, by_key: dict) -> dict | None:
    st = row["setting"]
    if row["knob"] == "resolution":
        return by_key.get(_key(dict(st, assembly=settings["assembly"])))
    layouts = [r["setting"]["layout"] for r in rows if r["knob"] == "layout" and r["supported"]]
    finest = max(layouts, key=_points)          # ties: the first listed
    return by_key.get(_key(dict(st, layout=finest)))


def analyse(settings: dict, rows: list, paper: dict | None = None) -> dict:
    """study.json from the study's settings (``asdict(StudySettings)``) and its rows (knob,
    setting, supported and the measured METRICS, wall_s, steps): each row's
    ``error_vs_own_reference`` (relative, against ``own_reference``, a setting) of
    ``error_kind`` numerical or model choice, ``error_vs_reference`` (rows[0]) and
    ``error_vs_paper``; the two references and the recommendations."""
    rows = [{k: v for k, v in r.items() if k not in DERIVED} for r in rows]
    by_key = {}
    for r in rows:
        if r["supported"]:
            by_key.setdefault(_key(r["setting"]), r)
    named, numerical = rows[0], numerical_reference(settings, rows)
    for row in rows:
        if not row["supported"]:
            continue
        row["error_vs_reference"] = _errors(row, named)
        if paper is not None:
            row["error_vs_paper"] = {m: _rel(row[m], paper.get(m)) for m in METRICS}
        if row["knob"] in MODEL_KNOBS:
            own, row["error_kind"] = _model_reference(settings, row, rows, by_key), MODEL
        elif row["knob"] in NUMERICAL_KNOBS:
            own, row["error_kind"] = numerical, NUMERICAL
        else:
            continue                                  # the named reference: see error_vs_reference
        row["own_reference"] = None if own is None else own["setting"]
        row["error_vs_own_reference"] = _errors(row, own)
    numeric_rows = [r for r in rows if r.get("error_kind") == NUMERICAL and r["error_vs_own_reference"]]
    fixed_rates = [r for r in numeric_rows if r["knob"] == "rate"]
    return dict(settings=settings, rows=rows,
                references=dict(named=named["setting"], numerical=numerical and numerical["setting"]),
                recommended=recommend(numeric_rows), recommended_rate=recommend(fixed_rates))


def recommend(rows, tolerance=0.02) -> dict | None:
    """The fastest of ``rows`` whose E and q_u errors against their own reference are both
    under ``tolerance``."""
    ok = [r for r in rows if r["supported"] and r.get("error_vs_own_reference")
          and all((r["error_vs_own_reference"].get(m) or 0.0) < tolerance for m in ("E_GPa", "qu_MPa"))]
    if not ok:
        return None
    best = min(ok, key=lambda r: r["wall_s"])
    return dict(setting=best["setting"], wall_s=best["wall_s"], error_vs_own_reference=best["error_vs_own_reference"],
                own_reference=best["own_reference"], tolerance=tolerance)


def reanalyse(study_json, out_dir) -> dict:
    """A study.json re-analysed from its rows' measured values (also one written before the
    own references): study.json and study.md written to ``out_dir``; no run is made."""
    from taichi_gcm.studies.campaign import PAPER_TABLE2
    old = json.loads(Path(study_json).read_text())
    study = analyse(old["settings"], old["rows"], paper_values(PAPER_TABLE2, old["settings"]["params"]))
    write_study(study, out_dir)
    return study


def paper_values(table: dict, params: str) -> dict:
    """The METRICS of a parameter set in the paper's Table 2 (None where it has none)."""
    row = table.get(params, {})
    return {m: row.get(m) for m in METRICS}


def write_study(study: dict, out_dir) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "study.json", study)
    atomic_write(out / "study.md", format_markdown(study).encode())


def label(setting: dict) -> str:
    control = setting.get("rate_control", FIXED)
    return (f"{setting['assembly']}, {setting['layout']}, rate x{setting['rate']:g}"
            + ("" if control == FIXED else f" {control}") + f", alpha {setting['alpha']:g}, {setting['precision']}")


def _pct(v):
    return "" if v is None else f"{100 * v:.1f}%"


def _num(v):
    return "" if v is None else f"{v:.3g}"


HEAD = ("| knob | setting | wall s | steps | E GPa | nu | q_u MPa | sigma_t MPa | err E | err nu | err q_u | "
        "err sigma_t |\n|---|---|---|---|---|---|---|---|---|---|---|---|")


def _line(r: dict, errors: dict | None) -> str:
    steps = "" if r.get("steps") is None else f"{r['steps']:,}"
    return (f"| {r['knob']} | {label(r['setting'])} | {r['wall_s']:.0f} | {steps} | {_num(r['E_GPa'])} | "
            f"{_num(r['nu'])} | {_num(r['qu_MPa'])} | {_num(r['sigma_t_MPa'])} | "
            + " | ".join(_pct((errors or {}).get(m)) for m in METRICS) + " |")


def _distinct(rows: list) -> list:
    """Rows of distinct settings (the fixed base rate is also the rate control's and the damping's)."""
    seen, out = set(), []
    for r in rows:
        if _key(r["setting"]) not in seen:
            seen.add(_key(r["setting"]))
            out.append(r)
    return out


def format_markdown(study: dict) -> str:
    rows, refs = study["rows"], study.get("references", {})
    numerical = [r for r in rows if r.get("error_kind") == NUMERICAL]
    model = [r for r in rows if r.get("error_kind") == MODEL]
    lines = ["# Error against run time", ""]
    if numerical:
        ref = refs.get("numerical")
        lines += ["## Numerical error (rate, rate control, damping)", "",
                  f"Against the converged reference of the base model: {label(ref) if ref else 'none studied'}.", "",
                  HEAD] + [_line(r, r["error_vs_own_reference"]) for r in _distinct(numerical)]
        for title, rec in (("Fastest fixed rate", study.get("recommended_rate")),
                           ("Fastest numerical setting", study.get("recommended"))):
            lines += ["", f"{title} with E and q_u within 2% of the converged reference: "
                      + (f"{label(rec['setting'])} ({rec['wall_s']:.0f} s)" if rec else "none met the bound")]
    if model:
        lines += ["", "## Model choices (layout, resolution): not numerical errors", "",
                  "A layout against the finest layout studied at the same rate and damping, a resolution against "
                  "the base specimen. The paper's micro-parameters are calibrated for its layout (gcm5).", "",
                  HEAD] + [_line(r, r["error_vs_own_reference"]) for r in model]
        ref, base = rows[0], refs.get("numerical")
        if (base and ref["supported"] and ref["setting"]["layout"] != base["layout"]
                and _key(dict(base, layout=ref["setting"]["layout"])) == _key(ref["setting"])):
            b = next(r for r in rows if _key(r["setting"]) == _key(base))
            lines += ["", f"At the slowest rate: {label(base)} against {label(ref['setting'])}: "
                      + ", ".join(f"{NAMES[m]} {_pct(b['error_vs_reference'][m])}" for m in METRICS)]
    lines += ["", f"## Every row against the named reference ({label(rows[0]['setting'])}): model choice and "
              "numerical error together", "", HEAD]
    for r in rows:
        if r["supported"]:
            lines.append(_line(r, r["error_vs_reference"]))
        else:
            lines.append(f"| {r['knob']} | {label(r['setting'])} | not supported: {r['reason']} ||||||||||")
    return "\n".join(lines) + "\n"
