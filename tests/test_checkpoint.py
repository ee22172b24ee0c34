"""Checkpoint and resume: a run killed with SIGKILL and resumed is byte-for-byte the
uninterrupted run; damaged, foreign and old checkpoint files are detected."""
import json
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from taichi_gcm.rundir import checkpoint as C
from taichi_gcm.cli import main

# a short uniaxial run on the tiny cylinder that cracks (4x the tests' usual rate)
def run_args(max_steps):
    return ["run", "uniaxial", "--assembly", "tiny", "--rate", "4e-8", "--record-every", "50",
            "--max-steps", str(max_steps), "--no-render", "--no-progress"]


RUN = run_args(1600)
OUTPUTS = ("history.csv", "cracks.csv", "particles.npz")


def result_without_wall_time(run_dir):
    res = json.loads((Path(run_dir) / "result.json").read_text())
    assert res.pop("wall_s") > 0
    for key in ("command", "started_utc", "resumes"):          # how and when each segment was started
        res["provenance"].pop(key, None)
    from taichi_gcm.labtests.settings import SETTINGS
    for s in SETTINGS:                                         # how it ran, not what: checkpoints, threads...
        if not s.bits:
            res["settings"].pop(s.name)
    return res


def assert_same_run(a, b):
    extra = ("membrane.csv",) if (Path(a) / "membrane.csv").exists() else ()     # runs with a membrane
    for name in OUTPUTS + extra:
        assert (Path(a) / name).read_bytes() == (Path(b) / name).read_bytes(), name
    assert result_without_wall_time(a) == result_without_wall_time(b)


def newest_step(ckpt_dir):
    files = C.checkpoint_files(ckpt_dir)
    return files[0][0] if files else 0


def test_sigkill_mid_run_then_resume_is_bit_identical(tmp_path, assembly_cache):
    killed = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "taichi_gcm", *RUN, "--checkpoint-every", "200",
                             "--out", str(killed)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None and newest_step(killed / "checkpoints") < 600:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL, err
    assert not (killed / "result.json").exists()
    at_kill = newest_step(killed / "checkpoints")
    assert at_kill >= 600 and len(C.checkpoint_files(killed / "checkpoints")) <= 2

    ref = tmp_path / "ref"
    assert main([*RUN, "--out", str(ref)]) == 0                 # uninterrupted, no checkpoints
    steps = result_without_wall_time(ref)["steps"]
    assert at_kill < steps, "the run finished before it was killed"
    assert result_without_wall_time(ref)["cracks_tension"] > 0

    assert main(["resume", str(killed), "--no-render", "--no-progress"]) == 0
    log = (killed / "checkpoints" / "resume.log").read_text()
    resumed_at = int(log.split("(step ")[1].split(")")[0])
    assert 600 <= resumed_at < steps
    assert_same_run(ref, killed)


@pytest.fixture(scope="module")
def checkpointed_run(tmp_path_factory, assembly_cache):
    """A complete run with checkpoints every 200 steps (the last two kept)."""
    out = tmp_path_factory.mktemp("full")
    assert main([*run_args(1000), "--checkpoint-every", "200",
                 "--out", str(out)]) == 0
    return out


def copy_checkpoints(src, dst):
    (dst / "checkpoints").mkdir(parents=True)
    for _, path in C.checkpoint_files(src / "checkpoints"):
        (dst / "checkpoints" / path.name).write_bytes(path.read_bytes())
    return [p for _, p in C.checkpoint_files(dst / "checkpoints")]


def test_last_two_checkpoints_are_kept(checkpointed_run):
    steps = [s for s, _ in C.checkpoint_files(checkpointed_run / "checkpoints")]
    assert steps == [800, 600]                                   # 200, 400 were pruned; 1000 is the end


