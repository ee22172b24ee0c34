"""Per-bond crack accounting: how many bonds have any or all of their local points
cracked, over the whole specimen and by region (centre / rim, surface / interior).

A bond of the 3D-GCM has P local points (paper section 2, eq. 1-4); each cracks at most once
(SPEC §3), so the crack log has at most one row per (bond, point).
"""
from __future__ import annotations

import numpy as np

from taichi_gcm.analysis.shape import Shape


def bond_centres(x: np.ndarray, r: np.ndarray, bonds: np.ndarray) -> np.ndarray:
    """(M, 3) [m] contact point of each bond: x_a + r_a / (r_a + r_b) (x_b - x_a), from
    particle positions x (N, 3), radii r (N,) and bonds (M, 2)."""
    a, b = bonds[:, 0], bonds[:, 1]
    t = (r[a] / (r[a] + r[b]))[:, None]
    return x[a] + t * (x[b] - x[a])


def cracked_points_per_bond(crack_bond: np.ndarray, crack_point: np.ndarray, n_bonds: int) -> np.ndarray:
    """(M,) int: number of distinct cracked points of each bond."""
    if crack_bond.size == 0:
        return np.zeros(n_bonds, np.int64)
    key = np.unique(crack_bond.astype(np.int64) * (int(crack_point.max()) + 1) + crack_point)
    return np.bincount(key // (int(crack_point.max()) + 1), minlength=n_bonds)


def regions(centres: np.ndarray, shape: Shape, surface_depth: float) -> dict[str, np.ndarray]:
    """(M,) bool masks of the bond regions.

    centre: r < R / sqrt(2) (the inner half of the cross-section's area); rim: the rest.
    surface: within ``surface_depth`` [m] of a boundary (``Shape.depth``); interior: the rest.
    """
    inner = shape.radial(centres) < shape.radius / np.sqrt(2.0)
    near = shape.depth(centres) < surface_depth
    return dict(centre=inner, rim=~inner, surface=near, interior=~near)


def _counts(per_bond: np.ndarray, n_points: int, mask: np.ndarray | None = None) -> dict:
    per_bond = per_bond if mask is None else per_bond[mask]
    m = int(per_bond.size)
    any_, all_ = int(np.count_nonzero(per_bond > 0)), int(np.count_nonzero(per_bond >= n_points))
    points = int(per_bond.sum())
    frac = (lambda k, n: k / n if n else None)
    return dict(bonds=m, bonds_any=any_, bonds_all=all_, points_cracked=points,
                any_fraction=frac(any_, m), all_fraction=frac(all_, m),
                point_fraction=frac(points, m * n_points))


def bond_accounting(crack_bond: np.ndarray, crack_point: np.ndarray, n_bonds: int, n_points: int,
                    centres: np.ndarray | None = None, shape: Shape | None = None,
                    surface_depth: float | None = None) -> dict:
    """Bonds with any / all points cracked, cracked points, and their fractions.

    crack_bond, crack_point: (K,) int of the cracks counted. n_bonds M, n_points P.
    With bond ``centres`` (M, 3) [m], the ``shape`` and ``surface_depth`` [m], the same
    counts per region of ``regions``. Fractions: any_fraction = bonds_any / M,
    all_fraction = bonds_all / M, point_fraction = points_cracked / (M P).
    """
    per_bond = cracked_points_per_bond(np.asarray(crack_bond), np.asarray(crack_point), n_bonds)
    out = _counts(per_bond, n_points)
    if centres is not None and shape is not None and surface_depth is not None:
        out["regions"] = {name: _counts(per_bond, n_points, mask)
                          for name, mask in regions(centres, shape, surface_depth).items()}
        out["region_rule"] = (f"centre: r < R/sqrt(2) (inner half of the section's area), rim: the rest; "
                              f"surface: within {surface_depth * 1e3:.3g} mm of a face, interior: the rest")
    return out
