"""Step-loop throughput of taichi-gcm side by side with the YADE peer, on the same assembly.

    python -m benchmarks.step_rate                       # the full matrix (~10-15 min here)
    python -m benchmarks.step_rate --quick               # coarse only, 2 threads
    python -m benchmarks.step_rate --specimens coarse fine --layouts gcm5 --threads 2
    python -m benchmarks.step_rate --json out.json       # also write the raw records
    python -m benchmarks.step_rate --quick --storages ndarray fields   # both storages, one call
    python -m benchmarks.step_rate --quick --params GCM-A1 GCM-G3       # brittle against softening law

Each taichi-gcm measurement runs in a fresh process (Taichi's ``cpu_max_num_threads`` is
fixed at ``ti.init``): it builds the uniaxial lab scene on the specimen (two platens,
unbonded-contact search on, GCM-A1, quasi-static), moves the top platen at the default
rate, runs 200 untimed warm-up steps (compilation, first contact build) and then times
whole ``Solver.step`` calls (host synchronisations every 200 steps and any contact
rebuild included) for at least ``--seconds``. YADE runs its peer harness
(``ucs_yade.py --steps``, timing mode, ``--law cohfrict``: one interaction per bond with
bending/twisting moments, the closest YADE law to ours) on the very same ``.npz`` in the
same call, interleaved with ours so both see the same machine load.

Reported: steps/s, ms/step, ns per bond point (step time / (bonds x points per bond)),
peak resident memory of the process (ru_maxrss) and the ratio of our steps/s to YADE's
at the same thread count.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPECIMENS = ("coarse", "fine", "s125k", "s1m")
YADE_STEPS = {"coarse": 400, "fine": 200, "s125k": 30, "s1m": 0}


# ---------------------------------------------------------------------------- worker
def worker(cfg: dict) -> dict:
    """One measurement in this (fresh) process: returns a JSON-able record."""
    t_start = time.perf_counter()
    from taichi_gcm.engine import backend
    backend.init(cfg.get("arch", "cpu"), threads=cfg["threads"], precision=cfg["precision"])
    import numpy as np
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.runner.scene import SceneSettings, build_scene
    from taichi_gcm.engine.solver import Solver
    from benchmarks.specimens import specimen
    d = specimen(cfg["specimen"])
    geometry = {"kind": "cylinder", "diameter": float(d["diameter"]), "height": float(d["height"])}
    edges = np.sort(np.asarray(d["edges"], np.int64), axis=1)
    t0 = time.perf_counter()
    scene = build_scene("uniaxial", d["x"], d["r"], edges, geometry, parameter_set(cfg.get("params", "GCM-A1")),
                        SceneSettings(layout=cfg["layout"], energy=cfg.get("energy", False)))
    storage, _, order = cfg.get("storage", "auto").partition("-")      # e.g. "fields-aos"
    sv = Solver(scene.model, storage=None if storage == "auto" else storage, field_layout=order or None)
    sv.state.set_wall_velocity([scene.top], [[0.0, 0.0, -0.25e-8]])
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    sv.step(cfg["warmup"])
    t_warm = time.perf_counter() - t0
    # timed window: whole Solver.step calls until at least cfg["seconds"] have passed
    chunk = cfg["chunk"]
    steps, wall = 0, 0.0
    load0 = os.getloadavg()[0]
    cpu0 = time.process_time()
    rebuilds0 = sv.rebuilds
    while wall < cfg["seconds"] or steps < cfg["min_steps"]:
        t0 = time.perf_counter()
        sv.step(chunk)
        wall += time.perf_counter() - t0
        steps += chunk
    cpu = time.process_time() - cpu0
    load1 = os.getloadavg()[0]
    m = scene.model
    bond_points = m.n_bonds * m.n_points
    x = sv.state.positions()
    return dict(cfg, n_particles=m.n_particles, n_bonds=m.n_bonds, n_points=m.n_points,
                steps=steps, wall_s=wall, steps_per_s=steps / wall, ms_per_step=1e3 * wall / steps,
                cpu_ms_per_step=1e3 * cpu / steps, cpu_steps_per_s=steps * cfg["threads"] / cpu,
                ns_per_bond_point=1e9 * wall / steps / bond_points,
                rss_peak_MiB=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                taichi_MiB=(sum(m.memory_bytes().values()) + sum(sv.state.memory_bytes().values())) / 2 ** 20,
                build_s=t_build, warmup_s=t_warm, process_s=time.perf_counter() - t_start,
                rebuilds=sv.rebuilds - rebuilds0, load=(load0, load1),
                storage_used=sv.storage + (f"-{sv.field_layout}" if sv.storage == "fields" else ""),
                top_force=float(sv.state.wall_forces()[scene.top]),
                x_checksum=float(np.abs(x - d["x"]).sum()))


def run_ours(cfg: dict, timeout: float = 900) -> dict:
    """A worker in a fresh process (thread count and precision are per-process in Taichi)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "benchmarks.step_rate", "--worker", json.dumps(cfg)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    for line in proc.stdout.splitlines()[::-1]:
        if line.startswith("RECORD "):
            return json.loads(line[7:])
    return dict(cfg, error=(proc.stderr or proc.stdout).strip().splitlines()[-3:] or ["no output"])


