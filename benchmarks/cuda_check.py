"""CUDA check: the same scene on the GPU and on the CPU, then the step-rate benchmark on cuda.

    python -m benchmarks.cuda_check [--steps 500] [--specimen coarse] [--no-bench]

Then the batch benchmark (``benchmarks.batch``: 1, 8 and 32 small specimens in one batch against
one at a time). Run it whenever a CUDA machine is available (the CPU stays the default and the test
backend). Exit codes: 0 agreement (and benchmark printed), 1 disagreement beyond the
tolerance, 3 no CUDA device (Taichi would silently fall back to the CPU: refused here).

Comparison: the uniaxial scene of ``--specimen`` (platens and contact search on, gcm5,
quasi-static, the top platen moving at the default rate) runs ``--steps`` steps in a CUDA
process and in a CPU process (fresh processes: one Taichi arch per process). Both are f64
IEEE arithmetic; the GPU may contract multiply-adds and its thread order differs only
where nothing depends on it (no float atomics), so the two agree to round-off that the
elastic, damped dynamics does not amplify. Tolerances, in the elastic phase (no cracks):

* particle positions: max |x_gpu - x_cpu| <= 1e-9 x mean radius (displacements over the
  run are ~1e-6 of the radius; round-off ~1e-16 relative);
* bond forces on B: max |F_gpu - F_cpu| <= 1e-6 x max |F_cpu|;
* platen force: relative difference <= 1e-6; crack counts: equal.
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOL_X, TOL_F, TOL_WALL = 1e-9, 1e-6, 1e-6


def run_scene(arch: str, specimen_name: str, steps: int, layout: str, out: str) -> int:
    from taichi_gcm.engine import backend
    backend.init(arch)
    import numpy as np
    import taichi as ti
    if arch == "cuda" and ti.lang.impl.current_cfg().arch != ti.cuda:
        print("no CUDA device: Taichi fell back to", ti.lang.impl.current_cfg().arch, file=sys.stderr)
        return 3
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.runner.scene import SceneSettings, build_scene
    from taichi_gcm.engine.solver import Solver
    from benchmarks.specimens import specimen
    d = specimen(specimen_name)
    geometry = {"kind": "cylinder", "diameter": float(d["diameter"]), "height": float(d["height"])}
    scene = build_scene("uniaxial", d["x"], d["r"], np.sort(d["edges"], axis=1), geometry,
                        parameter_set("GCM-A1"), SceneSettings(layout=layout))
    sv = Solver(scene.model)
    sv.state.set_wall_velocity([scene.top], [[0.0, 0.0, -0.25e-8]])
    sv.step(steps)
    F, MA, MB = sv.state.bond_forces(scene.model.n_bonds)
    np.savez(out, x=sv.state.positions(), F=F, MB=MB, wall=sv.state.wall_forces(),
             cracks=np.array(sv.crack_counts()), r=d["r"])
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--specimen", default="coarse")
    p.add_argument("--layout", default="gcm5")
    p.add_argument("--no-bench", action="store_true")
    p.add_argument("--arch", default="cuda", help="the arch checked against the CPU (cpu: dry run of this script)")
    p.add_argument("--work", default="/tmp/taichi-gcm-cuda-check")
    p.add_argument("--scene", nargs=2, metavar=("ARCH", "OUT"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.scene:
        return run_scene(args.scene[0], args.specimen, args.steps, args.layout, args.scene[1])
    import numpy as np
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    files = {}
    for arch in (args.arch, "cpu"):
        files[arch] = work / (f"{arch}.npz" if arch == "cpu" else "checked.npz")
        rc = subprocess.call([sys.executable, "-m", "benchmarks.cuda_check", "--steps", str(args.steps),
                              "--specimen", args.specimen, "--layout", args.layout,
                              "--scene", arch, str(files[arch])], cwd=ROOT, env=env)
        if rc != 0:
            print(f"{arch} run failed (exit {rc})")
            return 3 if rc == 3 else 1
    g, c = np.load(files[args.arch]), np.load(work / "cpu.npz")
    dx = float(np.max(np.abs(g["x"] - c["x"]))) / float(np.mean(c["r"]))
    dF = float(np.max(np.abs(g["F"] - c["F"]))) / max(float(np.max(np.abs(c["F"]))), 1e-300)
    dW = float(np.max(np.abs(g["wall"] - c["wall"]) / np.maximum(np.abs(c["wall"]), 1e-300)))
    same_cracks = bool(np.array_equal(g["cracks"], c["cracks"]))
    ok = dx <= TOL_X and dF <= TOL_F and dW <= TOL_WALL and same_cracks
    print(json.dumps(dict(specimen=args.specimen, layout=args.layout, steps=args.steps, dx_over_r=dx,
                          dF_rel=dF, dwall_rel=dW, cracks_gpu=g["cracks"].tolist(),
                          cracks_cpu=c["cracks"].tolist(), tolerance=dict(x=TOL_X, F=TOL_F, wall=TOL_WALL),
                          agree=ok)))
    print("CUDA vs CPU:", "AGREE" if ok else "DISAGREE")
    if not args.no_bench:
        from benchmarks.step_rate import run_ours
        for spec, steps in (("coarse", 2000), ("fine", 1000), ("s125k", 300), ("s1m", 50)):
            for layout in ("pcm", "gcm5"):
                cfg = dict(code="taichi-gcm", arch=args.arch, specimen=spec, layout=layout, precision="f64",
                           threads=1, warmup=50, chunk=min(steps, 200), seconds=2.0, min_steps=steps)
                rec = run_ours(cfg)
                if "error" in rec:
                    print(f"{args.arch} {spec} {layout}: ERROR {rec['error']}")
                else:
                    print(f"{args.arch} {spec} {layout}: {rec['steps_per_s']:.1f} steps/s, "
                          f"{rec['ns_per_bond_point']:.2f} ns/bond point, {rec['n_particles']:,} particles")
        # a batch of small specimens (what one small specimen cannot do: fill a GPU), its own process
        subprocess.call([sys.executable, "-m", "benchmarks.batch", "--arch", args.arch, "--assembly", "small",
                         "--sizes", "1", "8", "32", "--seconds", "2", "--repeats", "1"], cwd=ROOT, env=env)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
