"""Model (immutable scene data) and State (per-step data) of a bonded-particle scene.

Both hold ``ti.ndarray``s (declared in schema.py: shapes, columns, units) with host-side
NumPy twins where the host needs them. Shapes use N particles, M bonds, P local points
per bond, W walls. SI units throughout. A Model is frozen: a Solver that wants its hot
arrays in Taichi fields keeps its own view of them (``Solver.model_arrays``); only the
State, the run's data, changes during a run.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.backend import generation
from taichi_gcm.engine.features import Features
from taichi_gcm.engine.fields import TI_DTYPES
from taichi_gcm.errors import InputError

QUASI_STATIC, DYNAMIC = "quasi-static", "dynamic"


def to_nd(array: np.ndarray, dtype, vec: int = 0):
    """A ``ti.ndarray`` filled from ``array`` (``vec`` > 0: last axis becomes a vector)."""
    array = np.ascontiguousarray(array)
    if vec:
        nd = ti.Vector.ndarray(vec, dtype, shape=array.shape[:-1])
    else:
        nd = ti.ndarray(dtype, shape=array.shape)
    nd.from_numpy(array)
    return nd


def is_field(array) -> bool:
    """Whether ``array`` is a Taichi field (else a ``ti.ndarray``)."""
    return isinstance(array, ti.Field)


def vector_width(array) -> int:
    """Components of a vector element of a ti.ndarray or field (0: scalar elements)."""
    if is_field(array):
        return int(array.n) if isinstance(array, ti.MatrixField) else 0
    shape = tuple(getattr(array, "element_shape", ()) or ())
    return int(shape[0]) if shape else 0


# field sets no longer owned, by (names, shapes, element types, order): a new scene of the same
# shapes takes one back, so the kernels compiled for those very fields serve it (a new set of
# fields would compile them again, ~3.5 s per scene; the tests build many of the same shape)
_FREE_FIELDS: dict = {}


def to_fields(nd: dict, names, owner, soa: bool = False) -> None:
    """Move ``nd[name]`` for each of ``names`` from ``ti.ndarray`` into Taichi fields of the
    same shape, element type and contents (fields.py, "Storage"), all placed in one SNode
    tree. When ``owner`` is garbage-collected the set goes to a free list and the next
    owner of the same shapes reuses it (same kernels, no recompilation). Names already in
    fields are left as they are.

    ``soa`` places the first index (particle, bond) innermost, one array per row, column
    and vector component, so neighbouring GPU threads read neighbouring addresses (and,
    measured, the CPU step is faster too: docs/performance.md, optimisation 5); without it
    the fields keep the ndarray's row-major order with vector components together (AoS)."""
    names = [k for k in names if not is_field(nd[k])]
    if not names:
        return
    host = {k: nd[k].to_numpy() for k in names}        # (no kernel may run while a builder is open)
    key = (generation(), bool(soa), tuple((k, host[k].shape, host[k].dtype.str, vector_width(nd[k]))
                                          for k in names))
    free = _FREE_FIELDS.get(key)
    fields = free.pop() if free else _place_fields({k: nd[k] for k in names}, host, soa)
    for name in names:
        fields[name].from_numpy(host[name])
        nd[name] = fields[name]
    weakref.finalize(owner, _FREE_FIELDS.setdefault(key, []).append, fields).atexit = False


def _place_fields(arrays: dict, host: dict, soa: bool) -> dict:
    """New fields shaped like ``arrays`` (one SNode tree; kept for reuse, never destroyed)."""
    fb = ti.FieldsBuilder()
    fields = {}
    for name, a in arrays.items():
        data = host[name]
        width = vector_width(a)
        f, shape = (ti.Vector.field(width, a.dtype), data.shape[:-1]) if width else (ti.field(a.dtype), data.shape)
        if soa:
            for member in ([f.get_scalar_field(c) for c in range(width)] if width else [f]):
                node = fb.dense(ti.axes(*range(1, len(shape))), shape[1:]) if len(shape) > 1 else fb
                node.dense(ti.axes(0), shape[0]).place(member)
        else:
            fb.dense(ti.axes(*range(len(shape))), shape).place(f)
        fields[name] = f
    fb.finalize()
    return fields


