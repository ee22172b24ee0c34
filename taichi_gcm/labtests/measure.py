"""Macro measurements of the lab tests (paper section 3, SPEC §5).

Conventions: stresses and strains are compression positive. Lateral strain is
compression positive too, so a specimen that bulges has a negative lateral strain;
volumetric strain = axial + 2 lateral. Young's modulus and Poisson's ratio are the
tangent values over 40-60% of the peak stress on the pre-peak branch (SPEC: "at 50%
of peak"); the secant modulus at 50% is reported beside them. Besides the platen and
membrane measures, a cylinder carries strain gauges on the specimen itself (``gauge_sets``:
end slabs for the axial strain, a mid-height ring for the lateral strain), which leave out
the compliance of the platen contacts as a laboratory specimen's gauges do.
"""
from __future__ import annotations

import math

import numpy as np

from taichi_gcm.errors import GcmError


def radial_strain(x0: np.ndarray, x: np.ndarray, min_radius_fraction: float = 0.3, select=None) -> float:
    """Uniform radial strain of a cylinder (axis z through x = y = 0) from particle
    displacements: least-squares slope of radial displacement against radius over the
    particles farther than ``min_radius_fraction`` of the outer radius from the axis (or
    over the particles ``select``, indices or a mask). Positive = expansion."""
    rho0 = np.hypot(x0[:, 0], x0[:, 1])
    sel = rho0 > min_radius_fraction * rho0.max() if select is None else select
    u_r = np.hypot(x[sel, 0], x[sel, 1]) - rho0[sel]
    return float(np.dot(u_r, rho0[sel]) / np.dot(rho0[sel], rho0[sel]))


def area_corrected_stress(load: float, radius: float, lateral_strain: float) -> float:
    """Axial stress on the current section [Pa]: ``load / (pi (R (1 - lateral))^2)``, the
    lateral strain compression positive (a bulging specimen, lateral < 0, has a larger
    section and a lower corrected stress than the nominal ``load / (pi R^2)``)."""
    return load / (math.pi * (radius * (1.0 - lateral_strain)) ** 2)


GAUGE_END_FRACTION = 0.2     # axial gauge: end slabs within this fraction of the height of each end
GAUGE_MID_FRACTION = 0.2     # lateral gauge: the middle fraction of the height


def gauge_sets(x0: np.ndarray, r: np.ndarray, end_fraction: float = GAUGE_END_FRACTION,
               mid_fraction: float = GAUGE_MID_FRACTION) -> dict:
    """The particles of a cylinder's strain gauges (axis z), chosen on the initial centres
    ``x0`` (N, 3) with radii ``r`` (N,):

    bottom, top : the end slabs of the axial gauge, the particles whose centre lies within
                  ``end_fraction`` of the height of an end but more than a mean particle
                  diameter from it (the layer that touches a platen is left out, so that
                  neither the platen contacts nor that loose end layer enter the gauge);
    ring        : the lateral gauge, the outer layer (centre within two mean radii of the
                  outer surface) within the middle ``mid_fraction`` of the height.

    Index arrays; GcmError when a set is empty (a specimen too small for gauges)."""
    x0, r = np.asarray(x0, float), np.asarray(r, float)
    z_low, z_high = float(np.min(x0[:, 2] - r)), float(np.max(x0[:, 2] + r))
    height, d_mean = z_high - z_low, 2.0 * float(np.mean(r))
    z = x0[:, 2]
    rho = np.hypot(x0[:, 0], x0[:, 1])
    sets = dict(bottom=np.flatnonzero((z >= z_low + d_mean) & (z <= z_low + end_fraction * height)),
                top=np.flatnonzero((z <= z_high - d_mean) & (z >= z_high - end_fraction * height)),
                ring=np.flatnonzero((rho + r >= np.max(rho + r) - d_mean)
                                    & (np.abs(z - 0.5 * (z_low + z_high)) <= 0.5 * mid_fraction * height)))
    empty = [k for k, v in sets.items() if not len(v)]
    if empty:
        raise GcmError(f"strain gauges: no particle in the {', '.join(empty)} set(s) of a {len(r)}-particle "
                       "specimen")
    return sets


def gauge_strains(sets: dict, x_ref: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """(axial, lateral) gauge strains, compression positive, of positions ``x`` against
    ``x_ref`` (N, 3): axial = shortening of the distance between the mean z of the top
    and bottom slabs over its reference value; lateral = minus the radial strain of the
    mid-height ring (``radial_strain``: least-squares slope of radial displacement against
    radius)."""
    def length(pos):
        return float(np.mean(pos[sets["top"], 2]) - np.mean(pos[sets["bottom"], 2]))
    l_ref = length(x_ref)
    return (l_ref - length(x)) / l_ref, -radial_strain(x_ref, x, select=sets["ring"])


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
