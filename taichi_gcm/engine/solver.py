"""The explicit solver: advances a State under a Model (paper section 2, SPEC §1-3).

``Solver.step(n)`` runs n steps with no host synchronisation inside; every
``sync_every`` steps (and at the end) it reads the small flag array once to catch a
blow-up, to grow the crack log before it can overflow and to rebuild the contact lists.
The Model is never changed: the solver keeps its own view of the Model's arrays
(``model_arrays``, with the hot ones in Taichi fields for ``storage="fields"``).

The Solver composes the host-side jobs around the step kernel (kernels.advance), each in
its own module: the neighbour-list rebuilds (lists.ListRebuilder), the host's changes to
the walls (wall_geometry.WallGeometry), the blow-up report (blowup.blowup_error), the crack
log (crack_log.CrackLog) and the read-outs (readouts.py); its methods delegate to them.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from taichi_gcm.engine import columns, energy, kernels, readouts, schema
from taichi_gcm.engine.backend import current_arch
from taichi_gcm.engine.blowup import blowup_error
from taichi_gcm.engine.crack_log import CRACK_DTYPE, CrackLog
from taichi_gcm.engine.fields import STORAGES
from taichi_gcm.engine.lists import ListRebuilder
from taichi_gcm.engine.model import Model, State, is_field, to_fields, to_nd, vector_width
from taichi_gcm.engine.wall_geometry import WallGeometry
from taichi_gcm.errors import InputError

__all__ = ["CRACK_DTYPE", "FIELDS_FROM", "MODE_NAMES", "SERIAL_BELOW", "Solver"]      # CRACK_DTYPE: crack_log.py's

SERIAL_BELOW = 3000  # bond points + particles
# hot arrays in Taichi fields from this much work on (bond points + particles): x1.5-1.9 per
# step (SoA order) for ~3-4 s of compilation per new set of field shapes in a process
# (docs/performance.md, optimisations 4-5); the tests' tiny scenes stay below it and share
# one compiled ndarray kernel
FIELDS_FROM = 20_000
MODE_NAMES = {schema.POINT_TENSION: "tension", schema.POINT_SHEAR: "shear"}


class Solver:
    """Advance ``state`` under ``model``; one step (kernels.advance) = integrate (wall
    reactions, gather, damping, centred differences) -> walls move -> bond forces ->
    unbonded-contact forces, at the new configuration."""

    def __init__(self, model: Model, state: State | None = None, sync_every: int = 200,
                 serial: bool | None = None, parallel_walls: bool | None = None, storage: str | None = None,
                 field_layout: str | None = None, contact_order: str | None = None):
        self.model = model
        self.state = state if state is not None else model.state()
        self.sync_every = int(sync_every)
        # one thread below this much work: a parallel loop costs ~0.1 ms to dispatch
        work = model.n_bonds * model.n_points + model.n_particles
        self.serial = work < SERIAL_BELOW if serial is None else bool(serial)
        # wall reactions in parallel chunks (same bits for any thread count): on a GPU, where
        # one thread per wall would sum a platen's ~N/16 candidates alone; on the CPU the
        # serial per-wall sum is cheaper than another parallel loop's dispatch
        if parallel_walls is None:
            parallel_walls = current_arch() not in (None, "cpu")
        self.parallel_walls = bool(parallel_walls)
        # where the hot arrays live (fields.py, "Storage"): "ndarray" or "fields"
        if storage is None:
            storage = "fields" if work >= FIELDS_FROM else "ndarray"
        if storage not in STORAGES:
            raise InputError(f"Solver: unknown storage {storage!r}; use one of {', '.join(STORAGES)}")
        self.storage = storage
        # order of the fields' elements (model.to_fields): particle/bond index innermost (SoA),
        # for coalesced GPU access and, measured, x1.16-1.36 per step on the CPU too
        if field_layout is None:
            field_layout = "soa"
        if field_layout not in ("aos", "soa"):
            raise InputError(f"Solver: unknown field_layout {field_layout!r}; use aos or soa")
        self.field_layout = field_layout
        self.features = dataclasses.replace(model.features, serial=self.serial, parallel_walls=self.parallel_walls)
        # each particle's contact candidates by partner index, or in grid-scan order (contacts.py)
        if contact_order is None:
            contact_order = model.info.get("contact_order", schema.DEFAULT_CONTACT_ORDER)
        if contact_order not in schema.CONTACT_ORDERS:
            raise InputError(f"Solver: unknown contact_order {contact_order!r}; use one of "
                             f"{', '.join(schema.CONTACT_ORDERS)}")
        self.contact_order = contact_order
        self._model_arrays = dict(model.nd)
        self.walls = WallGeometry(self._model_arrays, model.n_walls)
        self.lists = ListRebuilder(model, storage, self.features, contact_order)
        self.crack_log = CrackLog(model)
        self.rebuilds = 0                    # neighbour-search rebuilds so far
        self.overruns = 0                    # rebuilds that came late (a particle moved > skin)
        if model.contacts or model.n_walls:
            self.rebuild_contacts()
        if self.features.energy:
            energy.start(self)                   # what a fresh state stores at step 0

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """Run ``n`` steps; raises BlowUpError naming the step and particle on instability.
        The steps run in chunks of ``sync_every`` launches of the step kernel, each chunk's
        arguments assembled once by name (kernels.step_args), only the step index changing
        between launches; ``check`` follows each chunk."""
        m, s = self.model, self.state
        advance, at = kernels.ADVANCE[self.storage], kernels.STEP_AT
        done = 0
        while done < n:
            chunk = min(self.sync_every, n - done)
            mn, sn = self.kernel_arrays()
            args = kernels.step_args(dict(mn, **sn, dt=m.dt, alpha=m.alpha, max_move=m.max_move, step=s.step,
                                          features=self.features))
            for _ in range(chunk):
                args[at] = s.step
                advance(*args)
                s.step += 1
            done += chunk
            self.check()

    def check(self) -> np.ndarray:
        """Read the flags: raise on blow-up, grow the crack log, rebuild the lists when a
        particle or wall has moved far enough. Returns the flags."""
        flags = self.state.nd["flags"].to_numpy()
        if flags[columns.FL_BLOW_STEP] != schema.NO_STEP:
            raise blowup_error(self.model, self.state, flags)
        self.crack_log.grow(self.state, flags)
        if flags[columns.FL_REBUILD]:
            self.overruns += int(flags[columns.FL_OVERRUN])
            self.rebuild_contacts()
        return flags

    @property
    def model_arrays(self) -> dict:
        """The Model's arrays as this solver's kernels take them (hot ones in fields when
        ``storage="fields"``); the Model itself keeps its ndarrays."""
        return self.kernel_arrays()[0]

    def kernel_arrays(self):
        """(model arrays, state.nd) with the hot arrays in this solver's storage. The model
        view is the solver's own; the State (a restored or replaced one arrives in
        ndarrays) is moved in place: it is the run's data."""
        st = self.state
        for owner, nd, names in ((self, self._model_arrays, schema.HOT_MODEL), (st, st.nd, schema.HOT_STATE)):
            if self.storage == "fields":
                to_fields(nd, names, owner, soa=self.field_layout == "soa")
                continue
            for k in names:
                if is_field(nd[k]):
                    nd[k] = to_nd(nd[k].to_numpy(), nd[k].dtype, vector_width(nd[k]))
        return self._model_arrays, st.nd

    # ------------------------------------------------------------------ contacts and walls
    def rebuild_contacts(self, bounds=None) -> int:
        """Rebuild the wall lists and the unbonded-contact candidate list (lists.py); returns
        the number of candidate pairs. ``bounds`` = (lo, hi) corners of the grid (default:
        the particles' bounding box); particles outside are clamped into the edge cells."""
        m, st = self.model, self.state
        mn, _ = self.kernel_arrays()
        if m.n_walls:
            self.lists.walls(mn, self.walls.list_constants(m.info["skin"]), st)
        total = 0
        if m.contacts:
            total = self.lists.contacts(mn, st, bounds)
        else:
            self.lists.clear_flags(st)
        self.rebuilds += 1
        return total

    def wall_extents(self) -> np.ndarray:
        """Half extents (W, 2) [m] of the walls' panels along e1, e2 (<= 0: unbounded):
        the Model's, or what ``set_wall_geometry`` made them."""
        return self.walls.extents()

    def set_wall_geometry(self, walls, positions=None, half1=None, half2=None, vmax=None) -> bool:
        """Move walls within their planes and resize their panels, at a synchronisation
        point (between ``step`` calls): ``positions`` (k, 3) [m] become the walls'
        reference points (State ``wall``, W_X), ``half1``, ``half2`` (k,) [m] their half
        extents and ``vmax`` (k,) [m per step] their servo travel limit (this solver's own
        copy of the Model's ``wall_const``: the Model stays as built). The walls' normals,
        stiffness and servo targets are unchanged.

        The wall lists stay valid: they are rebuilt at once (with the contacts, whose
        rebuild reference they share) when a panel grows past the extent its list was
        built for (its extent then plus ``wall_geometry.WALL_GROWTH`` skins) or a wall is now more than
        half the skin from where it was at the last rebuild (W_XREF, the step kernel's
        own rule); a panel that shrinks keeps its list (a superset). Returns whether the
        lists were rebuilt.

        With ``Features.energy`` the change is work done on the particles, the change of
        their wall-contact energy across it (energy.add_host_work: two passes of the
        stored-energy kernel compiled for the walls alone)."""
        walls = np.atleast_1d(np.asarray(walls, np.int64))
        if self.features.energy:
            before = energy.wall_terms(self)
        rebuilt = self.walls.apply(self.state, walls, positions, half1, half2, vmax, self.model.info["skin"])
        if rebuilt:
            self.rebuild_contacts()
        if self.features.energy:
            energy.add_host_work(self, before)
        return rebuilt

    def wall_geometry(self) -> dict:
        """What ``set_wall_geometry`` changed, to store with the State in a checkpoint
        ({} when nothing was set): wall_const (W, COLS), wall_followed (W,) and
        wall_reach (W, 2), the extents the current lists were built for."""
        return self.walls.stored()

    # ------------------------------------------------------------------ run state
    @property
    def reconstructed(self) -> np.ndarray:
        """Crack events rebuilt from the point state after a log overflow (CRACK_DTYPE,
        ``approx`` set): part of the run's state, stored by a checkpoint."""
        return self.crack_log.reconstructed

    def restore(self, state: State, rebuilds: int, overruns: int, reconstructed: np.ndarray,
                walls: dict | None = None) -> None:
        """Continue from a stored run: its State, counters, rebuilt crack events and what
        ``set_wall_geometry`` had changed (``wall_geometry()``; none: the Model's walls)."""
        self.state = state
        self.rebuilds, self.overruns = int(rebuilds), int(overruns)
        self.crack_log = CrackLog(self.model, reconstructed)
        if walls:
            self.walls.restore(walls, self.model.nd["wall_const"].shape)

    # ------------------------------------------------------------------ read-out
    def cracks(self) -> np.ndarray:
        """Every crack so far, a structured array sorted by (step, bond, point)."""
        return self.crack_log.cracks(self.state)

    def energy(self) -> dict:
        """The energy budget now [J] and its residual (engine/energy.py; needs
        ``finalize(energy=True)``)."""
        return energy.budget(self)

    def crack_counts(self) -> tuple[int, int]:
        """(tension, shear) cracks so far."""
        return readouts.crack_counts(self.state)

    def candidate_pairs(self) -> np.ndarray:
        """The current candidate pairs (C,2), i < j, in particle order."""
        return readouts.candidate_pairs(self.state)

    def contacts_in_touch(self) -> int:
        """Unbonded pairs touching at the current step."""
        return readouts.contacts_in_touch(self.state)

    def point_positions(self):
        """Current local-point positions (M,P,3) and bond normals (M,3) [m], from the host."""
        return readouts.point_positions(self.model, self.state)

    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy with the real masses [J] (half-step velocities)."""
        return readouts.kinetic_energy(self.model, self.state)

    def elastic_energy(self) -> float:
        """Energy stored in the bond points' springs [J]: normal ``kn U^2 / 2`` (a cracked
        point stores none in tension: it carries no tensile force) and shear ``|Fs|^2 / 2 ks``."""
        return readouts.elastic_energy(self.model, self.state)
