"""The step loop of one lab test: a resumable state machine with its measurements
(paper section 3, SPEC §5).

Phases: an isotropic stage when the test has a membrane (every wall servo-driven to the
confining stress, until each platen and each ring of panels holds it), then loading (the
top platen moves at the test's rate) until the stress falls below ``stop_fraction`` of the
peak with bonds broken since the peak, or a strain / step cap. Every ``record_every`` steps a record
(one host synchronisation): what it measures is the test's (``LabTest.measure``, the
area-corrected stress, the strain gauges where the test has them), and a membrane that
follows the specimen (``LoadSettings.membrane``) is moved to the current platen gap
(``scene.follow_geometry``).
"""
from __future__ import annotations

import math
import time

import numpy as np

from taichi_gcm.engine import columns
from taichi_gcm.engine.energy import budget, compression_across_gaps, stored_energy
from taichi_gcm.errors import GcmError, Interrupted
from taichi_gcm.labtests.adaptive import AdaptiveRate
from taichi_gcm.labtests.loading import ADAPTIVE, FOLLOW
from taichi_gcm.rundir.formats import ENERGY_TERMS
from taichi_gcm.labtests.measure import gauge_sets, gauge_strains, radial_strain
from taichi_gcm.runner.scene import contacted_area, follow_geometry


# a following membrane's panels may move this many platen rates per step: at the ends the
# specimen's surface moves out faster than the platen moves down (at 40 MPa on ``small``, at
# 4x the paper's rate, panels of the end rings held at the built 2e-8 m/step, twice the
# platen's rate, pressed up to 2.5x their target; docs/failure.md)
FOLLOW_VMAX_RATES = 10.0


