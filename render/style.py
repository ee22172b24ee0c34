"""Fixed colours and sizes of every render output.

The colours are plain RGB constants (0-255) so that tests, and anyone reading a crack
map, can count pixels of each crack mode: discs are drawn unlit and without
anti-aliasing, so a disc seen through nothing has exactly its mode colour, and one seen
through the faint specimen outline stays within ``COLOR_TOLERANCE`` of it.
"""

from __future__ import annotations

TENSION_RGB = (220, 30, 30)
"""Tension (mode-I) cracks: red."""
SHEAR_RGB = (30, 90, 220)
"""Shear (mode-II) cracks: blue."""
MODE_RGB = {"tension": TENSION_RGB, "shear": SHEAR_RGB}
"""Crack mode name -> RGB, in the order of ``rundir.formats.CRACK_MODES``."""

BACKGROUND_RGB = (255, 255, 255)
"""Image background: white."""
OUTLINE_RGB = (150, 150, 150)
"""Specimen outline surface and edges: grey."""
OUTLINE_OPACITY = 0.10
"""Opacity of the translucent specimen surface (edges are opaque)."""
TEXT_RGB = (20, 20, 20)
"""Title, scale bar and 'no cracks' text: near-black."""

COLOR_TOLERANCE = 45
"""Max per-channel difference for a pixel to count as a mode colour (covers the tint
of the translucent outline in front of a disc)."""

DISC_SIDES = 8
"""Polygon sides of each crack disc (an octagon: indistinguishable from a circle at a few
pixels radius, 6 triangles per crack)."""


def rgb_float(rgb: tuple[int, int, int]) -> tuple[float, float, float]:
    """An 0-255 RGB triple as 0-1 floats (matplotlib / VTK form)."""
    return tuple(c / 255.0 for c in rgb)
