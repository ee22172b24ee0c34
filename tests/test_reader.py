"""The run directory's one reader (``taichi_gcm.rundir.reader``): it reads what every version
wrote, refuses a damaged file with one line naming it, needs no Taichi, and a checkpoint of an
earlier version still resumes.

``tests/data/run-0.2.0-tiny-disc`` is a run directory written by taichi-gcm 0.2.0 (before the
run directory became a package; its README.md says how it was made).
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.errors import InputError, RunDirError, RunDirNotFoundError, RunFileError, RunFileNotFoundError
from taichi_gcm.rundir import reader as R
from taichi_gcm.rundir.formats import CRACK_COLUMNS, ENERGY_COLUMNS, HISTORY_COLUMNS

OLD = Path(__file__).resolve().parent / "data" / "run-0.2.0-tiny-disc"
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def old_copy(tmp_path) -> Path:
    """A writable copy of the 0.2.0 run directory."""
    return Path(shutil.copytree(OLD, tmp_path / "run"))


def test_importing_the_reader_imports_no_taichi():
    code = ("import sys, taichi_gcm.rundir.reader as r; r.read_history(sys.argv[1]); "
            "print('taichi' in sys.modules, 'taichi_gcm.engine' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(OLD)], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.split() == ["False", "False"], out.stdout + out.stderr


def test_a_run_of_0_2_0_reads_back_with_the_numbers_of_its_result():
    result = R.read_result(OLD, ("uniaxial", "triaxial", "brazilian"), geometry=True)
    assert result["provenance"]["taichi_gcm"] == "0.2.0"
    hist = R.read_history(OLD)
    assert tuple(hist) == HISTORY_COLUMNS                     # 0.2.0 wrote every declared column, in order
    assert all(v.dtype == np.float64 and v.shape == hist["step"].shape for v in hist.values())
    assert hist["step"][0] == 0 and hist["step"][-1] == result["steps"] == R.final_step(result, hist)
    assert hist["axial_stress_MPa"].max() == pytest.approx(result["peak_MPa"], rel=1e-9)
    assert R.peak_step(OLD, "load_N") == int(hist["step"][np.argmax(hist["load_N"])])
    assert hist["cracks_tension"][-1] == result["cracks_tension"] and hist["cracks_shear"][-1] == result["cracks_shear"]

    cracks = R.read_cracks(OLD)
    assert len(cracks) == result["cracks_tension"] + result["cracks_shear"]
    assert (cracks.count("tension"), cracks.count("shear")) == (result["cracks_tension"], result["cracks_shear"])
    assert cracks.disc_scale == pytest.approx(np.sqrt(1 / result["points_per_bond"]))
    np.testing.assert_allclose(np.linalg.norm(cracks.unit_normal, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(cracks.normal, cracks.unit_normal, atol=1e-8)   # as written: 9 digits

    p = R.read_particles(OLD)
    assert p["x"].shape == (result["n_particles"], 3) and p["bonds"].shape == (result["n_bonds"], 2)
    assert p["point_state"].shape == (result["n_bonds"], result["points_per_bond"])
    assert np.count_nonzero(p["point_state"]) == len(cracks)
    geo = R.geometry_of(result)
    assert (geo.kind, geo.diameter, geo.length) == ("disc", result["geometry"]["diameter"],
                                                   result["geometry"]["thickness"])
    assert R.list_snapshots(OLD) == []
    assert R.list_checkpoints(OLD) == [(1000, OLD / "checkpoints" / "ckpt-0000001000.ckpt")]
    assert R.read_membrane(OLD, missing_ok=True) is None and R.read_energy(OLD, missing_ok=True) is None
    with pytest.raises(RunFileNotFoundError, match="membrane.csv: missing"):
        R.read_membrane(OLD)
    run = R.read_run(OLD)
    assert run["result"] == result and len(run["cracks"]) == len(cracks)


def test_the_api_and_the_analysis_read_the_run_of_0_2_0():
    import taichi_gcm
    from taichi_gcm.analysis import analyse_run

    res = taichi_gcm.load_result(OLD)
    result = json.loads((OLD / "result.json").read_text())
    assert (res.test, res.peak_MPa, res.steps, res.cracks) == ("brazilian", result["peak_MPa"], result["steps"], 3)
    assert res.history["step"].dtype == np.int64 and tuple(res.history) == HISTORY_COLUMNS
    report = analyse_run(OLD)
    assert report["peak"]["cracks_final"] == 3
    assert report["peak"]["step"] == R.peak_step(OLD, "load_N")


def test_render_draws_the_run_of_0_2_0(tmp_path):
    from taichi_gcm.render import render_crack_map

    png = render_crack_map(OLD, tmp_path / "crack_iso.png", size=(160, 120))
    assert png.is_file() and png.stat().st_size > 1000


def test_envelope_and_table2_reading_accept_it_or_refuse_it_naming_the_file(tmp_path, old_copy):
    from taichi_gcm.analysis.envelope import envelope, read_results, run_dirs
    from taichi_gcm.studies.campaign import RESULT_KEYS

    rows = read_results(run_dirs([OLD]))
    assert len(rows) == 1 and rows[0]["peak_MPa"] == json.loads((OLD / "result.json").read_text())["peak_MPa"]
    assert envelope(rows)["sigma_t_MPa"] == rows[0]["peak_MPa"]        # a Brazilian run alone: sigma_t only
    assert R.read_result(OLD, keys=RESULT_KEYS)["params"] == "GCM-A1"
    assert R.finished_runs([tmp_path]) == [old_copy]               # a directory of runs stands for its runs
    result = json.loads((old_copy / "result.json").read_text())
    del result["rate_m_per_step"]
    (old_copy / "result.json").write_text(json.dumps(result))
    with pytest.raises(RunFileError, match=r"run/result.json: a brazilian result without 'rate_m_per_step' "
                                           r"\(written by taichi-gcm 0.2.0\)"):
        R.read_result(old_copy, keys=RESULT_KEYS)
    with pytest.raises(RunDirNotFoundError, match="nowhere: no such run directory"):
        run_dirs([tmp_path / "nowhere"])


def test_resuming_a_checkpoint_of_0_2_0_gives_its_history_byte_for_byte(old_copy, capsys):
    from taichi_gcm.cli import main

    (old_copy / "result.json").unlink()         # the run as it was at the kill: no result yet
    assert main(["resume", str(old_copy), "--no-progress", "--no-render"]) == 0
    assert "resuming from ckpt-0000001000.ckpt (step 1000)" in capsys.readouterr().err
    assert (old_copy / "history.csv").read_bytes() == (OLD / "history.csv").read_bytes()
    assert (old_copy / "cracks.csv").read_bytes() == (OLD / "cracks.csv").read_bytes()
    again, stored = R.read_result(old_copy), R.read_result(OLD)
    for key in ("peak_MPa", "sigma_t_MPa", "strain_at_peak", "steps", "status", "cracks_tension", "cracks_shear"):
        assert again[key] == stored[key], key


# ------------------------------------------------------------------ damaged files
HEADER = ",".join(HISTORY_COLUMNS)


@pytest.mark.parametrize("name, damage, pattern, error", [
    ("result.json", lambda t: t[: len(t) // 2], r"result.json: not valid JSON \(.* at line \d+, column \d+\)",
     RunFileError),
    ("result.json", lambda t: "[1, 2]", "result.json: expected a JSON object, got list", RunFileError),
    ("result.json", lambda t: json.dumps({"steps": 5}), "result.json: not a taichi-gcm result", RunFileError),
    ("history.csv", lambda t: t[:-7], r"history.csv: the last line \(line 30\) has no line end: the file was cut "
     "mid-row", RunFileError),
    ("history.csv", lambda t: t.replace("axial_stress_MPa,", "stress,", 1), "history.csv: header lacks column"
     r"\(s\) axial_stress_MPa", RunFileError),
    ("history.csv", lambda t: HEADER + "\n", "history.csv: no data rows", RunFileError),
    ("history.csv", lambda t: t + "1,2,3\n", "history.csv: unreadable row: line 31 has 3 values, the header 16",
     RunFileError),
    ("history.csv", lambda t: t.replace("\n2800,", "\n28x0,"), "history.csv: unreadable row: line 30, column "
     "step: '28x0' is not a number", RunFileError),
    ("history.csv", lambda t: t.replace("\n2800,", "\nnan,"), r"history.csv: column step has NaN or Inf values "
     r"\(line 30\)", RunFileError),
    ("history.csv", lambda t: "", "history.csv: the file is empty", RunFileError),
    ("cracks.csv", lambda t: t.replace(",tension,", ",crushing,", 1), r"cracks.csv: mode must be tension or shear, "
     r"got 'crushing' \(row 2\)", RunFileError),
    ("cracks.csv", lambda t: t.replace("nx,", "n_x,", 1), r"cracks.csv: header lacks column\(s\) nx", RunFileError),
    ("particles.npz", lambda t: None, "particles.npz: missing", RunFileNotFoundError),
])
def test_a_damaged_run_file_is_refused_with_one_line_naming_it(old_copy, name, damage, pattern, error):
    path = old_copy / name
    if name.endswith((".json", ".csv")):
        path.write_text(damage(path.read_text()))
    else:
        path.unlink()
    read = {"result.json": R.read_result, "history.csv": R.read_history, "cracks.csv": R.read_cracks,
            "particles.npz": R.read_particles}[name]
    with pytest.raises(error, match=pattern) as info:
        read(old_copy)
    message = str(info.value)
    assert isinstance(info.value, RunDirError) and isinstance(info.value, InputError)
    assert "\n" not in message and str(path) in message
    assert "numpy" not in message.lower() and "loadtxt" not in message and "dtype" not in message


def test_a_damaged_npz_and_a_missing_directory_name_the_path(old_copy, tmp_path):
    data = (old_copy / "particles.npz").read_bytes()
    (old_copy / "particles.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(RunFileError, match=r"particles.npz: not a readable .npz archive \(damaged, cut short"):
        R.read_particles(old_copy)
    np.savez(old_copy / "particles.npz", x=np.zeros((3, 3)))
    with pytest.raises(RunFileError, match="particles.npz: missing array.*x_initial"):
        R.read_particles(old_copy)
    with pytest.raises(RunDirNotFoundError, match="run directory not found: .*nowhere") as info:
        R.read_history(tmp_path / "nowhere")
    assert isinstance(info.value, FileNotFoundError)


def test_membrane_and_energy_files_read_by_their_declared_columns(old_copy):
    (old_copy / "membrane.csv").write_text("step,axial_strain,ring_0,ring_1\n0,0,1,1\n100,1e-4,0.98,1.01\n")
    table = R.read_membrane(old_copy)
    assert tuple(table) == ("step", "axial_strain", "ring_0", "ring_1")
    np.testing.assert_array_equal(table["ring_0"], [1.0, 0.98])
    (old_copy / "energy.csv").write_text(",".join(ENERGY_COLUMNS) + "\n" + ",".join(["1"] * len(ENERGY_COLUMNS))
                                         + "\n" + ",".join(["2"] * (len(ENERGY_COLUMNS) - 1)) + ",nan\n")
    energy = R.read_energy(old_copy)
    assert tuple(energy) == ENERGY_COLUMNS and np.isnan(energy["residual"][1])   # nan where not measured
    (old_copy / "energy.csv").write_text("step,axial_strain\n0,0\n")
    with pytest.raises(RunFileError, match=r"energy.csv: header lacks column\(s\) boundary_work_J"):
        R.read_energy(old_copy)
    (old_copy / "membrane.csv").write_text("step,axial_strain\n0,0\n")
    with pytest.raises(RunFileError, match="membrane.csv: no ring_<j> column"):
        R.read_membrane(old_copy)


def test_the_crack_columns_are_those_declared():
    assert (OLD / "cracks.csv").read_text().splitlines()[0] == ",".join(CRACK_COLUMNS)


def test_the_cli_refuses_a_damaged_run_with_exit_code_2_and_one_line(old_copy, capsys):
    from taichi_gcm.cli import main

    (old_copy / "cracks.csv").write_text("bond,point\n")
    assert main(["render", str(old_copy), "--views", "iso", "--size", "64x64"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cracks.csv: header lacks column(s) mode" in err[0]