class Driver:
    """The step loop of one lab test, with its measurements.

    A resumable state machine: ``phase`` is one of ``iso-start``, ``isotropic``,
    ``load-start``, ``loading``, ``done``; every loop variable is an attribute listed in
    SCALARS or ARRAYS, so a checkpoint taken at the end of a loop iteration (the solver
    has just synchronised) restores the loop exactly.
    """

    SCALARS = ("phase", "reason", "ref_gap", "peak", "iso_steps", "ok_records", "err_groups", "load_steps",
               "rate_multiple", "rate_latched", "last_cracks", "cracks_at_peak")
    # scalars a checkpoint of an older version may lack, and the value that keeps its rule
    # (cracks_at_peak 0: the post-peak stop needs cracks > 0, the rule before it existed)
    OPTIONAL_SCALARS = {"cracks_at_peak": 0}
    ARRAYS = ("ref_x", "ref_panels", "iso_window", "iso_track")
    ISO_WINDOW = 5                                 # records averaged by the isotropic criterion

    @classmethod
    def required_scalars(cls) -> tuple[str, ...]:
        """The scalars every checkpoint must hold for a resume (rundir.checkpoint.validate)."""
        return tuple(k for k in cls.SCALARS if k not in cls.OPTIONAL_SCALARS)

    def __init__(self, scene, solver, load, history, bar, stop, checkpointer=None, t0=None):
        self.scene, self.solver, self.settings, self.hist, self.bar, self.stop = scene, solver, load, history, bar, stop
        self.ckpt = checkpointer
        self.snapshots = None                    # runio.SnapshotWriter, or none taken
        # side files (runio.HistoryWriter) by name, "membrane" (membrane.csv) and "energy"
        # (energy.csv; kept in memory without a run directory): rows checkpointed as driver/<name>_rows
        self.logs = {}
        self.t0 = time.time() if t0 is None else t0
        self.elapsed_before = 0.0                # wall time of the segments before a resume [s]
        self.lab = scene.lab                     # the test's record: rate, cap, what a record measures
        g = scene.geometry
        self.radius = 0.5 * g["diameter"]
        self.area = math.pi * self.radius ** 2
        self.rate = load.rate_for(self.lab)
        self.phase = "iso-start" if self.lab.membrane else "load-start"
        self.reason = "finished"
        self.ref_gap = scene.height0
        self.ref_x = scene.model.host["x0"]
        self.ref_panels = None
        self.iso_window = None                   # (ISO_WINDOW, groups) last group stresses / target
        self.iso_track = None                    # (ISO_WINDOW + 1, 1 + panels) last platen gaps, panel positions [m]
        self.peak = 0.0
        self.cracks_at_peak = 0                  # cracks when the peak was reached
        self.iso_steps = 0
        self.ok_records = 0
        self.err_groups = math.nan
        self.load_steps = 0
        self.adaptive = AdaptiveRate() if load.rate_control_for(self.lab) == ADAPTIVE else None
        self.rate_multiple = 1.0                 # platen speed / rate (adaptive loading)
        self.rate_latched = False                # adaptive loading fell back to the rate for good
        self.last_cracks = 0                     # cracks at the previous record
        self.energy = scene.model.features.energy
        self.follows = bool(len(scene.membrane)) and load.membrane == FOLLOW
        m = scene.model
        self.gauge = gauge_sets(m.host["x0"], m.host["r"]) if self.lab.gauges else None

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
        if self.ckpt is None or not (force or self.ckpt.due(self.solver.state.step)):
            return
        meta = {k: getattr(self, k) for k in self.SCALARS}
        arrays = {k: getattr(self, k) for k in self.ARRAYS}
        for name, log in self.logs.items():
            arrays[f"{name}_rows"] = np.array(log.rows, float).reshape(-1, len(log.names))
        self.ckpt.save(self.solver, meta, arrays, self.hist.rows, self.elapsed())

    def restore(self, ckpt):
        """Continue from a checkpoint: loop variables and history so far (the solver's state
        is restored by the caller, ``checkpoint.restore_solver``)."""
        for k in self.SCALARS:
            setattr(self, k, ckpt.meta["driver"].get(k, self.OPTIONAL_SCALARS.get(k)))
        for k in self.ARRAYS:
            key = f"driver/{k}"
            setattr(self, k, ckpt.arrays[key].copy() if key in ckpt.arrays else None)
        self.hist.add_rows(ckpt.meta["history"])
        for name, log in self.logs.items():
            if f"driver/{name}_rows" in ckpt.arrays:
                log.add_rows((int(r[0]), *map(float, r[1:])) for r in ckpt.arrays[f"driver/{name}_rows"])
        self.elapsed_before = float(ckpt.meta.get("elapsed_s", 0.0))

    def snapshot(self):
        """Save the particle state if a snapshot is due (right after a record)."""
        if self.snapshots is not None and self.snapshots.due(self.load_steps):
            self.snapshots.write(self.solver)

    # -- measurement -----------------------------------------------------------
    def _gap(self):
        w = self.solver.state.wall_positions()
        return float(w[self.scene.top, 2] - w[self.scene.bottom, 2])

    def _platen_load(self):
        f = self.solver.state.wall_forces()
        return 0.5 * (f[self.scene.top] + f[self.scene.bottom])

    def _lateral(self):
        """Lateral strain, compression positive."""
        if len(self.scene.membrane):
            return float(np.mean(self._panel_inward()) / self.radius)
        return -radial_strain(self.ref_x, self.solver.state.positions())

    def _panel_inward(self):
        w = self.solver.state.wall_positions()[self.scene.membrane]
        n = self.scene.model.host["wall_n"][self.scene.membrane]
        return np.einsum("ij,ij->i", w - self.ref_panels, n)

    def _confinement(self):
        if not len(self.scene.membrane):
            return 0.0
        f = self.solver.state.wall_forces()[self.scene.membrane]
        return float(np.sum(f) / np.sum(self._panel_areas()))

    def _follow_geometry(self):
        """Where the panels go at the current platen gap (``scene.follow_geometry``)."""
        scene = self.scene
        w = self.solver.state.wall_positions()
        return follow_geometry(scene, w[scene.membrane], scene.model.host["wall_n"][scene.membrane], w[scene.bottom, 2], w[scene.top, 2])

    def _panel_areas(self):
        """The area [m2] each panel's servo holds the confinement on: its nominal area
        (fixed membrane), or its share of the deformed cylinder's surface (following)."""
        return self._follow_geometry().area if self.follows else self.scene.panel_area

    def ring_ratios(self) -> np.ndarray:
        """Per ring of panels (level j from the bottom): the confinement it holds (its panel
        force over its contacted area, ``scene.contacted_area``) over the target."""
        scene, st = self.scene, self.solver.state
        w = st.wall_positions()
        area = contacted_area(scene, w[scene.membrane], scene.model.host["wall_n"][scene.membrane],
                              self.solver.wall_extents()[scene.membrane, 0], w[scene.bottom, 2], w[scene.top, 2])
        force = np.bincount(scene.panel_level, weights=st.wall_forces()[scene.membrane], minlength=scene.membrane_levels)
        ring_area = np.bincount(scene.panel_level, weights=area, minlength=scene.membrane_levels)
        return force / (self.settings.confinement * ring_area)

    def follow_vmax(self) -> float:
        """Servo travel limit of a following membrane's panels [m per step]: FOLLOW_VMAX_RATES
        times the platen's current speed, and no less than the panels were built with. The
        current speed, not the fastest adaptive loading may reach: the isotropic stage (at
        the base rate) is then the fixed-rate test's, bit for bit; with 8x panels there it
        met its tolerance in a fifth of the steps, less settled, and the lateral strain
        measured from the panels drifted for the rest of the test (tiny, 10 MPa)."""
        built = float(self.scene.model.host["wall_const"][self.scene.membrane[0], columns.WC_VMAX])
        return max(built, FOLLOW_VMAX_RATES * self.rate * self.rate_multiple)

    def follow(self):
        """A following membrane to the current platen gap: panel heights, z-centres and
        widths (``scene.follow_geometry``; the solver keeps its wall lists valid) and each
        panel's servo target, the confinement on its contacted area. Right after a record."""
        if not self.follows:
            return
        geo = self._follow_geometry()
        vmax = np.full(len(self.scene.membrane), self.follow_vmax())
        self.solver.set_wall_geometry(self.scene.membrane, geo.centre, geo.half1, geo.half2, vmax)
        gain = self.settings.servo_gain if self.settings.confinement > 0 else 0.0
        self.solver.state.set_servo(self.scene.membrane, self.settings.confinement * geo.area, gain)

    def record(self):
        load = self._platen_load()
        disp = self.ref_gap - self._gap()
        strain, stress, lateral = self.lab.measure(disp, load, self.ref_gap, self.scene.geometry, self._lateral)
        ten, she = self.solver.crack_counts()
        corrected = self.lab.corrected_stress(load, self.scene.geometry, lateral)
        gauge = gauge_strains(self.gauge, self.ref_x, self.solver.state.positions()) if self.gauge is not None \
            else (math.nan, math.nan)
        gap_share, residual = self._survey(strain)
        row = (self.solver.state.step, strain, lateral, strain + 2 * lateral, stress / 1e6,
               self._confinement() / 1e6, ten, she, disp, load, corrected / 1e6, *gauge, gap_share, residual,
               self.rate * self.rate_multiple)
        self.hist.add(row)
        if "membrane" in self.logs:
            self.logs["membrane"].add((self.solver.state.step, strain, *self.ring_ratios()))
        return strain, stress, ten + she

    def _survey(self, strain: float) -> tuple[float, float]:
        """(share of the compression carried across gaps, energy residual) now, from one pass
        of the stored-energy kernel (engine/energy.py); the budget's terms go to energy.csv.
        The "surface" reading carries nothing across gaps by construction: without the energy
        budget its share is 0 without the pass."""
        if not self.energy and self.solver.features.surface_contact:
            return 0.0, math.nan
        stored = stored_energy(self.solver)
        share = compression_across_gaps(self.solver, stored)["share"]
        if not self.energy:
            return share, math.nan
        b = budget(self.solver, stored)
        if "energy" in self.logs:
            self.logs["energy"].add((self.solver.state.step, strain, *(b[t] for t in ENERGY_TERMS), b["residual"]))
        return share, b["residual"]

    def _adapt_rate(self, cracks: int) -> None:
        """Adaptive loading (labtests/adaptive.py): the platen speed for the next record."""
        if self.adaptive is not None:
            f = self.solver.state.wall_forces()
            multiple, self.rate_latched = self.adaptive.next(self.rate_multiple, self.rate_latched,
                                                             cracks - self.last_cracks, f[self.scene.top], f[self.scene.bottom])
            if multiple != self.rate_multiple:
                self.rate_multiple = multiple
                self._set_platen_speed()
        self.last_cracks = cracks

    def _set_platen_speed(self) -> None:
        # the rate is per step: a speed of rate / dt (dt = 1 in quasi-static mode)
        speed = self.rate * self.rate_multiple / self.solver.model.dt
        self.solver.state.set_wall_velocity([self.scene.bottom, self.scene.top], [[0.0, 0.0, 0.0], [0.0, 0.0, -speed]])

    # -- phases ----------------------------------------------------------------
    def _check_stop(self):
        if self.stop["signal"] is not None:
            self.checkpoint(force=True)             # the loop top: same state as the last iteration's end
            raise Interrupted("interrupted")

    def _iso_walls(self):
        scene = self.scene
        walls = np.concatenate([[scene.bottom, scene.top], scene.membrane])
        areas = np.concatenate([[self.area, self.area], self._panel_areas()])
        return walls, areas

    def iso_groups(self):
        """Group of each isotropic wall: 0 bottom platen, 1 top platen, 2.. one ring of
        membrane panels per level (panels at the same height)."""
        z = self.scene.model.host["wall_x"][self.scene.membrane, 2]          # as built: panels move radially
        _, level = np.unique(np.round(z / max(self.scene.height0, 1e-30), 9), return_inverse=True)
        return np.concatenate([[0, 1], 2 + level])

    def isotropic_start(self):
        """Servo every wall to the confining stress (no confinement: no isotropic phase)."""
        st, scene, settings = self.solver.state, self.scene, self.settings
        walls, areas = self._iso_walls()
        st.set_servo(walls, settings.confinement * areas, settings.servo_gain)
        self.phase = "isotropic"
        if settings.confinement <= 0:
            st.set_servo(walls, 0.0, 0.0)
            self.ref_panels = st.wall_positions()[scene.membrane]
            self.phase = "load-start"

    def isotropic(self):
        """Servo every wall to the confining stress until all are within tolerance."""
        st, scene, settings = self.solver.state, self.scene, self.settings
        target = settings.confinement
        walls, areas = self._iso_walls()
        group = self.iso_groups()
        group_area = np.bincount(group, weights=areas)
        if self.iso_window is None:
            self.iso_window = np.full((self.ISO_WINDOW, group_area.size), np.nan)
        while self.iso_steps < settings.iso_max_steps:
            self._check_stop()
            self.solver.step(settings.record_every)
            self.iso_steps += settings.record_every
            f = st.wall_forces()[walls]
            if self.follows:                                 # the panels' areas change
                group_area = np.bincount(group, weights=self._iso_walls()[1])
            # each platen and each ring of panels, as a stress over its area / target,
            # averaged over the last records (single panels touch a few particles each)
            ratio = np.bincount(group, weights=f) / (target * group_area)
            self.iso_window = np.vstack([self.iso_window[1:], ratio])
            self.err_groups = float(np.max(np.abs(np.mean(self.iso_window, axis=0) - 1.0)))
            creep = self._iso_creep()
            self.ok_records = self.ok_records + 1
            self.bar.show(f"isotropic {target / 1e6:.1f} MPa: step {st.step}, worst group error {self.err_groups:.2%}, "
                          f"creep {creep:.2f} of the loading rate")
            if self.ok_records >= self.ISO_WINDOW and self.err_groups < settings.iso_tolerance and creep <= settings.iso_settle:
                break
            self.follow()
            self.checkpoint()
        else:
            raise GcmError(f"isotropic confinement of {target / 1e6:g} MPa not reached within "
                           f"{settings.iso_max_steps} steps (error {self.err_groups:.1%}); raise iso_max_steps or "
                           "the servo gain")
        st.set_servo([scene.bottom, scene.top], 0.0, 0.0)
        self.ref_gap = self._gap()
        self.ref_x = st.positions()
        self.ref_panels = st.wall_positions()[scene.membrane]
        self.phase = "load-start"

    def _iso_creep(self) -> float:
        """How fast the specimen still creeps under the confinement: the platen gap's travel
        and the membrane panels' median travel over the last ISO_WINDOW records, as an axial
        and a lateral strain per step, the larger over the loading's axial strain rate (inf
        until the window is full). The median, not the mean: a panel with no particle in
        front of it runs inwards at its speed limit for as long as that lasts (tiny, soft
        material) and says nothing about the specimen. Call once per isotropic record: it
        keeps the window (the gap, then each panel's position along its normal)."""
        st, scene = self.solver.state, self.scene
        w = st.wall_positions()
        inward = np.einsum("ij,ij->i", w[scene.membrane], scene.model.host["wall_n"][scene.membrane])
        now = np.concatenate([[self._gap()], inward])[None, :]
        self.iso_track = now if self.iso_track is None else np.vstack([self.iso_track, now])[-(self.ISO_WINDOW + 1):]
        if len(self.iso_track) <= self.ISO_WINDOW:
            return math.inf
        steps = self.ISO_WINDOW * self.settings.record_every
        travel = self.iso_track[-1] - self.iso_track[0]
        axial = abs(travel[0]) / (steps * scene.height0)
        lateral = abs(float(np.median(travel[1:]))) / (steps * self.radius)
        return max(axial, lateral) / (self.rate / scene.height0)

    def load_start(self):
        st, scene = self.solver.state, self.scene
        self._set_platen_speed()
        if self.ref_panels is None:
            self.ref_panels = st.wall_positions()[scene.membrane]
        self.record()
        self.follow()
        self.snapshot()
        self.phase = "loading"

    def fraction_of_cap(self, strain: float) -> float:
        """How far the loading is towards its strain or step cap (the nearer one)."""
        settings = self.settings
        steps = self.load_steps / settings.max_steps if settings.max_steps else 0.0
        return max(strain / settings.max_strain_for(self.lab), steps, 0.0)

    def load(self):
        st, settings = self.solver.state, self.settings
        while True:
            self._check_stop()
            self.solver.step(settings.record_every)
            self.load_steps += settings.record_every
            strain, stress, cracks = self.record()
            self.follow()
            self._adapt_rate(cracks)
            self.snapshot()
            if stress > self.peak:
                self.peak, self.cracks_at_peak = stress, cracks
            ten, she = self.solver.crack_counts()
            self.bar.show(f"step {st.step}  strain {strain * 100:.3f}%  stress {stress / 1e6:.1f} MPa  "
                          f"peak {self.peak / 1e6:.1f}  cracks {ten}t/{she}s",
                          fraction=self.fraction_of_cap(strain))
            # post-peak: the stress fell below the fraction of its peak while bonds broke after
            # it (a drop without new cracks is a contact slipping, e.g. a disc seating on its
            # platens: the test goes on)
            if cracks > self.cracks_at_peak and self.peak > 0 and stress < settings.stop_fraction * self.peak:
                self.reason = "post-peak"
                break
            if strain >= settings.max_strain_for(self.lab):
                self.reason = "strain cap"
                break
            if settings.max_steps is not None and self.load_steps >= settings.max_steps:
                self.reason = "step cap"
                break
            self.checkpoint()
        self.phase = "done"
