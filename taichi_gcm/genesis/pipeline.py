"""Specimen genesis: pack, relax, confine, de-float and bond a sphere assembly.

Follows paper section 2.5 and SPEC section 4, after Potyondy & Cundall (2004, "PC2004"):

1. count ``N = 3 V (1 - n) / (4 pi Rbar^3)`` (PC2004) and insert the spheres at half
   their radius, without overlap, at random in the vessel;
2. restore the full radii and relax with a frictionless, cohesionless DEM (linear
   springs, local non-viscous damping, rigid vessel walls) to equilibrium;
3. bring the assembly to a low isotropic stress (0.1 MPa) by scaling all radii by a
   common factor under servo control, the vessel staying fixed (PC2004's method);
4. eliminate floaters (fewer than 3 contacts, walls included) by growing each into the
   largest sphere its cage holds, so that it touches 4 neighbours with zero force (the
   equilibrium is kept); PC2004 also grow their floaters. The rare floater that would
   need more than FLOATER_MAX_GROWTH is removed and the assembly re-relaxed;
5. Delaunay-triangulate the centres and keep the tetrahedron edges whose gap is at most
   ``SLIVER_GAP_RATIO * min(R_A, R_B)`` (the sliver filter of SPEC section 2), plus any
   touching pair the Delaunay missed. The engine makes the bonds stress-free.

The DEM (host-side NumPy, vectorised over contact pairs) is in :mod:`taichi_gcm.genesis.packing`.
Assemblies are cached (see :func:`default_cache_dir`) under a key hashing every field of
the spec and :data:`GENESIS_VERSION`. The decisions and measured statistics are in
docs/genesis.md.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from taichi_gcm.genesis.assembly import Assembly, delaunay_edges, vessel_of, vessel_volume, wall_gaps
from taichi_gcm.errors import GcmError, InputError
from taichi_gcm.genesis.packing import Packing, grow_floaters, insert_half_radius
from taichi_gcm.genesis.specimen import SpecimenSpec

GENESIS_VERSION = "taichi-gcm-genesis-1"

CONTACT_TOL = 1e-6           # a pair touches when its gap <= CONTACT_TOL * mean radius (paper 2.5)
MIN_CONTACTS = 3             # floaters have fewer contacts (PC2004 n_f = 3); walls count
RELAX_TOL = 1e-2             # step 2 (full radii, before confining) relaxes to this force ratio
FLOATER_ROUNDS = 5           # rounds of floater growth / removal / re-relaxation
FLOATER_MAX_GROWTH = 1.5     # a floater is never grown by more than this radius factor
SLIVER_GAP_RATIO = 2.0       # keep a Delaunay edge when gap <= 2 * min(R_A, R_B); see docs
OUTSIDE_TOL = 1e-3           # a sphere protruding through a wall by > 1e-3 R is "outside"

_log = logging.getLogger("taichi_gcm.genesis.pipeline")


def make_bonds(x, r, gap_ratio=SLIVER_GAP_RATIO, contact_tol=None):
    """Bonded pairs of step 5 and the filter's report.

    Delaunay edges whose gap ``d - (R_A + R_B)`` exceeds ``gap_ratio * min(R_A, R_B)`` are
    slivers across the hull, not material (SPEC section 2), and are dropped. Touching pairs
    (gap <= contact_tol) missing from the (unweighted) Delaunay are added, and a particle
    left with no bond keeps its shortest Delaunay edge. Returns (edges (M, 2), report).
    """
    if contact_tol is None:
        contact_tol = CONTACT_TOL * float(np.mean(r))
    raw = delaunay_edges(x)
    d = np.linalg.norm(x[raw[:, 1]] - x[raw[:, 0]], axis=1)
    rmin = np.minimum(r[raw[:, 0]], r[raw[:, 1]])
    gap = d - r[raw[:, 0]] - r[raw[:, 1]]
    keep = gap <= gap_ratio * rmin
    touching = cKDTree(x).query_pairs(2.0 * r.max() + contact_tol, output_type="ndarray").reshape(-1, 2)
    dt = np.linalg.norm(x[touching[:, 1]] - x[touching[:, 0]], axis=1)
    touching = touching[dt - r[touching[:, 0]] - r[touching[:, 1]] <= contact_tol]
    n = len(r)
    kept = raw[keep]
    known = np.isin(touching[:, 0] * n + touching[:, 1], kept[:, 0] * n + kept[:, 1])
    extra = np.sort(touching[~known], axis=1)
    edges = np.concatenate([kept, extra]).astype(np.int64)
    bonds = np.bincount(edges.ravel(), minlength=n)
    lonely = np.flatnonzero(bonds == 0)
    rescue = []
    for p in lonely:   # rare: never seen with floater elimination; kept for foreign inputs
        mine = np.flatnonzero((raw[:, 0] == p) | (raw[:, 1] == p))
        rescue.append(raw[mine[np.argmin(gap[mine])]])
    if rescue:
        edges = np.concatenate([edges, np.array(rescue, dtype=np.int64)])
    key = np.unique(edges[:, 0] * n + edges[:, 1])
    edges = np.stack([key // n, key % n], axis=1)
    ratio_all = d / (r[raw[:, 0]] + r[raw[:, 1]])
    report = {"n_delaunay_edges": int(len(raw)), "n_dropped_edges": int(np.count_nonzero(~keep)),
              "n_contacts_added": int(len(extra)), "n_rescued_particles": int(len(lonely)),
              "gap_rule": f"drop Delaunay edges with d - (R_A + R_B) > {gap_ratio:g} * min(R_A, R_B)",
              "sliver_gap_ratio": float(gap_ratio),
              "max_d_over_rsum_delaunay": float(ratio_all.max()),
              "delaunay_gap_quantiles_over_rmin": {str(q): float(np.quantile(gap / rmin, q))
                                                   for q in (0.5, 0.9, 0.95, 0.99, 1.0)}}
    return edges, report


def default_cache_dir() -> Path:
    """Assembly cache: $TAICHI_GCM_CACHE, else ~/.cache/taichi-gcm/assemblies."""
    env = os.environ.get("TAICHI_GCM_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "taichi-gcm" / "assemblies"


def cache_key(spec: SpecimenSpec) -> str:
    """SHA-256 of every field defining the assembly plus the algorithm version."""
    payload = json.dumps({"version": GENESIS_VERSION, "spec": spec.cache_fields()}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()


def make_assembly(spec: SpecimenSpec, cache_dir=None, use_cache=True, log=None) -> Assembly:
    """The assembly of ``spec``: from the cache when present, else by genesis (steps 1-5).

    Same spec (seed included) -> bit-identical arrays. ``log`` is a callable taking a line
    of text (default: the ``taichi_gcm.genesis.pipeline`` logger at INFO level).
    """
    say = log if log is not None else _log.info
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = folder / f"{spec.name}-{cache_key(spec)[:16]}.npz"
    if use_cache and path.is_file():
        try:
            assembly = Assembly.load(path)
            say(f"genesis: cache hit {path}")
            assembly.meta["cache"] = "hit"
            return assembly
        except InputError as exc:
            say(f"genesis: ignoring unreadable cache file ({exc})")
    say(f"genesis: {'cache miss' if use_cache else 'cache not used'}, generating {spec.name!r} (seed {spec.seed})")
    assembly = generate(spec, say)
    if use_cache:
        try:
            assembly.save(path)
            say(f"genesis: wrote {path}")
        except OSError as exc:      # a read-only or full cache is not fatal
            say(f"genesis: could not write the cache file {path} ({exc})")
    assembly.meta["cache"] = "miss" if use_cache else "off"
    return assembly


def generate(spec: SpecimenSpec, say=lambda line: None) -> Assembly:
    """Run genesis steps 1-5 for ``spec`` (no cache); ``say`` receives progress lines."""
    t0 = time.perf_counter()

    def done(line):
        say(f"  {line} ({time.perf_counter() - t0:.1f} s)")

    rng = np.random.default_rng(spec.seed)
    geometry = spec.geometry
    n = spec.particle_count()
    r = 0.5 * rng.uniform(spec.d_min, spec.d_max, n)
    # 1. half-radius insertion
    x = insert_half_radius(rng, 0.5 * r, geometry)
    done(f"1. inserted {n} particles at half radius")
    # 2. full radii, frictionless relaxation (local damping)
    pack = Packing(x, r, geometry, spec.contact_modulus)
    _, ratio, p = pack.run(20000, RELAX_TOL, method="local")
    done(f"2. relaxed at full radii: {pack.steps} cycles, force ratio {ratio:.1e}, stress {p / 1e6:.4g} MPa")
    # 3. isotropic stress by radius scaling
    steps2 = pack.steps
    _confine(pack, spec, "step 3")
    scale = pack.alpha
    ratio, p, _ = pack.measure()
    done(f"3. confined: {pack.steps - steps2} cycles, stress {p / 1e6:.4g} MPa, radius factor {scale:.4f}, "
         f"force ratio {ratio:.1e}")
    # 4. floaters
    pack, floaters = _eliminate_floaters(pack, spec)
    done(f"4. floaters: {floaters['floaters_found']} found, {floaters['floaters_grown']} grown "
         f"(max x{floaters['max_floater_growth']:.3f}), {floaters['floaters_removed']} removed")
    # 5. bonds
    edges, report = make_bonds(pack.x, pack.r)
    done(f"5. bonds: {len(edges)} ({report['n_dropped_edges']} of {report['n_delaunay_edges']} Delaunay "
         f"edges dropped by the sliver filter)")
    ratio, _, _ = pack.measure()
    p, side, end = pack.stress(pack.forces(measure=True)[2])
    meta = {"spec": spec.cache_fields(), "genesis_version": GENESIS_VERSION, "seed": spec.seed,
            "target_porosity": spec.porosity, "n_inserted": n, "contact_modulus": spec.contact_modulus,
            "stress_method": "radius scaling with the vessel fixed; servo on the mean wall stress (2 side + end) / 3",
            "isotropic_stress_target": spec.isotropic_stress, "stress_mean": p, "stress_side": side,
            "stress_end": end, "force_ratio": ratio, "radius_scale_step3": scale,
            **floaters, **report, "dem_cycles": pack.steps, "dem_rebuilds": pack.rebuilds,
            "genesis_wall_time_s": time.perf_counter() - t0}
    assembly = Assembly(pack.x, pack.r, edges, geometry, meta)
    meta.update({k: v for k, v in genesis_stats(assembly).items() if k not in meta})
    return assembly


def _confine(pack, spec, when):
    ok, ratio, p, _ = pack.confine(spec.isotropic_stress)
    if not ok:
        raise GcmError(f"genesis of {spec.name!r} ({when}): the isotropic stress servo did not converge "
                       f"(stress {p / 1e6:.4g} MPa for {spec.isotropic_stress / 1e6:.4g} MPa, force ratio "
                       f"{ratio:.2e} after {pack.steps} cycles); try another seed or a lower porosity")


def _eliminate_floaters(pack, spec):
    """Step 4: grow floaters into their cages (zero force, so the equilibrium is kept);
    remove the few that cannot grow, re-relax, repeat. Returns (packing, report)."""
    found, grown, removed, growth, rounds = None, 0, 0, [1.0], 0

    def floaters():
        return np.flatnonzero(pack.contact_counts(CONTACT_TOL * float(np.mean(pack.r))) < MIN_CONTACTS)

    for rounds in range(1, FLOATER_ROUNDS + 1):
        left = floaters()
        found = len(left) if found is None else found
        for _ in range(3):      # a floater that moved into its cage may leave an earlier one
            if len(left) == 0:
                break
            factors = grow_floaters(pack, left, FLOATER_MAX_GROWTH)
            grown += int(np.count_nonzero(factors > 1.0))
            growth.extend(factors[factors > 1.0])
            left = floaters()
        if len(left) == 0:
            break
        pack = pack.without(left)
        removed += len(left)
        _confine(pack, spec, f"floater round {rounds}")   # the removed ones may have carried force
    else:
        if len(floaters()):
            raise GcmError(f"genesis of {spec.name!r}: floaters remain after {FLOATER_ROUNDS} rounds")
    report = {"floater_rule": "grow each floater (< 3 contacts, walls included) into the largest sphere its "
                              "cage holds (it then touches 4, with zero force); remove those that cannot grow "
                              f"by <= x{FLOATER_MAX_GROWTH}, re-relax, repeat",
              "floaters_found": int(found), "floaters_grown": grown, "floaters_removed": removed,
              "max_floater_growth": float(max(growth)), "floater_rounds": rounds}
    return pack, report


def wall_stress(assembly: Assembly, modulus: float):
    """(mean, side, end) stress [Pa] the vessel walls would feel, from the wall overlaps.

    Wall contacts ``kw = E pi R`` as in genesis; mean = (2 side + end) / 3.
    """
    g_side, g_lo, g_hi, _ = wall_gaps(assembly.geometry, assembly.x, assembly.r)
    kw = modulus * math.pi * assembly.r
    _, _, radius, half = vessel_of(assembly.geometry)
    side = np.sum(kw * np.maximum(-g_side, 0.0)) / (2.0 * math.pi * radius * 2.0 * half)
    end = 0.5 * np.sum(kw * (np.maximum(-g_lo, 0.0) + np.maximum(-g_hi, 0.0))) / (math.pi * radius**2)
    return float((2.0 * side + end) / 3.0), float(side), float(end)


def genesis_stats(assembly: Assembly) -> dict:
    """Statistics of an assembly (any source): counts, porosity, coordination, filter.

    Contacts are pairs (and walls) with gap <= CONTACT_TOL * mean radius (the paper's
    1e-6 of the average radius). Floaters have fewer than 3 contacts, walls included.
    A particle is outside when it crosses a wall by more than OUTSIDE_TOL of its radius.
    """
    x, r, edges, n = assembly.x, assembly.r, assembly.edges, assembly.n_particles
    r_mean = float(np.mean(r))
    tol = CONTACT_TOL * r_mean
    pairs = cKDTree(x).query_pairs(2.0 * r.max() + tol, output_type="ndarray")
    gap = np.linalg.norm(x[pairs[:, 1]] - x[pairs[:, 0]], axis=1) - r[pairs[:, 0]] - r[pairs[:, 1]]
    touch = pairs[gap <= tol]
    contacts = np.bincount(touch.ravel(), minlength=n)
    g_side, g_lo, g_hi, _ = wall_gaps(assembly.geometry, x, r)
    wall = (g_side <= tol).astype(int) + (g_lo <= tol) + (g_hi <= tol)
    worst_wall = np.maximum(np.maximum(-g_side, -g_lo), -g_hi) / r
    bonds = np.bincount(edges.ravel(), minlength=n)
    d = np.linalg.norm(x[edges[:, 1]] - x[edges[:, 0]], axis=1)
    rsum = r[edges[:, 0]] + r[edges[:, 1]]
    rmin = np.minimum(r[edges[:, 0]], r[edges[:, 1]])
    stats = {
        "N": int(n), "bonds": int(len(edges)),
        "porosity": float(1.0 - np.sum(4.0 / 3.0 * math.pi * r**3) / vessel_volume(assembly.geometry)),
        "d_min_mm": float(2e3 * r.min()), "d_max_mm": float(2e3 * r.max()), "d_mean_mm": float(2e3 * r_mean),
        "bonds_per_particle": float(2.0 * len(edges) / n),
        "bonds_min": int(bonds.min()), "bonds_max": int(bonds.max()),
        "particles_without_bonds": int(np.count_nonzero(bonds == 0)),
        "contacts_per_particle": float(2.0 * len(touch) / n),
        "coordination_min": int((contacts + wall).min()), "coordination_max": int((contacts + wall).max()),
        "floaters": int(np.count_nonzero(contacts + wall < MIN_CONTACTS)),
        "outside": int(np.count_nonzero(worst_wall > OUTSIDE_TOL)),
        "max_overlap_over_rmean": float(max(-gap.min(), 0.0) / r_mean) if len(gap) else 0.0,
        "max_wall_overlap_over_r": float(max(worst_wall.max(), 0.0)),
        "max_d_over_rsum_bonded": float((d / rsum).max()) if len(d) else 0.0,
        "max_gap_over_rmin_bonded": float(((d - rsum) / rmin).max()) if len(d) else 0.0,
        "n_dropped_edges": assembly.meta.get("n_dropped_edges"),
    }
    modulus = assembly.meta.get("contact_modulus")
    if modulus:
        stats["stress_mean_MPa"], stats["stress_side_MPa"], stats["stress_end_MPa"] = (
            v / 1e6 for v in wall_stress(assembly, modulus))
    return stats


def format_stats(stats: dict, meta: dict | None = None) -> str:
    """A plain aligned two-column table of genesis statistics."""
    rows = dict(stats)
    for key in ("genesis_wall_time_s", "dem_cycles", "floaters_grown", "floaters_removed", "radius_scale_step3",
                "cache"):
        if meta and key in meta:
            rows[key] = meta[key]
    width = max(len(k) for k in rows)
    lines = []
    for key, value in rows.items():
        if isinstance(value, float):
            text = f"{value:.6g}"
        else:
            text = "-" if value is None else str(value)
        lines.append(f"{key:<{width}}  {text}")
    return "\n".join(lines)
