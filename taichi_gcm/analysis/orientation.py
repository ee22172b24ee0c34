"""Crack-normal orientation statistics: fabric and crack-density tensors, and the
distribution of the normals' angle to the loading axis.

Fabric tensor (Oda 1982, Kanatani 1984): F = (1/K) sum_k n_k n_k^T, symmetric, trace 1;
isotropic normals give F = I/3, normals all along e give F = e e^T.
Crack-density tensor: D = (1/V) sum_k A_k n_k n_k^T [1/m], A_k = pi rho_k^2 the crack
disc's area (rho_k its radius); its trace is the crack area per unit volume. Scalar crack
density (Budiansky & O'Connell 1976): rho = (1/V) sum_k rho_k^3 [-].
"""
from __future__ import annotations

import numpy as np


def fabric_tensor(normals: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """(3, 3) F = sum_k w_k n_k n_k^T / sum_k w_k of unit normals (K, 3) (w = 1 by default)."""
    w = np.ones(len(normals)) if weights is None else np.asarray(weights, float)
    return np.einsum("k,ki,kj->ij", w, normals, normals) / w.sum()


def crack_density_tensor(normals: np.ndarray, radius: np.ndarray, volume: float) -> np.ndarray:
    """(3, 3) D = (1/V) sum_k pi rho_k^2 n_k n_k^T [1/m]: normals (K, 3), disc radii rho (K,) [m],
    volume V [m^3]."""
    return np.einsum("k,ki,kj->ij", np.pi * radius ** 2, normals, normals) / volume


def principal(tensor: np.ndarray, axis: np.ndarray) -> dict:
    """Eigenvalues (descending), unit eigenvectors (rows, same order), the angle of each
    eigenvector to ``axis`` [deg, 0-90], and the anisotropy lambda_1 / lambda_3."""
    values, vectors = np.linalg.eigh(tensor)
    order = np.argsort(values)[::-1]
    values, vectors = values[order], vectors[:, order].T
    angles = np.degrees(np.arccos(np.clip(np.abs(vectors @ axis), 0.0, 1.0)))
    ratio = float(values[0] / values[2]) if values[2] > 1e-12 * max(values[0], 1e-300) else None
    return dict(eigenvalues=values, eigenvectors=vectors, angle_to_axis_deg=angles, anisotropy=ratio)


def angle_histogram(normals: np.ndarray, axis: np.ndarray, bin_deg: float = 10.0) -> dict:
    """Counts of the angle theta = acos |n . axis| in bins of ``bin_deg`` over 0-90 deg, beside
    the isotropic expectation K (cos theta_lo - cos theta_hi) of each bin (uniform normals
    have cos theta uniform on [0, 1])."""
    edges = np.arange(0.0, 90.0 + 0.5 * bin_deg, bin_deg)
    theta = np.degrees(np.arccos(np.clip(np.abs(normals @ axis), 0.0, 1.0)))
    counts = np.histogram(theta, bins=edges)[0]
    iso = len(normals) * (np.cos(np.radians(edges[:-1])) - np.cos(np.radians(edges[1:])))
    return dict(edges_deg=edges, counts=counts, isotropic=iso,
                mean_abs_cos=float(np.mean(np.abs(normals @ axis))) if len(normals) else None)


def azimuth_histogram(normals: np.ndarray, axis: np.ndarray, bins: int = 36) -> np.ndarray:
    """(bins,) counts over 0-360 deg of the azimuth about ``axis`` of the normals' component
    normal to it, as axial data (n and -n both counted, so the rose is symmetric); the
    azimuth's zero is the x axis (y for an axis along x)."""
    e1 = np.cross(axis, [0.0, 1.0, 0.0] if abs(axis[0]) > 0.9 else [1.0, 0.0, 0.0])
    e1 = np.cross(e1, axis) / np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    az = np.degrees(np.arctan2(normals @ e2, normals @ e1)) % 360.0
    return np.histogram(np.concatenate([az, (az + 180.0) % 360.0]), bins=bins, range=(0.0, 360.0))[0]


def orientation_statistics(normals: np.ndarray, radius: np.ndarray, volume: float, axis: np.ndarray,
                mode: np.ndarray | None = None) -> dict:
    """Fabric tensor and its principal axes, crack-density tensor, scalar crack density and
    angle histogram of cracks with unit ``normals`` (K, 3) and disc radii (K,) [m] in a specimen
    of ``volume`` [m^3] loaded along ``axis``; per mode (0 tension, 1 shear) too when ``mode``
    (K,) is given. mean_abs_cos: 1 for normals along the axis, 0.5 isotropic, 0 normal to it."""
    if len(normals) == 0:
        return dict(count=0)
    fabric = fabric_tensor(normals)
    out = dict(count=int(len(normals)), fabric=fabric, fabric_principal=principal(fabric, axis),
               density_tensor_per_m=crack_density_tensor(normals, radius, volume),
               density_scalar=float(np.sum(radius ** 3) / volume),
               angle_to_axis=angle_histogram(normals, axis), azimuth_counts=azimuth_histogram(normals, axis))
    if mode is not None:
        out["by_mode"] = {}
        for i, name in enumerate(("tension", "shear")):
            sel = mode == i
            if np.any(sel):
                f = fabric_tensor(normals[sel])
                out["by_mode"][name] = dict(count=int(sel.sum()), fabric=f, principal=principal(f, axis),
                                            mean_abs_cos=float(np.mean(np.abs(normals[sel] @ axis))))
    return out
