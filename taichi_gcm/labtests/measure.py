"""Macro measurements of the lab tests (paper section 3, SPEC §5).

Conventions: stresses and strains are compression positive. Lateral strain is
compression positive too, so a specimen that bulges has a negative lateral strain;
volumetric strain = axial + 2 lateral. Young's modulus and Poisson's ratio are the
tangent values over 40-60% of the peak stress on the pre-peak branch (SPEC: "at 50%
of peak"); the secant modulus at 50% is reported beside them.
"""
from __future__ import annotations

import math

import numpy as np

from taichi_gcm.errors import GcmError


def radial_strain(x0: np.ndarray, x: np.ndarray, min_radius_fraction: float = 0.3) -> float:
    """Uniform radial strain of a cylinder (axis z through x = y = 0) from particle
    displacements: least-squares slope of radial displacement against radius over the
    particles farther than ``min_radius_fraction`` of the outer radius from the axis.
    Positive = expansion."""
    rho0 = np.hypot(x0[:, 0], x0[:, 1])
    sel = rho0 > min_radius_fraction * rho0.max()
    u_r = np.hypot(x[sel, 0], x[sel, 1]) - rho0[sel]
    return float(np.dot(u_r, rho0[sel]) / np.dot(rho0[sel], rho0[sel]))


def elastic_constants(axial_strain, axial_stress, lateral_strain, window=(0.4, 0.6)):
    """(E [Pa], nu, E_secant_50 [Pa]) from a loading curve, using the pre-peak points with
    stress within ``window`` of the peak. Stresses in Pa, strains compression positive;
    NaN where the curve has too few points in the window."""
    eps = np.asarray(axial_strain, float)
    sig = np.asarray(axial_stress, float)
    lat = np.asarray(lateral_strain, float)
    if len(sig) < 3:
        return math.nan, math.nan, math.nan
    ipk = int(np.argmax(sig))
    peak = sig[ipk]
    pre = np.arange(ipk + 1)
    sel = pre[(sig[pre] >= window[0] * peak) & (sig[pre] <= window[1] * peak)]
    if len(sel) < 3 or np.ptp(eps[sel]) <= 0:
        return math.nan, math.nan, math.nan
    E = float(np.polyfit(eps[sel], sig[sel], 1)[0])
    nu = float(-np.polyfit(eps[sel], lat[sel], 1)[0])
    half = pre[sig[pre] >= 0.5 * peak]
    i50 = int(half[0]) if len(half) else ipk
    E_sec = float(sig[i50] / eps[i50]) if eps[i50] > 0 else math.nan
    return E, nu, E_sec


def mohr_coulomb(sigma3, sigma1):
    """Fit ``sigma_1 = q + N sigma_3`` to triaxial peaks (any consistent stress unit) and
    return dict(q, N, phi_deg, c) with ``phi = asin((N-1)/(N+1))`` and ``c = q/(2 sqrt N)``
    (SPEC §5)."""
    s3 = np.asarray(sigma3, float)
    s1 = np.asarray(sigma1, float)
    if len(s3) < 2 or np.ptp(s3) == 0:
        raise GcmError("a Mohr-Coulomb fit needs peaks at two or more confinements")
    N, q = np.polyfit(s3, s1, 1)
    if N <= 0:
        raise GcmError(f"Mohr-Coulomb fit gives a non-positive slope N = {N:.3g}: peaks {list(zip(s3, s1))}")
    phi, c = friction_cohesion(q, N)
    return dict(q=float(q), N=float(N), phi_deg=phi, c=c)


def friction_cohesion(q: float, N: float) -> tuple[float, float]:
    """(friction angle [deg], cohesion [unit of q]) of the line ``sigma_1 = q + N sigma_3``
    (N > 0): ``phi = asin((N-1)/(N+1))``, ``c = q / (2 sqrt N)`` (SPEC §5)."""
    return float(math.degrees(math.asin((N - 1) / (N + 1)))), float(q / (2 * math.sqrt(N)))


def secant_friction_angles(sigma3, sigma1) -> list[dict]:
    """The envelope between consecutive peaks (sorted by confinement): for each interval
    ``N = d sigma_1 / d sigma_3`` and its friction angle (NaN where N <= 0). A straight
    Mohr-Coulomb envelope gives the same angle everywhere; a brittle-ductile transition
    shows as angles that change with confinement."""
    pts = sorted(zip(map(float, sigma3), map(float, sigma1)))
    out = []
    for (a3, a1), (b3, b1) in zip(pts, pts[1:]):
        if b3 == a3:
            continue
        N = (b1 - a1) / (b3 - a3)
        phi = math.degrees(math.asin((N - 1) / (N + 1))) if N > 0 else math.nan
        out.append(dict(sigma3_MPa=(a3, b3), N=N, phi_deg=phi))
    return out


def brazilian_strength(peak_load: float, diameter: float, thickness: float) -> float:
    """Indirect tensile strength ``sigma_t = 2 P / (pi D t)`` [Pa]."""
    return 2.0 * peak_load / (math.pi * diameter * thickness)
