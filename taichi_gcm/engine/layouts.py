"""Local-point layouts of the 3D-GCM contact disc (paper section 2.2, Figure 1; SPEC §2).

A layout is an array ``(P, 3)`` of ``(s, t, weight)``: in-plane coordinates on the
contact disc normalised by the bond radius ``Rb`` (so the disc edge is at 1) and area
weights summing to 1. Point ``j`` of a bond gets ``kn_j = w_j Kn``, ``ks_j = w_j Ks``,
``Fnt_j = w_j Fnt`` and ``Fs_j = w_j Fs``.
"""
from __future__ import annotations

import re

import numpy as np

from taichi_gcm.errors import InputError

# Points per bond at most: each point costs memory and time per bond (docs/reliability.md);
# rings(N, M) is refused from its counts, before any point is made.
MAX_POINTS_PER_BOND = 256


def pcm() -> np.ndarray:
    """The classic point contact: one point at the disc centre."""
    return np.array([[0.0, 0.0, 1.0]])


def gcm5() -> np.ndarray:
    """The paper's layout: centre plus four points on the rim at 90 degree steps, equal weights."""
    return np.array([[0.0, 0.0, 0.2], [1.0, 0.0, 0.2], [0.0, 1.0, 0.2],
                     [-1.0, 0.0, 0.2], [0.0, -1.0, 0.2]])


def rings(n_rings: int, points_per_ring: int) -> np.ndarray:
    """``n_rings`` equal-width annuli, each with ``points_per_ring`` points at its RMS radius.

    Annulus k spans radii [k/n, (k+1)/n]; its points sit at sqrt((r_in^2 + r_out^2)/2),
    which makes the bending and twisting stiffness equal the uniform disc's
    (Kn Rb^2/4, Ks Rb^2/2) for any ring count. Weights are annulus areas / disc area,
    shared equally by the ring's points. Successive rings are staggered by half a step.
    """
    if n_rings < 1 or points_per_ring < 3:
        raise InputError(f"rings({n_rings}, {points_per_ring}): need n_rings >= 1 and points_per_ring >= 3")
    if n_rings * points_per_ring > MAX_POINTS_PER_BOND:
        raise InputError(f"local-point layout rings({n_rings},{points_per_ring}) has {n_rings * points_per_ring} "
                         f"points per bond, more than {MAX_POINTS_PER_BOND}")
    rows = []
    for k in range(n_rings):
        r_in, r_out = k / n_rings, (k + 1) / n_rings
        radius = np.sqrt(0.5 * (r_in ** 2 + r_out ** 2))
        weight = (r_out ** 2 - r_in ** 2) / points_per_ring
        phase = 0.5 * k * 2.0 * np.pi / points_per_ring
        for i in range(points_per_ring):
            a = phase + 2.0 * np.pi * i / points_per_ring
            rows.append([radius * np.cos(a), radius * np.sin(a), weight])
    return np.array(rows)


def parse_layout(spec: str) -> np.ndarray:
    """``"pcm"``, ``"gcm5"`` or ``"rings(N,M)"`` (also ``"rings:N:M"``) to a layout array."""
    text = str(spec).strip().lower()
    if text == "pcm":
        return pcm()
    if text == "gcm5":
        return gcm5()
    m = re.fullmatch(r"rings[(:]\s*(\d+)\s*[,:]\s*(\d+)\s*\)?", text)
    if m:
        return rings(int(m.group(1)), int(m.group(2)))
    raise InputError(f"unknown local-point layout {spec!r}; use pcm, gcm5 or rings(N,M)")


def disc_moments(layout: np.ndarray) -> tuple[float, float, float]:
    """Sums over points of ``w s^2``, ``w t^2`` and ``w (s^2 + t^2)`` (unit disc).

    Bending stiffness about the s axis is ``Kn Rb^2 * sum w t^2``; twisting stiffness is
    ``Ks Rb^2 * sum w (s^2 + t^2)``. The uniform disc gives 1/4, 1/4, 1/2.
    """
    s, t, w = layout[:, 0], layout[:, 1], layout[:, 2]
    return float(np.sum(w * s * s)), float(np.sum(w * t * t)), float(np.sum(w * (s * s + t * t)))
