"""A batch: independent scenes stepped together, one kernel launch per step for all.

``Batch(models)`` concatenates the scenes' Models into one (``merge``: particles, bonds and
walls one scene after another, indices shifted) and steps it with one Solver. The scenes
never touch: each particle and wall carries its scene as a group (``particle_group``,
``wall_group``), and the contact search pairs, and a wall lists, only particles of its own
group (contacts.py). ``Batch.view(k)`` is scene k seen as a Solver of its own (``SceneView``:
its particles, bonds and walls, renumbered from 0; its crack counts and crack log), so a lab
test's Driver runs on it unchanged.

Same bits as alone. Every per-particle sum (bonds in CSR order, contacts by partner index,
walls in wall order) and every per-wall sum (particles in index order) runs in the order the
scene alone has, and a candidate contact or wall contact that does not touch adds exactly
zero. What a batch changes (the search grid, the skin, when the lists are rebuilt, whether
the arrays live in ndarrays or fields, the thread count) changes none of a scene's numbers
with the "index" contact order (contacts.py), which a batch therefore requires.

What a batch needs of its scenes: the same compiled features (bond law, point layout,
mode, walls, servo, contacts), time step, damping and blow-up threshold, and one contact
material (the unbonded contacts' E_c, eta, mu are one constant of the step kernel). Not
in a batch: the energy budget (its sums are the whole batch's) and checkpoints.
"""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.model import Model, allocate
from taichi_gcm.engine.solver import Solver
from taichi_gcm.errors import BlowUpError, InputError

# host arrays of a Model with one row per particle, bond or wall (placeholders: a scene
# without bonds or walls has one-row arrays for the kernels)
PER_PARTICLE = ("x0", "r", "kind", "v0", "mass", "inertia")
PER_BOND = ("bond_const", "bond_n0", "bond_s0", "point_state0")
PER_WALL = ("wall_x", "wall_n", "wall_v", "wall_e1", "wall_e2", "wall_const", "wall_kind")


def _same(models, what, get) -> None:
    first = get(models[0])
    for k, m in enumerate(models[1:], 1):
        other = get(m)
        if not (np.array_equal(first, other) if isinstance(first, np.ndarray) else first == other):
            raise InputError(f"batch: scene {k} has another {what} than scene 0 ({other!r} vs {first!r}); "
                             "a batch steps its scenes with one kernel")


def check_batchable(models) -> None:
    """Refuse scenes that cannot share one step kernel (InputError naming what differs)."""
    if not models:
        raise InputError("batch: no scenes")
    _same(models, "compiled feature set", lambda m: m.features)
    _same(models, "mode", lambda m: m.mode)
    _same(models, "time step", lambda m: m.dt)
    _same(models, "damping alpha", lambda m: m.alpha)
    _same(models, "blow-up threshold max_move", lambda m: m.max_move)
    _same(models, "local-point layout", lambda m: m.host["layout"])
    _same(models, "contact material (E_c, eta, mu)", lambda m: tuple(m.nd["contact_const"].to_numpy()[:columns.CC_SKIN]))
    for k, m in enumerate(models):
        if m.features.energy:
            raise InputError(f"batch: scene {k} has the energy budget on; its sums would be the whole batch's")
        if m.info.get("contact_order", "index") != "index":
            raise InputError(f"batch: scene {k} has contact_order {m.info['contact_order']!r}; a batch repeats "
                             "its scenes bit for bit only in 'index' order")


