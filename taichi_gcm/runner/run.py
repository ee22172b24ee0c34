"""Running a lab test: the step loop (``driver``), the run directory, signals, progress.

``run_lab_test(scene, load, out_dir)`` drives a ``LabScene`` (``runner.scene``) under its
loading settings (``loading.LoadSettings``) and, with ``out_dir``, writes the run directory:
``history.csv`` (and, with a confining membrane, ``membrane.csv``) as it goes, ``run.log``,
optional ``snapshots/`` and ``checkpoints/``, then
``cracks.csv``, ``particles.npz`` and ``result.json`` (``result.assemble_result``) or
``INTERRUPTED.txt``. SIGINT / SIGTERM stop the loop at the next record (with a checkpoint
when checkpoints are on). One process writes a run directory at a time (``rundir.lock.locked``).
"""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

from taichi_gcm.engine.columns import BC_RB
from taichi_gcm.rundir.checkpoint import CKPT_DIR, clear, restore_solver
from taichi_gcm.errors import InputError, Interrupted
from taichi_gcm.runner.progress import Progress
from taichi_gcm.rundir.provenance import call_repr, collect, command, runtime
from taichi_gcm.rundir.lock import locked
from taichi_gcm.rundir.formats import ENERGY_COLUMNS, ENERGY_FILE, MEMBRANE_FILE, membrane_columns
from taichi_gcm.rundir.writer import (HistoryWriter, SnapshotWriter, clear_snapshots, crack_log, write_cracks, write_json,
                     write_particles)
from taichi_gcm.engine.solver import Solver
from taichi_gcm.runner.driver import Driver
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.result import assemble_result, crack_analysis, isotropic_summary
from taichi_gcm.runner.scene import LabScene


def run_lab_test(scene: LabScene, load: LoadSettings = LoadSettings(), out_dir=None, **options) -> dict:
    """Run the scene's protocol (options and outputs: ``_run_lab_test``) holding the lock
    of ``out_dir`` (rundir.locked: one process writes a run directory at a time)."""
    if out_dir is None:
        return _run_lab_test(scene, load, None, **options)
    with locked(out_dir, note=f"{scene.test} run"):
        return _run_lab_test(scene, load, out_dir, **options)


