"""Error against run time (``taichi-gcm study``).

Runs one knob at a time away from a base setting and reports, for each setting, the
error of the macro results (E, nu, q_u from a uniaxial test; sigma_t from a Brazilian
test) against a converged reference run of the same specimen (the slowest rate, the
finest layout, f64), separately against the paper's Table 2, and the wall time.

Knobs: loading rate per step, local-point layout, particle resolution (assembly),
damping coefficient. There is no precision knob: the engine is f64 only (positions and
accumulated displacements must be f64, SPEC §3; issue 15 chose "a real f32 engine or none":
none, until typed f32 storage exists and is measured here).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from taichi_gcm.studies.campaign import PAPER_TABLE2
from taichi_gcm.labtests import BRAZILIAN, UNIAXIAL
from taichi_gcm.labtests.request import RunRequest, run_request
from taichi_gcm.rundir import check_campaign_dir, locked, stale_results
from taichi_gcm.runio import atomic_write, write_json

METRICS = ("E_GPa", "nu", "qu_MPa", "sigma_t_MPa")


@dataclass(frozen=True)
class StudySettings:
    """A study: the base setting and the values each knob takes.

    rates are multiples of the default rates (0.25e-8 m/step compression, 0.75e-9 Brazilian)
    """

    params: str = "GCM-A1"
    assembly: str = "small"
    disc: str = "tiny-disc"
    rates: tuple = (8.0, 4.0, 2.0, 1.0, 0.5)
    layouts: tuple = ("pcm", "gcm5", "rings(2,8)")
    alphas: tuple = (0.5, 0.8)
    assemblies: tuple = ()                  # extra resolutions, e.g. ("coarse", "fine")
    base_rate: float = 1.0
    base_layout: str = "gcm5"
    base_alpha: float = 0.7
    reference: dict = field(default_factory=lambda: dict(rate=0.5, layout="rings(2,8)"))


def _setting(s: StudySettings, **over) -> dict:
    base = dict(rate=s.base_rate, layout=s.base_layout, alpha=s.base_alpha, assembly=s.assembly,
                precision="f64")
    base.update(over)
    return base


def plan(s: StudySettings) -> list[tuple[str, dict]]:
    rows = [("reference", _setting(s, **s.reference))]
    rows += [("rate", _setting(s, rate=r)) for r in s.rates]
    rows += [("layout", _setting(s, layout=l)) for l in s.layouts]
    rows += [("alpha", _setting(s, alpha=a)) for a in s.alphas]
    rows += [("resolution", _setting(s, assembly=a)) for a in s.assemblies]
    return rows


def check_study(s: StudySettings) -> None:
    """Every run of the study checked (labtests.request.check_request) before its directory is made
    or genesis runs (the runs ``_measure`` makes); at least one rate and one layout."""
    from taichi_gcm.errors import InputError
    from taichi_gcm.labtests.request import check_request
    if not s.rates:
        raise InputError("--rates names no rate multiple; give e.g. --rates 4,2,1")
    if not s.layouts:
        raise InputError("--layouts names no layout; give e.g. --layouts 'pcm;gcm5'")
    seen = set()
    for _, setting in plan(s):
        for req in _requests(s, setting):
            if req not in seen:
                seen.add(req)
                check_request(req)


def _requests(s: StudySettings, setting: dict) -> tuple[RunRequest, RunRequest]:
    """The (uniaxial, Brazilian) runs that measure one setting."""
    return (RunRequest(test=UNIAXIAL.name, params=s.params, assembly=setting["assembly"], layout=setting["layout"],
                       rate=UNIAXIAL.rate * setting["rate"], alpha=setting["alpha"]),
            RunRequest(test=BRAZILIAN.name, params=s.params, assembly=s.disc, layout=setting["layout"],
                       rate=BRAZILIAN.rate * setting["rate"], alpha=setting["alpha"]))


def _measure(s: StudySettings, setting: dict, out: Path, overwrite: bool = False) -> dict:
    tag = f"{setting['assembly']}-{setting['layout']}-r{setting['rate']:g}-a{setting['alpha']:g}"
    uni_req, bra_req = _requests(s, setting)
    uni = _run_or_reuse(uni_req, out / f"uni-{tag}", overwrite)
    bra = _run_or_reuse(bra_req, out / f"bra-{tag}", overwrite)
    return dict(supported=True, E_GPa=uni.get("E_GPa"), nu=uni.get("nu"), qu_MPa=uni["peak_MPa"],
                sigma_t_MPa=bra["sigma_t_MPa"], wall_s=uni["wall_s"] + bra["wall_s"],
                steps=uni["steps"] + bra["steps"])


def _run_or_reuse(req: RunRequest, run_dir: Path, overwrite: bool = False) -> dict:
    """A finished run of this very request already in ``run_dir`` (a restarted study) is
    reused with its own wall time; otherwise the run is made (replacing an unfinished
    one; a finished run of other settings only with ``overwrite``)."""
    from taichi_gcm.studies.campaign import finished_result
    reused = finished_result(req, run_dir)
    if reused is not None:
        return reused
    stale_results([run_dir], overwrite)
    return run_request(req, run_dir, overwrite=True)


def run_study(s: StudySettings, out_dir, log=print, overwrite: bool = False) -> dict:
    """Run (or reuse, restarted) every setting of the study; write study.json and study.md.
    ``out_dir`` is locked while the study runs; run directories holding a finished run
    of other settings are refused unless ``overwrite`` (rundir)."""
    check_campaign_dir(out_dir, overwrite)
    with locked(out_dir, note="study"):
        return _run_study(s, Path(out_dir), log, overwrite)


def _run_study(s: StudySettings, out: Path, log, overwrite: bool) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    rows, cache = [], {}
    for knob, setting in plan(s):
        key = tuple(sorted(setting.items()))
        if key not in cache:
            cache[key] = _measure(s, setting, out, overwrite)
            log(f"{knob:10s} {setting}: {cache[key]}")
        rows.append(dict(knob=knob, setting=setting, **cache[key]))
    ref = rows[0]
    paper = PAPER_TABLE2.get(s.params, {})
    for row in rows:
        if not row["supported"]:
            continue
        row["error_vs_reference"] = {m: _rel(row[m], ref[m]) for m in METRICS}
        row["error_vs_paper"] = {m: _rel(row[m], paper.get("qu_MPa" if m == "qu_MPa" else m)) for m in METRICS}
    rate_rows = [r for r in rows if r["knob"] == "rate" and r["supported"]]
    if rate_rows:
        slowest = min(rate_rows, key=lambda r: r["setting"]["rate"])
        for row in rate_rows:
            row["error_vs_slowest_rate"] = {m: _rel(row[m], slowest[m]) for m in METRICS}
    study = dict(settings=_plain(s), rows=rows, recommended=recommend(rows),
                 recommended_rate=recommend_rate(rate_rows))
    write_json(out / "study.json", study)
    atomic_write(out / "study.md", format_markdown(study).encode())
    return study


def _rel(value, ref):
    if value is None or ref is None or not ref or (isinstance(value, float) and math.isnan(value)):
        return None
    return abs(value - ref) / abs(ref)


def recommend(rows, tolerance=0.02) -> dict | None:
    """The fastest studied setting whose E and q_u errors against the reference are both
    under ``tolerance``."""
    ok = [r for r in rows if r["supported"] and r["knob"] != "reference"
          and all((r["error_vs_reference"].get(m) or 0.0) < tolerance for m in ("E_GPa", "qu_MPa"))]
    if not ok:
        return None
    best = min(ok, key=lambda r: r["wall_s"])
    return dict(setting=best["setting"], wall_s=best["wall_s"], error_vs_reference=best["error_vs_reference"],
                tolerance=tolerance)


def recommend_rate(rate_rows, tolerance=0.02) -> dict | None:
    """The fastest rate whose E and q_u stay within ``tolerance`` of the slowest rate's, at the
    base layout and damping: the rate error alone, apart from the layout's (a model choice)."""
    ok = [r for r in rate_rows if all((r["error_vs_slowest_rate"].get(m) or 0.0) < tolerance
                                      for m in ("E_GPa", "qu_MPa"))]
    if not ok:
        return None
    best = min(ok, key=lambda r: r["wall_s"])
    return dict(setting=best["setting"], wall_s=best["wall_s"], error_vs_slowest_rate=best["error_vs_slowest_rate"],
                tolerance=tolerance)