def merge(models) -> tuple[Model, dict]:
    """One Model of all ``models`` (checked by ``check_batchable``) and the offsets of each
    scene's particles, bonds and walls: dict(particles, bonds, walls), each (K + 1,)."""
    check_batchable(models)
    count = lambda attr: np.concatenate([[0], np.cumsum([getattr(m, attr) for m in models])]).astype(np.int64)
    off = dict(particles=count("n_particles"), bonds=count("n_bonds"), walls=count("n_walls"))
    nd = {k: [m.nd[k].to_numpy() for m in models] for k in models[0].nd}
    cat = lambda parts: np.concatenate(parts, axis=0)
    rows = lambda parts, n: cat([p[:n_k] for p, n_k in zip(parts, n)])
    nb, nw = [m.n_bonds for m in models], [m.n_walls for m in models]
    arrays = dict(particle_const=cat(nd["particle_const"]), particle_kind=cat(nd["particle_kind"]),
                  layout=nd["layout"][0])
    # CSR incidence: the offsets of each scene shifted by the codes before it, codes (2 bond +
    # side) by the bonds before it
    starts, codes = [], []
    for k, m in enumerate(models):
        csr = nd["csr"][k]
        start, inc = csr[: m.n_particles + 1], csr[m.n_particles + 1:]
        starts.append(start[:-1] + 2 * off["bonds"][k])
        codes.append(inc + 2 * off["bonds"][k])
    arrays["csr"] = np.concatenate([*starts, [2 * off["bonds"][-1]], *codes]).astype(np.int32)
    M, W = int(off["bonds"][-1]), int(off["walls"][-1])
    bond_ab = [p[:n] + off["particles"][k] for k, (p, n) in enumerate(zip(nd["bond_ab"], nb))]
    arrays["bond_ab"] = cat(bond_ab).astype(np.int32) if M else nd["bond_ab"][0]
    arrays["bond_const"] = rows(nd["bond_const"], nb) if M else nd["bond_const"][0]
    for k in ("wall_geom", "wall_const"):
        arrays[k] = rows(nd[k], nw) if W else nd[k][0]
    contact = nd["contact_const"][0].copy()
    contact[columns.CC_SKIN] = min(float(c[columns.CC_SKIN]) for c in nd["contact_const"])    # any skin: same bits
    arrays["contact_const"] = contact
    host = {}
    for key in PER_PARTICLE:
        host[key] = cat([m.host[key] for m in models])
    for key in PER_BOND:
        host[key] = rows([m.host[key] for m in models], nb) if M else models[0].host[key]
    for key in PER_WALL:
        host[key] = rows([m.host[key] for m in models], nw) if W else models[0].host[key]
    host["bonds"] = cat([m.host["bonds"] + off["particles"][k] for k, m in enumerate(models)])
    host["layout"] = models[0].host["layout"]
    host["incidence_start"] = arrays["csr"][: int(off["particles"][-1]) + 1].copy()
    host["incidence"] = arrays["csr"][int(off["particles"][-1]) + 1:].copy()
    host["particle_group"] = np.repeat(np.arange(len(models), dtype=np.int32), np.diff(off["particles"]))
    host["wall_group"] = np.repeat(np.arange(len(models), dtype=np.int32), np.diff(off["walls"]))
    m0 = models[0]
    info = dict(critical_dt=min(m.info["critical_dt"] for m in models),
                log_capacity=sum(m.info["log_capacity"] for m in models),
                dt_safety=m0.info["dt_safety"], skin=float(contact[columns.CC_SKIN]), contact_order="index",
                batch=len(models))
    model = Model(mode=m0.mode, dt=m0.dt, alpha=m0.alpha, max_move=m0.max_move,
                  n_particles=int(off["particles"][-1]), n_bonds=M, n_points=m0.n_points, n_walls=W,
                  layout_name=m0.layout_name, features=m0.features, host=host,
                  nd={k: allocate(k, v) for k, v in arrays.items()}, material=m0.material, info=info)
    return model, off


class Batch:
    """Scenes stepped together: ``step(n)`` advances all of them; ``view(k)`` is scene k."""

    def __init__(self, models, sync_every: int = 200, **solver_options):
        self.models = list(models)
        self.model, self.offsets = merge(self.models)
        self.solver = Solver(self.model, sync_every=sync_every, **solver_options)
        self.stepper = None                  # runner.batch.Lockstep, when drivers share the batch
        self._states = (None, None)          # (step, point states) read once per step for every view

    def __len__(self) -> int:
        return len(self.models)

    def step(self, n: int) -> None:
        """``n`` steps of every scene (a blow-up names the scene and its own particle)."""
        try:
            self.solver.step(n)
        except BlowUpError as exc:
            flags = self.solver.state.nd["flags"].to_numpy()
            i = int(flags[columns.FL_BLOW_PARTICLE])
            k = int(np.searchsorted(self.offsets["particles"], i, side="right") - 1)
            raise BlowUpError(f"scene {k} of the batch (its particle {i - int(self.offsets['particles'][k])}): "
                              f"{exc}") from None

    def point_states(self) -> np.ndarray:
        """Every bond point's state (M, P) now: one host read per step, shared by the views
        (each scene's record asks for its crack counts)."""
        step = self.solver.state.step
        if self._states[0] != step:
            self._states = (step, self.solver.state.numpy("point_int")[..., columns.PI_STATE])
        return self._states[1]

    def view(self, k: int) -> "SceneView":
        return SceneView(self, k)

    def span(self, k: int, what: str) -> slice:
        o = self.offsets[what]
        return slice(int(o[k]), int(o[k + 1]))


