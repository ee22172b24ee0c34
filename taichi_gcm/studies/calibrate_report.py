"""The record of a calibration (calibrate.py): the summary in calibration.json, the
sensitivity and uncertainty at the best point, and calibration.md.

**Sensitivity**: at the best point ``u*`` each free parameter is stepped alone (the
search's finite difference, ``step`` of its bound range); for every macro quantity the
change, its elasticity ``(dm / m) / (dp / p)`` (where both are non-zero) and ``dm / du``
(the change over the whole bound range, linearised), and the Jacobian of the residuals
``J = dr / du`` (tolerances per bound range).

**Uncertainty**: the change of a parameter that moves the fit by the target tolerances
(the residual vector by a norm of 1). Alone: ``du_j = 1 / |J[:, j]|``, the others held;
jointly: ``sqrt(diag((J^T J)^-1))``, the others re-fitted (the linearised covariance for
residuals of unit standard deviation), only where ``J^T J`` is well conditioned — where it is
not, the targets do not fix the free parameters together (a direction of parameters that
changes no target). Both in file units, as the interval ``p(u* +- du)`` clipped to the bounds.
"""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from taichi_gcm.studies.calibrate_space import PARAMETERS
from taichi_gcm.studies.campaign import COLUMNS

MACROS = (*COLUMNS, "sigma_ci_over_qu")
CONDITION_LIMIT = 1e10        # J^T J beyond this condition number: no joint uncertainty


