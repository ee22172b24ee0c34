"""The Table 2 campaign: for each parameter set, a uniaxial test, triaxial tests at a
set of confinements and a Brazilian test; the macro properties beside the paper's.

Independent runs go to a local process pool (default) or, given a scheduler address,
to a Dask distributed cluster (optional extra ``taichi-gcm[dask]``). Assemblies are
made (or taken from the cache) once in the calling process before any run starts.
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from multiprocessing import get_context
from pathlib import Path

from taichi_gcm.engine.schema import DEFAULT_CRACKED_CONTACT
from taichi_gcm.errors import GcmError, InputError, RunDirError
from taichi_gcm.labtests import BRAZILIAN, TRIAXIAL, UNIAXIAL, lab_test, peak_reached
from taichi_gcm.runner.request import RunRequest, default_assembly, load_assembly, resolve_material
from taichi_gcm.labtests.measure import mohr_coulomb, secant_friction_angles
from taichi_gcm.rundir.provenance import call_repr, command
from taichi_gcm.rundir.lock import check_campaign_dir, locked, stale_results
from taichi_gcm.rundir.reader import read_result
from taichi_gcm.rundir.writer import atomic_write, write_json

# the paper's Table 2 and the rock (SPEC §6)
PAPER_TABLE2 = {
    "GCM-A1": dict(E_GPa=72.8, nu=0.19, qu_MPa=202.1, phi_deg=44, c_MPa=42.5, sigma_t_MPa=28.7, qu_over_sigma_t=7.0),
    "GCM-A2": dict(E_GPa=72.7, nu=0.24, qu_MPa=201.6, phi_deg=40, c_MPa=47.5, sigma_t_MPa=28.5, qu_over_sigma_t=7.1),
    "GCM-B1": dict(E_GPa=74.0, nu=0.18, qu_MPa=205.5, phi_deg=46, c_MPa=41.6, sigma_t_MPa=26.4, qu_over_sigma_t=7.8),
    "GCM-B2": dict(E_GPa=73.5, nu=0.23, qu_MPa=203.3, phi_deg=43, c_MPa=43.9, sigma_t_MPa=24.3, qu_over_sigma_t=8.4),
}
ROCK = dict(E_GPa=69.0, nu=0.26, qu_MPa=200.0, phi_deg=59.0, c_MPa=30.0, sigma_t_MPa=9.3, qu_over_sigma_t=21.5)
COLUMNS = ("E_GPa", "nu", "qu_MPa", "phi_deg", "c_MPa", "sigma_t_MPa", "qu_over_sigma_t")
# the keys of a run's result.json that gathering finished runs into a table reads (tools/table2_docs.py)
RESULT_KEYS = ("params", "assembly", "confinement_MPa", "layout", "rate_m_per_step", "peak_MPa", "steps", "wall_s",
               "status")
DEFAULT_CONFINEMENTS = (5.0, 10.0, 20.0, 40.0)


@dataclass(frozen=True)
class CampaignSettings:
    """What a campaign runs. ``assembly``/``disc``: override the sets' own assemblies
    (e.g. "small" and "tiny-disc" for a quick campaign)."""

    sets: tuple = ("GCM-A1", "GCM-A2", "GCM-B1", "GCM-B2", "GCM-A3")
    confinements_MPa: tuple = DEFAULT_CONFINEMENTS
    assembly: str | None = None
    disc: str | None = None
    layout: str = "gcm5"
    cracked_contact: str = DEFAULT_CRACKED_CONTACT
    rate: float | None = None
    brazilian_rate: float | None = None
    record_every: int = 100


def plan(settings: CampaignSettings) -> list[RunRequest]:
    """The runs of a campaign, in a fixed order."""
    runs = []
    for name in settings.sets:
        resolve_material(name)                                    # fail early on a bad name
        cyl = settings.assembly or default_assembly(UNIAXIAL.name, name)
        disc = settings.disc or default_assembly(BRAZILIAN.name, name)
        common = dict(params=name, layout=settings.layout, cracked_contact=settings.cracked_contact,
                      record_every=settings.record_every)
        runs.append(RunRequest(test=UNIAXIAL.name, assembly=cyl, rate=settings.rate, **common))
        for c in settings.confinements_MPa:
            runs.append(RunRequest(test=TRIAXIAL.name, assembly=cyl, confinement_MPa=float(c), rate=settings.rate,
                                   **common))
        runs.append(RunRequest(test=BRAZILIAN.name, assembly=disc, rate=settings.brazilian_rate, **common))
    return runs


SCHEDULER_TIMEOUT_S = 5.0     # how long --scheduler may take to accept a connection


def check_campaign(settings: CampaignSettings, workers: int = 1, scheduler: str | None = None) -> list[RunRequest]:
    """Every input of a campaign, before its directory is made or genesis runs: the sets
    (at least one, each once), the confinements, the worker count (at most 4 x the usable
    cores, as --threads), each run's request (runner.request.check_request) and, with
    ``scheduler``, that a scheduler answers there. Returns the plan; InputError otherwise."""
    from taichi_gcm.engine.backend import check_threads
    from taichi_gcm.runner.request import check_request
    if not settings.sets:
        raise InputError("--sets names no parameter set; give e.g. --sets GCM-A1,GCM-B1")
    twice = sorted({s for s in settings.sets if settings.sets.count(s) > 1})
    if twice:
        raise InputError(f"--sets names {', '.join(twice)} more than once")
    bad = [c for c in settings.confinements_MPa if not (isinstance(c, (int, float)) and math.isfinite(c) and c > 0)]
    if not settings.confinements_MPa or bad:
        raise InputError(f"--confinements must be finite confinements > 0 MPa, got "
                         f"{', '.join(f'{c:g}' for c in settings.confinements_MPa) or 'none'}")
    check_threads(workers, "--workers")
    runs = plan(settings)
    for request in runs:
        check_request(request)
    if scheduler is not None:
        check_scheduler(scheduler)
    return runs


def check_scheduler(address: str) -> None:
    """A Dask scheduler address (tcp://HOST:PORT or HOST:PORT) where something accepts a
    connection within SCHEDULER_TIMEOUT_S, and the dask extra installed; InputError
    naming --scheduler otherwise. Other schemes (tls, inproc, ucx...) are left to Dask."""
    import importlib.util
    import socket
    if importlib.util.find_spec("distributed") is None:
        raise InputError("--scheduler needs the dask extra: pip install 'taichi-gcm[dask]'")
    text = str(address).strip()
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    if scheme != "tcp":
        return
    host, _, port = rest.rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InputError(f"--scheduler {address!r}: expected an address such as tcp://HOST:8786")
    try:
        socket.create_connection((host, int(port)), timeout=SCHEDULER_TIMEOUT_S).close()
    except OSError as exc:
        raise InputError(f"--scheduler {address}: no scheduler answers there "
                         f"({exc.strerror or exc})") from None


def run_dir_name(req: RunRequest) -> str:
    """SET-TEST[-CONFINEMENT]; a set from a parameter file (FILE.toml:SET) by its name."""
    tail = f"-{req.confinement_MPa:g}MPa" if lab_test(req.test).membrane else ""
    return f"{req.params.split(':')[-1]}-{req.test}{tail}"


def _worker(reqs, out_dirs, threads: int, command=None) -> list[dict]:
    """One unit of work in a worker process (initialises Taichi there): a run, or a batch of
    runs stepped together (``run_unit``); their directories were checked by the campaign."""
    from taichi_gcm.engine.backend import init
    init("cpu", threads=threads)
    return run_unit(reqs, out_dirs, command)


def run_unit(reqs, out_dirs, command=None) -> list[dict]:
    """One request alone (``request.run_request``), or several on one batch
    (``runner.batch.run_requests``: each scene's numbers are its run alone's); the first
    failure is raised once every scene of the batch has ended."""
    if len(reqs) == 1:
        from taichi_gcm.runner.request import run_request
        return [run_request(reqs[0], out_dirs[0], overwrite=True, command=command)]
    from taichi_gcm.runner.batch import run_requests
    results = run_requests(list(reqs), list(out_dirs), overwrite=True, command=command)
    for res in results:
        if isinstance(res, BaseException):
            raise res
    return results


def batch_key(req: RunRequest) -> tuple:
    """What the scenes of one batch must share (engine/batch.check_batchable), read off a
    request: the parameter set (bond law and contact material), layout, cracked contact,
    contact order, damping, record interval and whether the test has a servo membrane."""
    return (req.params, req.layout, req.cracked_contact, req.contact_order, req.alpha, req.record_every,
            lab_test(req.test).membrane)


def units(runs, batch: int) -> list[list[int]]:
    """The runs (indices) in units of work: up to ``batch`` runs of one ``batch_key`` each, in
    the order of their first run; a run with the energy budget (not batchable) alone."""
    groups: dict = {}
    for i, r in enumerate(runs):
        key = ("alone", i) if batch <= 1 or r.energy or r.contact_order != "index" else batch_key(r)
        groups.setdefault(key, []).append(i)
    return [idx[j:j + batch] for idx in groups.values() for j in range(0, len(idx), max(batch, 1))]


def run_campaign(settings: CampaignSettings, out_dir, workers: int = 1, scheduler: str | None = None,
                 log=print, overwrite: bool = False, batch: int = 1) -> dict:
    """Run every test of the campaign; write table2.json and table2.md; return the table.

    A restarted campaign reuses the finished runs of the same requests in ``out_dir`` and
    redoes unfinished ones; a run directory holding a finished run of other settings is
    refused unless ``overwrite``. ``out_dir`` is locked while the campaign runs (rundir).
    ``batch`` > 1: up to that many runs that can share a kernel (a set's triaxials; its
    uniaxial and Brazilian tests) step together on one batch, with the same numbers
    (docs/performance.md, "Many specimens at once": on this project's CPU it does not pay)."""
    check_campaign_dir(out_dir, overwrite)
    with locked(out_dir, note="table2 campaign"):
        return _run_campaign(settings, Path(out_dir), workers, scheduler, log, overwrite, batch)


def _run_campaign(settings, out, workers, scheduler, log, overwrite, batch=1) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    runs = plan(settings)
    for name in sorted({r.assembly for r in runs}):               # genesis once, here
        load_assembly(name)
    t0 = time.time()
    threads = max(1, (os.cpu_count() or 1) // max(workers, 1))
    results = _execute(runs, out, workers, scheduler, threads, log, overwrite, batch)
    table = summarise(settings, runs, results)
    table["campaign_wall_s"] = time.time() - t0
    table["settings"] = asdict(settings)
    write_json(out / "table2.json", table)
    atomic_write(out / "table2.md", format_markdown(table).encode())
    return table


def _iso_settle(res: dict) -> float:
    """The isotropic stage's creep tolerance a confined test's result ran with: null (infinite) or
    absent (a run from before the tolerance existed) is the force tolerance alone, inf."""
    value = res.get("load_settings", {}).get("iso_settle")
    return math.inf if value is None else float(value)


def finished_result(req: RunRequest, run_dir) -> dict | None:
    """The result.json a previous campaign left in ``run_dir`` if it is a finished run
    of this very request (same test, set, assembly, confinement, layout, rate, damping;
    a run the strain cap stopped counts only if its cap was at least the request's);
    None otherwise, so a restarted campaign redoes only what is missing."""
    from taichi_gcm.labtests import lab_test
    from taichi_gcm.labtests.loading import LoadSettings
    load = LoadSettings(rate=req.rate, max_strain=req.max_strain, rate_control=req.rate_control)
    try:
        res = read_result(run_dir)
    except RunDirError:                                  # none, or unreadable: run it again
        return None
    try:
        material = resolve_material(req.params)          # the rate defaults depend on its law
    except InputError:
        return None
    rate = load.rate_for(req.test, material)
    same = (isinstance(res, dict) and res.get("status") not in (None, "interrupted")
            and res.get("test") == req.test and res.get("params") == req.params.split(":")[-1]
            and res.get("assembly") == req.assembly and res.get("layout") == req.layout
            and res.get("cracked_contact", "bond") == req.cracked_contact
            and res.get("contact_order", "grid") == req.contact_order
            and res.get("load_settings", {}).get("membrane", "fixed") == req.membrane
            and res.get("rate_control", "fixed") == load.rate_control_for(req.test, material)
            and (not lab_test(req.test).membrane or _iso_settle(res) == req.iso_settle)
            and math.isclose(res.get("confinement_MPa", -1.0), req.confinement_MPa, abs_tol=1e-9)
            and math.isclose(res.get("rate_m_per_step", -1.0), rate, rel_tol=1e-9)
            and math.isclose(res.get("alpha", -1.0), req.alpha, rel_tol=1e-12))
    if same and res.get("status") == "strain cap":
        cap = load.max_strain_for(req.test)
        same = res.get("load_settings", {}).get("max_strain", 0.0) >= cap * (1 - 1e-12)
    return res if same else None


def _execute(runs, out, workers, scheduler, threads, log, overwrite=False, batch=1):
    cmd = command(call_repr("taichi_gcm.studies.campaign.run_campaign", str(out)))
    return execute_runs(runs, [str(out / run_dir_name(r)) for r in runs], workers, scheduler, threads, log,
                        overwrite, cmd, batch)


def execute_runs(runs, dirs, workers, scheduler, threads, log, overwrite=False, cmd=None,
                 batch: int = 1) -> list[dict]:
    """Each request of ``runs`` into its directory of ``dirs``: a finished run of the same
    request there is reused (``finished_result``), the rest run in one go (process pool,
    Dask, or this process), ``batch`` > 1 of them at a time on one batch where they can share
    a kernel (``units``; the same numbers as alone); a directory holding a finished run of
    other settings is refused before any run starts unless ``overwrite``. Returns the result
    dicts in order."""
    done = {i: finished_result(r, d) for i, (r, d) in enumerate(zip(runs, dirs))}
    done = {i: res for i, res in done.items() if res is not None}
    for i in sorted(done):
        log(f"reused {run_dir_name(runs[i])}: a finished run of the same request is in {dirs[i]}")
    todo = [i for i in range(len(runs)) if i not in done]
    stale_results([dirs[i] for i in todo], overwrite)           # before any run starts
    fresh = _execute_all([runs[i] for i in todo], [dirs[i] for i in todo], workers, scheduler, threads, log, cmd,
                         batch)
    done.update(zip(todo, fresh))
    return [done[i] for i in range(len(runs))]


def run_or_reuse(req: RunRequest, run_dir, overwrite: bool = False, log=lambda *_: None) -> dict:
    """One request into ``run_dir`` in this process: a finished run of this very request
    there (a restarted study or benchmark) is reused with its own wall time; a finished run
    of other settings is refused unless ``overwrite`` (``execute_runs`` of one run)."""
    return execute_runs([req], [str(run_dir)], 1, None, None, log, overwrite)[0]


def _execute_all(runs, dirs, workers, scheduler, threads, log, cmd=None, batch: int = 1):
    if not runs:
        return []
    work = units(runs, batch)
    args = [([runs[i] for i in u], [dirs[i] for i in u]) for u in work]

    def done(unit, unit_results):
        for i, res in zip(unit, unit_results):
            log(f"done {run_dir_name(runs[i])}: peak {res.get('peak_MPa', float('nan')):.1f} MPa "
                f"({res['wall_s']:.0f} s)" + (f", batch of {len(unit)}" if len(unit) > 1 else ""))
        return unit_results

    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise InputError("--scheduler needs the dask extra: pip install 'taichi-gcm[dask]'") from None
        with Client(scheduler) as client:
            futures = [client.submit(_worker, r, d, threads, cmd, pure=False) for r, d in args]
            unit_results = client.gather(futures)
    elif workers > 1:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            futures = [pool.submit(_worker, r, d, threads, cmd) for r, d in args]
            unit_results = [done(u, f.result()) for u, f in zip(work, futures)]
    else:
        unit_results = [done(u, run_unit(r, d, cmd)) for u, (r, d) in zip(work, args)]
    results: list = [None] * len(runs)
    for u, res in zip(work, unit_results):
        for i, one in zip(u, res):
            results[i] = one
    return results


def summarise(settings, runs, results) -> dict:
    """Per set: E, nu, q_u (uniaxial), phi and c (Mohr-Coulomb over the uniaxial and
    triaxial peaks), sigma_t (Brazilian), q_u / sigma_t, and the wall time of each run."""
    table = {"sets": {}}
    for name in settings.sets:
        mine = [(r, res) for r, res in zip(runs, results) if r.params == name]
        uni = next(res for r, res in mine if lab_test(r.test) is UNIAXIAL)
        bra = next(res for r, res in mine if lab_test(r.test) is BRAZILIAN)
        # a run stopped by a strain or step cap before its stress fell has no peak: its
        # largest stress is not a strength, so it stays out of the Mohr-Coulomb fit
        tri = [(r, res) for r, res in mine if lab_test(r.test) is TRIAXIAL]
        capped = [r.confinement_MPa for r, res in tri if not peak_reached(res)]
        s3 = [0.0] + [r.confinement_MPa for r, res in tri if peak_reached(res)]
        s1 = [uni["peak_MPa"]] + [res["peak_MPa"] for r, res in tri if peak_reached(res)]
        try:
            mc = mohr_coulomb(s3, s1)
        except GcmError:
            mc = dict(phi_deg=math.nan, c=math.nan, q=math.nan, N=math.nan)
        row = dict(E_GPa=uni.get("E_GPa"), nu=uni.get("nu"), qu_MPa=uni["peak_MPa"], phi_deg=mc["phi_deg"],
                   c_MPa=mc["c"], sigma_t_MPa=bra["sigma_t_MPa"],
                   qu_over_sigma_t=uni["peak_MPa"] / bra["sigma_t_MPa"] if bra["sigma_t_MPa"] else math.nan,
                   mohr_coulomb=dict(q_MPa=mc["q"], N=mc["N"]), peaks=dict(sigma3_MPa=s3, sigma1_MPa=s1),
                   no_peak_confinements_MPa=capped, secant=secant_friction_angles(s3, s1),
                   assembly=uni["assembly"], disc=bra["assembly"],
                   wall_s={run_dir_name(r): res["wall_s"] for r, res in mine},
                   steps={run_dir_name(r): res["steps"] for r, res in mine})
        table["sets"][name] = row
    return table


def format_markdown(table: dict) -> str:
    """table2.md: this project's numbers beside the paper's Table 2 and the rock's."""
    head = "| set | source | " + " | ".join(COLUMNS) + " |"
    lines = ["# Table 2 reproduced", "", head, "|" + "---|" * (len(COLUMNS) + 2)]
    fmt = lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}"
    for name, row in table["sets"].items():
        lines.append(f"| {name} | taichi-gcm ({row['assembly']}) | " + " | ".join(fmt(row[c]) for c in COLUMNS) + " |")
        paper = PAPER_TABLE2.get(name)
        if paper:
            lines.append(f"| | paper | " + " | ".join(fmt(paper[c]) for c in COLUMNS) + " |")
            diff = []
            for c in COLUMNS:
                mine, ref = row[c], paper[c]
                diff.append("" if mine is None or (isinstance(mine, float) and math.isnan(mine))
                            else f"{100 * (mine - ref) / ref:+.0f}%")
            lines.append("| | difference | " + " | ".join(diff) + " |")
    lines.append("| rock | Lac du Bonnet | " + " | ".join(fmt(ROCK[c]) for c in COLUMNS) + " |")
    for name, row in table["sets"].items():
        if row.get("no_peak_confinements_MPa"):
            lines.append(f"\n{name}: no peak within the strain cap at "
                         + ", ".join(f"{c:g}" for c in row["no_peak_confinements_MPa"])
                         + " MPa confinement (still hardening); left out of the Mohr-Coulomb fit.")
    for name, row in table["sets"].items():
        if len(row.get("secant", [])) > 1:
            lines.append(f"\n{name}: friction angle between consecutive confinements: " + ", ".join(
                f"{a:g}-{b:g} MPa {seg['phi_deg']:.1f}°" for seg in row["secant"] for a, b in [seg["sigma3_MPa"]]))
    lines += ["", "Wall time per run (s):", ""]
    for name, row in table["sets"].items():
        lines.append(f"- {name}: " + ", ".join(f"{k.split('-', 2)[-1]} {v:.0f}" for k, v in row["wall_s"].items()))
    return "\n".join(lines) + "\n"