@dataclass(frozen=True)
class Model:
    """Immutable data of a scene, built by ``ModelBuilder.finalize``.

    ``nd`` holds the model arrays of schema.py (owner "model"): particle_const,
    particle_kind, csr, bond_ab, bond_const, layout, wall_geom, wall_const, contact_const,
    as ``ti.ndarray``s; ``host`` their NumPy sources and the scene's inputs (x0, r, kind,
    bonds, bond_const, layout, walls, ...). ``features`` is what the kernels compile in.
    """

    mode: str
    dt: float
    alpha: float
    max_move: float
    n_particles: int
    n_bonds: int
    n_points: int
    n_walls: int
    layout_name: str
    features: Features
    host: dict                      # NumPy copies: x0, r, kind, bonds, d0, rb, walls, ...
    nd: dict                        # ti.ndarrays by array name (schema.py)
    material: object = None
    info: dict = field(default_factory=dict)

    def state(self) -> "State":
        """A fresh State at the initial configuration (bonds stress-free)."""
        return State.initial(self)

    @property
    def quasi_static(self) -> bool:
        return self.mode == QUASI_STATIC

    # the scene's compiled features by their finalize names (features.Features)
    bilinear = property(lambda self: self.features.bilinear)
    external_forces = property(lambda self: self.features.external)
    servo = property(lambda self: self.features.servo)
    contacts = property(lambda self: self.features.contacts)

    @property
    def sizes(self) -> dict:
        """The schema sizes of the scene (no bonds or walls: one-row placeholders)."""
        return dict(N=self.n_particles, M=max(self.n_bonds, 1), P=self.n_points, W=max(self.n_walls, 1))

    def memory_bytes(self) -> dict:
        """Bytes allocated per Model array."""
        return {k: nbytes(v) for k, v in self.nd.items()}


def allocate(name: str, host: np.ndarray):
    """A ``ti.ndarray`` of schema array ``name`` filled from ``host``."""
    spec = schema.BY_NAME[name]
    return to_nd(host, TI_DTYPES[spec.dtype], spec.vec)


def nbytes(nd) -> int:
    """Bytes held by a ti.ndarray or field (scalar or vector elements)."""
    n = int(np.prod(tuple(nd.shape)))
    element = max(vector_width(nd), 1)
    size = 4 if "32" in str(nd.dtype) else 8
    return n * element * size


