"""Specimen-steps per second: a batch of K scenes (engine/batch.py) against the same K one at a time.

    python -m benchmarks.batch                              # small, K = 1 2 4 8, this process's threads
    python -m benchmarks.batch --assembly tiny --sizes 1 4 16 --threads 1
    python -m benchmarks.batch --arch cuda --sizes 1 8 32 128   # where a GPU is (also run by cuda_check)

Each configuration builds K uniaxial scenes of one assembly (GCM-A1, seeds 0..K-1, the
platen at the paper's rate), runs 200 untimed warm-up steps (compilation, first contact
build), then times ``--seconds`` of whole ``step(200)`` calls: once as K Solvers stepped one
after the other (each its own kernel launches: the way one process runs K tests today),
once as one Batch (one launch per step for all). The two are interleaved per K in one
process so both see the same machine load; each is repeated ``--repeats`` times and the
median kept. Reported: specimen-steps/s (K x steps / s) both ways and their ratio, wall
and CPU-time clocks (on a shared machine the CPU-time rate is the one to trust).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time


def scenes(assembly: str, k: int):
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.labtests import LAB_TESTS
    from taichi_gcm.runner.request import load_assembly
    from taichi_gcm.runner.scene import SceneSettings, build_scene
    a = load_assembly(assembly)
    out = [build_scene("uniaxial", a.x, a.r, a.edges, a.geometry, parameter_set("GCM-A1"), SceneSettings(seed=s))
           for s in range(k)]
    return out, LAB_TESTS["uniaxial"].rate


def _load(stepper_views, scene_list, rate):
    for view, sc in zip(stepper_views, scene_list):
        view.state.set_wall_velocity([sc.bottom, sc.top], [[0.0, 0.0, 0.0], [0.0, 0.0, -rate]])


def timed(step, seconds: float, chunk: int = 200) -> tuple[float, float, int]:
    """(wall s, CPU s, steps) of whole ``step(chunk)`` calls for at least ``seconds``."""
    t0, c0, n = time.perf_counter(), time.process_time(), 0
    while time.perf_counter() - t0 < seconds:
        step(chunk)
        n += chunk
    return time.perf_counter() - t0, time.process_time() - c0, n


def measure(assembly: str, k: int, seconds: float, repeats: int) -> dict:
    from taichi_gcm.engine.batch import Batch
    from taichi_gcm.engine.solver import Solver
    alone_scenes, rate = scenes(assembly, k)
    solvers = [Solver(sc.model, sync_every=200) for sc in alone_scenes]
    _load(solvers, alone_scenes, rate)
    batch_scenes, _ = scenes(assembly, k)
    batch = Batch([sc.model for sc in batch_scenes], sync_every=200)
    _load([batch.view(i) for i in range(k)], batch_scenes, rate)

    def one_at_a_time(n):
        for sv in solvers:
            sv.step(n)

    one_at_a_time(200)
    batch.step(200)                                       # warm-up: compilation, first rebuilds
    runs = {"one at a time": [], "batch": []}
    for _ in range(repeats):
        for name, step in (("one at a time", one_at_a_time), ("batch", batch.step)):
            wall, cpu, n = timed(step, seconds)
            runs[name].append((k * n / wall, k * n / cpu))
    rec = dict(assembly=assembly, k=k, particles_per_scene=alone_scenes[0].model.n_particles,
               storage_alone=solvers[0].storage, storage_batch=batch.solver.storage)
    for name, vals in runs.items():
        rec[name] = dict(wall=statistics.median(v[0] for v in vals), cpu=statistics.median(v[1] for v in vals))
    rec["ratio_wall"] = rec["batch"]["wall"] / rec["one at a time"]["wall"]
    rec["ratio_cpu"] = rec["batch"]["cpu"] / rec["one at a time"]["cpu"]
    return rec


def table(records, threads: int, arch: str) -> str:
    lines = [f"| assembly | K | specimen-steps/s one at a time (wall / CPU) | batch (wall / CPU) | x wall | x CPU |"
             f" storage alone / batch |", "|---|---|---|---|---|---|---|"]
    for r in records:
        a, b = r["one at a time"], r["batch"]
        lines.append(f"| {r['assembly']} | {r['k']} | {a['wall']:,.0f} / {a['cpu']:,.0f} | {b['wall']:,.0f} / "
                     f"{b['cpu']:,.0f} | {r['ratio_wall']:.2f} | {r['ratio_cpu']:.2f} | "
                     f"{r['storage_alone']} / {r['storage_batch']} |")
    return f"{arch}, {threads} thread(s)\n\n" + "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.batch", description=__doc__.split("\n\n")[0])
    ap.add_argument("--assembly", default="small")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--seconds", type=float, default=4.0, help="timed window of the one-at-a-time pass")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    from taichi_gcm.engine.backend import current_arch, init
    init(a.arch, threads=a.threads)
    import taichi as ti
    running = ti.lang.impl.current_cfg().arch
    if running != getattr(ti, a.arch):            # Taichi falls back to the CPU silently: not a GPU number
        print(f"no {a.arch} device: Taichi runs on {running}", file=sys.stderr)
        return 3
    records = []
    for k in a.sizes:
        records.append(measure(a.assembly, k, a.seconds, a.repeats))
        print(f"K={k}: batch x{records[-1]['ratio_wall']:.2f} wall, x{records[-1]['ratio_cpu']:.2f} CPU",
              file=sys.stderr, flush=True)
    print(table(records, a.threads, current_arch()))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(dict(threads=a.threads, arch=current_arch(), records=records), fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
