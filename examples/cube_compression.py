"""Compress a small bonded cube between two prescribed-velocity particle layers.

    python examples/cube_compression.py

Shows the library API end to end: a scene built with ModelBuilder (inside
``compression_cube``), a Solver stepping it, and the boundary layers' reactions.
"""
from taichi_gcm.engine import backend
from taichi_gcm import parameter_set
from taichi_gcm.verification.cube import run_cube_compression

if __name__ == "__main__":
    backend.init("cpu")
    result = run_cube_compression(parameter_set("GCM-A1"), n_side=6, steps=2000, rate=1e-8)
    print(f"{result['n_particles']} particles, {result['n_bonds']} bonds: apparent modulus "
          f"{result['apparent_modulus_GPa']:.3g} GPa, final stress {result['final_stress_MPa']:.3g} MPa")
