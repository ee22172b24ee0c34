"""Acoustic-emission-like events: cracks clustered in space and time, their sizes, and the
Gutenberg-Richter b-value of the size distribution.

Two cracks are linked when (|dx| / d)^2 + (ds / s)^2 <= 1 (dx their distance [m], ds their
step difference, d and s the linking distance and step window); an event is a connected
component of that graph (the DEM practice of Hazzard & Young 2000, who merge cracks close in
space and time into one AE event). The crack log holds no kinetic energy, so an event's
magnitude is size-based: M = log10(size), size its crack count; its area (sum of crack-disc
areas) is an energy proxy (with the model's uniform strengths and stiffness per area, the
elastic energy a point releases at failure is proportional to its area).
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

LOG10_E = float(np.log10(np.e))


def link_components(coords: np.ndarray, radius: float = 1.0) -> np.ndarray:
    """(K,) component label of points (K, D) linked when within ``radius`` (Euclidean)."""
    k = len(coords)
    if k == 0:
        return np.zeros(0, np.int64)
    pairs = cKDTree(coords).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def cluster_events(position: np.ndarray, step: np.ndarray, distance: float, steps: float) -> np.ndarray:
    """(K,) event label of cracks at ``position`` (K, 3) [m] and ``step`` (K,), linked by the
    space-time rule above with linking ``distance`` [m] and step window ``steps``."""
    coords = np.column_stack([position / distance, np.asarray(step, float) / steps])
    return link_components(coords, 1.0)


def event_table(labels: np.ndarray, position: np.ndarray, step: np.ndarray, area: np.ndarray) -> dict:
    """Per event (E,): size (crack count), first and last step, centroid (E, 3) [m], area
    [m^2], magnitude log10(size); events ordered by first step."""
    n = int(labels.max()) + 1 if labels.size else 0
    size = np.bincount(labels, minlength=n)
    first = np.full(n, np.iinfo(np.int64).max)
    last = np.zeros(n, np.int64)
    np.minimum.at(first, labels, step)
    np.maximum.at(last, labels, step)
    centroid = np.stack([np.bincount(labels, position[:, i], n) for i in range(3)], axis=1) / np.maximum(size, 1)[:, None]
    order = np.argsort(first, kind="stable")
    return dict(size=size[order], first_step=first[order], last_step=last[order], centroid=centroid[order],
                area_m2=np.bincount(labels, area, n)[order], magnitude=np.log10(np.maximum(size[order], 1)))


def b_value(magnitudes: np.ndarray, m_min: float, bin_width: float = 0.0) -> dict:
    """Aki's (1965) maximum-likelihood b-value of magnitudes >= m_min, with Utsu's
    correction for binned magnitudes: b = log10(e) / (mean(M) - (m_min - bin_width / 2)).
    Uncertainty sigma_b = b / sqrt(n) (Aki 1965), 95% interval b (1 +- 1.96 / sqrt(n))."""
    m = np.asarray(magnitudes, float)
    m = m[m >= m_min - 1e-12]
    n = int(m.size)
    if n < 2 or np.mean(m) <= m_min - 0.5 * bin_width:
        return dict(b=None, sigma=None, n=n, m_min=float(m_min))
    b = LOG10_E / (np.mean(m) - (m_min - 0.5 * bin_width))
    half = 1.96 / np.sqrt(n)
    return dict(b=float(b), sigma=float(b / np.sqrt(n)), n=n, m_min=float(m_min),
                ci95=(float(b * (1 - half)), float(b * (1 + half))))


def b_value_of_sizes(sizes: np.ndarray, s_min: int) -> dict:
    """b of integer event sizes >= s_min, N(>= s) ~ s^-b (M = log10 s): Aki's estimator on
    continuous magnitudes with the discrete correction of Clauset et al. (2009, eq. 3.7),
    m_min = log10(s_min - 1/2)."""
    sizes = np.asarray(sizes)
    out = b_value(np.log10(sizes[sizes >= s_min]), np.log10(s_min - 0.5))
    out["s_min"] = int(s_min)
    return out


def fit_size_distribution(sizes: np.ndarray, min_events: int = 30) -> dict:
    """b-value with the completeness size s_min chosen as Clauset et al. (2009) do: the s_min
    (over the distinct sizes with >= min_events events at or above it) whose fitted law
    ((s - 1/2) / (s_min - 1/2))^-b is closest to the sizes' empirical N(>= s) / n in the
    Kolmogorov-Smirnov distance (``ks``)."""
    sizes = np.sort(np.asarray(sizes, np.int64))
    best = dict(b=None, sigma=None, n=int(sizes.size), s_min=None, ks=None)
    for s_min in np.unique(sizes):
        tail = sizes[sizes >= s_min]
        if tail.size < min_events:
            break
        fit = b_value_of_sizes(tail, int(s_min))
        if fit["b"] is None:
            continue
        values = np.unique(tail)
        empirical = 1.0 - np.searchsorted(tail, values, side="left") / tail.size
        model = ((values - 0.5) / (s_min - 0.5)) ** -fit["b"]
        fit["ks"] = float(np.max(np.abs(empirical - model)))
        if best["ks"] is None or fit["ks"] < best["ks"]:
            best = fit
    return best


def event_catalogue(position: np.ndarray, step: np.ndarray, area: np.ndarray, distance: float, steps: float,
           min_events: int = 30) -> dict:
    """Cluster cracks into events and fit the b-value of their sizes: the event table,
    the linking parameters and the fit (``fit_size_distribution``)."""
    labels = cluster_events(position, step, distance, steps)
    table = event_table(labels, position, step, area)
    return dict(count=int(table["size"].size), link_distance_m=float(distance), link_steps=float(steps),
                largest=int(table["size"].max()) if table["size"].size else 0,
                single_crack_fraction=float(np.mean(table["size"] == 1)) if table["size"].size else None,
                gutenberg_richter=fit_size_distribution(table["size"], min_events), table=table,
                magnitude_rule="size-based: M = log10(cracks in the event); the crack log holds no energy",
                link_rule="(|dx|/d)^2 + (dstep/s)^2 <= 1, connected components")
