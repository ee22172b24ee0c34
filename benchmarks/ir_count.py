"""The size of the compiled step kernel: optimised LLVM IR instructions of ``kernels.advance``.

    python -m benchmarks.ir_count                          # coarse, gcm5, auto storage, GCM-A1
    python -m benchmarks.ir_count --storage ndarray --params GCM-G3 --energy

A count that machine load cannot move, to set beside the step rate (benchmarks/step_rate.py)
when a change should leave the step's code as it was: Taichi (``print_kernel_llvm_ir_optimized``,
the offline cache off) writes each compiled kernel's optimised IR to a ``.ll`` file; this
builds the uniaxial lab scene of benchmarks/step_rate.py on the specimen, runs a few steps on
one thread and counts the instructions of every function of the files that hold ``advance``'s
tasks (lines of a function body that are neither labels nor comments). Another tree's code
is measured by running this file with that tree on PYTHONPATH.
"""
from __future__ import annotations

import argparse
import glob
import os
import re
import tempfile


def count_instructions(text: str) -> int:
    """Instructions in the function bodies of one ``.ll`` file."""
    n = 0
    for body in re.findall(r"^define [^\n]*\{\n(.*?)^\}", text, re.S | re.M):
        n += sum(1 for line in body.splitlines() if line.startswith("  ") and not line.lstrip().startswith(";"))
    return n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--specimen", default="coarse")
    ap.add_argument("--layout", default="gcm5")
    ap.add_argument("--storage", default="auto", choices=("auto", "ndarray", "fields"))
    ap.add_argument("--params", default="GCM-A1")
    ap.add_argument("--energy", action="store_true")
    args = ap.parse_args(argv)
    import numpy as np
    import taichi as ti
    init = ti.init

    def init_dumping(*a, **k):                  # backend.init's settings, plus the IR dump
        k.update(print_kernel_llvm_ir_optimized=True, offline_cache=False)
        return init(*a, **k)

    ti.init = init_dumping
    from taichi_gcm.engine import backend
    backend.init("cpu", threads=1)
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.engine.solver import Solver
    from taichi_gcm.runner.scene import SceneSettings, build_scene
    from benchmarks.specimens import specimen
    d = specimen(args.specimen)
    geometry = {"kind": "cylinder", "diameter": float(d["diameter"]), "height": float(d["height"])}
    edges = np.sort(np.asarray(d["edges"], np.int64), axis=1)
    scene = build_scene("uniaxial", d["x"], d["r"], edges, geometry, parameter_set(args.params),
                        SceneSettings(layout=args.layout, energy=args.energy))
    with tempfile.TemporaryDirectory() as tmp:
        here = os.getcwd()
        os.chdir(tmp)                           # Taichi writes the .ll files to the working directory
        try:
            sv = Solver(scene.model, storage=None if args.storage == "auto" else args.storage)
            sv.state.set_wall_velocity([scene.top], [[0.0, 0.0, -0.25e-8]])
            sv.step(3)
            total = 0
            for path in sorted(glob.glob("taichi_kernel_*.ll")):
                text = open(path).read()
                if re.search(r"^define [^@]*@advance", text, re.M):
                    total += count_instructions(text)
        finally:
            os.chdir(here)
    print(f"advance IR instructions: {total} ({args.specimen}, {args.layout}, storage {sv.storage}, "
          f"{args.params}{', energy' if args.energy else ''})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
