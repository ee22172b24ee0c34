"""Loading protocols of the lab tests and their measurements (paper section 3, SPEC §5).

``run_lab_test(scene, load, out_dir)`` drives a LabScene in quasi-static steps:

* uniaxial: the top platen moves down at ``rate`` (m per step), the bottom one is
  fixed; lateral strain from particle displacements;
* triaxial: first every wall (platens and membrane panels) is servo-driven to the
  confining stress; then the top platen moves at ``rate`` while the panels keep the
  confinement; lateral strain from the panels' inward motion;
* brazilian: the top platen moves down at ``rate`` on the disc.

Each run stops once the stress has fallen below ``stop_fraction`` of its peak after
cracking started, or at the strain / step cap. Measurements are recorded every
``record_every`` steps (one host synchronisation per record).
"""
from __future__ import annotations

import math
import os
import signal
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import kernels as K
from .errors import GcmError, InputError
from .measure import brazilian_strength, elastic_constants, radial_strain
from .progress import Progress
from .provenance import call_repr, collect, command, runtime
from .rundir import locked
from .runio import HistoryWriter, SnapshotWriter, clear_snapshots, write_cracks, write_json, write_particles
from .scenes.labtest import LabScene
from .solver import Solver

DEFAULT_RATE = {"uniaxial": 0.25e-8, "triaxial": 0.25e-8, "brazilian": 0.75e-9}   # m per step
# strain caps: a confined specimen peaks late (GCM-A1 at 40 MPa on `small`: 2.6% strain, and
# 70% of the peak at 4.4%; at a 2% cap most triaxial runs had no peak, docs/table2.md)
DEFAULT_MAX_STRAIN = {"uniaxial": 0.02, "triaxial": 0.06, "brazilian": 0.02}


@dataclass(frozen=True)
class LoadSettings:
    """Loading protocol of a lab test (SI units; rates in m per quasi-static step).

    rate          : platen speed (default: the paper's 0.25e-8 compression, 0.75e-9 Brazilian)
    confinement   : confining stress of the triaxial test [Pa]
    stop_fraction : stop when the stress falls below this fraction of the peak
    max_strain    : stop at this axial strain (Brazilian: platen displacement / D); default
                    2% (uniaxial, Brazilian), 6% (triaxial)
    max_steps     : stop after this many loading steps (None: no cap)
    record_every  : steps between measurements
    servo_gain    : membrane / isotropic servo gain (0 < gain < 1)
    iso_tolerance : isotropic phase ends when each platen and each ring of membrane panels,
                    averaged over the last ``ISO_WINDOW`` records, is within this fraction
                    of the target
    iso_max_steps : cap of the isotropic phase
    max_rate_multiple : rates above this multiple of the paper's are refused: the error-
                    against-run-time study (docs/study.md) finds x8 within 2% and results that
                    depend on the rate at x100 (set it higher to run such a test anyway)
    """

    rate: float | None = None
    confinement: float = 0.0
    stop_fraction: float = 0.7
    max_strain: float | None = None
    max_steps: int | None = None
    record_every: int = 100
    servo_gain: float = 0.3
    iso_tolerance: float = 0.02
    iso_max_steps: int = 200_000
    max_rate_multiple: float = 20.0

    def rate_for(self, test: str) -> float:
        return DEFAULT_RATE[test] if self.rate is None else float(self.rate)

    def max_strain_for(self, test: str) -> float:
        return DEFAULT_MAX_STRAIN[test] if self.max_strain is None else float(self.max_strain)

    def validate(self, test: str, geometry: dict | None = None) -> None:
        """Refuse impossible settings; with ``geometry``, also a rate that would crush the
        specimen within a thousand steps."""
        rate = self.rate_for(test)
        if not (math.isfinite(rate) and rate > 0):
            raise InputError(f"loading rate must be a number > 0 (m per step), got {rate}")
        size = geometry.get("height", geometry.get("diameter")) if geometry else math.inf
        if rate > 1e-3 * size:
            when = f"in {size / rate:.0f} steps" if size / rate >= 1.5 else "in a single step"
            raise InputError(f"loading rate {rate:g} m/step would crush the {size * 1e3:.3g} mm specimen "
                             f"{when}; use at most {1e-3 * size:.3g} (default "
                             f"{DEFAULT_RATE[test]:g})")
        if geometry and rate > self.max_rate_multiple * DEFAULT_RATE[test]:     # after the crush check
            raise InputError(f"loading rate {rate:g} m/step is {rate / DEFAULT_RATE[test]:.0f}x the paper's "
                             f"quasi-static {test} rate {DEFAULT_RATE[test]:g}: above ~{self.max_rate_multiple:g}x "
                             "the results depend on the rate (docs/study.md: x8 keeps E and q_u within 2%); "
                             "lower --rate, or pass --allow-fast-rate to run it anyway")
        if not (0 < self.stop_fraction < 1):
            raise InputError(f"stop_fraction must be in (0, 1), got {self.stop_fraction}")
        if not (self.confinement >= 0 and math.isfinite(self.confinement)):
            raise InputError(f"confinement must be >= 0, got {self.confinement}")
        if self.confinement > 0 and test != "triaxial":
            raise InputError(f"a confinement is only applied in the triaxial test, not the {test} test")
        if self.confinement > 1e9:
            raise InputError(f"confinement {self.confinement / 1e6:g} MPa is implausible: give it in MPa "
                             "(e.g. 10 for 10 MPa)")
        if not (0 < self.servo_gain < 1):
            raise InputError(f"servo_gain must be in (0, 1), got {self.servo_gain}")
        if self.record_every < 1:
            raise InputError("record_every must be >= 1")


