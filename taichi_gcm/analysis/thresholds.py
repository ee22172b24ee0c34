"""Crack initiation and crack damage stresses, and the energy budget of the loading curve.

Martin & Chandler (1994) read three thresholds off a compression test of Lac du Bonnet
granite: crack initiation sigma_ci ~ 0.3-0.4 q_u (where cracking starts), crack damage
sigma_cd ~ 0.7-0.8 q_u (where the volumetric strain reverses: dilatancy beats
compaction), and the peak q_u. Here they are read off ``history.csv``: stresses are
deviators q = sigma_1 - sigma_3 [MPa] (sigma_1 in a uniaxial test), strains compression
positive, and every threshold lies at or before the peak record.
"""
from __future__ import annotations

import numpy as np


def _stress_at_count(q: np.ndarray, n: np.ndarray, target: float, last: int) -> tuple[float, int] | None:
    """Stress where the cumulative count ``n`` first reaches ``target`` (linear in n between
    records), and that record, within records 0..last."""
    hit = np.nonzero(n[: last + 1] >= target)[0]
    if hit.size == 0:
        return None
    i = int(hit[0])
    if i == 0 or n[i] == n[i - 1]:
        return float(q[i]), i
    t = (target - n[i - 1]) / (n[i] - n[i - 1])
    return float(q[i - 1] + t * (q[i] - q[i - 1])), i


def crack_initiation(q: np.ndarray, cracks: np.ndarray, peak: int, fraction: float = 0.01) -> dict:
    """sigma_ci: the deviator where the cumulative crack count departs from zero.

    q (S,) deviator [MPa], cracks (S,) cumulative cracked points, peak: record of the peak.
    Departure: the count first reaches n* = max(1, fraction N_peak), N_peak the count at the
    peak (a fraction, so a few isolated early cracks do not set it); the stress is
    interpolated linearly in the count between the two records around it. Also the stress at
    the first crack (n* = 1).
    """
    n_peak = float(cracks[peak])
    first = _stress_at_count(q, cracks, 1.0, peak)
    target = max(1.0, fraction * n_peak)
    ci = _stress_at_count(q, cracks, target, peak)
    return dict(sigma_ci_MPa=ci[0] if ci else None, sigma_first_crack_MPa=first[0] if first else None,
                ci_count=target, cracks_at_peak=int(n_peak),
                ci_rule=f"deviator where the cumulative crack count first reaches max(1, {fraction:g} x "
                        "its value at the peak), interpolated between records")


def _vertex(y: np.ndarray, i: int) -> float:
    """Sub-record position of the maximum of ``y`` at record i: the vertex of the parabola
    through records i-1, i, i+1 (i itself at an end or on a flat top)."""
    if i == 0 or i + 1 >= y.size:
        return float(i)
    den = y[i - 1] - 2.0 * y[i] + y[i + 1]
    return float(i) if den >= 0 else float(i + 0.5 * (y[i - 1] - y[i + 1]) / den)


def crack_damage(q: np.ndarray, volumetric: np.ndarray, peak: int, lateral: np.ndarray | None = None) -> dict:
    """sigma_cd: the deviator at the maximum of the volumetric strain (compression positive)
    at or before the peak record, where the specimen turns from compaction to dilatancy.

    The maximum's position is refined by a parabola through the three records around it and q
    interpolated linearly there. ``reversal`` is False when the volumetric strain still grows
    at the peak (then sigma_cd is None), and for a test that measures no lateral strain
    (``lateral`` all zero: the Brazilian test).
    """
    if lateral is not None and not np.any(lateral):
        return dict(sigma_cd_MPa=None, reversal=False, cd_rule="no lateral strain measured")
    i = int(np.argmax(volumetric[: peak + 1]))
    rule = "deviator at the maximum of the volumetric strain before the peak (parabolic vertex)"
    if i >= peak:
        return dict(sigma_cd_MPa=None, reversal=False, cd_rule=rule + "; none: still compacting at the peak")
    t = _vertex(volumetric[: peak + 1], i)
    j = int(np.floor(t))
    q_cd = float(q[j] + (t - j) * (q[min(j + 1, q.size - 1)] - q[j]))
    return dict(sigma_cd_MPa=q_cd, reversal=True, volumetric_strain_max=float(volumetric[i]), cd_rule=rule)


def stress_thresholds(q: np.ndarray, volumetric: np.ndarray, lateral: np.ndarray, cracks: np.ndarray,
               peak: int, fraction: float = 0.01) -> dict:
    """sigma_ci, sigma_cd, the peak deviator q_u [MPa] and the ratios sigma_ci / q_u, sigma_cd / q_u."""
    out = dict(q_peak_MPa=float(q[peak]))
    out.update(crack_initiation(q, cracks, peak, fraction))
    out.update(crack_damage(q, volumetric, peak, lateral))
    for key in ("sigma_ci", "sigma_first_crack", "sigma_cd"):
        value = out[f"{key}_MPa"]
        out[f"{key}_over_peak"] = value / out["q_peak_MPa"] if value is not None and out["q_peak_MPa"] else None
    return out


def energy_budget(load: np.ndarray, disp: np.ndarray, peak: int) -> dict:
    """The platen's work and the share stored elastically, (S,) arrays [J].

    load (S,) net platen force F [N] (minus the confinement's share in a triaxial test),
    disp (S,) platen displacement u [m], peak: the peak record.
    work W_i = sum of (F_j + F_{j-1}) / 2 (u_j - u_{j-1}) (trapezoids);
    elastic U_i = F_i^2 / (2 k), k the least-squares slope dF/du over the pre-peak records
    with 0.2 <= F / F_peak <= 0.6 (the linear part); dissipated W - U (cracking, friction,
    damping: what unloading would not give back).
    """
    work = np.concatenate([[0.0], np.cumsum(0.5 * (load[1:] + load[:-1]) * np.diff(disp))])
    rel = load[: peak + 1] / load[peak] if load[peak] > 0 else np.zeros(peak + 1)
    lin = np.nonzero((rel >= 0.2) & (rel <= 0.6))[0]
    if lin.size >= 2 and np.ptp(disp[lin]) > 0:
        k = float(np.polyfit(disp[lin], load[lin], 1)[0])
    else:
        k = float(load[peak] / disp[peak]) if disp[peak] > 0 else float("nan")
    elastic = load ** 2 / (2.0 * k)
    return dict(work_J=work, elastic_J=elastic, dissipated_J=work - elastic, stiffness_N_per_m=k)
