"""A uniaxial test from Python in one call: measurements, crack map, stress-strain curve.

    python examples/uniaxial_api.py [OUT_DIR]          (default runs/uniaxial-api)

Runs GCM-A1 on the ``tiny`` specimen (~250 particles, about a minute on two cores) to
70 % of the peak past it, the same run as ``taichi-gcm run uniaxial --assembly tiny``,
and writes into OUT_DIR the run files, ``crack_map.png``, ``crack_map_peak.png`` and
``stress_strain.png``. ``TAICHI_GCM_EXAMPLE_MAX_STEPS=500`` stops the run after 500
loading steps (a quick check that the example works; the crack map is then empty).
The same steps as a notebook: ``examples/uniaxial_api.ipynb``.
"""
import os
import sys

import taichi_gcm

if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "runs/uniaxial-api"
    max_steps = os.environ.get("TAICHI_GCM_EXAMPLE_MAX_STEPS")
    res = taichi_gcm.run_test("uniaxial", assembly="tiny", params="GCM-A1", out=out, overwrite=True,
                              max_steps=int(max_steps) if max_steps else None)   # overwrite: rerun into out
    print(res.summary())
    strain, stress = res.stress_strain()                # NumPy arrays, one value per record
    print(f"{strain.size} records; peak {stress.max():.1f} MPa at strain {res.strain_at_peak:.3%}")
    for png in (*res.crack_maps, res.plot_stress_strain()):
        print(f"wrote {png}")