class Interrupted(GcmError):
    """The run was stopped by the user (SIGINT/SIGTERM); its history is on disk."""


def run_lab_test(scene: LabScene, load: LoadSettings = LoadSettings(), out_dir=None, **options) -> dict:
    """Run the scene's protocol (options and outputs: ``_run_lab_test``) holding the lock
    of ``out_dir`` (rundir.locked: one process writes a run directory at a time)."""
    if out_dir is None:
        return _run_lab_test(scene, load, None, **options)
    with locked(out_dir, note=f"{scene.test} run"):
        return _run_lab_test(scene, load, out_dir, **options)


def _run_lab_test(scene: LabScene, load: LoadSettings = LoadSettings(), out_dir=None,
                  label: dict | None = None, progress: bool = False, snapshot_every: int = 0,
                  checkpointer=None, resume=None, provenance: dict | None = None) -> dict:
    """Run the scene's protocol; write the run directory if ``out_dir``; return result.

    ``checkpointer`` (taichi_gcm.checkpoint.Checkpointer) writes the whole state every
    ``checkpointer.every`` steps (and when interrupted); ``resume`` (a Checkpoint of this
    scene) continues from it, bit for bit as if the run had never stopped.
    ``progress``: a bar or plain lines on stderr (taichi_gcm.progress); ``out_dir/run.log``
    gets the plain lines either way. ``provenance`` (taichi_gcm.provenance.collect; made
    here when None) goes into result.json.
    ``snapshot_every`` N > 0 saves the particle state every N loading steps (and at the
    start of loading) to ``out_dir/snapshots/step_XXXXXXXX.npz`` (runio.SnapshotWriter).
    """
    load.validate(scene.test, scene.geometry)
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
            from .checkpoint import CKPT_DIR, clear
            clear(out / CKPT_DIR)                   # an earlier run's checkpoints would mislead a resume
            clear_snapshots(out)
    solver = Solver(scene.model, sync_every=load.record_every)
    history = HistoryWriter(out / "history.csv" if out is not None else None)
    if provenance is None:
        provenance = collect(command(call_repr("taichi_gcm.protocol.run_lab_test", scene.test, load)),
                             scene.model.material)
    bar = Progress(scene.test, enabled=progress, log_path=out / "run.log" if out is not None else None,
                   append=resume is not None)
    bar.start(f"{scene.test} {', '.join(f'{k} {v}' for k, v in (label or {}).items())}: pid {os.getpid()}, "
              f"host {provenance.get('host')}, taichi-gcm {provenance.get('taichi_gcm')}, "
              f"arch {provenance.get('arch')}, command {provenance.get('command')}"
              + (f"; resumed from step {resume.step}" if resume is not None else ""))
    t0 = time.time()
    stop = {"signal": None}
    driver = _Driver(scene, solver, load, history, bar, stop, checkpointer, t0)
    if snapshot_every:
        driver.snapshots = SnapshotWriter(out, snapshot_every, scene.model.host["wall_kind"])
    if resume is not None:
        try:
            driver.restore(resume)
        except BaseException:
            history.close()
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
    wall_s = driver.elapsed()
    result = _result(scene, load, solver, history, wall_s, status, label or {})
    result["settings"]["arch"] = runtime()["arch"]           # the arch that ran, after any fallback
    result["provenance"] = provenance
    if scene.test == "triaxial" and load.confinement > 0:
        window = driver.iso_window
        result["isotropic"] = dict(steps=driver.iso_steps, worst_group_error=driver.err_groups,
                                   group_stress_over_target=None if window is None else
                                   np.mean(window, axis=0).tolist(),
                                   groups="bottom platen, top platen, then one ring of panels per level")
    if out is not None:
        write_cracks(out / "cracks.csv", solver.cracks(), scene.model.host["bond_const"][:, K.BC_RB])
        write_particles(out / "particles.npz", solver, scene.model.host["wall_kind"])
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