def _plain(s: StudySettings) -> dict:
    from dataclasses import asdict
    return asdict(s)


def format_markdown(study: dict) -> str:
    lines = ["# Error against run time", "",
             "| knob | setting | wall s | E GPa | nu | q_u MPa | sigma_t MPa | err E | err nu | err q_u | err sigma_t |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    pct = lambda v: "" if v is None else f"{100 * v:.1f}%"
    num = lambda v: "" if v is None else f"{v:.3g}"
    for r in study["rows"]:
        st = r["setting"]
        label = f"{st['assembly']}, {st['layout']}, rate x{st['rate']:g}, alpha {st['alpha']:g}, {st['precision']}"
        if not r["supported"]:
            lines.append(f"| {r['knob']} | {label} | not supported: {r['reason']} |||||||||")
            continue
        e = r["error_vs_reference"]
        lines.append(f"| {r['knob']} | {label} | {r['wall_s']:.0f} | {num(r['E_GPa'])} | {num(r['nu'])} | "
                     f"{num(r['qu_MPa'])} | {num(r['sigma_t_MPa'])} | " +
                     " | ".join(pct(e[m]) for m in METRICS) + " |")
    rec = study.get("recommended")
    lines += ["", "Recommended (fastest with E and q_u within 2% of the reference): " +
              (f"{rec['setting']} ({rec['wall_s']:.0f} s)" if rec else "none met the bound")]
    rate_rows = [r for r in study["rows"] if "error_vs_slowest_rate" in r]
    if rate_rows:
        lines += ["", "Loading rate alone (base layout and damping; error against the slowest rate):", "",
                  "| rate | wall s | err E | err nu | err q_u | err sigma_t |", "|---|---|---|---|---|---|"]
        for r in rate_rows:
            e = r["error_vs_slowest_rate"]
            lines.append(f"| x{r['setting']['rate']:g} | {r['wall_s']:.0f} | " + " | ".join(pct(e[m]) for m in METRICS) + " |")
        rr = study.get("recommended_rate")
        lines += ["", "Fastest rate with E and q_u within 2% of the slowest: " +
                  (f"x{rr['setting']['rate']:g} ({rr['wall_s']:.0f} s)" if rr else "none met the bound")]
    return "\n".join(lines) + "\n"
