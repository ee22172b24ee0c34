"""Macro-fracture detection: planes through the fully cracked bonds.

The fully cracked bonds (every local point cracked: the bond carries no tension at all) are
grouped into linked clusters (connected components at a linking distance); in each large
cluster planes are found one after another by RANSAC (Fischler & Bolles 1981: the plane
through three random points with the most points within a tolerance), each refitted to its
inliers by total least squares (the SVD: the normal is the singular vector of the smallest
singular value, the RMS misfit that value / sqrt(n)), its inliers removed before the next.

Angles: dip = angle between the plane and the plane normal to the loading axis (0 deg a
horizontal plane, 90 deg an axial split) = acos |n . axis|; angle to the axis = 90 - dip.
Mohr-Coulomb (sigma_3 minor principal stress, horizontal in a triaxial test) expects shear
planes at 45 + phi/2 from the minor principal direction, i.e. dip = 45 + phi/2.
"""
from __future__ import annotations

import numpy as np

from taichi_gcm.analysis.events import link_components
from taichi_gcm.analysis.shape import Shape


def fit_plane(points: np.ndarray) -> dict:
    """Total-least-squares plane of points (n, 3): centroid (3,) [m], unit normal (3,) (sign:
    n_z >= 0), RMS distance to the plane [m], and the in-plane extents (2,) [m] (max - min
    along the two in-plane principal directions)."""
    centroid = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - centroid, full_matrices=False)
    normal = vt[2] if vt[2][2] >= 0 else -vt[2]
    inplane = (points - centroid) @ vt[:2].T
    return dict(centroid=centroid, normal=normal, rms_m=float(s[2] / np.sqrt(len(points))),
                extent_m=np.ptp(inplane, axis=0), axes=vt[:2])


def ransac_plane(points: np.ndarray, tol: float, rng: np.random.Generator, trials: int = 400) -> np.ndarray:
    """(n,) bool: the points within ``tol`` [m] of the best of ``trials`` planes through three
    random points (the most inliers), then of its least-squares refit."""
    n = len(points)
    idx = rng.integers(0, n, (trials, 3))      # a repeated point gives a zero normal, dropped
    p0 = points[idx[:, 0]]
    normals = np.cross(points[idx[:, 1]] - p0, points[idx[:, 2]] - p0)
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 0
    normals, p0 = normals[ok] / norm[ok, None], p0[ok]
    dist = np.abs(points @ normals.T - np.sum(p0 * normals, axis=1))
    inliers = dist[:, int(np.argmax(np.sum(dist <= tol, axis=0)))] <= tol
    for _ in range(2):                          # refit, re-select
        plane = fit_plane(points[inliers])
        inliers = np.abs((points - plane["centroid"]) @ plane["normal"]) <= tol
    return inliers


def section_area(shape: Shape, centroid: np.ndarray, normal: np.ndarray, cells: int = 120) -> float:
    """Area [m^2] of the plane (centroid, normal) inside the specimen, by counting the cells of
    a grid on the plane whose centres lie inside (``Shape.depth`` >= 0)."""
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    half = np.hypot(2 * shape.radius, shape.length)
    g = (np.arange(cells) + 0.5) / cells * 2 * half - half
    a, b = np.meshgrid(g, g)
    pts = centroid + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v
    return float(np.count_nonzero(shape.depth(pts) >= 0) * (2 * half / cells) ** 2)


def plane_angles(normal: np.ndarray, axis: np.ndarray) -> dict:
    """dip_deg = acos |n . axis| and angle_to_axis_deg = 90 - dip [deg]."""
    dip = float(np.degrees(np.arccos(np.clip(abs(float(normal @ axis)), 0.0, 1.0))))
    return dict(dip_deg=dip, angle_to_axis_deg=90.0 - dip)


def detect_planes(points: np.ndarray, link: float, tol: float, min_size: int, max_planes: int = 6,
                  seed: int = 0) -> list[np.ndarray]:
    """Index arrays into ``points`` (K, 3) [m] of the planes found, largest first, at most
    ``max_planes``: in each linked cluster (link [m]) of at least ``min_size`` points, a RANSAC
    plane (tolerance ``tol`` [m]) of the points not yet assigned, whose members are the largest
    linked patch of the cluster's points within ``tol`` of it (points where two planes cross
    belong to both, so a plane cut by an earlier one stays whole); repeated while a patch holds
    at least ``min_size`` unassigned points."""
    rng = np.random.default_rng(seed)
    found = []
    labels = link_components(points / link)
    for lab in np.argsort(-np.bincount(labels)) if labels.size else []:
        members = np.nonzero(labels == lab)[0]
        left = members
        while left.size >= min_size and len(found) < max_planes:
            plane = fit_plane(points[left[ransac_plane(points[left], tol, rng)]])
            near = members[np.abs((points[members] - plane["centroid"]) @ plane["normal"]) <= tol]
            patch = link_components(points[near] / link)
            patch = near[patch == np.argmax(np.bincount(patch))]
            if np.intersect1d(patch, left).size < min_size:
                break
            found.append(patch)
            left = np.setdiff1d(left, patch)
    return sorted(found, key=len, reverse=True)


def macro_fractures(points: np.ndarray, shape: Shape, axis: np.ndarray, link: float, tol: float,
                    min_size: int, friction_angle_deg: float | None = None, max_planes: int = 6,
                    seed: int = 0, localised: float = 2.0) -> dict:
    """Planes through the fully cracked bonds at ``points`` (K, 3) [m] (``detect_planes``), each
    with size, centroid, normal, dip and angle to the axis, RMS misfit, in-plane extent and
    concentration = (inliers per band volume 2 tol A) / (K / V), A the plane's section of the
    specimen (1 for points spread evenly, large for a fracture); with ``friction_angle_deg``
    phi the Mohr-Coulomb dip 45 + phi/2 and each plane's difference from it. ``members``: the
    plane's indices into ``points``."""
    planes = []
    for idx in detect_planes(points, link, tol, min_size, max_planes, seed):
        fit = fit_plane(points[idx])
        area = section_area(shape, fit["centroid"], fit["normal"])
        mean_density = len(points) / shape.volume
        plane = dict(size=int(idx.size), centroid_m=fit["centroid"], normal=fit["normal"], rms_m=fit["rms_m"],
                     extent_m=fit["extent_m"], section_area_m2=area,
                     concentration=float(idx.size / (2 * tol * area) / mean_density) if area > 0 else None,
                     **plane_angles(fit["normal"], axis))
        plane["localised"] = bool(plane["concentration"] is not None and plane["concentration"] >= localised)
        plane["members"] = idx
        planes.append(plane)
    out = dict(points=int(len(points)), link_m=float(link), tolerance_m=float(tol), min_size=int(min_size),
               localised_concentration=localised, planes=planes)
    if friction_angle_deg is not None:
        out["mohr_coulomb_dip_deg"] = 45.0 + 0.5 * friction_angle_deg
        for plane in planes:
            plane["dip_minus_mohr_coulomb_deg"] = plane["dip_deg"] - out["mohr_coulomb_dip_deg"]
    return out
