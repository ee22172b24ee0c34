"""Gather the granite comparison into docs/granite.json and print the tables of docs/granite.md.

    python tools/granite_docs.py --sets runs/calibrate/sets \
        --calibration runs/calibrate/stage1 runs/calibrate/stage2

--sets: run directories (or folders of them) of parameter sets on the small specimens (uniaxial
and Brazilian at least; triaxials add phi and c), summarised as the table2 campaign does.
--sets-coarse, --sets-fine: the same for sets on the paper's coarse specimens and on the fine ones.
--calibration: `taichi-gcm calibrate` output directories (calibration.json): the command, the best
set, its macro properties and residuals, the verification, the error per batch, the runs and their
cost. Beside them: the rock (SPEC §6), the paper's GCM-A1 and ours (docs/table2.json).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from taichi_gcm.labtests import UNIAXIAL
from taichi_gcm.runner.request import RunRequest
from taichi_gcm.rundir.reader import finished_runs as run_dirs, read_result
from taichi_gcm.rundir.writer import write_json
from taichi_gcm.studies.campaign import COLUMNS, PAPER_TABLE2, RESULT_KEYS, ROCK, CampaignSettings, summarise

FIELDS = (*COLUMNS, "sigma_ci_over_qu")
# issue 17's goal on the paper's coarse specimen
GOAL = dict(E_GPa=(62.1, 75.9), nu=(0.22, 0.30), qu_MPa=(180.0, 220.0), sigma_t_MPa=(None, 13.3),
            qu_over_sigma_t=(15.0, None), phi_deg=(52.0, None), c_MPa=(20.0, 40.0))


def sets_table(paths) -> dict:
    """Per set: the campaign row of its runs, sigma_ci / q_u, and every run with its command."""
    found = {}
    for d in run_dirs(paths):
        r = read_result(d, keys=(*RESULT_KEYS, "provenance", "crack_analysis"))
        found[(r["params"], r["test"], r["confinement_MPa"])] = (d, r)
    dirs, results = [d for d, _ in found.values()], [r for _, r in found.values()]
    names = tuple(sorted({r["params"] for r in results}))
    reqs = [RunRequest(test=r["test"], params=r["params"], assembly=r["assembly"], confinement_MPa=r["confinement_MPa"],
                       layout=r["layout"], rate=r["rate_m_per_step"]) for r in results]
    table = summarise(CampaignSettings(sets=names), reqs, results)["sets"]
    for name in names:
        mine = [(d, r) for d, r in zip(dirs, results) if r["params"] == name]
        uni = next(r for d, r in mine if r["test"] == UNIAXIAL.name)
        table[name]["sigma_ci_over_qu"] = uni["crack_analysis"]["thresholds"].get("sigma_ci_over_peak")
        table[name]["cracked_contact"] = uni.get("cracked_contact")
        table[name]["runs"] = {f"{r['test']}-{r['confinement_MPa']:g}MPa": dict(
            run=str(d), command=" ".join(r["provenance"]["command"]), rate_m_per_step=r["rate_m_per_step"],
            peak_MPa=r["peak_MPa"], steps=r["steps"], wall_s=r["wall_s"], status=r["status"]) for d, r in mine}
    return table


def calibration(path) -> dict:
    rec = json.loads((Path(path) / "calibration.json").read_text())
    best = rec["best"]
    out = dict(path=str(path), command=" ".join(rec["command"]) if isinstance(rec["command"], list) else rec["command"],
               status=rec["status"], base=rec["space"]["base"], free=rec["space"]["free"],
               bounds=dict(zip(rec["space"]["free"], zip(rec["space"]["lo"], rec["space"]["hi"]))),
               targets=rec["targets"], best=dict(dir=best["dir"], parameters=best["parameters"],
                                                 macros={k: best["macros"].get(k) for k in FIELDS},
                                                 residuals=best["residuals"], error=best["error"]),
               error_per_batch=[dict(kind=h["kind"], new=h.get("new"), best_error=h["best_error"],
                                     errors=h["errors"]) for h in rec["history"]],
               counts=rec["counts"], run_s=rec["run_s"], wall_s=rec["wall_s"], cpu_s=rec["cpu_s"],
               settings={k: rec["settings"][k] for k in ("assembly", "disc", "confinements_MPa", "rate",
                                                         "brazilian_rate", "stop_fraction", "cracked_contact")})
    material = json.loads((Path(path) / best["dir"] / "eval.json").read_text())["material"]
    out["best"]["material"] = material
    out["verify"] = [dict(assembly=v["assembly"], disc=v["disc"], confinements_MPa=v["confinements_MPa"], dir=v["dir"],
                          macros={k: v["macros"].get(k) for k in (*FIELDS, "secant", "peaks", "wall_s", "steps")},
                          residuals=v["residuals"], error=v["error"], run_s=v["macros"].get("run_wall_s"))
                     for v in rec.get("verify") or []]
    out["sessions"], out["total"] = rec.get("sessions"), rec.get("total")
    if rec.get("sensitivity"):
        s = rec["sensitivity"]
        out["sensitivity"] = dict(elasticity={p: {m: s["macros"][p][m]["elasticity"] for m in FIELDS}
                                              for p in rec["space"]["free"]},
                                  parameter_step={p: s["macros"][p]["parameter_step"] for p in rec["space"]["free"]},
                                  uncertainty=s["uncertainty"], condition=s["condition"])
    return out


def _f(v, fmt=".3g"):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def markdown(doc: dict) -> str:
    head = "| | specimen | " + " | ".join(FIELDS) + " |"
    lines = [head, "|---|---|" + "---|" * len(FIELDS)]
    row = lambda name, spec, r: f"| {name} | {spec} | " + " | ".join(_f(r.get(k)) for k in FIELDS) + " |"
    lines.append(row("Lac du Bonnet granite", "rock", doc["rock"]))
    lines.append(row("GCM-A1, paper", "coarse", doc["paper"]["GCM-A1"]))
    for key, r in doc["ours_table2"].items():
        lines.append(row(f"GCM-A1, ours ({key}, `bond`)", r.get("assembly", key), r))
    for name, c in doc["calibrations"].items():
        lines.append(row(f"calibrated ({name}), search", c["settings"]["assembly"], c["best"]["macros"]))
        for v in c["verify"]:
            lines.append(row(f"calibrated ({name}), verify", f"{v['assembly']} / {v['disc']}", v["macros"]))
    for key, spec in (("sets_small", "small"), ("sets_coarse", "coarse"), ("sets_fine", "fine")):
        for name, r in doc.get(key, {}).items():
            lines.append(row(name, f"{spec}, `{r['cracked_contact']}`", r))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", nargs="+", required=True)
    ap.add_argument("--sets-coarse", nargs="*", default=[])
    ap.add_argument("--sets-fine", nargs="*", default=[])
    ap.add_argument("--calibration", nargs="+", required=True)
    ap.add_argument("--table2", default="docs/table2.json")
    ap.add_argument("--out", default="docs/granite.json")
    args = ap.parse_args(argv)
    t2 = json.loads(Path(args.table2).read_text())
    ours = {size: {k: v for k, v in t2[size]["sets"]["GCM-A1"].items() if k in (*FIELDS, "secant", "assembly", "disc")}
            for size in ("full", "small")}
    doc = dict(rock=dict(ROCK), goal_on_coarse=GOAL, paper={"GCM-A1": PAPER_TABLE2["GCM-A1"]}, ours_table2=ours,
               calibrations={Path(p).name: calibration(p) for p in args.calibration},
               sets_small=sets_table(args.sets), sets_coarse=sets_table(args.sets_coarse) if args.sets_coarse else {},
               sets_fine=sets_table(args.sets_fine) if args.sets_fine else {})
    write_json(Path(args.out), doc)
    print(markdown(doc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
