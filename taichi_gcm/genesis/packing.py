"""Frictionless, cohesionless DEM packing of spheres in a rigid cylindrical vessel.

The machinery of genesis steps 1-4 (see :mod:`taichi_gcm.genesis.pipeline`, SPEC section 4):
random sequential insertion at half radius, a vectorised NumPy DEM (linear contacts,
scipy cKDTree Verlet lists with an adaptive skin, sparse incidence matrices for the force
sums), the radius-scaling stress servo, and the growth of floaters into their cages.

Time integration uses density scaling as in the paper's quasi-static mode (section 2.3):
``dt = 1`` and each particle's mass is the sum of its current contact stiffnesses, which
bounds the stiffness-to-mass ratio by 2 for any size ratio (Gershgorin). Step 2 damps
with the local non-viscous damping of eqs. 2-3; steps 3-4 use FIRE (Bitzek et al.,
Phys. Rev. Lett. 97, 170201, 2006) on the same dynamics, which reaches equilibrium near
jamming (p / E ~ 2e-6) several times faster; docs/genesis.md has the measurements.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from taichi_gcm.genesis.assembly import vessel_of, vessel_volume, wall_gaps
from taichi_gcm.errors import GcmError

DAMPING = 0.7                # local non-viscous damping (eq. 2-3), step 2
FIRE_DT_MAX = 1.2            # FIRE (steps 3-4): largest step, in units of the scaled-mass step
FIRE_MIX = 0.1               # FIRE: initial velocity mixing
SKIN = 0.1                   # Verlet skin, fraction of the mean radius (grows to MAX_SKIN
MAX_SKIN = 0.6               # while the particles move a lot)
DECOMPRESSION = 0.1          # step 3: each servo round asks for at most a 10x stress drop
STRESS_TOL = 0.02            # step 3 ends when the wall stress is within 2% of the target ...
FORCE_TOL = 1e-3             # ... and mean unbalanced force / mean contact force below this


def contact_stiffness(E, ri, rj):
    """Normal stiffness [N/m] of genesis' contacts: the unbonded contact law of the engine,
    eq. 19 with ``d0 = R_A + R_B``, ``Kn = E pi Rmin^2 / (R_A + R_B)``. Genesis keeps this
    NumPy twin of ``laws.unbonded_stiffness`` instead of calling it: it runs without Taichi
    (a ``ti.func`` needs a kernel), and it keeps its own association of the product
    (``(E pi) Rmin^2``, the kernel forms ``((E pi) Rmin) Rmin``) so that cached assemblies
    stay bit for bit what they were; tests/test_laws.py checks the two agree to 1e-15."""
    return E * math.pi * np.minimum(ri, rj) ** 2 / (ri + rj)


class Packing:
    """Frictionless, cohesionless DEM of spheres in a fixed cylindrical vessel.

    Linear contacts ``kn = E pi Rmin^2 / (R_A + R_B)`` (eq. 19 with d0 = R_A + R_B) and
    wall contacts ``kw = E pi R`` (SPEC section 5); translations only (no friction, so no
    torques); dt = 1 with masses = current contact stiffness sums (density scaling).
    :meth:`run` damps with the local non-viscous damping ``F_d = -DAMPING |F| sign(v)``
    (eqs. 2-3) or with FIRE. State: ``x`` (N, 3) [m], ``v`` (N, 3) [m/cycle], ``r`` (N,) [m],
    ``alpha`` the common radius factor the stress servo has applied.
    """

    def __init__(self, x, r, geometry, modulus):
        self.x = np.array(x, dtype=np.float64)
        self.r = np.array(r, dtype=np.float64)
        self.v = np.zeros_like(self.x)
        self.geometry = geometry
        self.E = float(modulus)
        self.axis, self.centre, self.vessel_radius, self.half = vessel_of(geometry)
        self.plane = [k for k in range(3) if k != self.axis]
        self.area_side = 2.0 * math.pi * self.vessel_radius * 2.0 * self.half
        self.area_end = math.pi * self.vessel_radius**2
        self.volume = vessel_volume(geometry)
        self.skin = SKIN * float(np.mean(self.r))
        self.steps = 0
        self.rebuilds = 0
        self.alpha = 1.0          # common radius factor applied by the stress servo
        self._build()

    # -- neighbour list ------------------------------------------------------------------
    def _build(self):
        """Verlet list: pairs closer than R_A + R_B + skin, as sparse incidence matrices."""
        n = len(self.r)
        pairs = cKDTree(self.x).query_pairs(2.0 * self.r.max() + self.skin, output_type="ndarray")
        pairs = pairs.reshape(-1, 2).astype(np.int64)   # i < j, in the tree's deterministic order
        d = np.linalg.norm(self.x[pairs[:, 1]] - self.x[pairs[:, 0]], axis=1)
        pairs = pairs[d < self.r[pairs[:, 0]] + self.r[pairs[:, 1]] + self.skin]
        self.i, self.j = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
        p = len(pairs)
        # incidence (N, P): the force on j is +f n (n from i to j), on i it is -f n
        transposed = csr_matrix((np.tile([1.0, -1.0], p), pairs[:, ::-1].ravel(), np.arange(0, 2 * p + 1, 2)),
                                shape=(p, n))
        self.incidence = transposed.T
        self.membership = abs(self.incidence)
        g_side, g_lo, g_hi, _ = wall_gaps(self.geometry, self.x, self.r)
        self.near_wall = np.flatnonzero(np.minimum(np.minimum(g_side, g_lo), g_hi) < self.skin)
        self.x_built = self.x.copy()
        self.r_built = self.r.copy()
        self.built_at = self.steps
        self._radii_changed()
        self.rebuilds += 1

    def _radii_changed(self):
        ri, rj = self.r[self.i], self.r[self.j]
        self.rsum = ri + rj
        self.kn = contact_stiffness(self.E, ri, rj)
        self.kw = self.E * math.pi * self.r
        self.k_floor = 0.5 * self.E * math.pi * self.r   # one contact with an equal sphere

    def _maybe_rebuild(self):
        shift = self.x - self.x_built
        moved = math.sqrt(float(np.max(np.einsum("ij,ij->i", shift, shift))))
        grown = max(float(np.max(self.r - self.r_built)), 0.0)
        if 2.0 * (moved + grown) > self.skin:
            # adapt the skin so that a rebuild (~10 cycles' cost) comes every 20-400 cycles
            interval = self.steps - self.built_at
            r_mean = float(np.mean(self.r))
            if interval < 20:
                self.skin = min(1.5 * self.skin, MAX_SKIN * r_mean)
            elif interval > 400:
                self.skin = max(0.7 * self.skin, SKIN * r_mean)
            self._build()

    def without(self, drop):
        """A new packing without the particles ``drop`` (same state otherwise)."""
        keep = np.setdiff1d(np.arange(len(self.r)), drop)
        other = Packing(self.x[keep], self.r[keep], self.geometry, self.E)
        other.v = self.v[keep].copy()
        other.steps, other.rebuilds, other.alpha = self.steps, self.rebuilds, self.alpha
        return other

    def scale_radii(self, factor):
        """Multiply radii (all, or per particle with an (N,) array) about fixed centres."""
        self.r = self.r * factor
        self._radii_changed()
        self._maybe_rebuild()

    # -- forces --------------------------------------------------------------------------
    def forces(self, measure=False):
        """Contact forces (N, 3) [N] and stiffness sums (N,) [N/m] on every particle.

        With ``measure``, also a dict of wall force totals [N], contact force sum and
        count, and the affine stiffness dp/dalpha [Pa] (see :meth:`confine`).
        """
        x = self.x
        dx = np.take(x, self.j, axis=0)
        dx -= np.take(x, self.i, axis=0)
        d = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        overlap = np.maximum(self.rsum - d, 0.0)
        touching = overlap > 0.0
        f = self.kn * overlap
        dx *= (f / d)[:, None]
        F = self.incidence @ dx
        ksum = self.membership @ (self.kn * touching)
        # walls (only the spheres listed near them): the side pushes inwards along -radial,
        # the ends along +-axis
        w = self.near_wall
        xw, rw, kw = np.take(x, w, axis=0), self.r[w], self.kw[w]
        s = xw[:, self.axis] - self.centre[self.axis]
        radial = np.take(xw, self.plane, axis=1) - self.centre[self.plane]
        rho = np.sqrt(np.einsum("ij,ij->i", radial, radial))
        f_side = kw * np.maximum(rho + rw - self.vessel_radius, 0.0)
        f_lo = kw * np.maximum(rw - (s + self.half), 0.0)
        f_hi = kw * np.maximum(rw - (self.half - s), 0.0)
        radial *= (f_side / np.maximum(rho, 1e-300))[:, None]
        Fw = np.zeros((len(w), 3))
        Fw[:, self.plane] = -radial
        Fw[:, self.axis] = f_lo - f_hi
        F[w] += Fw
        on_wall = (f_side > 0).astype(np.float64) + (f_lo > 0) + (f_hi > 0)
        ksum[w] += kw * on_wall
        if not measure:
            return F, ksum
        info = {"side": f_side.sum(), "low": f_lo.sum(), "high": f_hi.sum(),
                "contact_force_sum": f.sum() + f_side.sum() + f_lo.sum() + f_hi.sum(),
                "n_contacts": int(np.count_nonzero(touching) + on_wall.sum()),
                "affine_stiffness": (np.sum(self.kn * touching * self.rsum * d)
                                     + np.sum(on_wall * kw * 2.0 * rw**2)) / (3.0 * self.volume)}
        return F, ksum, info

    def stress(self, info):
        """(mean, side, end) wall stress [Pa]; mean = (2 side + end) / 3."""
        side = info["side"] / self.area_side
        end = 0.5 * (info["low"] + info["high"]) / self.area_end
        return (2.0 * side + end) / 3.0, side, end

    @staticmethod
    def _ratio(F, info):
        """Mean unbalanced force over mean contact force (0 = static equilibrium)."""
        if info["n_contacts"] == 0:
            return math.inf
        mean_contact = info["contact_force_sum"] / info["n_contacts"]
        return float(np.mean(np.sqrt(np.einsum("ij,ij->i", F, F))) / mean_contact)

    def measure(self):
        """(force ratio, mean wall stress [Pa], affine stiffness [Pa]) now."""
        F, _, info = self.forces(measure=True)
        return self._ratio(F, info), self.stress(info)[0], info["affine_stiffness"]

    # -- integration ---------------------------------------------------------------------
    def run(self, max_steps, force_tol, check_every=50, method="fire"):
        """Cycle at fixed radii until the force ratio is below ``force_tol``.

        ``method`` "local": dt = 1 and local non-viscous damping (eq. 2-3). "fire": the
        same dynamics with FIRE's velocity mixing and adaptive dt instead of the local
        damping (Bitzek et al. 2006), several times faster near jamming (docs/genesis.md).
        Returns (converged, force ratio, mean wall stress [Pa]).
        """
        ratio, p = math.inf, 0.0
        dt, mix, uphill = 0.5 * FIRE_DT_MAX, FIRE_MIX, 0
        for step in range(1, max_steps + 1):
            if step % check_every == 0 or step == max_steps:
                F, ksum, info = self.forces(measure=True)
                ratio, p = self._ratio(F, info), self.stress(info)[0]
                if ratio < force_tol:
                    return True, ratio, p
            else:
                F, ksum = self.forces()
            mass = np.maximum(ksum, self.k_floor)[:, None]
            if method == "local":
                F -= DAMPING * np.abs(F) * np.sign(self.v)
                self.v += F / mass
                self.x += self.v
            else:
                # (einsum, not np.vdot: a threaded BLAS dot costs ~1 ms per call here)
                power = np.einsum("ij,ij->", F, self.v)
                if power > 0.0:
                    scale = mix * math.sqrt(np.einsum("ij,ij->", self.v, self.v)
                                            / max(np.einsum("ij,ij->", F, F), 1e-300))
                    self.v *= 1.0 - mix
                    self.v += scale * F
                    uphill += 1
                    if uphill > 5:
                        dt, mix = min(1.1 * dt, FIRE_DT_MAX), 0.99 * mix
                else:
                    uphill, dt, mix = 0, 0.5 * dt, FIRE_MIX
                    self.v[:] = 0.0
                self.v += F / mass * dt
                self.x += self.v * dt
            self.steps += 1
            self._maybe_rebuild()
        return False, ratio, p

    def confine(self, target, max_rounds=60, steps_per_round=40000, max_steps=400_000, trace=None):
        """Servo the common radius factor until the mean wall stress is ``target`` [Pa].

        Each round relaxes to equilibrium at fixed radii, measures the wall stress ``p``
        and rescales every radius by ``1 + (goal - p) / K``, where the round's goal is at
        most a tenfold stress drop (a staged decompression keeps the packing jammed) and
        ``K`` is the secant stiffness dp/dalpha of the last two rounds bounded by the
        affine one. An unjammed packing (p = 0) grows its radii by 1e-6, 2e-6, 4e-6, ...
        Gives up after ``max_rounds`` rounds or ``max_steps`` cycles.
        Returns (converged, force ratio, stress, rounds).
        """
        last, loose, start = None, 0, self.steps
        ok, ratio, p = self.run(steps_per_round, FORCE_TOL)
        for rounds in range(1, max_rounds + 1):
            ratio, p, k = self.measure()
            if trace:
                trace(f"    servo round {rounds}: alpha {self.alpha:.7f} stress {p / 1e6:.5g} MPa "
                      f"force ratio {ratio:.1e} steps {self.steps}")
            if ok and abs(p / target - 1.0) < STRESS_TOL:
                return True, ratio, p, rounds
            if self.steps - start > max_steps:
                break
            goal = max(target, DECOMPRESSION * p)
            if last is not None and p > 0 and last[1] > 0 and last[0] != self.alpha:
                secant = (p - last[1]) / (self.alpha - last[0]) * self.alpha
                k = float(np.clip(secant, 0.2 * k, k))
            if p < 1e-3 * target or k <= 0:
                loose += 1
                delta = 1e-6 * 2.0 ** (loose - 1)
            else:
                loose = 0
                delta = float(np.clip((goal - p) / k, -0.01, 2e-3))
            last = (self.alpha, p)
            self.scale_radii(1.0 + delta)
            self.alpha *= 1.0 + delta
            # every stage is relaxed to FORCE_TOL: a stage left less relaxed keeps creeping
            # after the next rescale, and the servo then overshoots (measured: 2-5x slower)
            ok, ratio, p = self.run(steps_per_round, FORCE_TOL)
        return False, ratio, p, rounds

    def gaps(self):
        """Pair gaps (P,) [m] of the Verlet list and wall gaps (N, 3) [m] (side, low, high)."""
        d = np.linalg.norm(self.x[self.j] - self.x[self.i], axis=1)
        g_side, g_lo, g_hi, _ = wall_gaps(self.geometry, self.x, self.r)
        return d - self.rsum, np.stack([g_side, g_lo, g_hi], axis=1)

    def contact_counts(self, tol):
        """Contacts per particle (pairs and walls with gap <= tol [m])."""
        pair_gap, wall_gap = self.gaps()
        touch = (pair_gap <= tol).astype(np.float64)
        return np.rint(self.membership @ touch).astype(int) + np.count_nonzero(wall_gap <= tol, axis=1)


def insert_half_radius(rng, r_half, geometry, max_rounds=1000):
    """Random sequential insertion of spheres of radii ``r_half`` without overlap (step 1)."""
    axis, centre, radius, half = vessel_of(geometry)
    n = len(r_half)
    x = np.zeros((n, 3))
    placed = np.zeros(n, dtype=bool)
    reach = 2.0 * r_half.max()
    for _ in range(max_rounds):
        todo = np.flatnonzero(~placed)
        if len(todo) == 0:
            return x
        rr = r_half[todo]
        rho = (radius - rr) * np.sqrt(rng.random(len(todo)))
        theta = 2.0 * math.pi * rng.random(len(todo))
        s = (half - rr) * (2.0 * rng.random(len(todo)) - 1.0)
        other = [k for k in range(3) if k != axis]
        cand = np.empty((len(todo), 3))
        cand[:, other[0]] = rho * np.cos(theta)
        cand[:, other[1]] = rho * np.sin(theta)
        cand[:, axis] = s
        cand += centre
        x[todo] = cand
        # every sphere is now placed or a candidate; a candidate that overlaps a placed
        # sphere, or a candidate of lower index, is drawn again in the next round
        pairs = cKDTree(x).query_pairs(reach, output_type="ndarray")
        reject = np.zeros(n, dtype=bool)
        if len(pairs):
            a, b = pairs[:, 0], pairs[:, 1]
            hit = np.linalg.norm(x[a] - x[b], axis=1) < r_half[a] + r_half[b]
            a, b = a[hit], b[hit]
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            loser = np.where(placed[lo], hi, np.where(placed[hi], lo, hi))
            reject[loser] = True
        placed[todo[~reject[todo]]] = True
    raise GcmError(f"half-radius insertion did not place all {n} particles in {max_rounds} rounds "
                   f"({int(placed.sum())} placed); lower the target porosity's solid fraction")


def grow_floaters(pack, floaters, max_growth):
    """Grow each floater into the largest sphere its cage holds; return the growth factors.

    For floater ``f`` with neighbours ``k`` (its 24 nearest) and the vessel walls, solve
    ``max t`` over centre ``c`` subject to ``|c - x_k| - r_k >= t`` and the wall gaps
    ``>= t`` (SLSQP, lengths in mean radii). The optimum touches 4 surfaces with zero
    force, so the stress state is unchanged. Floaters are treated in turn (index order),
    each seeing the others' new sizes. A floater whose cage would need a growth beyond
    ``max_growth`` (or where SLSQP fails) is left as it is (factor 1).
    """
    unit = float(np.mean(pack.r))
    tree = cKDTree(pack.x)
    k = min(len(pack.r), 25)
    axis, plane = pack.axis, pack.plane
    factors = np.ones(len(floaters))
    for n_f, f in enumerate(floaters):
        _, nb = tree.query(pack.x[f], k=k)
        nb = nb[nb != f]
        origin = pack.x[f].copy()
        P = (pack.x[nb] - origin) / unit
        R = pack.r[nb] / unit
        cz = (pack.centre - origin) / unit
        Rv, half = pack.vessel_radius / unit, pack.half / unit

        def gaps(z):
            rel = z[:3] - cz
            rho = math.hypot(rel[plane[0]], rel[plane[1]])
            dist = np.sqrt(np.einsum("ij,ij->i", P - z[:3], P - z[:3]))
            return np.concatenate([dist - R, [Rv - rho, rel[axis] + half, half - rel[axis]]]) - z[3]

        def jac(z):
            rel = z[:3] - cz
            rho = max(math.hypot(rel[plane[0]], rel[plane[1]]), 1e-300)
            diff = z[:3] - P
            J = np.zeros((len(P) + 3, 4))
            J[:len(P), :3] = diff / np.linalg.norm(diff, axis=1)[:, None]
            J[len(P), plane] = -rel[plane] / rho
            J[len(P) + 1, axis], J[len(P) + 2, axis] = 1.0, -1.0
            J[:, 3] = -1.0
            return J

        z0 = np.zeros(4)
        z0[3] = float(np.min(gaps(z0)))
        res = minimize(lambda z: -z[3], z0, jac=lambda z: np.array([0.0, 0.0, 0.0, -1.0]),
                       constraints=[{"type": "ineq", "fun": gaps, "jac": jac}], method="SLSQP",
                       options={"ftol": 1e-14, "maxiter": 200})
        radius = float(res.x[3]) * unit
        if not res.success or np.min(gaps(res.x)) < -1e-9 or radius < pack.r[f] \
                or radius > max_growth * pack.r[f]:
            continue
        factors[n_f] = radius / pack.r[f]
        pack.x[f] = origin + res.x[:3] * unit
        pack.r[f] = radius
    pack._radii_changed()
    pack._build()
    return factors