# ---------------------------------------------------------------------------- YADE
def yade_binary():
    return shutil.which("yade")


def yade_dir(work: Path) -> Path:
    """A writable copy of the peer harness (shared/ may be read-only)."""
    from benchmarks.specimens import PEER
    dst = work / "yade-peer"
    if not dst.is_dir():
        dst.mkdir(parents=True)
        for name in ("ucs_yade.py", "make_specimen.py", "run_timing.sh"):
            shutil.copy2(PEER / name, dst / name)
    return dst


def run_yade(specimen_name: str, threads: int, steps: int, work: Path, law: str = "cohfrict",
             timeout: float = 1200) -> dict:
    """The peer harness in timing mode, twice (``steps`` and ``steps // 10``): wall-time
    steps/s from the long run's own timer, and the CPU time per step from the difference
    of the two processes' CPU times (setup and warm-up cancel), which the load of a shared
    machine perturbs much less."""
    short = max(10, steps // 10)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rec_short = _run_yade_once(specimen_name, threads, short, work, law, timeout)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rec = _run_yade_once(specimen_name, threads, steps, work, law, timeout)
    c2 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_short = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
    cpu_long = (c2.ru_utime + c2.ru_stime) - (c1.ru_utime + c1.ru_stime)
    if "error" not in rec and "error" not in rec_short:
        per_step = (cpu_long - cpu_short) / (steps - short)
        rec["cpu_ms_per_step"] = 1e3 * per_step
        rec["cpu_steps_per_s"] = threads / per_step
    return rec


def _run_yade_once(specimen_name, threads, steps, work, law, timeout):
    from benchmarks.specimens import specimen_file
    folder = yade_dir(work)
    spec = specimen_file(specimen_name, folder)
    out = folder / "runs" / f"bench_{specimen_name}_{law}_j{threads}"
    out.parent.mkdir(exist_ok=True)
    cmd = [yade_binary(), "-n", f"-j{threads}", "-x", "ucs_yade.py", "--specimen", str(spec), "--law", law,
           "--steps", str(steps), "--rate", "0.5", "--out", str(out)]
    load0 = os.getloadavg()[0]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return dict(code="yade", specimen=specimen_name, threads=threads, error=[f"timeout {timeout}s"])
    rec = dict(code="yade", specimen=specimen_name, threads=threads, law=law, process_s=time.perf_counter() - t0,
               load=(load0, os.getloadavg()[0]))
    for line in proc.stdout.splitlines()[::-1]:
        if line.startswith("RESULT "):
            rec.update(json.loads(line[7:]))
            return rec
    rec["error"] = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
    return rec


# ---------------------------------------------------------------------------- driver
def machine() -> dict:
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2 ** 30
    import taichi as ti
    return dict(cpu=cpu, cores=os.cpu_count(), memory_GiB=round(mem, 1), python=platform.python_version(),
                taichi=".".join(map(str, ti.__version__)), system=platform.platform())


def plan(args) -> list[dict]:
    """The measurement matrix (scaled specimens: f64, fewer thread counts and steps)."""
    cfgs = []
    for spec in args.specimens:
        big = spec in ("s125k", "s1m")
        for layout in args.layouts:
            if spec == "s1m" and layout != "gcm5" and not args.full:
                continue                       # the million: gcm5 only (minutes to build)
            for precision in args.precisions:
                if spec != "coarse" and precision != "f64" and not args.full:
                    continue                   # f32 mode: coarse only (see docs/performance.md)
                for threads, storage, energy, params in ((t, s, e, m) for t in args.threads for s in args.storages
                                                         for e in args.energy for m in args.params):
                    if big and threads != max(args.threads) and not args.full:
                        continue
                    cfgs.append(dict(code="taichi-gcm", specimen=spec, layout=layout, precision=precision,
                                     threads=threads, storage=storage, energy=energy == "on", params=params, warmup=200 if not big else (10 if spec == "s125k" else 2),
                                     chunk=200 if not big else (10 if spec == "s125k" else 3),
                                     seconds=args.seconds if not big else 0.0,
                                     min_steps=200 if not big else (30 if spec == "s125k" else 3)))
    return cfgs


def summarise(records: list[dict]) -> list[dict]:
    """Median over repeats; ratio against YADE at the same specimen and thread count."""
    groups = {}
    for r in records:
        if "error" in r:
            continue
        key = (r["code"], r["specimen"], r.get("layout", "-"), r.get("precision", "f64"), r["threads"],
               r.get("storage_used", "-"), r.get("energy", False), r.get("params", "GCM-A1"))
        groups.setdefault(key, []).append(r)
    rows = []
    for key, rs in groups.items():
        code, spec, layout, precision, threads, storage, energy, params = key
        sps = statistics.median(r["steps_per_s"] for r in rs)
        cps = [r["cpu_steps_per_s"] for r in rs if "cpu_steps_per_s" in r]
        row = dict(code=code, specimen=spec, layout=layout, precision=precision, threads=threads, storage=storage,
                   energy=energy, params=params, steps_per_s=sps, repeats=len(rs), n_particles=rs[0].get("n_particles", rs[0].get("N")),
                   n_bonds=rs[0].get("n_bonds", rs[0].get("bonds")),
                   rss_peak_MiB=max(r.get("rss_peak_MiB", 0.0) for r in rs) if code != "yade" else None,
                   load=statistics.mean(sum(r.get("load", (0, 0))) / 2 for r in rs))
        if cps:
            row["cpu_steps_per_s"] = statistics.median(cps)
        if code == "taichi-gcm":
            row["ns_per_bond_point"] = 1e9 / sps / (rs[0]["n_bonds"] * rs[0]["n_points"])
            row["build_s"] = statistics.median(r["build_s"] for r in rs)
        else:
            row["ns_per_bond_point"] = 1e9 / sps / rs[0]["bonds"]
            row["ns_per_interaction"] = statistics.median(r["ns_per_interaction_step"] for r in rs)
        rows.append(row)
    for row in rows:
        if row["code"] != "taichi-gcm":
            continue
        peer = [y for y in rows if y["code"] == "yade" and y["specimen"] == row["specimen"]
                and y["threads"] == row["threads"]]
        if peer:
            row["vs_yade"] = row["steps_per_s"] / peer[0]["steps_per_s"]
            if "cpu_steps_per_s" in row and "cpu_steps_per_s" in peer[0]:
                row["vs_yade_cpu"] = row["cpu_steps_per_s"] / peer[0]["cpu_steps_per_s"]
    return rows


def scaling_exponent(rows: list[dict], layout: str, threads: int, key: str = "cpu_steps_per_s"):
    """Least-squares slope of log(step time) against log(particles), taichi-gcm f64
    (CPU-time step rate by default: the load of a shared machine varies between rows)."""
    import numpy as np
    mine = [r for r in rows if key in r and r["code"] == "taichi-gcm" and r["layout"] == layout
            and r["precision"] == "f64" and r["threads"] == threads]
    if len({r.get("storage") for r in mine}) > 1:             # a storage comparison: the default's rows
        present = {r.get("storage") for r in mine}
        default = next((s for s in ("fields-soa", "fields") if s in present), mine[0].get("storage"))
        mine = [r for r in mine if r.get("storage") == default]
    pts = sorted((r["n_particles"], 1.0 / r[key]) for r in mine)
    if len({n for n, _ in pts}) < 2:
        return None
    n, t = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(n, t, 1)[0]), pts


