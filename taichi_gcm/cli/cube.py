"""``taichi-gcm cube``: a small bonded cube compressed between boundary particle layers
(verification/cube.py; an engine smoke test)."""
from __future__ import annotations

from taichi_gcm.cli.common import EXIT_OK, positive


def add_arguments(cube) -> None:
    cube.add_argument("--n-side", type=positive(int, "--n-side"), default=6)
    cube.add_argument("--steps", type=positive(int, "--steps"), default=2000)
    cube.add_argument("--rate", type=positive(float, "--rate"), default=1e-8)
    cube.add_argument("--params", default="GCM-A1")
    cube.add_argument("--layout", default="gcm5")
    cube.add_argument("--out", default=None)


def run(args) -> int:
    from taichi_gcm.runner.request import resolve_material
    from taichi_gcm.verification.cube import check_cube, run_cube_compression
    material = resolve_material(args.params)
    check_cube(args.n_side, args.layout, args.out)
    res = run_cube_compression(material, n_side=args.n_side, steps=args.steps,
                               rate=args.rate, layout=args.layout, out_dir=args.out)
    print(f"cube {args.n_side}^3: {res['n_particles']} particles, {res['n_bonds']} bonds, {res['steps']} steps, "
          f"apparent modulus {res['apparent_modulus_GPa']:.4g} GPa, final stress {res['final_stress_MPa']:.4g} MPa"
          + (f"; wrote {args.out}" if args.out else ""))
    return EXIT_OK
