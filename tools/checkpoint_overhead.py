"""Measure what a checkpoint costs: file size, write and read time, and the end-to-end
overhead of ``--checkpoint-every`` on the tiny and small specimens (docs/reliability.md).

    python tools/checkpoint_overhead.py [--specimens tiny,small] [--steps 1000]
"""
import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from taichi_gcm.engine import backend
from taichi_gcm.rundir.checkpoint import Checkpointer, read
from taichi_gcm.runner.request import RunRequest, load_assembly, run_request
from taichi_gcm.materials import parameter_set
from taichi_gcm.runner.scene import build_scene
from taichi_gcm.engine.solver import Solver


def file_costs(name, test, tmp):
    a = load_assembly(name)
    sc = build_scene(test, a.x, a.r, a.edges, a.geometry, parameter_set("GCM-A1"))
    sv = Solver(sc.model, sync_every=100)
    sv.step(500)                                        # compiled, contacts and crack log in use
    t = time.perf_counter()
    sv.step(500)
    step_ms = (time.perf_counter() - t) / 500 * 1e3
    ck = Checkpointer(Path(tmp) / f"{name}-{test}", 100, {"note": "benchmark"}, dict(x=a.x, r=a.r, edges=a.edges))
    writes, reads = [], []
    for _ in range(7):
        t = time.perf_counter()
        path = ck.save(sv, {}, {"ref_x": a.x}, [], 0.0)
        writes.append(time.perf_counter() - t)
        t = time.perf_counter()
        read(path)
        reads.append(time.perf_counter() - t)
    return dict(specimen=name, test=test, particles=sc.model.n_particles, bonds=sc.model.n_bonds,
                walls=sc.model.n_walls, file_kB=ck.last_bytes / 1e3, write_ms=statistics.median(writes) * 1e3,
                read_ms=statistics.median(reads) * 1e3, step_ms=step_ms)


def end_to_end(name, steps, every, tmp, repeats=2):
    """Wall time of a uniaxial run of ``steps`` loading steps with and without checkpoints."""
    times = {}
    for label, ck in (("off", None), (f"every {every}", every)) * repeats:
        req = RunRequest(test="uniaxial", assembly=name, rate=4e-8, max_steps=steps, record_every=100)
        t = time.perf_counter()
        run_request(req, Path(tmp) / f"e2e-{name}", checkpoint_every=ck, overwrite=True)   # a scratch directory
        times.setdefault(label, []).append(time.perf_counter() - t)
    return {k: min(v) for k, v in times.items()}


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--specimens", default="tiny,small")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--every", type=int, default=100)
    args = p.parse_args()
    backend.init("cpu")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.specimens.split(","):
            for test in ("uniaxial", "triaxial"):
                rows.append(file_costs(name, test, tmp))
                print(json.dumps(rows[-1]), flush=True)
            e2e = end_to_end(name, args.steps, args.every, tmp)
            print(json.dumps(dict(specimen=name, steps=args.steps, wall_s=e2e)), flush=True)


if __name__ == "__main__":
    main()
