"""Lab tests end to end on tiny specimens: uniaxial, triaxial, Brazilian; outputs,
measurements and the CLI's handling of bad input and interruption."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from taichi_gcm.materials import parameter_set
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.run import run_lab_test
from taichi_gcm.runner.scene import build_scene

A1 = parameter_set("GCM-A1")
FAST = 1e-8          # m per step: 4x the paper's rate, enough for these tiny specimens


def run(test, assembly, out=None, confinement=0.0, material=A1, **scene):
    sc = build_scene(test, assembly.x, assembly.r, assembly.edges, assembly.geometry, material)
    return sc, run_lab_test(sc, LoadSettings(rate=FAST, confinement=confinement), out)


def read_history(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def uniaxial_run(tiny, tmp_path_factory):
    """The tiny uniaxial test with its run directory (shared: the triaxial test compares with it)."""
    out = tmp_path_factory.mktemp("uniaxial")
    sc, res = run("uniaxial", tiny, out)
    return sc, res, out


def test_uniaxial_run_directory(uniaxial_run):
    sc, res, tmp_path = uniaxial_run
    assert res["status"] == "post-peak"
    for key in ("E_GPa", "nu", "peak_MPa", "n_particles", "n_bonds", "points_per_bond", "steps", "wall_s",
                "cracks_tension", "cracks_shear"):
        assert key in res
    assert 5 < res["E_GPa"] < 200 and 0 < res["nu"] < 0.5 and res["peak_MPa"] > 10
    assert res["settings"] == dict(layout="gcm5", rate_m_per_step=FAST, alpha=0.7, mode="quasi-static",
                                   arch="cpu", precision="f64")
    # the run does not read the committed study (labrun, for the CLI and the campaign, adds its bound)
    assert "study_error_bound" not in res
    # the crack analytics of the run's own crack log, computed from the files it wrote
    from taichi_gcm.analysis import analyse_run
    assert res["crack_analysis"]["peak"]["cracks_final"] == res["cracks_tension"] + res["cracks_shear"] > 0
    assert analyse_run(tmp_path)["bonds"] == res["crack_analysis"]["bonds"]
    assert json.loads((tmp_path / "result.json").read_text())["peak_MPa"] == pytest.approx(res["peak_MPa"])
    h = read_history(tmp_path / "history.csv")
    assert np.all(np.diff(h["step"]) > 0)
    # stress at the end has dropped below 70% of the peak, after cracking started
    assert h["axial_stress_MPa"][-1] < 0.7 * h["axial_stress_MPa"].max()
    assert h["cracks_tension"][-1] == res["cracks_tension"] and h["cracks_shear"][-1] == res["cracks_shear"]
    with open(tmp_path / "cracks.csv") as fh:
        cracks = list(csv.DictReader(fh))
    assert len(cracks) == res["cracks_tension"] + res["cracks_shear"]
    assert {c["mode"] for c in cracks} <= {"tension", "shear"}
    # E from the history: the slope of stress against strain between 40 and 60% of peak
    s, e = h["axial_stress_MPa"], h["axial_strain"]
    ipk = int(np.argmax(s))
    sel = (s[: ipk + 1] > 0.4 * s[ipk]) & (s[: ipk + 1] < 0.6 * s[ipk])
    assert np.polyfit(e[: ipk + 1][sel], s[: ipk + 1][sel], 1)[0] / 1e3 == pytest.approx(res["E_GPa"], rel=1e-6)


def test_triaxial_holds_the_confinement_and_is_stronger(tiny, tmp_path, uniaxial_run):
    _, uni, _ = uniaxial_run
    sc, tri = run("triaxial", tiny, tmp_path, confinement=10e6)
    h = read_history(tmp_path / "history.csv")
    pre = h["axial_stress_MPa"] < 0.9 * h["axial_stress_MPa"].max()
    pre[np.argmax(h["axial_stress_MPa"]):] = False
    assert np.all(np.abs(h["confinement_MPa"][pre] - 10.0) < 0.3)     # servo: within 3% before peak
    assert h["axial_stress_MPa"][0] == pytest.approx(10.0, rel=0.02)   # isotropic start
    assert tri["peak_MPa"] > uni["peak_MPa"] + 10
    assert len(sc.membrane) == 16 * 8 and sc.model.servo


def test_brazilian_strength_formula_and_no_membrane(tiny_disc, tmp_path):
    sc, res = run("brazilian", tiny_disc, tmp_path)
    g = tiny_disc.geometry
    h = read_history(tmp_path / "history.csv")
    assert res["sigma_t_MPa"] == pytest.approx(2 * h["load_N"].max() / (math.pi * g["diameter"] * g["thickness"]) / 1e6,
                                               rel=1e-6)
    assert res["sigma_t_MPa"] > 0.5
    assert sc.model.n_walls == 2 and len(sc.membrane) == 0 and not sc.model.servo



# a set of granite calibration 2 whose disc slips on its platens at ~28 % of its strength (one
# bond broken): under a rule that stopped at any drop once cracking had started, its
# Brazilian test ended there with sigma_t 3.78 MPa (runs/calibrate/stage2, evaluation 39)
SEATING_SET = """[seating]
E_tension_GPa = 68.49
E_compression_GPa = 68.49
eta = 0.5623
sigma_t_MPa = 13.18
tau_MPa = 34.64
mu = 0.7701
density_kg_m3 = 2650.0
G_f2_J_m2 = 739.0
slit_gapped_fraction = 0.4466
sigma_c_MPa = 400.0
"""


def test_a_drop_without_new_cracks_does_not_end_a_test(tmp_path, assembly_cache):
    """The post-peak stop needs bonds broken since the peak: a disc that seats on its
    platens (the load falls 10 % with no new crack) is loaded on to its split."""
    from taichi_gcm.cli import main
    (tmp_path / "seating.toml").write_text(SEATING_SET)
    out = tmp_path / "run"
    assert main(["run", "brazilian", "--params", f"{tmp_path / 'seating.toml'}:seating", "--assembly", "small-disc",
                 "--rate", "3e-9", "--stop-fraction", "0.9", "--no-render", "--no-progress", "--out", str(out)]) == 0
    h = read_history(out / "history.csv")
    cracks = h["cracks_tension"] + h["cracks_shear"]
    peak_so_far = np.maximum.accumulate(h["axial_stress_MPa"])
    at_peak = np.array([cracks[: i + 1][h["axial_stress_MPa"][: i + 1].argmax()] for i in range(len(cracks))])
    seated = (h["axial_stress_MPa"] < 0.9 * peak_so_far) & (cracks > 0) & (cracks == at_peak)
    assert seated.any(), "no drop without new cracks: the set no longer exercises the rule"
    res = json.loads((out / "result.json").read_text())
    knee = peak_so_far[seated.argmax()]
    assert res["status"] == "post-peak" and res["sigma_t_MPa"] > 2.5 * knee          # the split, not the seating
    assert h["axial_stress_MPa"][-1] < 0.9 * h["axial_stress_MPa"].max() and cracks[-1] > at_peak[-1]

def test_scene_rejects_the_wrong_specimen_shape(tiny, tiny_disc):
    from taichi_gcm.errors import InputError
    with pytest.raises(InputError, match="disc"):
        build_scene("brazilian", tiny.x, tiny.r, tiny.edges, tiny.geometry, A1)
    with pytest.raises(InputError, match="cylinder"):
        build_scene("uniaxial", tiny_disc.x, tiny_disc.r, tiny_disc.edges, tiny_disc.geometry, A1)


def cli(*args, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "taichi_gcm", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.mark.parametrize("args,needle", [
    (["run", "uniaxial", "--params", "GCM-Z9"], "unknown parameter set"),
    (["run", "uniaxial", "--confinement", "-5"], "must be >= 0"),
    (["run", "uniaxial", "--assembly", "tiny", "--confinement", "5"], "only applied in the triaxial"),
    (["run", "triaxial", "--confinement", "5e6"], "implausible"),
    (["run", "uniaxial", "--rate", "abc"], "must be a number"),
    (["run", "uniaxial", "--assembly", "tiny", "--rate", "1.0"], "crush"),
    (["run", "uniaxial", "--assembly", "tiny", "--rate", "1e-6"], "pass --allow-fast-rate"),
    (["run", "shear"], "invalid choice"),
    (["run", "uniaxial", "--assembly", "nowhere.npz"], "does not exist"),
    (["run", "uniaxial", "--assembly", "tiny", "--layout", "gcm7"], "layout"),
    (["run", "uniaxial", "--assembly", "no-such-specimen"], "unknown specimen"),
    (["run", "uniaxial", "--max-steps", "0"], "must be a whole number >= 1"),
    (["run", "brazilian", "--assembly", "tiny"], "disc"),
])
def test_cli_bad_input_exits_2_without_a_result(args, needle, tmp_path, assembly_cache):
    out = cli(*args, "--out", str(tmp_path / "run"))
    assert out.returncode == 2, out.stderr
    assert needle in out.stderr and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run" / "result.json").exists()


def test_interrupted_run_keeps_its_history_and_writes_no_result(tmp_path, assembly_cache):
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-m", "taichi_gcm", "run", "uniaxial", "--assembly", "tiny",
                             "--rate", "1e-9", "--out", str(tmp_path), "--no-progress", "--no-render"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    hist = tmp_path / "history.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not hist.exists() or len(hist.read_text().splitlines()) < 5):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert not (tmp_path / "result.json").exists()
    assert (tmp_path / "INTERRUPTED.txt").exists()
    assert len(hist.read_text().splitlines()) >= 5


@pytest.mark.parametrize("modulus", [1e9, 1e12])
def test_isotropic_stage_holds_every_panel_group_for_soft_and_stiff_materials(tiny, modulus):
    """E_c from 1 to 1000 GPa: each platen and each ring of membrane panels ends the
    isotropic stage within 2% of the confining stress (the servo gain follows the
    contact stiffness), and the loading starts from that state."""
    import dataclasses
    material = dataclasses.replace(A1, E_tension=modulus, E_compression=modulus)
    sc = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, material)
    res = run_lab_test(sc, LoadSettings(rate=FAST, confinement=10e6, max_steps=100))
    groups = np.array(res["isotropic"]["group_stress_over_target"])
    assert groups.size == 2 + 8                                         # platens + 8 rings
    assert np.all(np.abs(groups - 1.0) < 0.02), groups
    assert res["isotropic"]["steps"] < 50_000


@pytest.mark.parametrize("test", ["uniaxial", "triaxial"])
def test_rates_are_per_step_in_dynamic_mode_too(tiny, tmp_path, test):
    """In dynamic mode (real masses, dt ~1e-7 s) the loading rate and the servo limit are
    still metres per step: the platen travels rate x steps, and the membrane reaches its
    confinement (before the fix they were taken as m/s: the platen did not move)."""
    from taichi_gcm.runner.scene import SceneSettings
    sc = build_scene(test, tiny.x, tiny.r, tiny.edges, tiny.geometry, A1, SceneSettings(mode="dynamic"))
    assert sc.model.dt < 1e-5
    conf = 5e6 if test == "triaxial" else 0.0
    res = run_lab_test(sc, LoadSettings(rate=FAST, confinement=conf, max_steps=400, iso_max_steps=60_000),
                       tmp_path)
    h = read_history(tmp_path / "history.csv")
    assert h["platen_disp_m"][-1] - h["platen_disp_m"][0] == pytest.approx(FAST * (h["step"][-1] - h["step"][0]),
                                                                            rel=1e-6)
    if test == "triaxial":
        assert res["isotropic"]["worst_group_error"] < 0.02
