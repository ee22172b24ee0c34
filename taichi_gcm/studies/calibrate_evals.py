"""The evaluations of a calibration (calibrate.py): one point's parameter file and the Table 2
campaign's runs of it (``RunEvaluator``), the record of every evaluation by key with its reuse
from ``OUT/evals`` on a restart (``Evaluations``), and the budget."""
from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from taichi_gcm.labtests import UNIAXIAL, lab_test
from taichi_gcm.materials import FILE_UNITS, Material
from taichi_gcm.rundir.provenance import call_repr, command
from taichi_gcm.rundir.writer import atomic_write, write_json
from taichi_gcm.studies.calibrate_space import fit_error, residuals


class BudgetSpent(Exception):
    """The next batch of evaluations would exceed the budget."""


def eval_key(material: Material, runs: dict) -> str:
    """12 hex digits of the Material (but its name) and the run settings."""
    mat = {k: v for k, v in asdict(material).items() if k != "name"}
    blob = json.dumps(dict(material=mat, runs=runs), sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def material_toml(material: Material) -> str:
    """The parameter-file table of ``material`` (specimens/lac_du_bonnet.toml's keys)."""
    lines = [f"[{material.name}]   # taichi-gcm calibrate"]
    for key, (name, factor) in FILE_UNITS.items():
        value = getattr(material, name)
        if value is not None:
            lines.append(f"{key} = {float(f'{value / factor:.12g}')!r}")
    return "\n".join(lines) + "\n"


def plan_eval(s, params: str, runs: dict):
    """(campaign settings, run requests) of one evaluation: the campaign's plan for the
    parameter set ``params`` with the calibration's stop fraction."""
    from taichi_gcm.studies.campaign import CampaignSettings, plan
    camp = CampaignSettings(sets=(params,), confinements_MPa=tuple(runs["confinements_MPa"]),
                            assembly=runs["assembly"], disc=runs["disc"], layout=runs["layout"],
                            cracked_contact=runs["cracked_contact"], rate=runs["rate"],
                            brazilian_rate=runs["brazilian_rate"])
    return camp, [replace(r, stop_fraction=runs["stop_fraction"], max_steps=runs["max_steps"]) for r in plan(camp)]


@dataclass
class RunEvaluator:
    """Evaluations by lab-test runs: each point's parameter file and the campaign's runs in
    its directory, every run of a batch in one pool (campaign.execute_runs)."""

    settings: object                    # calibrate.CalibrationSettings
    out: Path
    runs: dict
    workers: int = 1
    scheduler: str | None = None
    threads: int | None = None
    log: object = print
    overwrite: bool = False
    batch: int = 1                      # campaign.execute_runs: runs that can share a kernel, together
    _ready: bool = field(default=False, repr=False)

    def _prepare(self):
        """Genesis once, here (as the campaign); Taichi in this process when it runs them."""
        if self._ready:
            return
        from taichi_gcm.runner.request import load_assembly
        for name in (self.runs["assembly"], self.runs["disc"]):
            load_assembly(name)
        if self.workers == 1 and not self.scheduler:
            from taichi_gcm.engine.backend import init
            init("cpu", threads=self.threads)
        self._ready = True

    def __call__(self, jobs) -> list[dict]:
        """jobs: [(key, Material, eval_dir)] -> [macros] (a campaign row, with sigma_ci / q_u,
        the runs' wall time, how many ran now, their directories)."""
        from taichi_gcm.studies.campaign import execute_runs, finished_result, run_dir_name, summarise
        self._prepare()
        plans, all_runs, all_dirs = [], [], []
        for key, material, d in jobs:
            toml = d / "params.toml"
            text = material_toml(material)
            if not toml.is_file() or toml.read_text() != text:
                atomic_write(toml, text.encode())
            camp, runs = plan_eval(self.settings, f"{toml.resolve()}:{material.name}", self.runs)
            dirs = [str(d / run_dir_name(r)) for r in runs]
            plans.append((camp, runs, dirs))
            all_runs += runs
            all_dirs += dirs
        fresh = [finished_result(r, d) is None for r, d in zip(all_runs, all_dirs)]
        cmd = command(call_repr("taichi_gcm.studies.calibrate.run_calibration", str(self.out)))
        results = execute_runs(all_runs, all_dirs, self.workers, self.scheduler, self.threads, self.log,
                               self.overwrite, cmd, self.batch)
        out, i = [], 0
        for camp, runs, dirs in plans:
            mine, new = results[i:i + len(runs)], sum(fresh[i:i + len(runs)])
            i += len(runs)
            row = summarise(camp, runs, mine)["sets"][camp.sets[0]]
            uni = next(res for r, res in zip(runs, mine) if lab_test(r.test) is UNIAXIAL)
            th = (uni.get("crack_analysis") or {}).get("thresholds") or {}
            row.update(sigma_ci_over_qu=th.get("sigma_ci_over_peak"), sigma_cd_over_qu=th.get("sigma_cd_over_peak"),
                       run_wall_s=sum(r["wall_s"] for r in mine), runs_made=int(new),
                       run_dirs=[os.path.relpath(d, self.out) for d in dirs])
            out.append(row)
        return out


class Evaluations:
    """Every evaluation of one calibration, by key in the order first asked; an evaluation
    already in ``out/evals`` (a restart) is read back, not run. ``budget``: distinct
    evaluations at most; a batch that would pass it raises BudgetSpent before it runs."""

    def __init__(self, out: Path, space, targets, evaluator, runs: dict, budget: int, log=print, on_batch=None):
        self.out, self.space, self.targets, self.evaluator = out, space, targets, evaluator
        self.runs, self.budget, self.log, self.on_batch = runs, budget, log, on_batch
        self.rows: dict[str, dict] = {}
        self.history: list[dict] = []
        self.chosen: str | None = None      # the search's best, kept while the sensitivity runs around it

    def point(self, u):
        values = self.space.from_unit(u)
        material = self.space.material(values, "cal")
        key = eval_key(material, self.runs)
        return key, values, material.with_(name=f"cal-{key}")

    def batch(self, U, kind: str) -> list[dict]:
        points = [self.point(u) for u in U]
        new = list(dict.fromkeys(k for k, _, _ in points if k not in self.rows))
        if len(self.rows) + len(new) > self.budget:
            raise BudgetSpent
        jobs, firsts = [], {}
        for u, (key, values, material) in zip(U, points):
            if key in self.rows or key in firsts:
                continue
            firsts[key] = (u, values, material)
            row = self._stored(key)
            if row is None:
                jobs.append((key, material, self.out / "evals" / material.name))
                jobs[-1][2].mkdir(parents=True, exist_ok=True)
            else:
                self._add(key, u, values, material, row, reused=True)
        if jobs:
            t0 = time.time()
            macros = self.evaluator(jobs)
            for (key, material, d), m in zip(jobs, macros):
                u, values, _ = firsts[key]
                record = dict(key=key, material=asdict(material), parameters=dict(zip(self.space.names, values)),
                              runs=self.runs, macros=m)
                write_json(d / "eval.json", record)
                self._add(key, u, values, material, record, reused=False)
            self.log(f"{kind}: {len(jobs)} evaluation(s) in {time.time() - t0:.0f} s")
        rows = [self.rows[k] for k, _, _ in points]
        self.history.append(dict(kind=kind, keys=[r["key"] for r in rows], errors=[r["error"] for r in rows],
                                 best_error=self.lowest()["error"], evaluations=len(self.rows), new=len(jobs)))
        if self.on_batch is not None:
            self.on_batch()
        return rows

    def _stored(self, key: str) -> dict | None:
        path = self.out / "evals" / f"cal-{key}" / "eval.json"
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        return record if record.get("key") == key and record.get("runs") == self.runs else None

    def _add(self, key, u, values, material, record, reused: bool):
        r = residuals(self.targets, record["macros"])
        self.rows[key] = dict(key=key, index=len(self.rows), u=[float(x) for x in u],
                              parameters=dict(zip(self.space.names, values)), macros=record["macros"],
                              residuals={t.label: float(x) for t, x in zip(self.targets, r)},
                              cost=float(np.dot(r, r)), error=fit_error(r), reused=reused,
                              dir=f"evals/{material.name}")

    def residual_vector(self, row) -> np.ndarray:
        return np.array([row["residuals"][t.label] for t in self.targets], float)

    def lowest(self) -> dict:
        """The evaluation of the lowest cost so far."""
        return min(self.rows.values(), key=lambda r: (r["cost"], r["index"]))

    def best(self) -> dict:
        """The search's result: the lowest evaluation, or the one ``chosen`` when the search ended
        (a sensitivity point that happens to be lower is a finite difference, not a result)."""
        return self.rows[self.chosen] if self.chosen else self.lowest()
