"""The specimen's shape, from ``result.json["geometry"]``: a circular cylinder (the
compression tests' specimen, axis z, base at z = 0) or a Brazilian disc (axis y).

Both are loaded along z by the platens, so the loading axis is z for every test kind.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
LOAD_AXIS = np.array([0.0, 0.0, 1.0])
"""The platens' loading direction (unit, every test kind)."""


@dataclass(frozen=True)
class Shape:
    """A circular cylinder: centre (3,) [m], unit axis (3,) of its circular faces, radius and
    length along the axis [m]."""

    centre: np.ndarray
    axis: np.ndarray
    radius: float
    length: float

    @property
    def volume(self) -> float:
        """pi R^2 L [m^3]."""
        return float(np.pi * self.radius ** 2 * self.length)

    def axial(self, p: np.ndarray) -> np.ndarray:
        """(K,) signed distance of points (K, 3) from the mid-plane along the axis [m]."""
        return (np.asarray(p, float) - self.centre) @ self.axis

    def radial(self, p: np.ndarray) -> np.ndarray:
        """(K,) distance of points (K, 3) from the axis [m]."""
        rel = np.asarray(p, float) - self.centre
        return np.linalg.norm(rel - np.outer(rel @ self.axis, self.axis), axis=1)

    def depth(self, p: np.ndarray) -> np.ndarray:
        """(K,) distance from the nearest boundary, curved face or flat end [m]
        (negative outside): min(R - r, L/2 - |a|)."""
        return np.minimum(self.radius - self.radial(p), 0.5 * self.length - np.abs(self.axial(p)))


def shape_of(geometry: dict) -> Shape:
    """The ``Shape`` of a result.json ``geometry`` record (kind cylinder: diameter, height;
    kind disc: diameter, thickness; optional axis name and centre)."""
    d = float(geometry["diameter"])
    if geometry["kind"] == "cylinder":
        length, axis, centre = float(geometry["height"]), "z", (0.0, 0.0, 0.5 * float(geometry["height"]))
    else:
        length, axis, centre = float(geometry["thickness"]), "y", (0.0, 0.0, 0.5 * d)
    axis = geometry.get("axis", axis)
    centre = geometry.get("centre", centre)
    return Shape(np.asarray(centre, float), np.asarray(_AXES[axis], float), 0.5 * d, length)
