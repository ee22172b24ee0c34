"""The one-call Python API (taichi_gcm.run_test / load_result / LabResult): the same run
as the CLI, result fields from result.json, bad input as InputError; the example script
and notebook; the snapshots of a run and the ParaView series made from them."""
import csv
import json
import os
import runpy
import subprocess
import sys
import types
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import taichi_gcm
from taichi_gcm import InputError
from taichi_gcm.cli import main as cli_main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
# a short run that still measures E and nu: 300 steps at 8x the paper's rate, a record every 10
SHORT = dict(max_steps=300, rate=2e-8, record_every=10)
SHORT_ARGS = ["--max-steps", "300", "--rate", "2e-8", "--record-every", "10"]
# result.json keys that differ between two identical runs (timings, provenance)
VARYING = ("wall_s", "time", "date", "host", "provenance", "started", "finished", "elapsed")


def same_run_keys(result):
    return {k: v for k, v in result.items() if not any(word in k for word in VARYING)}


@pytest.fixture(scope="module")
def short_runs(tiny, tmp_path_factory):
    """The same short run through run_test and through the CLI, with snapshots."""
    root = tmp_path_factory.mktemp("api")
    res = taichi_gcm.run_test("uniaxial", assembly="tiny", params="GCM-A1", out=root / "api", render=False,
                              snapshot_every=100, **SHORT)
    code = cli_main(["run", "uniaxial", "--assembly", "tiny", "--params", "GCM-A1", "--out", str(root / "cli"),
                     "--no-render", "--no-progress", "--snapshot-every", "100", *SHORT_ARGS])
    assert code == 0
    return res, root / "api", root / "cli"


