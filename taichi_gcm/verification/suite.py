"""Stability suite: runs the stiff and extreme cases of ``taichi_gcm.verification.cases`` in
quasi-static and dynamic mode and reports them (``taichi-gcm stability``).

``run_suite`` runs a selection and writes ``stability.json`` / ``stability.md``;
``memory_layout`` (``taichi_gcm.verification.memory``) measures bytes per particle, bond and bond point.
"""
from __future__ import annotations

import json
import platform
import time
from pathlib import Path

from taichi_gcm.errors import GcmError, InputError
from taichi_gcm.verification.memory import memory_layout
from taichi_gcm.verification.cases import (CASES, ELASTIC, MODES, R, _row, case_critical_step,  # noqa: F401 (re-exported)
                              pair_critical_dt, pair_stiffness)


def run_case(name, mode, size="small"):
    """Rows of one case in one mode, each with its wall time; an unexpected error is a FAIL row."""
    t = time.time()
    try:
        rows = CASES[name](mode, size)
    except GcmError as exc:
        rows = [_row("ran without an unexpected error", 0, 0, False, outcome=f"FAIL: {type(exc).__name__}",
                     note=str(exc)[:300])]
    wall = time.time() - t
    for row in rows:
        row.update(case=name, mode=mode, size=size, wall_s=wall / len(rows))
    return rows


# ---------------------------------------------------------------- suite
def check_cases(cases, named: bool = False) -> list:
    """The cases of ``taichi-gcm stability --cases`` (names; ``named``: the flag named some,
    so an empty list is an error, not "all"); InputError naming the unknown ones."""
    cases = list(cases)
    unknown = [c for c in cases if c not in CASES]
    if unknown or (named and not cases):
        raise InputError(f"--cases: unknown case(s) {', '.join(unknown) or '(none named)'}; known: {', '.join(CASES)}")
    return cases


def run_suite(cases=None, size="small", out_dir=None, modes=MODES, echo=None) -> list:
    """Run ``cases`` (default all) in both modes; write stability.json / stability.md to
    ``out_dir``; ``echo(row)`` is called as rows come in. Returns the rows."""
    names = list(CASES) if not cases else list(cases)
    unknown = [c for c in names if c not in CASES]
    if unknown:
        raise InputError(f"unknown stability case(s) {', '.join(unknown)}; known: {', '.join(CASES)}")
    if size not in ("small", "large"):
        raise InputError(f"size must be small or large, got {size!r}")
    rows = []
    for name in names:
        for mode in modes:
            for row in run_case(name, mode, size):
                rows.append(row)
                if echo:
                    echo(row)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        memory = memory_layout()
        doc = dict(machine=machine(), size=size, rows=rows, memory=memory,
                   passed=sum(r["ok"] for r in rows), total=len(rows))
        (out / "stability.json").write_text(json.dumps(doc, indent=1))
        (out / "stability.md").write_text(markdown(rows, memory, size))
    return rows


def machine() -> str:
    import os
    return f"{platform.machine()} {os.cpu_count()} cores, {platform.system()} {platform.release()}, " \
           f"Python {platform.python_version()}"


def table(rows) -> str:
    """A plain-text table: case, mode, outcome, check, value, wall s."""
    lines = [f"{'case':16s} {'mode':12s} {'outcome':22s} {'value':>10s} {'limit':>9s} {'wall s':>7s}  check"]
    for r in rows:
        lines.append(f"{r['case']:16s} {r['mode']:12s} {r['outcome'][:22]:22s} {r['value']:10.3g} "
                     f"{r['limit']:9.3g} {r['wall_s']:7.2f}  {r['check']}")
    return "\n".join(lines)


def markdown(rows, memory=None, size="small") -> str:
    out = [f"# Stability suite ({size})", "", f"Machine: {machine()}.", "",
           "| case | mode | outcome | check | value | limit | wall s | note |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['case']} | {r['mode']} | {r['outcome']} | {r['check']} | {r['value']:.3g} | "
                   f"{r['limit']:.3g} | {r['wall_s']:.2f} | {r['note'][:160].replace('|', '/')} |")
    passed = sum(r["ok"] for r in rows)
    out += ["", f"{passed} of {len(rows)} rows pass."]
    if memory:
        out += ["", "Memory (allocated arrays, fitted over cube scenes):", "",
                f"- per particle: {memory['per_particle']:.1f} B", f"- per bond: {memory['per_bond']:.1f} B",
                f"- per bond point: {memory['per_bond_point']:.1f} B",
                f"- fit error: {memory['fit_max_error_bytes']:.2g} B"]
    return "\n".join(out) + "\n"