def table(rows: list[dict]) -> str:
    lines = ["| code | specimen | particles | bonds | layout | precision | storage | threads | steps/s "
             "| ns/bond point | peak RSS MiB | vs YADE | CPU-time steps/s | vs YADE (CPU time) | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    order = {s: i for i, s in enumerate(SPECIMENS)}
    for r in sorted(rows, key=lambda r: (order.get(r["specimen"], 9), r["code"] != "yade", r["layout"],
                                         r["precision"], r.get("storage", "-"), r["threads"])):
        ratio = f"{r['vs_yade']:.1f}x" if "vs_yade" in r else ""
        cratio = f"{r['vs_yade_cpu']:.1f}x" if "vs_yade_cpu" in r else ""
        csps = f"{r['cpu_steps_per_s']:.1f}" if "cpu_steps_per_s" in r else ""
        rss = f"{r['rss_peak_MiB']:.0f}" if r.get("rss_peak_MiB") else "n/a"
        lines.append(f"| {r['code']} | {r['specimen']} | {r['n_particles']:,} | {r['n_bonds']:,} | {r['layout']} "
                     f"| {r['precision']} | {r.get('storage', '-')}{' +energy' if r.get('energy') else ''}"
                     f"{' ' + r['params'] if r.get('params', 'GCM-A1') != 'GCM-A1' else ''} | {r['threads']} | {r['steps_per_s']:.1f} | {r['ns_per_bond_point']:.1f} "
                     f"| {rss} | {ratio} | {csps} | {cratio} | {r['load']:.1f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--worker", help=argparse.SUPPRESS)
    p.add_argument("--specimens", nargs="+", default=list(SPECIMENS), choices=SPECIMENS)
    p.add_argument("--layouts", nargs="+", default=["pcm", "gcm5"])
    p.add_argument("--precisions", nargs="+", default=["f64"], choices=["f64"],
                   help="f64 only: backend.init refuses f32 (typed f32 storage is future work)")
    p.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    p.add_argument("--storages", nargs="+", default=["auto"],
                   choices=["auto", "ndarray", "fields", "fields-aos", "fields-soa"],
                   help="where the hot arrays live (Solver(storage=..., field_layout=...); auto: fields "
                        "from solver.FIELDS_FROM bond points + particles on, SoA order)")
    p.add_argument("--energy", nargs="+", default=["off"], choices=["off", "on"],
                   help="the energy budget's accumulators compiled in (Features.energy); 'off on' measures both")
    p.add_argument("--params", nargs="+", default=["GCM-A1"],
                   help="parameter sets (e.g. GCM-A1 GCM-G3: the brittle law against the softening one, same call)")
    p.add_argument("--seconds", type=float, default=3.0, help="minimum timed wall time per measurement")
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--full", action="store_true",
                   help="every combination also on the scaled specimens (default: f32 on coarse only, "
                        "scaled specimens at the largest thread count, the million with gcm5 only)")
    p.add_argument("--no-yade", action="store_true")
    p.add_argument("--yade-law", default="cohfrict", choices=["cohfrict", "jcfpm"])
    p.add_argument("--quick", action="store_true", help="coarse, f64, 2 threads, both layouts")
    p.add_argument("--work", default="/tmp/taichi-gcm-bench")
    p.add_argument("--json", help="write the raw records and summary here")
    args = p.parse_args(argv)
    if args.worker:
        rec = worker(json.loads(args.worker))
        print("RECORD " + json.dumps(rec), flush=True)
        return 0
    if args.quick:
        args.specimens, args.precisions, args.threads = ["coarse"], ["f64"], [2]
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    have_yade = bool(yade_binary()) and not args.no_yade
    records = []
    t_all = time.perf_counter()
    for rep in range(args.repeats):
        for spec in args.specimens:
            cfgs = [c for c in plan(args) if c["specimen"] == spec]
            yade_jobs = [t for t in args.threads if have_yade and YADE_STEPS[spec] > 0
                         and (spec == "coarse" or spec == "fine" or t == max(args.threads) or args.full)]
            # interleave: ours and YADE's alternate so both see the same load
            queue = []
            for i, c in enumerate(cfgs):
                queue.append(("ours", c))
                if yade_jobs and i % max(1, len(cfgs) // len(yade_jobs)) == 0:
                    queue.append(("yade", yade_jobs.pop(0)))
            queue += [("yade", t) for t in yade_jobs]
            for kind, job in queue:
                if kind == "ours":
                    rec = run_ours(job)
                    tag = (f"{job['specimen']} {job['layout']} {job['precision']} {job['storage']} j{job['threads']}"
                           + (" energy" if job.get("energy") else "")
                           + (f" {job['params']}" if job.get("params", "GCM-A1") != "GCM-A1" else ""))
                else:
                    rec = run_yade(spec, job, YADE_STEPS[spec], work, args.yade_law)
                    tag = f"{spec} YADE {args.yade_law} j{job}"
                records.append(rec)
                if "error" in rec:
                    print(f"  {tag}: ERROR {rec['error']}", file=sys.stderr, flush=True)
                else:
                    print(f"  {tag}: {rec['steps_per_s']:.1f} steps/s (load {rec['load'][0]:.1f})",
                          file=sys.stderr, flush=True)
    rows = summarise(records)
    print(table(rows))
    exps = {}
    for layout in args.layouts:
        for threads in args.threads:
            e = scaling_exponent(rows, layout, threads)
            if e:
                exps[f"{layout} j{threads}"] = e[0]
                print(f"exponent of step time vs particles, {layout} {threads} thread(s): {e[0]:.3f}")
    summary = dict(machine=machine(), command="python -m benchmarks.step_rate " + " ".join(argv or sys.argv[1:]),
                   yade=("yade " + args.yade_law) if have_yade else None, total_s=time.perf_counter() - t_all,
                   rows=rows, exponents=exps, records=records)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
