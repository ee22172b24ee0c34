"""Time to answer: a lab test at the paper's rate (the reference) against its fast paths, in one call.

    python -m benchmarks.time_to_answer                          # the issue's four cases (~1 h here)
    python -m benchmarks.time_to_answer --quick                  # small specimens (~10 min here)
    python -m benchmarks.time_to_answer --cases uniaxial:coarse --fast adaptive x4-adaptive
    python -m benchmarks.time_to_answer --out runs/tta --json runs/tta/tta.json

Each case (``test:assembly[:confinement MPa]``) runs once with the fixed paper rate, the
reference, and once per fast path, in this process, one after the other, with the same
thread count; the run directories stay under ``--out`` and a restarted call reuses the
finished runs of the same settings (``studies.campaign.finished_result``), keeping their own
wall times. Fast paths (``FAST_PATHS``): ``adaptive`` (``--rate-control adaptive`` at the
paper's rate), ``x2`` and ``x4`` (fixed rates 2x and 4x the paper's; x4: docs/study.md's converged fast rate),
``x4-adaptive`` (both).

Printed per case and path: steps, wall seconds and their ratio to the reference, and each
result's error against the reference beside the bounds of issue 15 (``BOUNDS``): E and q_u
(or sigma_t) relative, nu absolute, strain at peak and cracks at peak relative.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

# issue 15's error bounds against the paper-rate reference: (kind, bound)
BOUNDS = {"E_GPa": ("rel", 0.005), "nu": ("abs", 0.005), "peak_MPa": ("rel", 0.01),
          "sigma_t_MPa": ("rel", 0.01), "strain_at_peak": ("rel", 0.02), "cracks_at_peak": ("rel", 0.05)}
QUANTITIES = {"uniaxial": ("E_GPa", "nu", "peak_MPa", "strain_at_peak", "cracks_at_peak"),
              "triaxial": ("E_GPa", "nu", "peak_MPa", "strain_at_peak", "cracks_at_peak"),
              "brazilian": ("sigma_t_MPa", "strain_at_peak", "cracks_at_peak")}
FAST_PATHS = {"adaptive": dict(rate_multiple=1.0, rate_control="adaptive"),
              "x2": dict(rate_multiple=2.0, rate_control="fixed"),
              "x4": dict(rate_multiple=4.0, rate_control="fixed"),
              "x4-adaptive": dict(rate_multiple=4.0, rate_control="adaptive")}
CASES = ("uniaxial:coarse", "uniaxial:fine", "brazilian:brazilian-coarse", "triaxial:coarse:10")
QUICK_CASES = ("uniaxial:small", "brazilian:small-disc", "triaxial:small:10")


def parse_case(text: str) -> tuple[str, str, float]:
    """``test:assembly[:confinement MPa]`` -> (test, assembly, confinement)."""
    parts = text.split(":")
    if len(parts) not in (2, 3) or parts[0] not in QUANTITIES:
        raise SystemExit(f"time_to_answer: a case is test:assembly[:confinement MPa] with test one of "
                         f"{', '.join(QUANTITIES)}; got {text!r}")
    confinement = float(parts[2]) if len(parts) == 3 else 0.0
    if parts[0] != "triaxial" and confinement:
        raise SystemExit(f"time_to_answer: {text!r}: only a triaxial case takes a confinement")
    return parts[0], parts[1], confinement


def request(test: str, assembly: str, confinement: float, params: str, path: str | None):
    """The RunRequest of a case: the reference (path None) or a fast path."""
    from taichi_gcm.runner.request import RunRequest
    from taichi_gcm.labtests import LAB_TESTS
    fast = FAST_PATHS[path] if path else dict(rate_multiple=1.0, rate_control="fixed")
    return RunRequest(test=test, params=params, assembly=assembly, confinement_MPa=confinement,
                      rate=LAB_TESTS[test].rate * fast["rate_multiple"], rate_control=fast["rate_control"])


def measured(res: dict) -> dict:
    """The quantities the bounds are on, from a result.json."""
    out = {k: res.get(k) for k in ("E_GPa", "nu", "peak_MPa", "sigma_t_MPa", "strain_at_peak")}
    out["cracks_at_peak"] = (res.get("crack_analysis") or {}).get("peak", {}).get("cracks")
    out.update(steps=res["steps"], wall_s=res["wall_s"])
    return out


def errors(test: str, ref: dict, fast: dict) -> dict:
    """Each bounded quantity's error against the reference: {name: (error, bound, within)}.
    A quantity either run lacks (NaN, None) is reported as not within."""
    out = {}
    for q in QUANTITIES[test]:
        kind, bound = BOUNDS[q]
        a, b = ref.get(q), fast.get(q)
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or (kind == "rel" and a == 0):
            out[q] = (math.nan, bound, False)
            continue
        err = (b - a) / abs(a) if kind == "rel" else b - a
        out[q] = (err, bound, abs(err) <= bound)
    return out


def table(rows: list[dict]) -> str:
    """Markdown: one line per case and path."""
    lines = ["| case | path | steps | wall s | x steps | x wall | errors against the reference (bound) | within |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["path"] == "reference":
            errs, within = "", ""
        else:
            errs = ", ".join(f"{q} {e * 100:+.2f}% ({b * 100:g}%)" if BOUNDS[q][0] == "rel" else
                             f"{q} {e:+.4f} ({b:g})" for q, (e, b, _) in r["errors"].items())
            within = "yes" if all(ok for _, _, ok in r["errors"].values()) else "**no**"
        lines.append(f"| {r['case']} | {r['path']} | {r['steps']:,} | {r['wall_s']:.0f} | "
                     f"{r['steps_ratio']:.2f} | {r['wall_ratio']:.2f} | {errs} | {within} |")
    return "\n".join(lines)


def run(cases, paths, out: Path, params: str, log=print, overwrite: bool = False) -> list[dict]:
    from taichi_gcm.studies.campaign import run_or_reuse
    rows = []
    for case in cases:
        test, assembly, confinement = parse_case(case)
        tag = case.replace(":", "-")
        ref = measured(run_or_reuse(request(test, assembly, confinement, params, None), out / f"{tag}-reference", overwrite))
        rows.append(dict(case=case, path="reference", **ref, steps_ratio=1.0, wall_ratio=1.0))
        log(f"{case} reference: {ref['steps']:,} steps, {ref['wall_s']:.0f} s")
        for path in paths:
            fast = measured(run_or_reuse(request(test, assembly, confinement, params, path), out / f"{tag}-{path}", overwrite))
            row = dict(case=case, path=path, **fast, steps_ratio=fast["steps"] / ref["steps"],
                       wall_ratio=fast["wall_s"] / ref["wall_s"], errors=errors(test, ref, fast))
            rows.append(row)
            log(f"{case} {path}: {fast['steps']:,} steps (x{row['steps_ratio']:.2f}), {fast['wall_s']:.0f} s "
                f"(x{row['wall_ratio']:.2f}), within the bounds: "
                f"{all(ok for _, _, ok in row['errors'].values())}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.time_to_answer", description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=None, help=f"test:assembly[:MPa] (default {' '.join(CASES)})")
    ap.add_argument("--quick", action="store_true", help=f"the small specimens: {' '.join(QUICK_CASES)}")
    ap.add_argument("--fast", nargs="+", default=list(FAST_PATHS), choices=list(FAST_PATHS))
    ap.add_argument("--params", default="GCM-A1")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="runs/time_to_answer", help="run directories (reused when restarted)")
    ap.add_argument("--json", default=None, help="also write the rows here")
    ap.add_argument("--overwrite", action="store_true", help="redo runs whose directory holds a finished run of "
                    "other settings (refused otherwise; finished runs of the same settings are reused)")
    a = ap.parse_args(argv)
    cases = a.cases or (QUICK_CASES if a.quick else CASES)
    for c in cases:
        parse_case(c)                                   # every case checked before any run
    from taichi_gcm.engine.backend import init
    init("cpu", threads=a.threads)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = run(cases, a.fast, out, a.params, log=lambda m: print(m, file=sys.stderr, flush=True), overwrite=a.overwrite)
    print(table(rows))
    if a.json:
        Path(a.json).write_text(json.dumps(dict(threads=a.threads, params=a.params, rows=rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
