"""Rebuilding the neighbour lists of a run on the host: the unbonded-contact candidate pairs
(uniform-grid search, contacts.build_contacts) and the wall lists (contacts.build_wall_lists).

The step kernel flags a rebuild once a particle or wall has moved more than half the skin
since the last one (FL_REBUILD); the Solver calls ``ListRebuilder`` at its next
synchronisation. Contacts and wall lists never cross scenes (a batch's particle and wall
groups, engine/batch.py; all 0 in a single scene)."""
from __future__ import annotations

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns
from taichi_gcm.engine.contacts import BUILD_CONTACTS, BUILD_WALL_LISTS
from taichi_gcm.engine.model import Model, State, to_nd


class ListRebuilder:
    """The list builds of one Model with the kernels of ``storage`` (fields.STORAGES)."""

    def __init__(self, model: Model, storage: str, features, contact_order: str):
        self.model = model
        self.features = features
        self.by_index = contact_order == "index"
        self.build_contacts = BUILD_CONTACTS[storage]
        self.build_wall_lists = BUILD_WALL_LISTS[storage]
        # the scene of each particle and wall (a batch's; 0 in a single scene)
        self.groups = {k: to_nd(np.asarray(model.host.get(k, np.zeros(max(n, 1), np.int32)), np.int32), ti.i32)
                       for k, n in (("particle_group", model.n_particles), ("wall_group", model.n_walls))}

    def contacts(self, arrays: dict, state: State, bounds=None) -> int:
        """Rebuild the unbonded-contact candidate list (carrying each kept pair's shear force)
        and clear the rebuild flags; returns the number of candidate pairs. ``bounds`` = (lo, hi)
        corners of the grid (default: the particles' bounding box); particles outside are
        clamped into the edge cells."""
        m, st = self.model, state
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
            self.build_contacts(arrays["particle_const"], arrays["csr"], arrays["bond_ab"], arrays["contact_const"],
                                grid_f, grid_i, old["contact_pair"], old["contact_vec"], old["contact_start"],
                                m.n_bonds > 0, self.groups["particle_group"], self.by_index,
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
        return total

    def walls(self, arrays: dict, wall_const, state: State) -> None:
        """Rebuild the wall lists (each wall's particles within reach, and each particle's
        walls) with the wall constants ``wall_const`` (WallGeometry.list_constants)."""
        m, st = self.model, state
        N, W = m.n_particles, m.n_walls
        cap = max((st.nd["wall_lists"].shape[0] - W - N - 2) // 2, N // 4, 16)
        count = to_nd(np.zeros(W + N + 1, np.int32), ti.i32)
        while True:
            lists = to_nd(np.zeros(W + 1 + N + 1 + 2 * cap, np.int32), ti.i32)
            self.build_wall_lists(arrays["particle_const"], arrays["wall_geom"], wall_const, arrays["contact_const"],
                                  self.groups["particle_group"], self.groups["wall_group"],
                                  st.nd["particle"], st.nd["wall"], count, lists)
            total = int(count.to_numpy()[0])
            if total <= cap:
                break
            cap = 2 * total
        st.nd["wall_lists"] = lists

    @staticmethod
    def clear_flags(state: State) -> None:
        """Clear the rebuild flags where there is no contact list to rebuild."""
        flags = state.nd["flags"].to_numpy()
        flags[columns.FL_REBUILD] = flags[columns.FL_OVERRUN] = 0
        state.nd["flags"].from_numpy(flags)