def _run_lab_test(scene: LabScene, load: LoadSettings = LoadSettings(), out_dir=None,
                  label: dict | None = None, progress: bool = False, snapshot_every: int = 0,
                  checkpointer=None, resume=None, provenance: dict | None = None,
                  extra: dict | None = None, solver=None) -> dict:
    """Run the scene's protocol; write the run directory if ``out_dir``; return result.

    ``checkpointer`` (taichi_gcm.rundir.checkpoint.Checkpointer) writes the whole state every
    ``checkpointer.every`` steps (and when interrupted); ``resume`` (a Checkpoint of this
    scene) continues from it, bit for bit as if the run had never stopped.
    ``progress``: a bar or plain lines on stderr (taichi_gcm.runner.progress); ``out_dir/run.log``
    gets the plain lines either way. ``provenance`` (taichi_gcm.rundir.provenance.collect; made
    here when None) goes into result.json, and so do the ``extra`` fields (the caller's
    knowledge of the run, e.g. the request's ``study_error_bound``). ``solver``: what steps the
    scene (default a Solver of its own; a batch's scene view, labtests/batch.py).
    ``snapshot_every`` N > 0 saves the particle state every N loading steps (and at the
    start of loading) to ``out_dir/snapshots/step_XXXXXXXX.npz`` (runio.SnapshotWriter).
    """
    load.validate(scene.test, scene.geometry)
    load = load.resolved(scene.test, scene.model.material)   # the defaults written out (loading.py)
    out = Path(out_dir) if out_dir is not None else None
    if checkpointer is not None and out is None:
        raise InputError("checkpoints need a run directory (out_dir)")
    if snapshot_every and out is None:
        raise InputError("snapshots need a run directory (out_dir)")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for stale in ("result.json", "INTERRUPTED.txt", "FAILED.txt"):
            (out / stale).unlink(missing_ok=True)
        if resume is None:
            clear(out / CKPT_DIR)                   # an earlier run's checkpoints would mislead a resume
            clear_snapshots(out)
    if solver is None:
        solver = Solver(scene.model, sync_every=load.record_every)
    history = HistoryWriter(out / "history.csv" if out is not None else None)
    if provenance is None:
        provenance = collect(command(call_repr("taichi_gcm.runner.run.run_lab_test", scene.test, load)),
                             scene.model.material)
    bar = Progress(scene.test, enabled=progress, log_path=out / "run.log" if out is not None else None,
                   append=resume is not None)
    bar.start(f"{scene.test} {', '.join(f'{k} {v}' for k, v in (label or {}).items())}: pid {os.getpid()}, "
              f"host {provenance.get('host')}, taichi-gcm {provenance.get('taichi_gcm')}, "
              f"arch {provenance.get('arch')}, command {provenance.get('command')}"
              + (f"; resumed from step {resume.step}" if resume is not None else ""))
    t0 = time.time()
    stop = {"signal": None}
    driver = Driver(scene, solver, load, history, bar, stop, checkpointer, t0)
    if snapshot_every:
        driver.snapshots = SnapshotWriter(out, snapshot_every, scene.model.host["wall_kind"])
    if out is not None and len(scene.membrane) and load.confinement > 0:
        driver.logs["membrane"] = HistoryWriter(out / MEMBRANE_FILE, membrane_columns(scene.membrane_levels))
    if scene.model.features.energy:
        driver.logs["energy"] = HistoryWriter(out / ENERGY_FILE if out is not None else None, ENERGY_COLUMNS)
    if resume is not None:
        try:
            restore_solver(solver, resume)
            driver.restore(resume)
        except BaseException:
            history.close()
            for log in driver.logs.values():
                log.close()
            bar.done("failed: the checkpoint could not be restored")
            raise
        bar.offset_s = driver.elapsed_before

    def on_signal(signum, _frame):
        stop["signal"] = signum

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)} \
        if _main_thread() else {}
    status = "finished"
    try:
        driver.run()
        status = driver.reason
    except Interrupted:
        status = "interrupted"
    except BaseException as exc:
        bar.done(f"failed at step {solver.state.step}: {type(exc).__name__}: {exc}")
        raise
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        history.close()
        for log in driver.logs.values():
            log.close()
    wall_s = driver.elapsed()
    result = assemble_result(scene, load, solver, history, wall_s, status, label or {}, driver.logs.get("energy"))
    result["settings"]["arch"] = runtime()["arch"]           # the arch that ran, after any fallback
    result["provenance"] = provenance
    extra = dict(extra or {})
    if "settings" in extra:                     # every setting's value beside the scene's (request.settings_block)
        result["settings"] = {**extra.pop("settings"), **result["settings"]}
    result.update(extra)
    if scene.lab.membrane and load.confinement > 0:
        result["isotropic"] = isotropic_summary(driver)
    cracks = solver.cracks()
    bond_radius = scene.model.host["bond_const"][:, BC_RB]
    if out is not None:
        write_cracks(out / "cracks.csv", cracks, bond_radius)
        write_particles(out / "particles.npz", solver, scene.model.host["wall_kind"])
    if status != "interrupted" and history.rows:
        # from the files when there are files, so that analyse_run(out) gives the same numbers
        if out is not None:
            from taichi_gcm.rundir.reader import read_cracks, read_history
            log, columns = read_cracks(out), read_history(out)
        else:
            log, columns = crack_log(cracks, bond_radius), history.columns()
        result["crack_analysis"] = crack_analysis(scene, log, columns, scene.model.host["x0"])
        del result["crack_analysis"]["analysis_s"]       # a time (< 1 s): results of one run must not vary
    if out is not None:
        if status == "interrupted":
            tip = (f"; resume it with: taichi-gcm resume {out}" if checkpointer is not None else "")
            (out / "INTERRUPTED.txt").write_text(
                f"run interrupted at step {solver.state.step}; history.csv and cracks.csv hold what was "
                f"measured so far; no result.json was written{tip}\n")
        else:
            write_json(out / "result.json", result)
    bar.done(f"{status} at step {solver.state.step} after {wall_s:.1f} s; "
             + ("no result.json (interrupted)" if status == "interrupted" else
                "result.json written" if out is not None else "no run directory"))
    if status == "interrupted":
        raise Interrupted(f"run interrupted at step {solver.state.step}"
                          + (f"; partial history in {out}" if out is not None else ""))
    return result


def _main_thread() -> bool:
    import threading
    return threading.current_thread() is threading.main_thread()