def _num(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def summary(evals, s, space) -> dict:
    """calibration.json's fields from the evaluations so far: the space, the targets, every
    evaluation, the history (error per batch), the best, the counts and the run time."""
    rows = list(evals.rows.values())
    made = [r for r in rows if not r["reused"]]
    per = s.runs_per_eval

    return dict(
        space=dict(base=space.base.name, free=list(space.names), lo=list(space.lo), hi=list(space.hi),
                   units=[PARAMETERS[n].unit for n in space.names],
                   base_values={n: space.value(space.base, n) for n in space.names}),
        targets=[asdict(t) for t in s.targets],
        evaluations=rows, history=evals.history, best=evals.best() if rows else None,
        lowest=evals.lowest()["key"] if rows else None,
        counts=dict(evaluations=len(rows), evaluations_made=len(made), runs=per * len(rows),
                    runs_made=sum(r["macros"].get("runs_made", per) for r in made), runs_per_evaluation=per,
                    budget_runs=s.max_runs, budget_evaluations=s.max_evals),
        run_s=sum(_num(r["macros"].get("run_wall_s")) or 0.0 for r in rows),
        run_s_made=sum(_num(r["macros"].get("run_wall_s")) or 0.0 for r in made))


def sensitivity(evals, best: dict, rows: list, steps) -> dict:
    """Sensitivity and uncertainty at ``best`` from the rows of its finite-difference points
    (module docstring)."""
    space = evals.space
    r0 = evals.residual_vector(best)
    J = np.column_stack([(evals.residual_vector(r) - r0) / h for r, h in zip(rows, steps)])
    out = dict(step=[float(h) for h in steps], points=[r["key"] for r in rows],
               jacobian={t.label: {n: float(J[i, j]) for j, n in enumerate(space.names)}
                         for i, t in enumerate(evals.targets)},
               macros={}, uncertainty={})
    for j, (name, row, h) in enumerate(zip(space.names, rows, steps)):
        p0, p1 = best["parameters"][name], row["parameters"][name]
        entry = {}
        for m in MACROS:
            m0, m1 = _num(best["macros"].get(m)), _num(row["macros"].get(m))
            if m0 is None or m1 is None:
                entry[m] = dict(change=None, per_range=None, elasticity=None)
                continue
            el = ((m1 - m0) / m0) / ((p1 - p0) / p0) if m0 and p0 and p1 != p0 else None
            entry[m] = dict(change=m1 - m0, per_range=(m1 - m0) / h, elasticity=el)
        out["macros"][name] = dict(parameter_step=p1 - p0, **entry)
    u = np.asarray(best["u"], float)
    norms = np.linalg.norm(J, axis=0)
    alone = [1.0 / v if v > 0 else math.inf for v in norms]
    JTJ = J.T @ J
    cond = np.linalg.cond(JTJ) if np.all(np.isfinite(JTJ)) else math.inf
    joint = np.sqrt(np.clip(np.diag(np.linalg.inv(JTJ)), 0, None)) if cond < CONDITION_LIMIT else None
    for j, name in enumerate(space.names):
        out["uncertainty"][name] = dict(alone_du=alone[j], alone=_interval(space, u, j, alone[j]),
                                        joint_du=None if joint is None else float(joint[j]),
                                        joint=None if joint is None else _interval(space, u, j, joint[j]))
    out["condition"] = float(cond)
    return out


def _interval(space, u, j, du):
    """(low, high) of parameter j in file units for u_j -+ du, clipped to the bounds."""
    lo, hi = u.copy(), u.copy()
    lo[j] = max(0.0, u[j] - du) if math.isfinite(du) else 0.0
    hi[j] = min(1.0, u[j] + du) if math.isfinite(du) else 1.0
    return [space.from_unit(lo)[j], space.from_unit(hi)[j]]


def _mpa(values) -> str:
    return ", ".join(f"{x:g}" for x in values) + " MPa" if values else "none"


def _f(v, fmt=".3g"):
    v = _num(v)
    return "-" if v is None else format(v, fmt)


def format_markdown(rec: dict) -> str:
    """calibration.md: the command, the best set against the targets, the search, the
    sensitivity and uncertainty, the verification, the runs and their cost."""
    sp, best, c, verify = rec["space"], rec.get("best"), rec["counts"], rec.get("verify") or []
    cmd = rec["command"]
    lines = ["# Calibration", "", "Command: `" + (" ".join(cmd) if isinstance(cmd, list) else str(cmd)) + "`", "",
             f"Status: {rec['status']}. Base set {sp['base']}; specimens {rec['settings']['assembly']} / "
             f"{rec['settings']['disc']}, confinements {_mpa(rec['settings']['confinements_MPa'])}; {c['evaluations']} evaluations ({c['evaluations_made']} made now), {c['runs']} runs "
             f"({c['runs_made']} made now) of a budget of {c['budget_runs']}; runs {rec['run_s']:.0f} s "
             f"({rec['run_s_made']:.0f} s made now), wall {rec['wall_s']:.0f} s, CPU {rec['cpu_s']:.0f} s this session; "
             f"{len(rec['sessions'])} session(s), in all wall {rec['total']['wall_s']:.0f} s, CPU "
             f"{rec['total']['cpu_s']:.0f} s.", ""]
    if best is None:
        return "\n".join(lines) + "\n"
    lines += ["## Best set against the targets", "",
              f"Best evaluation: `{best['dir']}`, fit error {best['error']:.3g} (RMS of the residuals in "
              "tolerances; 1 = every target off by its tolerance).", "",
              "| target | value | tolerance | best | residual |" + "".join(
                  f" {v['assembly']} | residual |" for v in verify),
              "|---|---|---|---|---|" + "---|---|" * len(verify)]
    for t in rec["targets"]:
        row = (f"| {t['label']} | {t['value']:g} {t['unit']} | {t['tolerance']:g} | {_f(best['macros'].get(t['name']))} | "
               f"{best['residuals'][t['label']]:+.2f} |")
        for v in verify:
            row += f" {_f(v['macros'].get(t['name']))} | {v['residuals'][t['label']]:+.2f} |"
        lines.append(row)
    lines += ["", "| parameter | unit | base | best | bounds |", "|---|---|---|---|---|"]
    for n, unit, lo, hi in zip(sp["free"], sp["units"], sp["lo"], sp["hi"]):
        lines.append(f"| {n} | {unit} | {sp['base_values'][n]:.4g} | {best['parameters'][n]:.4g} | {lo:g}-{hi:g} |")
    others = [m for m in MACROS if m not in {t["name"] for t in rec["targets"]}]
    lines += ["", "Other macro quantities of the best: " + ", ".join(f"{m} {_f(best['macros'].get(m))}" for m in others)]
    lines += ["", "## Search", "", "| batch | kind | evaluations | new | errors | best error |", "|---|---|---|---|---|---|"]
    for i, h in enumerate(rec["history"]):
        errs = ", ".join(f"{e:.3g}" for e in h["errors"][:8]) + (", ..." if len(h["errors"]) > 8 else "")
        lines.append(f"| {i} | {h['kind']} | {h['evaluations']} | {h.get('new', '')} | {errs} | {h['best_error']:.3g} |")
    sens = rec.get("sensitivity")
    if sens:
        lines += ["", "## Sensitivity at the best point", "",
                  "Elasticity (dm/m)/(dp/p) of each macro quantity to each free parameter (step "
                  + ", ".join(f"{n} {sens['macros'][n]['parameter_step']:+.3g}" for n in sp["free"]) + "):", "",
                  "| parameter | " + " | ".join(MACROS) + " |", "|---|" + "---|" * len(MACROS)]
        for n in sp["free"]:
            m = sens["macros"][n]
            lines.append(f"| {n} | " + " | ".join(_f(m[q]["elasticity"], "+.2f") for q in MACROS) + " |")
        lines += ["", "Jacobian of the residuals, dr/du (tolerances per bound range):", "",
                  "| target | " + " | ".join(sp["free"]) + " |", "|---|" + "---|" * len(sp["free"])]
        for t, row in sens["jacobian"].items():
            lines.append(f"| {t} | " + " | ".join(f"{row[n]:+.2f}" for n in sp["free"]) + " |")
        rank = (f"; {len(sp['free'])} free parameters, {len(rec['targets'])} targets: at most "
                f"{len(rec['targets'])} are fixed together" if len(sp["free"]) > len(rec["targets"]) else "")
        lines += ["", f"Uncertainty (the change that moves the fit by the tolerances; J^T J condition "
                  f"{sens['condition']:.3g}{rank}):", "", "| parameter | best | alone | jointly |", "|---|---|---|---|"]
        for n in sp["free"]:
            u = sens["uncertainty"][n]
            rng = lambda iv: "-" if iv is None else f"{iv[0]:.4g} - {iv[1]:.4g}"
            lines.append(f"| {n} | {best['parameters'][n]:.4g} | {rng(u['alone'])} | "
                         f"{rng(u['joint']) if u['joint'] is not None else 'not determined'} |")
    for v in verify:
        lines += ["", f"## Verification on {v['assembly']} / {v['disc']}, confinements "
                  f"{_mpa(v['confinements_MPa'])}", "",
                  f"`{v['dir']}`: fit error {v['error']:.3g}; " + ", ".join(
                      f"{m} {_f(v['macros'].get(m))}" for m in MACROS)]
    return "\n".join(lines) + "\n"