class _Driver:
    """The step loop of one lab test, with its measurements.

    A resumable state machine: ``phase`` is one of ``iso-start``, ``isotropic``,
    ``load-start``, ``loading``, ``done``; every loop variable is an attribute listed in
    SCALARS or ARRAYS, so a checkpoint taken at the end of a loop iteration (the solver
    has just synchronised) restores the loop exactly.
    """

    SCALARS = ("phase", "reason", "ref_gap", "peak", "iso_steps", "ok_records", "err_groups", "load_steps")
    ARRAYS = ("ref_x", "ref_panels", "iso_window")
    ISO_WINDOW = 5                                 # records averaged by the isotropic criterion

    def __init__(self, scene, solver, load, history, bar, stop, checkpointer=None, t0=None):
        self.sc, self.sv, self.ld, self.hist, self.bar, self.stop = scene, solver, load, history, bar, stop
        self.ckpt = checkpointer
        self.snapshots = None                    # runio.SnapshotWriter, or none taken
        self.t0 = time.time() if t0 is None else t0
        self.elapsed_before = 0.0                # wall time of the segments before a resume [s]
        g = scene.geometry
        self.radius = 0.5 * g["diameter"]
        self.area = math.pi * self.radius ** 2
        self.rate = load.rate_for(scene.test)
        self.phase = "iso-start" if scene.test == "triaxial" else "load-start"
        self.reason = "finished"
        self.ref_gap = scene.height0
        self.ref_x = scene.model.host["x0"]
        self.ref_panels = None
        self.iso_window = None                   # (ISO_WINDOW, groups) last group stresses / target
        self.peak = 0.0
        self.iso_steps = 0
        self.ok_records = 0
        self.err_groups = math.nan
        self.load_steps = 0

    def run(self):
        if self.phase == "iso-start":
            self.isotropic_start()
        if self.phase == "isotropic":
            self.isotropic()
        if self.phase == "load-start":
            self.load_start()
        if self.phase == "loading":
            self.load()

    def elapsed(self) -> float:
        return self.elapsed_before + (time.time() - self.t0)

    # -- checkpoints -----------------------------------------------------------
    def checkpoint(self, force: bool = False):
        """Write a checkpoint if one is due (or ``force``); call only right after a
        synchronised solver.step, at the end of a loop iteration."""
        if self.ckpt is None or not (force or self.ckpt.due(self.sv.state.step)):
            return
        meta = {k: getattr(self, k) for k in self.SCALARS}
        arrays = {k: getattr(self, k) for k in self.ARRAYS}
        self.ckpt.save(self.sv, meta, arrays, self.hist.rows, self.elapsed())

    def restore(self, ckpt):
        """Continue from a checkpoint: solver state, loop variables, history so far."""
        from .checkpoint import restore_solver
        restore_solver(self.sv, ckpt)
        for k in self.SCALARS:
            setattr(self, k, ckpt.meta["driver"][k])
        for k in self.ARRAYS:
            key = f"driver/{k}"
            setattr(self, k, ckpt.arrays[key].copy() if key in ckpt.arrays else None)
        self.hist.add_rows(ckpt.meta["history"])
        self.elapsed_before = float(ckpt.meta.get("elapsed_s", 0.0))

    def snapshot(self):
        """Save the particle state if a snapshot is due (right after a record)."""
        if self.snapshots is not None and self.snapshots.due(self.load_steps):
            self.snapshots.write(self.sv)

    # -- measurement -----------------------------------------------------------
    def _gap(self):
        w = self.sv.state.wall_positions()
        return float(w[self.sc.top, 2] - w[self.sc.bottom, 2])

    def _platen_load(self):
        f = self.sv.state.wall_forces()
        return 0.5 * (f[self.sc.top] + f[self.sc.bottom])

    def _lateral(self):
        """Lateral strain, compression positive."""
        if len(self.sc.membrane):
            return float(np.mean(self._panel_inward()) / self.radius)
        return -radial_strain(self.ref_x, self.sv.state.positions())

    def _panel_inward(self):
        w = self.sv.state.wall_positions()[self.sc.membrane]
        n = self.sc.model.host["wall_n"][self.sc.membrane]
        return np.einsum("ij,ij->i", w - self.ref_panels, n)

    def _confinement(self):
        if not len(self.sc.membrane):
            return 0.0
        f = self.sv.state.wall_forces()[self.sc.membrane]
        return float(np.sum(f) / np.sum(self.sc.panel_area))

    def record(self):
        load = self._platen_load()
        disp = self.ref_gap - self._gap()
        if self.sc.test == "brazilian":
            strain = disp / self.sc.geometry["diameter"]
            stress = brazilian_strength(load, self.sc.geometry["diameter"], self.sc.geometry["thickness"])
            lateral = 0.0
        else:
            strain = disp / self.ref_gap
            stress = load / self.area
            lateral = self._lateral()
        ten, she = self.sv.crack_counts()
        row = (self.sv.state.step, strain, lateral, strain + 2 * lateral, stress / 1e6,
               self._confinement() / 1e6, ten, she, disp, load)
        self.hist.add(row)
        return strain, stress, ten + she

    # -- phases ----------------------------------------------------------------
    def _check_stop(self):
        if self.stop["signal"] is not None:
            self.checkpoint(force=True)             # the loop top: same state as the last iteration's end
            raise Interrupted("interrupted")

    def _iso_walls(self):
        sc = self.sc
        walls = np.concatenate([[sc.bottom, sc.top], sc.membrane])
        areas = np.concatenate([[self.area, self.area], sc.panel_area])
        return walls, areas

    def iso_groups(self):
        """Group of each isotropic wall: 0 bottom platen, 1 top platen, 2.. one ring of
        membrane panels per level (panels at the same height)."""
        z = self.sc.model.host["wall_x"][self.sc.membrane, 2]          # as built: panels move radially
        _, level = np.unique(np.round(z / max(self.sc.height0, 1e-30), 9), return_inverse=True)
        return np.concatenate([[0, 1], 2 + level])

    def isotropic_start(self):
        """Servo every wall to the confining stress (no confinement: no isotropic phase)."""
        st, sc, ld = self.sv.state, self.sc, self.ld
        walls, areas = self._iso_walls()
        st.set_servo(walls, ld.confinement * areas, ld.servo_gain)
        self.phase = "isotropic"
        if ld.confinement <= 0:
            st.set_servo(walls, 0.0, 0.0)
            self.ref_panels = st.wall_positions()[sc.membrane]
            self.phase = "load-start"

    def isotropic(self):
        """Servo every wall to the confining stress until all are within tolerance."""
        st, sc, ld = self.sv.state, self.sc, self.ld
        target = ld.confinement
        walls, areas = self._iso_walls()
        group = self.iso_groups()
        group_area = np.bincount(group, weights=areas)
        if self.iso_window is None:
            self.iso_window = np.full((self.ISO_WINDOW, group_area.size), np.nan)
        while self.iso_steps < ld.iso_max_steps:
            self._check_stop()
            self.sv.step(ld.record_every)
            self.iso_steps += ld.record_every
            f = st.wall_forces()[walls]
            # each platen and each ring of panels, as a stress over its area / target,
            # averaged over the last records (single panels touch a few particles each)
            ratio = np.bincount(group, weights=f) / (target * group_area)
            self.iso_window = np.vstack([self.iso_window[1:], ratio])
            self.err_groups = float(np.max(np.abs(np.mean(self.iso_window, axis=0) - 1.0)))
            self.ok_records = self.ok_records + 1
            self.bar.show(f"isotropic {target / 1e6:.1f} MPa: step {st.step}, worst group error {self.err_groups:.2%}")
            if self.ok_records >= self.ISO_WINDOW and self.err_groups < ld.iso_tolerance:
                break
            self.checkpoint()
        else:
            raise GcmError(f"isotropic confinement of {target / 1e6:g} MPa not reached within "
                           f"{ld.iso_max_steps} steps (error {self.err_groups:.1%}); raise iso_max_steps or "
                           "the servo gain")
        st.set_servo([sc.bottom, sc.top], 0.0, 0.0)
        self.ref_gap = self._gap()
        self.ref_x = st.positions()
        self.ref_panels = st.wall_positions()[sc.membrane]
        self.phase = "load-start"

    def load_start(self):
        st, sc = self.sv.state, self.sc
        # the rate is per step: a speed of rate / dt (dt = 1 in quasi-static mode)
        st.set_wall_velocity([sc.bottom, sc.top], [[0.0, 0.0, 0.0], [0.0, 0.0, -self.rate / self.sv.model.dt]])
        if self.ref_panels is None:
            self.ref_panels = st.wall_positions()[sc.membrane]
        self.record()
        self.snapshot()
        self.phase = "loading"

    def fraction_of_cap(self, strain: float) -> float:
        """How far the loading is towards its strain or step cap (the nearer one)."""
        ld = self.ld
        steps = self.load_steps / ld.max_steps if ld.max_steps else 0.0
        return max(strain / ld.max_strain_for(self.sc.test), steps, 0.0)

    def load(self):
        st, ld = self.sv.state, self.ld
        while True:
            self._check_stop()
            self.sv.step(ld.record_every)
            self.load_steps += ld.record_every
            strain, stress, cracks = self.record()
            self.snapshot()
            self.peak = max(self.peak, stress)
            ten, she = self.sv.crack_counts()
            self.bar.show(f"step {st.step}  strain {strain * 100:.3f}%  stress {stress / 1e6:.1f} MPa  "
                          f"peak {self.peak / 1e6:.1f}  cracks {ten}t/{she}s",
                          fraction=self.fraction_of_cap(strain))
            if cracks > 0 and self.peak > 0 and stress < ld.stop_fraction * self.peak:
                self.reason = "post-peak"
                break
            if strain >= ld.max_strain_for(self.sc.test):
                self.reason = "strain cap"
                break
            if ld.max_steps is not None and self.load_steps >= ld.max_steps:
                self.reason = "step cap"
                break
            self.checkpoint()
        self.phase = "done"


