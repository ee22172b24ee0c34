"""Many lab tests at once: one batch of scenes (engine/batch.py), each run by its own Driver.

``run_scenes`` runs every scene's protocol (``run._run_lab_test``: the isotropic stage, its
servo, its loading, its stop rule, its run directory) in a thread of its own on a view of
one Batch; the threads take turns (one holds the lock at a time, so host code never runs
concurrently) and meet at each record: when every scene still running has asked for its
next ``record_every`` steps, the batch takes them, one kernel launch per step for all. A
scene that has finished has written its results; its walls stop and it rests while the
others go on (its particles are still stepped: the batch's shape is fixed). Each scene's
history.csv, cracks.csv and result numbers are those of the same scene run alone, bit for bit
(tests/test_batch.py); what a batch changes is its diagnostics: ``neighbour_rebuilds``,
``compiled_features.storage``, memory and wall time are the batch's.

``run_requests`` does the same from RunRequests (``request.run_request`` for each, on one
batch). A failure in one scene's host code ends that scene alone; a blow-up in the step ends
them all (the batch's state is one) and names the scene.
"""
from __future__ import annotations

import threading
from contextlib import nullcontext
from functools import partial

import numpy as np

from taichi_gcm.engine.batch import Batch
from taichi_gcm.errors import InputError


class Lockstep:
    """Where the scenes' drivers meet: ``step(k, n)`` blocks scene k until every live scene
    has asked for n steps, then the batch takes them. Call with ``lock`` held (the threads
    of ``run_scenes`` hold it whenever they run)."""

    def __init__(self, batch: Batch):
        self.batch = batch
        self.lock = threading.Condition()
        self.live = set(range(len(batch)))
        self.waiting: dict[int, int] = {}
        self.generation = 0
        self.error: BaseException | None = None

    def step(self, k: int, n: int) -> None:
        if self.error is not None:
            raise self.error
        self.waiting[k] = n
        generation = self.generation
        self._advance()
        while self.generation == generation and self.error is None:
            self.lock.wait()
        if self.error is not None:
            raise self.error

    def leave(self, k: int) -> None:
        """Scene k is done (finished or failed): the others no longer wait for it."""
        self.live.discard(k)
        self.waiting.pop(k, None)
        self._advance()

    def _advance(self) -> None:
        if not self.waiting or set(self.waiting) != self.live:
            return
        steps = set(self.waiting.values())
        try:
            if len(steps) != 1:
                raise InputError(f"batch: scenes asked for {sorted(steps)} steps at one record; a batch's "
                                 "scenes must record every as many steps")
            self.batch.step(steps.pop())
        except BaseException as exc:                  # the batch's state is one: every scene fails
            self.error = exc
        self.waiting.clear()
        self.generation += 1
        self.lock.notify_all()


def rest(view, scene) -> None:
    """A finished scene's walls stop (no platen travel, no servo) while the batch goes on."""
    walls = np.arange(scene.model.n_walls)
    if len(walls):
        view.state.set_wall_velocity(walls, np.zeros((len(walls), 3)))
        if scene.model.features.servo:
            view.state.set_servo(walls, 0.0, 0.0)


def run_scenes(scenes, loads, out_dirs=None, options=None, solver_options=None, claims=None) -> list:
    """Run each LabScene under its LoadSettings on one batch; ``out_dirs`` (one per scene, or
    None) and ``options`` (one dict per scene of ``run._run_lab_test`` keywords: label,
    provenance, extra) as for ``run_lab_test``; ``claims``: per scene, a callable giving the
    context its run holds (a run directory's claim: rundir locks are per thread, so it is
    entered in the scene's thread). Returns, per scene, its result dict or the exception
    that ended it."""
    from taichi_gcm.runner.run import run_lab_test
    n = len(scenes)
    out_dirs = list(out_dirs) if out_dirs is not None else [None] * n
    options = list(options) if options is not None else [{} for _ in range(n)]
    if not (len(loads) == len(out_dirs) == len(options) == n):
        raise InputError(f"batch: {n} scenes, {len(loads)} load settings, {len(out_dirs)} run directories, "
                         f"{len(options)} option sets")
    every = {ld.record_every for ld in loads}
    if len(every) != 1:
        raise InputError(f"batch: the scenes record every {sorted(every)} steps; a batch steps them together "
                         "between records, so they must record every as many")
    for k, (sc, ld) in enumerate(zip(scenes, loads)):
        try:
            ld.validate(sc.test, sc.geometry)
        except InputError as exc:
            raise InputError(f"batch scene {k}: {exc}") from None
    options = [dict(o, extra={**o.get("extra", {}), "batch": dict(scenes=n, index=k)}) for k, o in enumerate(options)]
    batch = Batch([sc.model for sc in scenes], sync_every=every.pop(), **(solver_options or {}))
    stepper = batch.stepper = Lockstep(batch)
    results: list = [None] * n

    def scene_thread(k):
        with stepper.lock:
            view = batch.view(k)
            try:
                with claims[k]() if claims else nullcontext():
                    results[k] = run_lab_test(scenes[k], loads[k], out_dirs[k], solver=view, **options[k])
            except BaseException as exc:
                results[k] = exc
            finally:
                if stepper.error is None:
                    rest(view, scenes[k])
                stepper.leave(k)

    threads = [threading.Thread(target=scene_thread, args=(k,), name=f"batch-scene-{k}") for k in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results


def run_requests(requests, out_dirs, overwrite: bool = False, command=None) -> list:
    """``request.run_request`` for each RunRequest, on one batch: every request checked before
    any scene is built, each run directory claimed in its scene's thread (rundir locks are per
    thread); returns per request its result or its exception."""
    from taichi_gcm.runner.request import check_run, request_scene, study_bound
    from taichi_gcm.rundir.provenance import call_repr, collect
    from taichi_gcm.rundir.provenance import command as provenance_command
    from taichi_gcm.rundir.lock import claim_fresh
    if len(requests) != len(out_dirs):
        raise InputError(f"batch: {len(requests)} requests, {len(out_dirs)} run directories")
    checked = [check_run(req, out, overwrite=overwrite) for req, out in zip(requests, out_dirs)]
    scenes, options = [], []
    for req, chk in zip(requests, checked):
        _, _, scene, label = request_scene(req, chk)
        prov = collect(command or provenance_command(call_repr("taichi_gcm.runner.batch.run_requests", req)),
                       chk.material)
        scenes.append(scene)
        options.append(dict(label=label, provenance=prov, extra=study_bound(scene, chk.load, chk.assembly_name)))
    claims = [partial(claim_fresh, out, overwrite, note=f"{req.test} run (batch)") if out is not None else nullcontext
              for req, out in zip(requests, out_dirs)]
    return run_scenes(scenes, [c.load for c in checked], out_dirs, options, claims=claims)