def test_run_test_makes_the_cli_run(short_runs):
    res, api_dir, cli_dir = short_runs
    assert (api_dir / "history.csv").read_bytes() == (cli_dir / "history.csv").read_bytes()
    assert (api_dir / "cracks.csv").read_bytes() == (cli_dir / "cracks.csv").read_bytes()
    api_json = json.loads((api_dir / "result.json").read_text())
    cli_json = json.loads((cli_dir / "result.json").read_text())
    assert same_run_keys(api_json) == same_run_keys(cli_json)
    assert api_json["steps"] == 300 and api_json["status"] == "step cap"
    snaps = sorted(p.name for p in (api_dir / "snapshots").iterdir())
    assert snaps == [f"step_{s:08d}.npz" for s in (0, 100, 200, 300)]
    assert snaps == sorted(p.name for p in (cli_dir / "snapshots").iterdir())
    for name in snaps:
        with np.load(api_dir / "snapshots" / name) as a, np.load(cli_dir / "snapshots" / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for key in a.files:
                np.testing.assert_array_equal(a[key], b[key])


def test_lab_result_fields_are_result_json(short_runs):
    res, api_dir, _ = short_runs
    result = json.loads((api_dir / "result.json").read_text())
    assert res.result == result and res.run_dir == api_dir
    # the caller of the run (labrun, for the CLI and the API) adds the committed study's bound
    assert result["study_error_bound"]["status"] in ("studied", "setting not covered by the study")
    assert res.E_GPa is not None and res.nu is not None        # the short run measures them
    for name in ("E_GPa", "nu", "peak_MPa", "strain_at_peak", "cracks_tension", "cracks_shear", "steps",
                 "status", "test", "params", "assembly"):
        assert getattr(res, name) == result[name], name
    assert res.sigma_t_MPa is None and res.crack_maps == ()         # uniaxial, rendered off
    with open(api_dir / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(res.history) == list(rows[0])
    for column, values in res.history.items():
        np.testing.assert_array_equal(values, [float(r[column]) for r in rows])
    assert res.history["step"].dtype == np.int64 and res.history["load_N"].dtype == np.float64
    strain, stress = res.stress_strain()
    assert stress.max() == pytest.approx(res.peak_MPa)
    assert strain[int(np.argmax(stress))] == pytest.approx(res.strain_at_peak)
    again = taichi_gcm.load_result(api_dir)
    assert again.result == res.result and again.E_GPa == res.E_GPa
    np.testing.assert_array_equal(again.history["axial_stress_MPa"], res.history["axial_stress_MPa"])
    assert "peak" in res.summary() and "E_GPa" in repr(res)


def test_snapshots_are_the_states_of_the_history(short_runs):
    from taichi_gcm.rundir.reader import read_particles, read_snapshot
    res, api_dir, _ = short_runs
    final = read_particles(api_dir)
    snap = read_snapshot(api_dir / "snapshots" / "step_00000300.npz", n_bonds=final["bonds"].shape[0],
                         n_particles=final["x"].shape[0])
    for key in ("x", "v", "w", "point_state", "wall_point"):     # the last snapshot is the final state
        np.testing.assert_array_equal(snap[key], final[key])
    first = read_snapshot(api_dir / "snapshots" / "step_00000000.npz")
    np.testing.assert_array_equal(first["x"], final["x_initial"])
    assert not np.array_equal(first["wall_point"], final["wall_point"])     # the platen moved


BAD = [
    (dict(test="biaxial"), "unknown test"),
    (dict(test=3), "test must be"),
    (dict(params="GCM-Z9"), "GCM-Z9"),
    (dict(max_step=300), "unknown option"),
    (dict(max_steps=0), "max_steps must be a whole number >= 1, got 0"),      # the setting by its name
    (dict(rate=-1e-8), "rate"),
    (dict(record_every=100, snapshot_every=150), "snapshot_every 150 must be a multiple of record_every 100"),
    (dict(assembly="nowhere.npz"), "nowhere.npz"),
    (dict(assembly="tiny-disc"), "cylinder"),
    (dict(confinement_MPa=5.0), "confinement"),
    (dict(out=3), "out must be"),
    (dict(out=""), "out is empty"),
    (dict(out="  "), "out is empty"),
]


@pytest.mark.parametrize("kwargs, needle", BAD, ids=[k for k, _ in (list(b[0].items())[0] for b in BAD)])
def test_bad_input_raises_input_error_before_any_work(kwargs, needle, tmp_path, assembly_cache):
    kwargs = dict(dict(test="uniaxial", assembly="tiny", out=tmp_path / "run", render=False), **kwargs)
    with pytest.raises(InputError, match=needle):
        taichi_gcm.run_test(**kwargs)
    assert not (tmp_path / "run").exists()


def test_bad_run_directory_raises_input_error(tmp_path, assembly_cache):
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="file"):
        taichi_gcm.run_test("uniaxial", assembly="tiny", out=tmp_path / "file", render=False, max_steps=100)
    with pytest.raises(InputError, match="no such run directory"):
        taichi_gcm.load_result(tmp_path / "nowhere")
    (tmp_path / "unfinished").mkdir()
    (tmp_path / "unfinished" / "INTERRUPTED.txt").write_text("x")
    with pytest.raises(InputError, match="interrupted"):
        taichi_gcm.load_result(tmp_path / "unfinished")


def test_brazilian_result_is_the_tensile_strength(tiny_disc, tmp_path):
    res = taichi_gcm.run_test("brazilian", assembly="tiny-disc", out=tmp_path / "run", render=False,
                              max_steps=300)
    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert res.sigma_t_MPa == result["sigma_t_MPa"] == res.peak_MPa > 0
    assert res.E_GPa is None and res.nu is None and "E_GPa" not in result
    assert f"sigma_t {res.sigma_t_MPa:.4g} MPa" in res.summary()


def test_import_stays_light():
    code = ("import sys, taichi_gcm; taichi_gcm.run_test, taichi_gcm.LabResult; "
            "heavy = [m for m in ('taichi', 'pyvista', 'matplotlib', 'taichi_gcm.runner.request') if m in sys.modules]; "
            "assert not heavy, heavy; assert 'run_test' in taichi_gcm.__all__")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


# ----------------------------------------------------------------------- examples

def _png(path):
    path = Path(path)
    return path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_example_script_runs(tmp_path, monkeypatch, capsys, assembly_cache):
    monkeypatch.setenv("TAICHI_GCM_EXAMPLE_MAX_STEPS", "500")
    monkeypatch.setattr(sys, "argv", ["uniaxial_api.py", str(tmp_path / "run")])
    runpy.run_path(str(EXAMPLES / "uniaxial_api.py"), run_name="__main__")
    runpy.run_path(str(EXAMPLES / "uniaxial_api.py"), run_name="__main__")     # a rerun replaces the run
    out = capsys.readouterr().out
    for name in ("crack_map.png", "crack_map_peak.png", "stress_strain.png"):
        assert _png(tmp_path / "run" / name) and f"wrote {tmp_path / 'run' / name}" in out
    assert json.loads((tmp_path / "run" / "result.json").read_text())["steps"] == 500


def notebook():
    return json.loads((EXAMPLES / "uniaxial_api.ipynb").read_text())


def test_notebook_is_valid_and_its_code_compiles():
    nb = notebook()
    assert nb["nbformat"] == 4 and isinstance(nb["metadata"], dict)
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code and {c["cell_type"] for c in nb["cells"]} <= {"code", "markdown", "raw"}
    for i, cell in enumerate(code):
        assert cell["outputs"] == [] and cell["execution_count"] is None   # committed without outputs
        compile("".join(cell["source"]), f"uniaxial_api.ipynb[{i}]", "exec")
    text = "".join("".join(c["source"]) for c in code)
    for step in ("run_test(", "crack_maps", "plot_stress_strain(", "IPython.display", "load_result("):
        assert step in text


def test_notebook_cells_run(tmp_path, monkeypatch, assembly_cache):
    """The code cells in order, as a kernel runs them (IPython.display recorded)."""
    shown = []
    display = types.ModuleType("IPython.display")
    display.Image = lambda filename: Path(filename)
    display.display = shown.append
    monkeypatch.setitem(sys.modules, "IPython", types.ModuleType("IPython"))
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    monkeypatch.setenv("TAICHI_GCM_EXAMPLE_MAX_STEPS", "200")
    monkeypatch.chdir(tmp_path)
    scope = {"__name__": "__main__"}
    for i, cell in enumerate(c for c in notebook()["cells"] if c["cell_type"] == "code"):
        exec(compile("".join(cell["source"]), f"uniaxial_api.ipynb[{i}]", "exec"), scope)
    assert [p.name for p in shown] == ["crack_map.png", "crack_map_peak.png", "stress_strain.png"]
    assert all(_png(p) for p in shown)
    assert scope["again"].steps == 200


# ------------------------------------------------------- snapshots -> ParaView series

def test_pvd_series_of_a_run_with_snapshots(tiny, tmp_path):
    """A run to past its peak with snapshots: the .pvd lists every snapshot and the final
    state; each state's crack points are the cracks.csv rows up to its step, and its
    bonds' cracked points the history's crack count at that step."""
    import pyvista as pv
    every = 400
    res = taichi_gcm.run_test("uniaxial", assembly="tiny", out=tmp_path / "run", render=False,
                              rate=2e-8, snapshot_every=every)
    assert res.status == "post-peak" and res.cracks > 0
    pvd = res.write_vtk()
    entries = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    steps = sorted({int(float(e.get("timestep"))) for e in entries})
    assert steps == sorted({*range(0, res.steps + 1, every), res.steps}) and len(steps) > 3
    with open(tmp_path / "run" / "cracks.csv") as fh:
        crack_steps = np.array([int(r["step"]) for r in csv.DictReader(fh)])
    cracks_at = dict(zip(res.history["step"], res.history["cracks_tension"] + res.history["cracks_shear"]))
    counts = []
    for step in steps:
        files = {e.get("part"): e.get("file") for e in entries if int(float(e.get("timestep"))) == step}
        assert set(files) == {"0", "1", "2", "3"}
        cloud = pv.read(pvd.parent / files["3"])
        assert cloud.n_points == np.count_nonzero(crack_steps <= step)
        assert set(np.unique(cloud.point_data["mode"])) <= {0, 1}
        assert cloud.n_points == 0 or cloud.point_data["step"].max() <= step
        bonds = pv.read(pvd.parent / files["1"])
        assert bonds.cell_data["n_cracked"].sum() == cracks_at[step]
        counts.append(cloud.n_points)
    assert np.all(np.diff(counts) >= 0) and counts[0] == 0 and counts[-1] == res.cracks
    assert len(set(counts)) > 2                                   # the series shows the cracks grow
    assert _png(res.crack_map(view="front", until="peak")) and (tmp_path / "run" / "crack_front_peak.png").is_file()


def test_a_resumed_run_takes_the_same_snapshots(tiny, tmp_path):
    """Stopped after its checkpoint at step 300 (the later files removed, as after a kill),
    the run resumes and writes the snapshots it had not written yet, the same arrays."""
    from taichi_gcm.runner.request import resume_run
    run = tmp_path / "run"
    taichi_gcm.run_test("uniaxial", assembly="tiny", out=run, render=False, checkpoint_every=300,
                        snapshot_every=100, **dict(SHORT, max_steps=600))
    before = {}
    for step in (400, 500, 600):
        path = run / "snapshots" / f"step_{step:08d}.npz"
        with np.load(path) as data:
            before[step] = {k: data[k] for k in data.files}
        path.unlink()
    (run / "result.json").unlink()
    resume_run(run)
    for step, arrays in before.items():
        with np.load(run / "snapshots" / f"step_{step:08d}.npz") as data:
            for key, value in arrays.items():
                np.testing.assert_array_equal(data[key], value)