def _result(scene: LabScene, load: LoadSettings, solver: Solver, history: HistoryWriter,
            wall_s: float, status: str, label: dict) -> dict:
    m = scene.model
    ten, she = solver.crack_counts()
    res = dict(test=scene.test, params=label.get("params", m.material.name if m.material else None),
               assembly=label.get("assembly"), n_particles=m.n_particles, n_bonds=m.n_bonds,
               points_per_bond=m.n_points, layout=m.layout_name,
               confinement_MPa=load.confinement / 1e6, steps=solver.state.step, wall_s=wall_s,
               cracks_tension=ten, cracks_shear=she, status=status,
               rate_m_per_step=load.rate_for(scene.test), alpha=m.alpha, mode=m.mode,
               geometry=scene.geometry)
    if history.rows:
        strain = history.column("axial_strain")
        stress = history.column("axial_stress_MPa") * 1e6
        lateral = history.column("lateral_strain")
        ipk = int(np.argmax(stress))
        res["peak_MPa"] = float(stress[ipk] / 1e6)
        res["strain_at_peak"] = float(strain[ipk])
        if scene.test == "brazilian":
            res["sigma_t_MPa"] = res["peak_MPa"]
            res["peak_load_N"] = float(history.column("load_N")[ipk])
        else:
            deviator = stress - load.confinement
            E, nu, E_sec = elastic_constants(strain, deviator, lateral)
            res.update(E_GPa=E / 1e9, nu=nu, E_secant_GPa=E_sec / 1e9)
            res["deviator_peak_MPa"] = float(deviator[ipk] / 1e6)
    model_mem, state_mem = m.memory_bytes(), solver.state.memory_bytes()
    res["memory_bytes"] = dict(model=sum(model_mem.values()), state=sum(state_mem.values()),
                               per_particle=(sum(model_mem.values()) + sum(state_mem.values())) / m.n_particles,
                               per_bond_point=(model_mem["bond_const"] + state_mem["point_f"] + state_mem["point_int"]
                                               + state_mem["bond_vec"]) / max(m.n_bonds * m.n_points, 1))
    res["allocated"] = {**{f"model.{k}": v for k, v in model_mem.items()},
                        **{f"state.{k}": v for k, v in state_mem.items()}}
    res["compiled_features"] = dict(points_per_bond=m.n_points, bilinear=m.bilinear, walls=m.n_walls,
                                    membrane_panels=int(len(scene.membrane)), servo=m.servo,
                                    unbonded_contacts=m.contacts, quasi_static=m.quasi_static,
                                    storage=solver.storage)
    if "membrane_particles_per_panel" in scene.info:
        res["membrane_particles_per_panel"] = scene.info["membrane_particles_per_panel"]
    res["neighbour_rebuilds"] = solver.rebuilds
    res["load_settings"] = dict(asdict(load), rate=load.rate_for(scene.test),
                                max_strain=load.max_strain_for(scene.test))
    from .backend import current_settings
    from .study import study_error_bound
    res["settings"] = dict(layout=m.layout_name, rate_m_per_step=res["rate_m_per_step"], alpha=m.alpha,
                           mode=m.mode, **current_settings())
    res["study_error_bound"] = study_error_bound(scene.test, m.layout_name, m.alpha, res["rate_m_per_step"],
                                                 label.get("assembly"))
    return res