class SceneView:
    """Scene k of a Batch as a Solver of its own, for a Driver and the result writers: its
    Model, a State view of its rows, its crack counts and log (bond and wall indices its
    own), and ``step`` (the batch's stepper when drivers share it, else the batch)."""

    def __init__(self, batch: Batch, k: int):
        self.batch, self.k = batch, k
        self.model = batch.models[k]
        self.state = StateView(batch, k)
        sv = batch.solver
        self.features, self.storage, self.contact_order = sv.features, sv.storage, sv.contact_order
        self.sync_every = sv.sync_every
        self._bonds, self._walls = batch.span(k, "bonds"), batch.span(k, "walls")

    @property
    def rebuilds(self) -> int:
        """The batch's neighbour rebuilds (a diagnostic: none of the scene's numbers depend on it)."""
        return self.batch.solver.rebuilds

    @property
    def overruns(self) -> int:
        return self.batch.solver.overruns

    def step(self, n: int = 1) -> None:
        if self.batch.stepper is not None:
            self.batch.stepper.step(self.k, n)
        else:
            self.batch.step(n)

    def crack_counts(self) -> tuple[int, int]:
        """(tension, shear) cracked points of this scene, from its points' states (the kernel's
        counters are the batch's)."""
        state = self.batch.point_states()[self._bonds]
        return int(np.count_nonzero(state == schema.POINT_TENSION)), int(np.count_nonzero(state == schema.POINT_SHEAR))

    def cracks(self) -> np.ndarray:
        """This scene's crack events, its own bond numbers, sorted as ``Solver.cracks``."""
        rec = self.batch.solver.cracks()
        rec = rec[(rec["bond"] >= self._bonds.start) & (rec["bond"] < self._bonds.stop)].copy()
        rec["bond"] -= self._bonds.start
        return rec

    def wall_extents(self) -> np.ndarray:
        return self.batch.solver.wall_extents()[self._walls]

    def set_wall_geometry(self, walls, positions=None, half1=None, half2=None, vmax=None) -> bool:
        walls = np.atleast_1d(np.asarray(walls, np.int64)) + self._walls.start
        return self.batch.solver.set_wall_geometry(walls, positions, half1, half2, vmax)

    def point_positions(self):
        xj, n = self.batch.solver.point_positions()
        return xj[self._bonds], n[self._bonds]


class StateView:
    """The rows of scene k in a Batch's State (host copies; setters take its own indices)."""

    ROWS = dict(particle="particles", bond_vec="bonds", point_f="bonds", point_int="bonds", wall="walls",
                wall_load="walls")

    def __init__(self, batch: Batch, k: int):
        self.batch, self.k = batch, k
        self._p, self._w = batch.span(k, "particles"), batch.span(k, "walls")

    @property
    def _st(self):
        return self.batch.solver.state

    @property
    def step(self) -> int:
        return self._st.step

    def positions(self) -> np.ndarray:
        return self._st.positions()[self._p]

    def velocities(self) -> np.ndarray:
        return self._st.velocities()[self._p]

    def spins(self) -> np.ndarray:
        return self._st.spins()[self._p]

    def forces(self) -> np.ndarray:
        return self._st.forces()[self._p]

    def moments(self) -> np.ndarray:
        return self._st.moments()[self._p]

    def wall_positions(self) -> np.ndarray:
        return self._st.wall_positions()[self._w]

    def wall_forces(self) -> np.ndarray:
        return self._st.wall_forces()[self._w]

    def numpy(self, name: str) -> np.ndarray:
        if name not in self.ROWS:
            raise InputError(f"a batch's scene view has no {name!r} of its own (only {', '.join(self.ROWS)})")
        return self._st.numpy(name)[self.batch.span(self.k, self.ROWS[name])]

    def bond_forces(self, n_bonds: int):
        b = self.batch.span(self.k, "bonds")
        return tuple(a[b] for a in self._st.bond_forces(self.batch.model.n_bonds))

    def _wall_index(self, index):
        return np.asarray(index, np.int64) + self._w.start

    def set_wall_velocity(self, index, v) -> None:
        self._st.set_wall_velocity(self._wall_index(index), v)

    def set_servo(self, index, target_force, gain) -> None:
        self._st.set_servo(self._wall_index(index), target_force, gain)

    def set_velocity(self, index, v) -> None:
        self._st.set_velocity(np.asarray(index, np.int64) + self._p.start, v)

    def memory_bytes(self) -> dict:
        """The batch State's bytes per array, the share of this scene's rows."""
        share = (self._p.stop - self._p.start) / self.batch.model.n_particles
        return {k: int(v * share) for k, v in self._st.memory_bytes().items()}
