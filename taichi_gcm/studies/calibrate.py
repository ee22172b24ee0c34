"""``taichi-gcm calibrate``: micro-parameters from macro targets.

Given targets (E, nu, q_u, sigma_t, phi, c; by default the Lac du Bonnet granite of SPEC §6)
and free micro-parameters with bounds around a base set (calibrate_space), a bounded
least-squares search (``scipy.optimize.least_squares``, trust-region reflective, in the
normalised space) drives one *evaluation* per point: the Table 2 campaign's runs of that
parameter set (uniaxial, triaxials, Brazilian; campaign.plan, execute_runs, summarise: the
same Mohr-Coulomb fit) on small specimens at each test's default rate for that set, as table2
runs it (``LoadSettings.resolved``: the paper's rate for a softening-law set, whose rate
sensitivity is not measured, ``loading.measured_fast``), stopped at 90 % of the peak. The
Jacobian is a forward difference whose columns are evaluated together, in a process pool
(``--workers``) or on a Dask cluster (``--scheduler``). After the search: the sensitivity of
every macro quantity to every free parameter at the best point, the parameter uncertainty
from that Jacobian (calibrate_report), and optionally the best set on the paper's coarse
specimens (``--verify coarse``).

Restartable: an evaluation lives in ``OUT/evals/cal-<key>/`` (``params.toml``, its runs,
``eval.json``), ``key`` a digest of the Material and of the run settings, so the same point
of a restarted search names the same directory and is not run again; the search is
deterministic, so a restart with the same settings replays it from those files. The budget
(``max_runs``) counts the runs of every distinct evaluation, reused or new. The evaluations
themselves (the runs of a point, their record and reuse) are in calibrate_evals.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from taichi_gcm.engine.schema import DEFAULT_CRACKED_CONTACT
from taichi_gcm.errors import InputError
from taichi_gcm.labtests import BRAZILIAN
from taichi_gcm.rundir.provenance import call_repr, command
from taichi_gcm.rundir.lock import check_campaign_dir, locked
from taichi_gcm.rundir.writer import atomic_write, write_json
from taichi_gcm.studies.calibrate_evals import (BudgetSpent, Evaluations, RunEvaluator, eval_key,  # noqa: F401
                                                material_toml, plan_eval)
from taichi_gcm.studies.calibrate_space import DEFAULT_FREE, GRANITE, check_targets, make_space

VERIFY_CONFINEMENTS = (10.0, 40.0)   # --verify of a calibration without triaxials: every target measured


@dataclass(frozen=True)
class CalibrationSettings:
    """What a calibration fits and runs. ``bounds``: ((name, lo, hi), ...) in file units over
    the defaults; ``max_runs``: lab-test runs at most (sensitivity included); ``initial``: Latin
    hypercube points evaluated with the base before the local search; ``step``: the finite
    difference in the normalised space; ``rate``, ``brazilian_rate``: the platen speeds of the
    cylinder and disc tests [m per step] (None: each test's default for the set, as table2);
    ``verify``: specimens CYLINDER[,DISC] each run with the best
    set, at ``verify_confinements`` (None: the calibration's, or VERIFY_CONFINEMENTS if it has none)."""

    base: str = "GCM-S3"
    free: tuple = DEFAULT_FREE
    bounds: tuple = ()
    targets: tuple = GRANITE
    assembly: str = "small"
    disc: str = "small-disc"
    confinements_MPa: tuple = (10.0, 40.0)
    rate: float | None = None          # None: each test's default rate for the set (table2's)
    brazilian_rate: float | None = None
    stop_fraction: float = 0.9
    layout: str = "gcm5"
    cracked_contact: str = DEFAULT_CRACKED_CONTACT
    max_runs: int = 120
    initial: int = 0
    step: float = 0.05
    seed: int = 0
    sensitivity: bool = True
    verify: tuple = ()
    max_steps: int | None = None      # a step cap per run (smoke tests; None: run to the stop)
    verify_confinements: tuple | None = None

    @property
    def runs_per_eval(self) -> int:
        return 2 + len(self.confinements_MPa)

    @property
    def max_evals(self) -> int:
        return self.max_runs // self.runs_per_eval

    def runs(self, assembly: str | None = None, disc: str | None = None, confinements=None) -> dict:
        """What an evaluation's runs depend on (with the Material, its key)."""
        confinements = self.confinements_MPa if confinements is None else confinements
        return dict(assembly=assembly or self.assembly, disc=disc or self.disc,
                    confinements_MPa=[float(c) for c in confinements], rate=self.rate,
                    brazilian_rate=self.brazilian_rate, stop_fraction=self.stop_fraction, layout=self.layout,
                    cracked_contact=self.cracked_contact, max_steps=self.max_steps)

    def verify_runs(self) -> list[dict]:
        """The run settings of each --verify specimen pair."""
        conf = self.verify_confinements
        conf = conf if conf is not None else (self.confinements_MPa or VERIFY_CONFINEMENTS)
        out = []
        for spec in (self.verify,) if isinstance(self.verify, str) else self.verify:
            cyl, _, disc = str(spec).partition(",")
            out.append(self.runs(cyl.strip(), disc.strip() or BRAZILIAN.assembly_for(cyl.strip()), conf))
        return out


def check_calibration(s: CalibrationSettings, workers: int = 1, scheduler: str | None = None, threads=None):
    """Every input before a directory is made or genesis runs: targets, free parameters and
    bounds, the base set, triaxials for phi and c, the budget, the step, and the runs of the
    base set (and of --verify) as the campaign checks them. Returns the Space; InputError
    otherwise."""
    from taichi_gcm.engine.backend import check_threads
    from taichi_gcm.runner.request import check_request, resolve_material
    from taichi_gcm.studies.campaign import CampaignSettings, check_campaign
    targets = check_targets(s.targets)
    space = make_space(resolve_material(s.base), s.free, {n: (lo, hi) for n, lo, hi in s.bounds})
    triax = [t.label for t in targets if t.needs_triaxials]
    if triax and not s.confinements_MPa:
        raise InputError(f"targets {', '.join(triax)} need triaxial runs: give --confinements (e.g. 10,40) "
                         f"or switch them off (--{triax[0].replace('_', '-')} off)")
    if not (isinstance(s.step, float) and 0 < s.step <= 0.5):
        raise InputError(f"--step must be in (0, 0.5] (a fraction of each bound range), got {s.step!r}")
    if isinstance(s.initial, bool) or not isinstance(s.initial, int) or s.initial < 0:
        raise InputError(f"--initial must be a whole number >= 0, got {s.initial!r}")
    if not (isinstance(s.stop_fraction, float) and 0 < s.stop_fraction < 1):
        raise InputError(f"--stop-fraction must be in (0, 1), got {s.stop_fraction!r}")
    n = len(space.names)
    need = 2 + n + (n if s.sensitivity else 0)
    if isinstance(s.max_runs, bool) or not isinstance(s.max_runs, int) or s.max_evals < need:
        raise InputError(f"--max-runs {s.max_runs} allows {max(s.max_evals, 0)} evaluations of {s.runs_per_eval} "
                         f"runs; {n} free parameters need at least {need} (the start, a Jacobian, a step"
                         f"{', the sensitivity' if s.sensitivity else ''}): --max-runs {need * s.runs_per_eval}")
    check_threads(threads)
    camp = CampaignSettings(sets=(s.base,), confinements_MPa=tuple(s.confinements_MPa) or (1.0,),
                            assembly=s.assembly, disc=s.disc, layout=s.layout, cracked_contact=s.cracked_contact,
                            rate=s.rate, brazilian_rate=s.brazilian_rate)
    check_campaign(camp, workers, scheduler)
    for verify in s.verify_runs():
        for req in plan_eval(s, s.base, verify)[1]:
            check_request(req)
    return space


def jacobian_points(u, step: float) -> tuple[list[np.ndarray], np.ndarray]:
    """The forward-difference points around ``u`` (backward where a step would leave [0, 1])
    and the signed steps."""
    u = np.asarray(u, float)
    steps = np.where(u + step <= 1.0, step, -step)
    points = []
    for j, h in enumerate(steps):
        p = u.copy()
        p[j] += h
        points.append(p)
    return points, steps


def search(evals: Evaluations, s: CalibrationSettings, log=print) -> str:
    """The search: the base (and ``initial`` Latin-hypercube points), then bounded least
    squares (TRF) from the best of them. Returns why it stopped."""
    from scipy.optimize import least_squares
    from scipy.stats import qmc
    n = len(evals.space.names)
    start = [evals.space.start()]
    if s.initial:
        start += list(qmc.LatinHypercube(d=n, seed=s.seed).random(s.initial))
    try:
        evals.batch(start, "start")
    except BudgetSpent:
        return "budget spent"
    x0 = np.array(evals.best()["u"])

    def fun(u):
        return evals.residual_vector(evals.batch([u], "step")[0])

    def jac(u):
        points, steps = jacobian_points(u, s.step)
        center, *rows = evals.batch([u, *points], "jacobian")
        r0 = evals.residual_vector(center)
        return np.column_stack([(evals.residual_vector(r) - r0) / h for r, h in zip(rows, steps)])

    try:
        res = least_squares(fun, x0, jac=jac, bounds=(0.0, 1.0), method="trf", x_scale=1.0,
                            ftol=1e-3, xtol=1e-3, gtol=1e-6, max_nfev=100 * max(s.max_evals, 1))
    except BudgetSpent:
        return "budget spent"
    log(f"least squares: {res.message}")
    return f"converged: {res.message.rstrip('.')}"


def run_calibration(s: CalibrationSettings, out_dir, workers: int = 1, scheduler: str | None = None,
                    threads: int | None = None, log=print, overwrite: bool = False, evaluator=None,
                    batch: int = 1) -> dict:
    """Calibrate (module docstring); write OUT/calibration.json and calibration.md after every
    batch; return the record. ``evaluator``: jobs -> macros (RunEvaluator by default; a test
    gives a closed form). ``out_dir`` is locked while it runs (rundir). ``batch`` > 1: an
    evaluation's runs that can share a kernel step together (campaign.execute_runs)."""
    space = check_calibration(s, workers, scheduler, threads)
    check_campaign_dir(out_dir, overwrite)
    with locked(out_dir, note="calibration"):
        return _run_calibration(s, space, Path(out_dir), workers, scheduler, threads, log, overwrite, evaluator,
                                batch)


def _run_calibration(s, space, out, workers, scheduler, threads, log, overwrite, evaluator, batch=1) -> dict:
    from taichi_gcm.studies import calibrate_report as report
    out.mkdir(parents=True, exist_ok=True)
    threads = threads or max(1, (os.cpu_count() or 1) // max(workers, 1))
    runs = s.runs()
    custom = evaluator
    evaluator = evaluator or RunEvaluator(s, out, runs, workers, scheduler, threads, log, overwrite, batch)
    t0, cpu0 = time.time(), _cpu_s()
    n = len(space.names)
    record = dict(command=command(call_repr("taichi_gcm.studies.calibrate.run_calibration", str(out))),
                  settings=asdict(s), status="running")
    sessions = _sessions(out / "calibration.json")
    started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())

    def write():
        record.update(report.summary(evals, s, space), wall_s=time.time() - t0, cpu_s=_cpu_s() - cpu0)
        verified = sum(v["macros"].get("runs_made", 0) for v in record.get("verify") or [] if not v["reused"])
        now = dict(started_utc=started, command=record["command"], wall_s=record["wall_s"], cpu_s=record["cpu_s"],
                   evaluations_made=record["counts"]["evaluations_made"],
                   runs_made=record["counts"]["runs_made"] + verified)
        record["sessions"] = [*sessions, now]
        record["total"] = {k: sum(x[k] for x in record["sessions"]) for k in ("wall_s", "cpu_s", "runs_made")}
        write_json(out / "calibration.json", record)
        atomic_write(out / "calibration.md", report.format_markdown(record).encode())

    evals = Evaluations(out, space, s.targets, evaluator, runs, s.max_evals - (n if s.sensitivity else 0), log, write)
    record["status"] = search(evals, s, log)
    best = evals.best()
    evals.chosen = best["key"]
    if s.sensitivity:
        evals.budget = s.max_evals
        points, steps = jacobian_points(best["u"], s.step)
        rows = evals.batch(points, "sensitivity")
        record["sensitivity"] = report.sensitivity(evals, best, rows, steps)
    record["verify"] = []
    for vruns in s.verify_runs():
        vev = custom or RunEvaluator(s, out, vruns, workers, scheduler, threads, log, overwrite, batch)
        row = Evaluations(out, space, s.targets, vev, vruns, 1, log).batch([best["u"]], "verify")[0]
        record["verify"].append(dict(assembly=vruns["assembly"], disc=vruns["disc"],
                                     confinements_MPa=vruns["confinements_MPa"],
                                     **{k: row[k] for k in ("key", "dir", "macros", "residuals", "error", "reused")}))
        write()
    write()
    return record


def _sessions(path: Path) -> list[dict]:
    """The sessions an earlier calibration.json in this directory records (a restart adds one)."""
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return []
    if "sessions" in old:
        return list(old["sessions"])
    keys = ("wall_s", "cpu_s")
    return [dict(command=old.get("command"), runs_made=old.get("counts", {}).get("runs_made", 0),
                 **{k: old.get(k, 0.0) for k in keys})] if all(k in old for k in keys) else []


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (pool workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system