@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_damaged_newest_checkpoint_is_skipped_for_the_previous_one(checkpointed_run, tmp_path, damage, capsys):
    newest, older = copy_checkpoints(checkpointed_run, tmp_path)
    data = bytearray(newest.read_bytes())
    if damage == "truncate":
        newest.write_bytes(bytes(data[: len(data) // 2]))
    else:
        data[len(data) // 2] ^= 0x40
        newest.write_bytes(bytes(data))
    half_written = newest.parent / f".{newest.name}.x1y2.tmp"       # a kill during a write leaves this
    half_written.write_bytes(bytes(data[:1000]))
    assert main(["resume", str(tmp_path), "--no-render", "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert ("truncated" if damage == "truncate" else "checksum mismatch") in err
    assert f"resuming from {older.name}" in err
    assert not half_written.exists()
    assert_same_run(checkpointed_run, tmp_path)


def test_resume_from_the_isotropic_and_the_loading_phase_of_a_triaxial_run(tmp_path, assembly_cache,
                                                                             monkeypatch):
    monkeypatch.setattr(C, "KEEP", 10_000)                       # keep every checkpoint of this run
    full = tmp_path / "full"
    args = ["run", "triaxial", "--confinement", "2", "--assembly", "tiny", "--rate", "4e-8", "--record-every", "50",
            "--max-steps", "200", "--no-render", "--no-progress"]
    assert main([*args, "--checkpoint-every", "100", "--out", str(full)]) == 0
    files = {s: C.read(p) for s, p in C.checkpoint_files(full / "checkpoints")}
    phases = {s: c.meta["driver"]["phase"] for s, c in files.items()}
    iso = max(s for s, ph in phases.items() if ph == "isotropic")
    loading = max(s for s, ph in phases.items() if ph == "loading")
    assert files[iso].meta["driver"]["ok_records"] > 0           # mid-convergence of the servo
    for step in (iso, loading):
        run_dir = tmp_path / f"from-{step}"
        (run_dir / "checkpoints").mkdir(parents=True)
        name = f"ckpt-{step:010d}.ckpt"
        (run_dir / "checkpoints" / name).write_bytes((full / "checkpoints" / name).read_bytes())
        assert main(["resume", str(run_dir), "--no-render", "--no-progress"]) == 0
        assert_same_run(full, run_dir)


def test_a_model_that_does_not_match_the_checkpoint_is_refused(checkpointed_run, tmp_path, capsys):
    newest, _ = copy_checkpoints(checkpointed_run, tmp_path)
    ck = C.read(newest)
    ck.meta["model_digest"]["bond_const"] = "0" * 64            # as if the builder had changed
    newest.write_bytes(C.encode(ck.meta, ck.arrays))
    _, older = copy_checkpoints(checkpointed_run, tmp_path / "b")
    older.unlink()
    assert main(["resume", str(tmp_path), "--no-render", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "differs from the one it was written with (bond_const)" in err
    assert not (tmp_path / "result.json").exists()



def test_a_checkpoint_written_before_cracks_at_peak_existed_resumes(checkpointed_run, tmp_path):
    """A checkpoint of a version that did not record the crack count at the peak (the
    post-peak stop's rule since session 9) resumes, and the run ends as the uninterrupted one."""
    from taichi_gcm.runner.driver import Driver
    for path in copy_checkpoints(checkpointed_run, tmp_path):
        ck = C.read(path)
        del ck.meta["driver"]["cracks_at_peak"]
        path.write_bytes(C.encode(ck.meta, ck.arrays))
        assert set(Driver.SCALARS) - set(C.read(path).meta["driver"]) == {"cracks_at_peak"}
    assert main(["resume", str(tmp_path), "--no-render", "--no-progress"]) == 0
    assert_same_run(checkpointed_run, tmp_path)


def test_a_checkpoint_of_a_default_rate_run_before_session_10_resumes_at_the_papers_rate(checkpointed_run, tmp_path):
    """Before session 10 a recipe's rate None was the paper's rate (now the default is 4x it):
    such a checkpoint resumes at the paper's rate, fixed, in the grid contact order it ran with."""
    from taichi_gcm.labtests import UNIAXIAL
    for path in copy_checkpoints(checkpointed_run, tmp_path):
        ck = C.read(path)
        recipe = ck.meta["recipe"]
        recipe["load"].update(rate=None, rate_control="fixed")
        recipe["scene"].pop("contact_order")
        path.write_bytes(C.encode(ck.meta, ck.arrays))
    assert main(["resume", str(tmp_path), "--no-render", "--no-progress"]) == 0
    res = json.loads((tmp_path / "result.json").read_text())
    assert res["rate_m_per_step"] == UNIAXIAL.rate and res["rate_control"] == "fixed"
    assert res["contact_order"] == "grid"


def test_fresh_run_clears_an_earlier_runs_checkpoints(checkpointed_run, tmp_path, assembly_cache):
    copy_checkpoints(checkpointed_run, tmp_path)
    (tmp_path / "checkpoints" / "resume.log").write_text("resumed from ckpt-0000000800.ckpt (step 800)\n")
    assert main([*run_args(100), "--out", str(tmp_path)]) == 2              # an unfinished run: kept
    assert main([*run_args(100), "--out", str(tmp_path), "--overwrite"]) == 0
    assert not (tmp_path / "checkpoints").exists() or list((tmp_path / "checkpoints").iterdir()) == []


# ---------------------------------------------------------------------- the file format
def small_file():
    return C.encode({"step": 7}, {"a": np.arange(5.0)})


def test_a_file_reads_back_exactly(tmp_path):
    ck = C.decode(small_file(), tmp_path / "x")
    assert ck.step == 7 and ck.meta["format_version"] == C.FORMAT_VERSION and ck.meta["kind"] == C.KIND
    assert np.array_equal(ck.arrays["a"], np.arange(5.0)) and ck.arrays["a"].dtype == np.float64


@pytest.mark.parametrize("make,needle", [
    (lambda d: d[:30], "too short"),
    (lambda d: d[:-1], "truncated"),
    (lambda d: d + b"\0", "truncated"),
    (lambda d: d[:60] + bytes([d[60] ^ 1]) + d[61:], "checksum mismatch"),
    (lambda d: b"PK\x03\x04" + d[4:], "not a taichi-gcm checkpoint"),
    (lambda d: d[:8] + struct.pack("<I", 0) + d[12:], "format version 0"),
    (lambda d: d[:8] + struct.pack("<I", C.FORMAT_VERSION + 1) + d[12:], f"version {C.FORMAT_VERSION + 1}"),
])
def test_damaged_foreign_or_old_files_are_refused(make, needle, tmp_path):
    with pytest.raises(C.CheckpointError, match=needle):
        C.decode(make(small_file()), tmp_path / "x")


def test_a_checkpoint_of_another_kind_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(C, "KIND", "something else")
    data = small_file()
    monkeypatch.undo()
    with pytest.raises(C.CheckpointError, match="kind 'something else'"):
        C.decode(data, tmp_path / "x")


def test_an_assembly_npz_is_not_a_checkpoint(tiny, tmp_path):
    path = tiny.save(tmp_path / "checkpoints" / "ckpt-0000000100.ckpt")
    with pytest.raises(C.CheckpointError, match="no usable checkpoint.*not a taichi-gcm checkpoint"):
        C.load_latest(path.parent)


def test_every_piece_of_run_state_is_checkpointed_or_derived(tiny):
    """A guard for later changes: new mutable state on the Solver, the State or the
    protocol driver must be added to the checkpoint (checkpoint.solver_arrays /
    restore_solver, Driver.SCALARS / ARRAYS) or listed here as derived."""
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.runner.driver import Driver
    from taichi_gcm.labtests.loading import LoadSettings
    from taichi_gcm.rundir.writer import HistoryWriter
    from taichi_gcm.runner.scene import build_scene
    from taichi_gcm.engine.solver import Solver
    sc = build_scene("triaxial", tiny.x, tiny.r, tiny.edges, tiny.geometry, parameter_set("GCM-A1"))
    sv = Solver(sc.model, sync_every=50)
    sv.step(50)
    assert set(vars(sv)) == {"model", "state", "sync_every", "serial", "parallel_walls", "storage",
                             "field_layout", "rebuilds", "overruns", "crack_log", "features", "_model_arrays",
                             "walls", "contact_order", "lists"}
    assert set(vars(sv.crack_log)) == {"model", "reconstructed"}
    assert set(vars(sv.walls)) == {"arrays", "followed", "reach"}
    assert set(vars(sv.lists)) == {"model", "features", "by_index", "build_contacts", "build_wall_lists", "groups"}
    # serial, parallel_walls, storage, field_layout: derived (size, arch; same bits either way);
    # contact_order: the Model's (its info, from the recipe's scene settings); lists: its kernels,
    # the features, the order and the Model's particle and wall groups (all 0 unless a batch's);
    # crack_log.reconstructed: stored as solver/reconstructed;
    # features: the Model's plus serial and parallel_walls; _model_arrays (= walls.arrays): the
    # Model's arrays (but wall_const once set_wall_geometry changed it: stored with
    # walls.followed and walls.reach, Solver.wall_geometry, as solver/wall_*)
    assert set(vars(sv.state)) == {"nd", "step"}
    arrays, meta = C.solver_arrays(sv)
    assert {k.split("/", 1)[1] for k in arrays if k.startswith("state/")} == set(sv.state.nd)
    assert not any(k.startswith("solver/wall_") for k in arrays)
    sv.set_wall_geometry(sc.membrane[:1], half1=[1e-3])                # a membrane that follows
    assert {f"solver/{k}" for k in C.WALL_GEOMETRY} <= set(C.solver_arrays(sv)[0])
    driver = Driver(sc, sv, LoadSettings(confinement=1e6), HistoryWriter(None), None, {})
    derived = {"scene", "solver", "settings", "hist", "bar", "stop", "ckpt", "snapshots", "t0", "elapsed_before", "radius", "area", "lab",
               "rate", "follows", "gauge", "adaptive", "energy",
               "logs"}                    # their rows are stored as driver/<name>_rows
    assert set(vars(driver)) == derived | set(Driver.SCALARS) | set(Driver.ARRAYS)


def test_resume_with_a_new_stop_fraction_ends_where_a_run_with_it_ends(tmp_path, assembly_cache):
    """`resume --stop-fraction 0.9` from a run started with 0.7: the same files as a run made
    with 0.9 from the start (the stop rule changes where the run ends, no step before it)."""
    run = ["run", "uniaxial", "--assembly", "tiny", "--rate", "4e-8", "--record-every", "50",
           "--no-render", "--no-progress"]
    ref70, ref90 = tmp_path / "ref70", tmp_path / "ref90"
    assert main([*run, "--checkpoint-every", "200", "--out", str(ref70)]) == 0
    assert main([*run, "--stop-fraction", "0.9", "--out", str(ref90)]) == 0
    steps70, steps90 = (result_without_wall_time(d)["steps"] for d in (ref70, ref90))
    assert steps90 < steps70                                  # 0.9 stops earlier: the test can fail
    newest = C.checkpoint_files(ref70 / "checkpoints")[0][0]
    assert newest < steps90, "no checkpoint before the earlier stop"
    cont = tmp_path / "cont"
    copy_checkpoints(ref70, cont)
    assert main(["resume", str(cont), "--stop-fraction", "1.5", "--no-render", "--no-progress"]) != 0
    assert main(["resume", str(cont), "--stop-fraction", "0.9", "--no-render", "--no-progress"]) == 0
    assert "stop rule stop_fraction 0.7 -> 0.9" in (cont / "checkpoints" / "resume.log").read_text()
    assert_same_run(ref90, cont)


def test_resume_runs_on_the_threads_the_run_was_started_with(checkpointed_run, tmp_path, capsys, monkeypatch):
    """`resume` without --threads asks for the run's own thread count (its newest checkpoint's
    provenance: the last resume's, else the first segment's), not this machine's default;
    --threads still overrides it. (Taichi's threads are fixed once per process, so the
    thread count handed to init is what is checked here.)"""
    from taichi_gcm.engine import backend
    from taichi_gcm.runner import request
    monkeypatch.delenv("TAICHI_GCM_THREADS", raising=False)
    started = json.loads((checkpointed_run / "result.json").read_text())["provenance"]["threads"]
    cont = tmp_path / "cont"
    copy_checkpoints(checkpointed_run, cont)
    recorded_threads = request.recorded_threads
    assert recorded_threads(cont) == started
    own = started + 1                                        # a count this process was not started with
    monkeypatch.setattr(request, "recorded_threads", lambda run_dir: own)
    asked, real_init = [], backend.init
    monkeypatch.setattr(backend, "init", lambda **kw: (asked.append(kw.get("threads")), real_init(**kw))[1])
    for name, flags, expected in (("same", [], own), ("override", ["--threads", "1"], 1)):
        run_dir = tmp_path / name
        copy_checkpoints(checkpointed_run, run_dir)
        assert main(["resume", str(run_dir), *flags, "--no-render"]) == 0
        assert asked[-1] == expected, name
    assert f"{own} CPU thread(s), as the run was" in capsys.readouterr().err
    for path in (cont / "checkpoints").glob("ckpt-*"):
        path.write_bytes(b"not a checkpoint")
    assert recorded_threads(cont) is None            # resume itself says what is wrong
