"""The explicit solver: advances a State under a Model (paper section 2, SPEC §1-3).

``Solver.step(n)`` runs n steps with no host synchronisation inside; every
``sync_every`` steps (and at the end) it reads the small flag array once to catch a
blow-up, to grow the crack log before it can overflow and to rebuild the contact lists.
The Model is never changed: the solver keeps its own view of the Model's arrays
(``model_arrays``, with the hot ones in Taichi fields for ``storage="fields"``).
"""
from __future__ import annotations

import numpy as np

import dataclasses

import taichi as ti

from taichi_gcm.engine import kernels
from taichi_gcm.engine import columns, schema
from taichi_gcm.errors import BlowUpError
from taichi_gcm.engine.fields import STORAGES
from taichi_gcm.engine.model import Model, State, is_field, to_fields, to_nd, vector_width

CRACK_DTYPE = np.dtype([("bond", np.int32), ("point", np.int32), ("mode", np.int32), ("step", np.int32),
                        ("x", np.float64, 3), ("n", np.float64, 3), ("approx", np.bool_)])
SERIAL_BELOW = 3000  # bond points + particles
# hot arrays in Taichi fields from this much work on (bond points + particles): x1.5-1.9 per
# step (SoA order) for ~3-4 s of compilation per new set of field shapes in a process
# (docs/performance.md, optimisations 4-5); the tests' tiny scenes stay below it and share
# one compiled ndarray kernel
FIELDS_FROM = 20_000
MODE_NAMES = {schema.POINT_TENSION: "tension", schema.POINT_SHEAR: "shear"}
_EXTENT = [columns.WC_HALF1, columns.WC_HALF2]           # wall_const columns of a panel's half extents
WALL_GROWTH = 0.5   # skins a resized panel may grow past its extent at the last list build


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
            from taichi_gcm.engine.backend import current_arch
            parallel_walls = current_arch() not in (None, "cpu")
        self.parallel_walls = bool(parallel_walls)
        # where the hot arrays live (fields.py, "Storage"): "ndarray" or "fields"
        if storage is None:
            storage = "fields" if work >= FIELDS_FROM else "ndarray"
        if storage not in STORAGES:
            from taichi_gcm.errors import InputError
            raise InputError(f"Solver: unknown storage {storage!r}; use one of {', '.join(STORAGES)}")
        self.storage = storage
        # order of the fields' elements (model.to_fields): particle/bond index innermost (SoA),
        # for coalesced GPU access and, measured, x1.16-1.36 per step on the CPU too
        if field_layout is None:
            field_layout = "soa"
        if field_layout not in ("aos", "soa"):
            from taichi_gcm.errors import InputError
            raise InputError(f"Solver: unknown field_layout {field_layout!r}; use aos or soa")
        self.field_layout = field_layout
        self.features = dataclasses.replace(model.features, serial=self.serial, parallel_walls=self.parallel_walls)
        # each particle's contact candidates by partner index, or in grid-scan order (contacts.py)
        from taichi_gcm.engine.schema import CONTACT_ORDERS, DEFAULT_CONTACT_ORDER
        if contact_order is None:
            contact_order = model.info.get("contact_order", DEFAULT_CONTACT_ORDER)
        if contact_order not in CONTACT_ORDERS:
            from taichi_gcm.errors import InputError
            raise InputError(f"Solver: unknown contact_order {contact_order!r}; use one of {', '.join(CONTACT_ORDERS)}")
        self.contact_order = contact_order
        # the scene of each particle and wall (a batch's, engine/batch.py; 0 in a single scene):
        # contacts and wall lists never cross scenes
        self._groups = {k: to_nd(np.asarray(model.host.get(k, np.zeros(max(n, 1), np.int32)), np.int32), ti.i32)
                        for k, n in (("particle_group", model.n_particles), ("wall_group", model.n_walls))}
        self._model_arrays = dict(model.nd)
        # walls whose plane position or panel extents the host sets (set_wall_geometry), and
        # the panel extents their lists were last built with (grown by WALL_GROWTH skins)
        self._wall_followed = np.zeros(model.n_walls, bool)
        self._wall_reach = None
        self.rebuilds = 0                    # neighbour-search rebuilds so far
        self.overruns = 0                    # rebuilds that came late (a particle moved > skin)
        if model.contacts or model.n_walls:
            self.rebuild_contacts()
        self._reconstructed = np.zeros(0, CRACK_DTYPE)
        if self.features.energy:
            from taichi_gcm.engine.energy import start
            start(self)                          # what a fresh state stores at step 0

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        """Run ``n`` steps; raises BlowUpError naming the step and particle on instability."""
        m, s = self.model, self.state
        advance = kernels.ADVANCE[self.storage]
        done = 0
        while done < n:
            chunk = min(self.sync_every, n - done)
            mn, sn = self._storage()
            args = kernels.step_args(dict(mn, **sn, dt=m.dt, alpha=m.alpha, max_move=m.max_move, step=s.step,
                                    features=self.features))
            at = kernels.ADVANCE_PARAMS.index("step")
            for _ in range(chunk):
                args[at] = s.step
                advance(*args)
                s.step += 1
            done += chunk
            self.check()

    @property
    def model_arrays(self) -> dict:
        """The Model's arrays as this solver's kernels take them (hot ones in fields when
        ``storage="fields"``); the Model itself keeps its ndarrays."""
        return self._storage()[0]

    def _storage(self):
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

    def check(self) -> np.ndarray:
        """Read the flags: raise on blow-up, grow the crack log. Returns the flags."""
        flags = self.state.nd["flags"].to_numpy()
        if flags[columns.FL_BLOW_STEP] != schema.NO_STEP:
            self._raise_blowup(flags)
        self._grow_log(flags)
        if flags[columns.FL_REBUILD]:
            self.overruns += int(flags[columns.FL_OVERRUN])
            self.rebuild_contacts()
        return flags

    # ------------------------------------------------------------------ contacts
    def rebuild_contacts(self, bounds=None) -> int:
        """Rebuild the unbonded-contact candidate list with the grid search (Taichi);
        returns the number of candidate pairs. ``bounds`` = (lo, hi) corners of the grid
        (default: the particles' bounding box); particles outside are clamped into the
        edge cells."""
        m, st = self.model, self.state
        if m.n_walls:
            self._rebuild_wall_lists()
        if not m.contacts:
            flags = st.nd["flags"].to_numpy()
            flags[columns.FL_REBUILD] = flags[columns.FL_OVERRUN] = 0
            st.nd["flags"].from_numpy(flags)
            self.rebuilds += 1
            return 0
        from taichi_gcm.engine.contacts import BUILD_CONTACTS
        build_contacts = BUILD_CONTACTS[self.storage]
        mn, _ = self._storage()
        N = m.n_particles
        x = st.positions()
        skin = m.info["skin"]
        h = 2.0 * float(m.host["r"].max()) + skin
        lo, hi = (x.min(0), x.max(0)) if bounds is None else (np.asarray(bounds[0], float),
                                                             np.asarray(bounds[1], float))
        dims = np.maximum(1, np.ceil((hi - lo) / h).astype(np.int64))
        while dims.prod() > max(8 * N, 64):              # flying fragments: coarser cells
            h *= 1.25
            dims = np.maximum(1, np.ceil((hi - lo) / h).astype(np.int64))
        n_cells = int(dims.prod())
        grid_f = to_nd(np.array([*lo, h]), ti.f64)
        grid_i = to_nd(dims.astype(np.int32), ti.i32)
        cell_start = to_nd(np.zeros(n_cells + 1, np.int32), ti.i32)
        cell_items = to_nd(np.zeros(N, np.int32), ti.i32)
        count = to_nd(np.zeros(max(n_cells, N) + 1, np.int32), ti.i32)
        cap = max(st.nd["contact_pair"].shape[0], 2 * N)
        old = {k: st.nd[k] for k in ("contact_pair", "contact_vec", "contact_start")}
        while True:
            new = {k: v for k, v in st.alloc_contacts(N, cap, self.features).items()}
            build_contacts(mn["particle_const"], mn["csr"], mn["bond_ab"], mn["contact_const"],
                           grid_f, grid_i, old["contact_pair"], old["contact_vec"], old["contact_start"],
                           m.n_bonds > 0, self._groups["particle_group"], self.contact_order == "index",
                           st.nd["particle"], st.nd["flags"], cell_start, cell_items, count,
                           new["contact_pair"], new["contact_vec"], new["contact_start"], new["contact_csr"])
            flags = st.nd["flags"].to_numpy()
            total = int(new["contact_start"].to_numpy()[-1])
            if not flags[columns.FL_CONTACT_OVERFLOW]:
                break
            flags[columns.FL_CONTACT_OVERFLOW] = 0
            st.nd["flags"].from_numpy(flags)
            cap = 2 * total
        flags[columns.FL_REBUILD] = 0
        flags[columns.FL_OVERRUN] = 0
        st.nd["flags"].from_numpy(flags)
        self.rebuilds += 1
        return total

    def _rebuild_wall_lists(self) -> None:
        from taichi_gcm.engine.contacts import BUILD_WALL_LISTS
        build_wall_lists = BUILD_WALL_LISTS[self.storage]
        mn, _ = self._storage()
        m, st = self.model, self.state
        N, W = m.n_particles, m.n_walls
        cap = max((st.nd["wall_lists"].shape[0] - W - N - 2) // 2, N // 4, 16)
        count = to_nd(np.zeros(W + N + 1, np.int32), ti.i32)
        wall_const = mn["wall_const"]
        if self._wall_followed.any():
            # panels the host resizes get lists for extents grown by WALL_GROWTH skins, so
            # that they may grow that much before the lists must be rebuilt
            host = wall_const.to_numpy()
            ext = host[:, _EXTENT]
            grow = self._wall_followed[:, None] & (ext > 0)
            ext[grow] += WALL_GROWTH * m.info["skin"]
            host[:, _EXTENT] = ext
            self._wall_reach = ext.copy()
            wall_const = to_nd(host, ti.f64)
        while True:
            lists = to_nd(np.zeros(W + 1 + N + 1 + 2 * cap, np.int32), ti.i32)
            build_wall_lists(mn["particle_const"], mn["wall_geom"], wall_const, mn["contact_const"],
                             self._groups["particle_group"], self._groups["wall_group"],
                             st.nd["particle"], st.nd["wall"], count, lists)
            total = int(count.to_numpy()[0])
            if total <= cap:
                break
            cap = 2 * total
        st.nd["wall_lists"] = lists

    # ------------------------------------------------------------------ walls
    def wall_extents(self) -> np.ndarray:
        """Half extents (W, 2) [m] of the walls' panels along e1, e2 (<= 0: unbounded):
        the Model's, or what ``set_wall_geometry`` made them."""
        return self._model_arrays["wall_const"].to_numpy()[:, _EXTENT]

    def set_wall_geometry(self, walls, positions=None, half1=None, half2=None, vmax=None) -> bool:
        """Move walls within their planes and resize their panels, at a synchronisation
        point (between ``step`` calls): ``positions`` (k, 3) [m] become the walls'
        reference points (State ``wall``, W_X), ``half1``, ``half2`` (k,) [m] their half
        extents and ``vmax`` (k,) [m per step] their servo travel limit (this solver's own
        copy of the Model's ``wall_const``: the Model stays as built). The walls' normals,
        stiffness and servo targets are unchanged.

        The wall lists stay valid: they are rebuilt at once (with the contacts, whose
        rebuild reference they share) when a panel grows past the extent its list was
        built for (its extent then plus ``WALL_GROWTH`` skins) or a wall is now more than
        half the skin from where it was at the last rebuild (W_XREF, the step kernel's
        own rule); a panel that shrinks keeps its list (a superset). Returns whether the
        lists were rebuilt.

        With ``Features.energy`` the change is work done on the particles, the change of
        their wall-contact energy across it (energy.add_host_work: two passes of the
        stored-energy kernel compiled for the walls alone)."""
        walls = np.atleast_1d(np.asarray(walls, np.int64))
        m, st = self.model, self.state
        if self.features.energy:
            from taichi_gcm.engine.energy import add_host_work, wall_terms
            before = wall_terms(self)
        if self._wall_reach is None:                    # lists built for the Model's extents
            self._wall_reach = self.wall_extents()
        self._wall_followed[walls] = True
        nd = self._model_arrays["wall_const"]
        host = nd.to_numpy()
        for col, value in ((columns.WC_HALF1, half1), (columns.WC_HALF2, half2), (columns.WC_VMAX, vmax)):
            if value is not None:
                host[walls, col] = value
        if half1 is not None or half2 is not None or vmax is not None:
            fresh = to_nd(host, ti.f64)                 # the Model's array is never written
            self._model_arrays["wall_const"] = fresh
        data = st.nd["wall"].to_numpy()
        if positions is not None:
            data[walls, columns.W_X] = positions
            st.nd["wall"].from_numpy(data)
        ext, reach = host[walls][:, _EXTENT], self._wall_reach[walls]
        grew = np.any((reach > 0) & ((ext <= 0) | (ext > reach)))
        moved = np.linalg.norm(data[walls, columns.W_X] - data[walls, columns.W_XREF], axis=1).max(initial=0.0)
        rebuilt = bool(grew or moved > 0.5 * m.info["skin"])
        if rebuilt:
            self.rebuild_contacts()
        if self.features.energy:
            add_host_work(self, before)
        return rebuilt

    def wall_geometry(self) -> dict:
        """What ``set_wall_geometry`` changed, to store with the State in a checkpoint
        ({} when nothing was set): wall_const (W, COLS), wall_followed (W,) and
        wall_reach (W, 2), the extents the current lists were built for."""
        if not self._wall_followed.any():
            return {}
        return dict(wall_const=self._model_arrays["wall_const"].to_numpy(),
                    wall_followed=self._wall_followed.copy(), wall_reach=np.array(self._wall_reach))

    def candidate_pairs(self) -> np.ndarray:
        """The current candidate pairs (C,2), i < j, in particle order."""
        n = int(self.state.nd["flags"].to_numpy()[columns.FL_N_CONTACTS])
        return self.state.nd["contact_pair"].to_numpy()[:n]

    def contacts_in_touch(self) -> int:
        """Unbonded pairs touching at the current step."""
        n = int(self.state.nd["flags"].to_numpy()[columns.FL_N_CONTACTS])
        cv = self.state.nd["contact_vec"].to_numpy()[:n]
        return int(np.count_nonzero(np.any(cv[:, columns.CV_N] != 0, axis=1)))

    def _raise_blowup(self, flags):
        m = self.model
        i = int(flags[columns.FL_BLOW_PARTICLE])
        blow = int(flags[columns.FL_BLOW_KIND])
        kind = "NaN/Inf in its position or spin" if blow == schema.BLOW_NAN else \
            f"runaway motion (moved more than {m.max_move:g} of its radius in one step)"
        if blow == schema.BLOW_BOND:
            kind, hint = self._crushed_bond(i)
        elif blow == schema.BLOW_UNRESISTED:
            kind = "an applied force but no bond, contact or wall to resist it"
            hint = ("there is no quasi-static equilibrium: remove the force, bond or support the particle, "
                    "or run it in dynamic mode")
        elif m.quasi_static:
            hint = ("quasi-static mass scaling should be unconditionally stable: check for bad stiffness "
                    "input (negative/huge moduli), a loading rate or applied force that crushes the specimen, "
                    "or near-coincident particles")
        else:
            hint = (f"dt = {m.dt:.3g} s against a critical step of about {m.info['critical_dt']:.3g} s: "
                    "lower the time step (dt_safety) or stiffness, "
                    "or the load if it far exceeds what the bonds can carry")
        raise BlowUpError(f"blow-up at step {int(flags[columns.FL_BLOW_STEP])}: particle {i} "
                          f"(x0 = {np.round(m.host['x0'][i], 6).tolist()} m, r = {m.host['r'][i]:.3g} m) "
                          f"has {kind}; likely cause: {hint}")

    def _crushed_bond(self, i):
        """(what, hint) for a bond of particle ``i`` whose normal turned too far in a step."""
        m = self.model
        bonds = m.host["bonds"]
        mine = np.flatnonzero((bonds[:, 0] == i) | (bonds[:, 1] == i))
        x, x0 = self.state.positions(), m.host["x0"]
        d = np.linalg.norm(x[bonds[mine, 1]] - x[bonds[mine, 0]], axis=1)
        d0 = np.linalg.norm(x0[bonds[mine, 1]] - x0[bonds[mine, 0]], axis=1)
        k = int(np.argmin(d / d0))
        e = int(mine[k])
        what = (f"a bond (bond {e}, particles {int(bonds[e, 0])}-{int(bonds[e, 1])}, centre distance "
                f"{d[k]:.3g} m, made at {d0[k]:.3g} m) whose normal turned by more than 60 degrees in one step")
        hint = ("the centres were pushed through each other: the load is far beyond what the bond's "
                "stiffness can carry (raise E_c, lower the load, confinement or rate), or the two "
                "particles are near-coincident (merge them or do not bond them)")
        return what, hint

    def _grow_log(self, flags):
        st = self.state
        cap = st.nd["log"].shape[0]
        count = int(flags[columns.FL_LOG_COUNT])
        limit = max(self.model.n_bonds * self.model.n_points, 1)
        if count > cap:                      # events were not stored: rebuild them from point state
            self._reconstruct(cap)
            kept = int(st.nd["flags"].to_numpy()[columns.FL_LOG_COUNT])
        else:
            kept = count
        if count > cap // 2 and cap < limit:
            new_cap = int(min(max(2 * count, 2 * cap), limit))
            st.alloc_log(new_cap, keep=kept)

    def _reconstruct(self, cap):
        """Events beyond the log's capacity: recover them from point_crack_step, with
        the position and normal of the current geometry (flagged ``approx``).

        Deterministic: which events of the step that overflowed the log won a slot depends
        on thread timing, so every event from that step on is taken from the point state
        (the log keeps only the earlier steps, which all found a slot)."""
        st = self.state
        log = st.nd["log"].to_numpy()
        done = set(map(tuple, self._reconstructed[["bond", "point"]].tolist()))
        logged = set(map(tuple, log[:cap, :2].astype(int).tolist()))
        pint = st.numpy("point_int")[: self.model.n_bonds]
        step, mode = pint[..., columns.PI_STEP], pint[..., columns.PI_STATE]
        e, j = np.nonzero(step >= 0)
        missing = np.array([(int(a), int(b)) not in logged and (int(a), int(b)) not in done
                            for a, b in zip(e, j)], bool)
        if not missing.any():
            return
        first = int(step[e[missing], j[missing]].min())              # the step that overflowed
        kept = log[:cap][log[:cap, 3] < first]
        log[: len(kept)] = kept
        st.nd["log"].from_numpy(log)
        take = np.array([step[a, b] >= first and (int(a), int(b)) not in done for a, b in zip(e, j)], bool)
        e, j = e[take], j[take]
        xj, n = self.point_positions()
        rec = np.zeros(len(e), CRACK_DTYPE)
        rec["bond"], rec["point"], rec["mode"], rec["step"] = e, j, mode[e, j], step[e, j]
        rec["x"], rec["n"], rec["approx"] = xj[e, j], n[e], True
        self._reconstructed = np.concatenate([self._reconstructed, rec])
        flags = st.nd["flags"].to_numpy()
        flags[columns.FL_LOG_COUNT] = len(kept)
        flags[columns.FL_LOG_OVERFLOW] = 0
        st.nd["flags"].from_numpy(flags)

    # ------------------------------------------------------------------ read-out
    @property
    def reconstructed(self) -> np.ndarray:
        """Crack events rebuilt from the point state after a log overflow (CRACK_DTYPE,
        ``approx`` set): part of the run's state, stored by a checkpoint."""
        return self._reconstructed

    def restore(self, state: State, rebuilds: int, overruns: int, reconstructed: np.ndarray,
                walls: dict | None = None) -> None:
        """Continue from a stored run: its State, counters, rebuilt crack events and what
        ``set_wall_geometry`` had changed (``wall_geometry()``; none: the Model's walls)."""
        self.state = state
        self.rebuilds, self.overruns = int(rebuilds), int(overruns)
        self._reconstructed = np.array(reconstructed, CRACK_DTYPE)
        if walls:
            const = np.asarray(walls["wall_const"], np.float64)
            if const.shape != tuple(self.model.nd["wall_const"].shape):
                from taichi_gcm.errors import InputError
                raise InputError(f"stored wall constants of shape {const.shape}, the Model has "
                                 f"{tuple(self.model.nd['wall_const'].shape)}")
            self._model_arrays["wall_const"] = to_nd(const, ti.f64)
            self._wall_followed = np.asarray(walls["wall_followed"], bool).copy()
            self._wall_reach = np.asarray(walls["wall_reach"], np.float64).copy()

    def cracks(self) -> np.ndarray:
        """Every crack so far, a structured array sorted by (step, bond, point)."""
        flags = self.state.nd["flags"].to_numpy()
        count = min(int(flags[columns.FL_LOG_COUNT]), self.state.nd["log"].shape[0])
        log = self.state.nd["log"].to_numpy()[:count]
        rec = np.zeros(count, CRACK_DTYPE)
        for c, name in enumerate(("bond", "point", "mode", "step")):
            rec[name] = log[:, c]
        rec["x"], rec["n"] = log[:, 4:7], log[:, 7:10]
        rec = np.concatenate([rec, self._reconstructed])
        return rec[np.lexsort((rec["point"], rec["bond"], rec["step"]))]

    def energy(self) -> dict:
        """The energy budget now [J] and its residual (engine/energy.py; needs
        ``finalize(energy=True)``)."""
        from taichi_gcm.engine.energy import budget
        return budget(self)

    def crack_counts(self) -> tuple[int, int]:
        """(tension, shear) cracks so far."""
        flags = self.state.nd["flags"].to_numpy()
        return int(flags[columns.FL_TENSION]), int(flags[columns.FL_SHEAR])

    def point_positions(self):
        """Current local-point positions (M,P,3) and bond normals (M,3) [m], from the host."""
        m, st = self.model, self.state
        x = st.positions()
        a, b = m.host["bonds"][:, 0], m.host["bonds"][:, 1]
        r = m.host["r"]
        dvec = x[b] - x[a]
        d = np.linalg.norm(dvec, axis=1)
        n = dvec / d[:, None]
        s = st.numpy("bond_vec")[: m.n_bonds, columns.B_S]
        t = np.cross(n, s)
        x0 = x[a] + (r[a] - 0.5 * (r[a] + r[b] - d))[:, None] * n
        rb = m.host["bond_const"][:, columns.BC_RB]
        lay = m.host["layout"]
        xj = x0[:, None, :] + rb[:, None, None] * (lay[None, :, 0, None] * s[:, None, :] + lay[None, :, 1, None] * t[:, None, :])
        return xj, n

    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy with the real masses [J] (half-step velocities)."""
        m = self.model
        v, w = self.state.velocities(), self.state.spins()
        free = m.host["kind"] == 0
        return float(0.5 * np.sum(m.host["mass"][free] * np.sum(v[free] ** 2, 1))
                     + 0.5 * np.sum(m.host["inertia"][free] * np.sum(w[free] ** 2, 1)))

    def elastic_energy(self) -> float:
        """Energy stored in the bond points' springs [J]: normal ``kn U^2 / 2`` (a cracked
        point stores none in tension: it carries no tensile force) and shear ``|Fs|^2 / 2 ks``."""
        m = self.model
        if not m.n_bonds:
            return 0.0
        c, lay = m.host["bond_const"], m.host["layout"]
        pf = self.state.numpy("point_f")[: m.n_bonds]
        U, fs = pf[..., columns.PT_U], pf[..., columns.PT_FS:]
        intact = self.state.numpy("point_int")[: m.n_bonds, :, columns.PI_STATE] == schema.POINT_INTACT
        U = np.where(intact | (U > 0), U, 0.0)
        w = lay[None, :, 2]
        kn = np.where(U < 0, c[:, columns.BC_KN_T, None], c[:, columns.BC_KN, None]) * w
        ks = c[:, columns.BC_KS, None] * w
        return float(0.5 * np.sum(kn * U ** 2) + 0.5 * np.sum(np.sum(fs ** 2, -1) / ks))
