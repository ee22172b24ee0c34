"""The bonded cube end to end: from the library (as examples/cube_compression.py does)
and from the CLI."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.cube import run_cube_compression

ROOT = Path(__file__).resolve().parents[1]


def test_cube_compression_is_linear_elastic_before_cracking():
    res = run_cube_compression(parameter_set("GCM-A1"), n_side=5, steps=1500, rate=1e-8)
    h = res["history"]
    assert res["cracks"] == [0, 0]
    assert res["apparent_modulus_GPa"] > 10
    # the reaction grows linearly with the imposed strain (after the first wave passes)
    late = h[len(h) // 3:]
    fit = np.polyfit(late[:, 1], late[:, 2], 1)
    resid = late[:, 2] - np.polyval(fit, late[:, 1])
    assert np.max(np.abs(resid)) < 0.02 * late[-1, 2]


def test_cube_example_script_runs():
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "cube_compression.py")],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "apparent modulus" in out.stdout


def test_cube_from_the_cli(tmp_path):
    out = subprocess.run([sys.executable, "-m", "taichi_gcm", "cube", "--n-side", "4", "--steps", "400",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["n_particles"] == 64 and res["steps"] == 400
    from taichi_gcm.rundir.formats import HISTORY_COLUMNS
    assert (tmp_path / "history.csv").read_text().splitlines()[0] == ",".join(HISTORY_COLUMNS)