class State:
    """Per-step data of a scene (created by ``Model.state()``).

    ``nd`` holds: particle (N,5..7) vec3 position [m], velocity [m/s], spin [rad/s] (both
    at half steps, centred differences), contact force [N] and moment [N m] of the last
    step, then (only where used) the position at the last rebuild and the applied force; bond_vec (M,5) vec3 normal, in-plane axis s, force on B, moment on A, moment
    on B; point_f (M,P,3) accumulated normal approach U [m] and shear force along s, t
    [N]; point_int (M,P,2) state (0 intact / 1 tension crack / 2 shear crack) and crack
    step (-1 intact); wall (W,3) vec3 position, velocity and position at the last
    neighbour rebuild; wall_lists candidate particle-wall pairs; wall_load (W, N_WALL_LOAD)
    normal force of the particles on each wall [N], their stiffness, the servo's target
    and gain; flags (schema.N_FLAGS,); log (L,10) cracks: bond, point, mode, step,
    position, normal; the unbonded contacts' arrays. Columns and units: schema.py. In
    quasi-static mode "s" means "step".
    """

    def __init__(self, nd: dict, step: int = 0):
        self.nd = nd
        self.step = step

    @classmethod
    def initial(cls, model: Model) -> "State":
        h, sizes, feat = model.host, model.sizes, model.features
        zeros = lambda name: schema.host_zeros(name, sizes, feat)
        flags = zeros("flags")
        flags[columns.FL_BLOW_STEP] = schema.NO_STEP
        flags[columns.FL_BLOW_PARTICLE] = np.iinfo(np.int32).max
        # optional rows only where used (schema: the rebuild reference with walls or
        # contacts, the applied force with external forces)
        particle = zeros("particle")
        particle[:, columns.P_X], particle[:, columns.P_V] = h["x0"], h["v0"]
        if particle.shape[1] > columns.P_XREF:
            particle[:, columns.P_XREF] = h["x0"]
        bond_vec = zeros("bond_vec")
        bond_vec[: model.n_bonds, columns.B_N], bond_vec[: model.n_bonds, columns.B_S] = h["bond_n0"], h["bond_s0"]
        point_int = zeros("point_int")
        point_int[..., columns.PI_STEP] = -1
        if "point_state0" in h:                      # partial bonding: slit points (builder.slit_points)
            point_int[: model.n_bonds, :, columns.PI_STATE] = h["point_state0"]
        wall = zeros("wall")
        wall[: model.n_walls, columns.W_X], wall[: model.n_walls, columns.W_V] = h["wall_x"], h["wall_v"]
        wall[: model.n_walls, columns.W_XREF] = h["wall_x"]
        arrays = dict(particle=particle, bond_vec=bond_vec, point_f=zeros("point_f"), point_int=point_int,
                      wall=wall, wall_load=zeros("wall_load"), flags=flags)
        state = cls({k: allocate(k, v) for k, v in arrays.items()})
        state.alloc_log(model.info.get("log_capacity", 1024))
        # what the scene disables gets one-element placeholders (kernel arguments only)
        state.alloc_contacts(sizes["N"] if model.contacts else 0, 1, feat)
        state.nd["wall_lists"] = allocate("wall_lists", schema.host_zeros("wall_lists", dict(sizes, Q=1))
                                          if model.n_walls else np.zeros(1, np.int32))
        return state

    def alloc_contacts(self, n_particles: int, capacity: int, features=None) -> dict:
        """Fresh (empty) unbonded-contact arrays of ``capacity`` pairs (the optional rows of
        ``features``); returns them."""
        sizes = dict(N=n_particles, C=capacity)
        arrays = {k: allocate(k, schema.host_zeros(k, sizes, features))
                  for k in ("contact_pair", "contact_vec", "contact_start", "contact_csr")}
        self.nd.update(arrays)
        return arrays

    def alloc_log(self, capacity: int, keep: int = 0) -> None:
        """(Re)allocate the crack log with ``capacity`` rows, keeping the first ``keep``."""
        log = schema.host_zeros("log", dict(L=capacity))
        if keep:
            log[:keep] = self.nd["log"].to_numpy()[:keep]
        self.nd["log"] = allocate("log", log)

    # named views of the packed arrays (host copies)
    def positions(self) -> np.ndarray:
        return self.nd["particle"].to_numpy()[:, columns.P_X]

    def velocities(self) -> np.ndarray:
        return self.nd["particle"].to_numpy()[:, columns.P_V]

    def spins(self) -> np.ndarray:
        return self.nd["particle"].to_numpy()[:, columns.P_W]

    def forces(self) -> np.ndarray:
        """Contact force on each particle in the last step (N,3) [N]."""
        return self.nd["particle"].to_numpy()[:, columns.P_F]

    def moments(self) -> np.ndarray:
        return self.nd["particle"].to_numpy()[:, columns.P_M]

    def bond_forces(self, n_bonds: int):
        """Force on B, moment on A and moment on B about their centres of each bond at the
        current configuration: three (M,3) arrays [N, N m]."""
        bv = self.nd["bond_vec"].to_numpy()[:n_bonds]
        return bv[:, columns.B_F], bv[:, columns.B_MA], bv[:, columns.B_MB]

    def set_rows(self, row: int, index, values) -> None:
        """Overwrite one packed particle row (schema.P_*) of some particles, e.g. the
        velocity of prescribed particles or an applied force (host round trip)."""
        data = self.nd["particle"].to_numpy()
        data[index, row] = values
        self.nd["particle"].from_numpy(data)

    def set_velocity(self, index, v) -> None:
        self.set_rows(columns.P_V, index, v)

    def set_spin(self, index, w) -> None:
        self.set_rows(columns.P_W, index, w)

    def set_external_force(self, index, f) -> None:
        """Applied force [N] (the Model must be finalized with external_forces=True)."""
        if self.nd["particle"].shape[1] <= columns.P_FEXT:
            raise InputError("set_external_force: finalize the Model with external_forces=True")
        self.set_rows(columns.P_FEXT, index, f)

    def set_wall_velocity(self, index, v) -> None:
        data = self.nd["wall"].to_numpy()
        data[index, columns.W_V] = v
        self.nd["wall"].from_numpy(data)

    def wall_positions(self) -> np.ndarray:
        return self.nd["wall"].to_numpy()[:, columns.W_X]

    def wall_forces(self) -> np.ndarray:
        """Normal force of the particles on each wall in the last step (W,) [N]."""
        return self.nd["wall_load"].to_numpy()[:, columns.WL_FORCE]

    def set_servo(self, index, target_force, gain) -> None:
        """Servo-drive walls to a target normal force [N] with ``gain`` (0 < gain < 1;
        0 turns the servo off and leaves the wall at its current velocity). The Model
        must be finalized with ``servo=True``."""
        data = self.nd["wall_load"].to_numpy()
        data[index, columns.WL_TARGET] = target_force
        data[index, columns.WL_GAIN] = gain
        self.nd["wall_load"].from_numpy(data)

    def numpy(self, name: str) -> np.ndarray:
        """A host copy of one State field."""
        return self.nd[name].to_numpy()

    def memory_bytes(self) -> dict:
        """Bytes allocated per State field."""
        return {k: nbytes(v) for k, v in self.nd.items()}
