"""ModelBuilder: a scene assembled on the host with NumPy, then finalized into a Model.

Bond constants come from the material's bond law (laws.BondLaw.constants: eq. 19-20 and
the eq. 18 mass-scaling stiffnesses, summed per particle at finalize in CSR order so the
integrator adds only contacts and walls per step). The arrays are those of schema.py.
Partial bonding (``Material.slit_fraction``): the points that start unbonded are drawn at
finalize from each bond set's seed (``slit_points``) and become the State's initial point
states (Model.host ``point_state0``).
"""
from __future__ import annotations

import math

import numpy as np

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.backend import ensure_init
from taichi_gcm.errors import InputError
from taichi_gcm.engine.features import Features
from taichi_gcm.engine.laws import CRACKED_CONTACTS, bond_law_for
from taichi_gcm.engine.layouts import parse_layout
from taichi_gcm.materials import Material
from taichi_gcm.engine.model import DYNAMIC, QUASI_STATIC, Model, allocate


def _finite(name, array):
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        raise InputError(f"{name}: non-finite value at index {tuple(int(i) for i in bad)}")


def perpendicular_axes(n: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Unit vectors (M,3) perpendicular to each row of ``n``, at a random angle about it."""
    helper = np.zeros_like(n)
    axis = np.argmin(np.abs(n), axis=1)
    helper[np.arange(len(n)), axis] = 1.0
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    angle = rng.uniform(0.0, 2.0 * np.pi, size=len(n))[:, None]
    return np.cos(angle) * e1 + np.sin(angle) * e2


class ModelBuilder:
    """Collects particles, bonds and walls; ``finalize()`` makes the Model.

    >>> b = ModelBuilder()
    >>> b.add_particles(x, r)                      # (N,3), (N,) in m
    >>> b.add_bonds(edges, parameter_set("GCM-A1"), layout="gcm5")
    >>> b.add_wall(point=(0, 0, 0), normal=(0, 0, 1), velocity=(0, 0, 0))
    >>> model = b.finalize(mode="quasi-static")
    """

    def __init__(self):
        self._x, self._r, self._kind, self._v = [], [], [], []
        self._bond_sets = []
        self._cracked_contact = "bond"
        self._walls = []
        self._n = 0

    @property
    def n_particles(self) -> int:
        return self._n

    def add_particles(self, x, r, kind=None, velocity=None) -> np.ndarray:
        """Add spheres. x (N,3) m; r (N,) m; kind (N,) 0 free, 1 prescribed velocity;
        velocity (N,3) m/s (or m/step in quasi-static mode). Returns their indices."""
        x = np.asarray(x, np.float64).reshape(-1, 3)
        r = np.broadcast_to(np.asarray(r, np.float64), (len(x),)).copy()
        _finite("particle x", x)
        _finite("particle r", r)
        if np.any(r <= 0):
            raise InputError(f"particle radius must be > 0; particle {int(np.argmin(r)) + self._n} has {r.min()}")
        kind = np.zeros(len(x), np.int32) if kind is None else np.broadcast_to(np.asarray(kind, np.int32), (len(x),)).copy()
        v = np.zeros((len(x), 3)) if velocity is None else np.broadcast_to(np.asarray(velocity, np.float64), (len(x), 3)).copy()
        _finite("particle velocity", v)
        self._x.append(x); self._r.append(r); self._kind.append(kind); self._v.append(v)
        idx = np.arange(self._n, self._n + len(x))
        self._n += len(x)
        return idx

    def add_bonds(self, pairs, material: Material, layout="gcm5", seed: int = 0,
                  cracked_contact: str = "bond") -> None:
        """Bond the index pairs (M,2) with ``material`` and local-point ``layout``
        ("pcm", "gcm5", "rings(N,M)" or a (P,3) array). In-plane axes start at a random
        angle about the normal, drawn from ``seed``. ``cracked_contact``: where a cracked
        point of a gapped pair pushes again, ``"bond"`` or ``"surface"`` (SPEC §2,
        laws.CRACKED_CONTACTS)."""
        if cracked_contact not in CRACKED_CONTACTS:
            raise InputError(f"cracked_contact must be one of {', '.join(CRACKED_CONTACTS)}, got {cracked_contact!r}")
        if self._bond_sets and self._cracked_contact != cracked_contact:
            raise InputError("all bonds of a scene must share one cracked_contact")
        self._cracked_contact = cracked_contact
        pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
        if not isinstance(material, Material):
            raise InputError(f"add_bonds: material must be a Material, got {type(material).__name__}")
        lay = parse_layout(layout) if isinstance(layout, str) else np.asarray(layout, np.float64)
        name = layout if isinstance(layout, str) else f"custom({len(lay)})"
        if lay.ndim != 2 or lay.shape[1] != 3 or not np.isclose(lay[:, 2].sum(), 1.0) or np.any(lay[:, 2] <= 0):
            raise InputError("layout must be (P,3) rows of (s, t, weight) with positive weights summing to 1")
        if self._bond_sets and (len(lay) != len(self._bond_sets[0][2]) or not np.allclose(lay, self._bond_sets[0][2])):
            raise InputError("all bonds of a scene must share one local-point layout")
        self._bond_sets.append((pairs, material, lay, str(name), int(seed)))

    def add_wall(self, point, normal, velocity=(0.0, 0.0, 0.0), modulus: float | None = None,
                 stiffness_factor: float = 1.0, axis1=None, half1: float = 0.0, half2: float = 0.0,
                 kind: int = 0, vmax: float = 2e-8, edge_band=(0.0, 0.0)) -> int:
        """A rigid planar wall through ``point`` with inward unit ``normal``, moving at
        ``velocity``. Contact stiffness with a particle of radius R is
        ``stiffness_factor * E * pi * R`` (SPEC §5) where E is ``modulus`` or the bonds'
        compression modulus. ``half1``/``half2`` > 0 bound the wall to a panel of that
        half-extent along ``axis1`` and ``normal x axis1``; ``edge_band`` (two fractions of
        those half extents, in [0, 1)) the bands inside a panel's edges over which its force
        ramps down to 0 (laws.panel_weight; 0: a hard edge). ``vmax`` caps a servo-driven
        wall's travel [m per step, in both modes]; ``velocity`` is in m/s (m per step in
        quasi-static mode, where dt = 1). Returns the wall index."""
        n = np.asarray(normal, np.float64)
        if not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
            raise InputError(f"wall normal must be a finite non-zero vector, got {normal}")
        if stiffness_factor <= 0 or (modulus is not None and modulus <= 0):
            raise InputError("wall stiffness_factor and modulus must be > 0")
        band = np.broadcast_to(np.asarray(edge_band, np.float64), (2,))
        if not np.all((band >= 0) & (band < 1)):
            raise InputError(f"wall edge_band must be two fractions in [0, 1), got {edge_band}")
        n = n / np.linalg.norm(n)
        if axis1 is None:
            axis1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 = np.asarray(axis1, np.float64)
        e1 = e1 - e1.dot(n) * n
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        self._walls.append(dict(x=np.asarray(point, np.float64), n=n, v=np.asarray(velocity, np.float64),
                                e1=e1, e2=e2, modulus=modulus, factor=float(stiffness_factor),
                                half1=float(half1), half2=float(half2), kind=int(kind), vmax=float(vmax),
                                band=band.copy()))
        return len(self._walls) - 1

    # ------------------------------------------------------------------ finalize
    def finalize(self, mode: str = QUASI_STATIC, alpha: float = 0.7, dt: float | None = None,
                 dt_safety: float = 0.5, max_move: float = 0.1, log_capacity: int | None = None,
                 external_forces: bool = False, servo: bool = False, contacts: bool = False,
                 contact_material: Material | None = None, skin: float | None = None,
                 energy: bool = False, contact_order: str = "index") -> Model:
        """Freeze the scene into a Model.

        mode      : "quasi-static" (dt = 1, scaled masses, eq. 17-18) or "dynamic"
                    (real masses; dt = dt_safety * critical step unless ``dt`` is given)
        alpha     : local non-viscous damping coefficient (eq. 2), 0 <= alpha < 1
        max_move  : a particle moving more than this fraction of its radius in one step
                    is reported as a blow-up
        external_forces : apply per-particle applied forces (State.set_external_force)
        servo     : compile the wall servo in (State.set_servo)
        contacts  : unbonded frictional particle contacts found by the grid search, with
                    E_c, eta, mu of ``contact_material`` (default: the bonds' material) and
                    a search ``skin`` [m] (default 0.2 of the mean radius)
        energy    : compile in the energy budget's accumulators (engine/energy.py)
        contact_order : each particle's contact candidates by partner "index" (a run's bits
                    independent of the search grid) or in "grid" scan order (contacts.py)
        """
        ensure_init()
        if mode not in (QUASI_STATIC, DYNAMIC):
            raise InputError(f"mode must be {QUASI_STATIC!r} or {DYNAMIC!r}, got {mode!r}")
        if not (0.0 <= alpha < 1.0):
            raise InputError(f"damping alpha must be in [0, 1), got {alpha}")
        if not (0.0 < dt_safety <= 1.0):
            # the automatic step is dt_safety times a lower bound of the critical step:
            # above 1 it is no longer guaranteed stable
            raise InputError(f"dt_safety must be in (0, 1] (fraction of the critical step), got {dt_safety}")
        if self._n == 0:
            raise InputError("a scene needs at least one particle")
        x = np.concatenate(self._x); r = np.concatenate(self._r)
        kind = np.concatenate(self._kind); v0 = np.concatenate(self._v)
        N = len(x)
        bonds, const, n0, s0, lay, layout_name, material, slits = self._bond_arrays(x, r)
        M, P = len(bonds), len(lay)
        density = material.density if material is not None else 2650.0
        mass = density * 4.0 / 3.0 * np.pi * r ** 3
        inertia = 0.4 * mass * r ** 2
        # CSR incidence: for each particle its bonds in bond order, code = 2*bond + side
        owner = np.concatenate([bonds[:, 0], bonds[:, 1]]) if M else np.zeros(0, np.int64)
        codes = np.concatenate([2 * np.arange(M), 2 * np.arange(M) + 1]) if M else np.zeros(0, np.int64)
        order = np.lexsort((codes, owner))
        incidence = codes[order].astype(np.int32)
        start = np.zeros(N + 1, np.int32)
        np.cumsum(np.bincount(owner, minlength=N), out=start[1:])
        walls = self._walls
        W = len(walls)
        E_ref = material.E_compression if material is not None else None
        wall_const = np.zeros((max(W, 1), columns.N_WALL_CONST))
        for i, w in enumerate(walls):
            E = w["modulus"] if w["modulus"] is not None else E_ref
            if E is None:
                raise InputError(f"wall {i}: give a modulus, the scene has no bonded material")
            wall_const[i] = (w["factor"] * E, w["half1"], w["half2"], w["vmax"], *w["band"])
        stack = lambda key: np.array([w[key] for w in walls]).reshape(-1, 3) if W else np.zeros((1, 3))
        cmat = contact_material or material
        contact_kt = None
        if contacts and cmat is not None:
            # unbonded contacts may appear: count 6 of them on an unbonded particle and 2
            # on a bonded one, each 2 (Kn + Ks) with Kn = E_c pi r^2 / (2 r)
            n_bonds_i = np.diff(start)
            contact_kt = np.where(n_bonds_i > 0, 2, 6) * 2 * (1 + cmat.eta) * cmat.E_compression * np.pi * r / 2
        if W:
            # walls: a particle may press on two at once (a platen and a membrane panel), each
            # adding 2 k_w with k_w = factor E pi r, as the quasi-static mass scaling counts them
            kmods = np.sort(wall_const[:W, columns.WC_KMOD])[::-1]
            wall_kt = 2.0 * kmods[:2].sum() * np.pi * r
            contact_kt = wall_kt if contact_kt is None else contact_kt + wall_kt
        crit = critical_dt(mass, inertia, const, incidence, start, kind, contact_kt)
        if mode == QUASI_STATIC:
            step_dt = 1.0 if dt is None else float(dt)
        else:
            step_dt = dt_safety * crit if dt is None else float(dt)
            if not np.isfinite(step_dt) or step_dt <= 0:
                raise InputError("dynamic mode needs bonds (for an automatic dt) or an explicit dt > 0")
        host = dict(x0=x, r=r, kind=kind, v0=v0, bonds=bonds, bond_const=const, bond_n0=n0, bond_s0=s0,
                    layout=lay, incidence=incidence, incidence_start=start, mass=mass, inertia=inertia,
                    wall_x=stack("x"), wall_n=stack("n"), wall_v=stack("v"), wall_e1=stack("e1"),
                    wall_e2=stack("e2"), wall_const=wall_const,
                    wall_kind=np.array([w["kind"] for w in walls], np.int32), point_state0=slits)
        features = Features(n_points=P, bond_law=bond_law_for(material, self._cracked_contact),
                            quasi_static=mode == QUASI_STATIC,
                            bonds=M > 0, walls=W > 0, external=bool(external_forces), servo=bool(servo),
                            contacts=bool(contacts), energy=bool(energy))
        arrays = dict(
            particle_const=np.stack([r, mass, inertia, *bond_stiffness_sums(const, incidence, start)], 1),
            particle_kind=kind,
            csr=np.concatenate([start, incidence]).astype(np.int32),
            bond_ab=bonds.astype(np.int32) if M else np.zeros((1, 2), np.int32),
            bond_const=np.ascontiguousarray((const if M else np.zeros((1, columns.N_BOND_CONST)))[:, :schema.columns_used("bond_const", features)]),
            layout=lay,
            wall_geom=np.stack([host["wall_n"], host["wall_e1"], host["wall_e2"]], 1),
            wall_const=wall_const,
        )
        cap = log_capacity or int(min(max(1024, M * P // 32), max(M * P, 1)))
        if contacts and cmat is None:
            raise InputError("unbonded contacts need a contact_material (the scene has no bonds)")
        skin = 0.2 * float(np.mean(r)) if skin is None else float(skin)
        if not skin > 0:
            raise InputError(f"contact search skin must be > 0, got {skin}")
        contact_const = np.array([cmat.E_compression, cmat.eta, cmat.mu, skin]) if cmat else \
            np.array([0.0, 0.0, 0.0, skin])
        arrays["contact_const"] = contact_const
        if contact_order not in schema.CONTACT_ORDERS:
            raise InputError(f"contact_order must be one of {', '.join(schema.CONTACT_ORDERS)}, got {contact_order!r}")
        info = dict(critical_dt=crit, log_capacity=cap, dt_safety=dt_safety, skin=skin, contact_order=contact_order)
        return Model(mode=mode, dt=step_dt, alpha=float(alpha), max_move=float(max_move),
                     n_particles=N, n_bonds=M, n_points=P, n_walls=W, layout_name=layout_name, features=features,
                     host=host, nd={k: allocate(k, v) for k, v in arrays.items()}, material=material, info=info)

    def _bond_arrays(self, x, r):
        N = len(x)
        if not self._bond_sets:
            lay = parse_layout("pcm")
            return (np.zeros((0, 2), np.int64), np.zeros((0, columns.N_BOND_CONST)), np.zeros((1, 3)),
                    np.zeros((1, 3)), lay, "pcm", None, np.zeros((0, len(lay)), np.int32))
        all_pairs, consts, ns, ss, slits = [], [], [], [], []
        material = self._bond_sets[0][1]
        for pairs, mat, lay, name, seed in self._bond_sets:
            if len(pairs) == 0:
                continue
            if pairs.min() < 0 or pairs.max() >= N:
                bad = int(np.argmax((pairs < 0).any(1) | (pairs >= N).any(1)))
                raise InputError(f"bond {bad} refers to particle {pairs[bad].tolist()}, outside 0..{N - 1}")
            if np.any(pairs[:, 0] == pairs[:, 1]):
                raise InputError(f"bond {int(np.argmax(pairs[:, 0] == pairs[:, 1]))} joins a particle to itself")
            a, b = pairs[:, 0], pairs[:, 1]
            dvec = x[b] - x[a]
            d0 = np.linalg.norm(dvec, axis=1)
            rb = np.minimum(r[a], r[b])
            if np.any(d0 <= 1e-6 * rb):
                i = int(np.argmin(d0 / rb))
                raise InputError(f"bond {i} ({a[i]}-{b[i]}): centres coincide (d0 = {d0[i]:.3g} m); "
                                 "remove the duplicate particle")
            n = dvec / d0[:, None]
            c = bond_law_for(mat).constants(mat, r[a], r[b], d0, lay)
            all_pairs.append(pairs); consts.append(c); ns.append(n)
            ss.append(perpendicular_axes(n, np.random.default_rng(seed)))
            gapped = d0 > r[a] + r[b]
            slits.append(slit_points(len(pairs), len(lay), mat.slit_fraction, seed, gapped, mat.slit_gapped_fraction))
        bonds = np.concatenate(all_pairs)
        key = np.minimum(bonds[:, 0], bonds[:, 1]) * N + np.maximum(bonds[:, 0], bonds[:, 1])
        if len(np.unique(key)) != len(key):
            raise InputError("duplicate bond: a pair of particles is bonded twice")
        lay, name = self._bond_sets[0][2], self._bond_sets[0][3]
        return (bonds, np.concatenate(consts), np.concatenate(ns), np.concatenate(ss), lay, name, material,
                np.concatenate(slits))


# the random stream of the slits, apart from the in-plane axes' (same seed, another stream)
SLIT_STREAM = 17


def slit_points(n_bonds: int, n_points: int, fraction: float, seed: int, gapped=None,
                gapped_fraction: float = 0.0) -> np.ndarray:
    """Initial point states (n_bonds, n_points) int32 of partial bonding: each local point
    independently unbonded (schema.POINT_SLIT) with probability ``fraction``, and each bond
    flagged in ``gapped`` (n_bonds,) bool wholly unbonded with probability ``gapped_fraction``,
    drawn from ``seed`` (the scene's) on a stream of its own; all POINT_INTACT when both
    fractions are 0 (no draw at all: the brittle scenes are untouched)."""
    states = np.full((n_bonds, n_points), schema.POINT_INTACT, np.int32)
    if fraction > 0 or gapped_fraction > 0:
        rng = np.random.default_rng((int(seed), SLIT_STREAM))
        states[rng.random((n_bonds, n_points)) < fraction] = schema.POINT_SLIT
        if gapped is not None:
            states[np.asarray(gapped, bool) & (rng.random(n_bonds) < gapped_fraction)] = schema.POINT_SLIT
    return states


def bond_stiffness_sums(const, incidence, start):
    """Per particle, the sums of its bonds' eq. 18 stiffnesses (k_t, and k_theta of its
    side), accumulated one bond at a time in CSR order from 0.0: bit for bit the sums the
    integrator used to form every step."""
    n = len(start) - 1
    kt, kth = np.zeros(n), np.zeros(n)
    if len(incidence) == 0:
        return kt, kth
    degree = np.diff(start)
    e, side = incidence >> 1, incidence & 1
    kt_code = const[e, columns.BC_KT]
    kth_code = np.where(side == 1, const[e, columns.BC_KTH_B], const[e, columns.BC_KTH_A])
    for k in range(int(degree.max())):
        rows = np.nonzero(degree > k)[0]
        kt[rows] += kt_code[start[rows] + k]
        kth[rows] += kth_code[start[rows] + k]
    return kt, kth


def critical_dt(mass, inertia, const, incidence, start, kind, contact_kt=None) -> float:
    """Smallest ``2 sqrt(m / k_t)`` and ``2 sqrt(I / k_theta)`` over free particles (the
    centred-difference limit with the eq. 18 stiffness bound; ``contact_kt`` (N,) adds an
    allowance for unbonded contacts and walls); inf when no particle has any stiffness."""
    n = len(mass)
    kt, kth = np.zeros(n), np.zeros(n)
    if len(incidence):
        e = incidence >> 1
        side = incidence & 1
        owner = np.repeat(np.arange(len(start) - 1), np.diff(start))
        kt = np.bincount(owner, const[e, columns.BC_KT], minlength=n)
        kth = np.bincount(owner, np.where(side == 1, const[e, columns.BC_KTH_B], const[e, columns.BC_KTH_A]), minlength=n)
    if contact_kt is not None:
        kt = kt + contact_kt
    free = (kind == 0) & (kt > 0)
    if not np.any(free):
        return math.inf
    crit = np.min(2 * np.sqrt(mass[free] / kt[free]))
    rot = free & (kth > 0)
    if np.any(rot):
        crit = min(crit, np.min(2 * np.sqrt(inertia[rot] / kth[rot])))
    return float(crit)
