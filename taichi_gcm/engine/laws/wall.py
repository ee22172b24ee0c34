"""The wall laws, as pure ``ti.func``s (re-exported by the package: ``laws.wall_overlap``...): a sphere
against a rigid frictionless plane or bounded panel (SPEC §5) and the energy a panel gives where
its weight under a sphere changes. Tested against closed forms in tests/test_laws.py.
"""
import taichi as ti

from taichi_gcm.engine.fields import f64, vec3

PI = 3.141592653589793


@ti.func
def panel_weight(a: f64, half: f64, band: f64) -> f64:
    """How much of its force a bounded panel applies to a centre at ``a`` along one of its
    axes: 1 within ``half (1 - band)`` of its middle, then down to 0 at its edge ``half`` as
    ``q^2 (3 - 2 q)`` (q from 1 to 0 across the band, so the force has no jump and no kink),
    0 beyond; with ``band = 0`` a hard edge (1 up to ``half``). An unbounded axis
    (``half <= 0``): 1."""
    w = 1.0
    if half > 0.0:
        out = ti.abs(a)
        if out > half:
            w = 0.0
        elif band > 0.0:
            q = (half - out) / (band * half)
            if q < 1.0:
                w = q * q * (3.0 - 2.0 * q)
    return w


@ti.func
def wall_overlap(x: vec3, r: f64, wx: vec3, wn: vec3, e1: vec3, e2: vec3, h1: f64, h2: f64, b1: f64, b2: f64):
    """(overlap [m], weight in [0, 1]) of a sphere with a planar wall: the overlap with its
    plane (0 if apart), and how much of ``k_w overlap`` the wall applies there (its force is
    ``weight k_w overlap`` along its normal, its energy ``weight k_w overlap^2 / 2``): 1 on
    an unbounded wall; on a bounded panel of half extents ``h1, h2`` along ``e1, e2`` the
    product of ``panel_weight`` along both (edge bands ``b1, b2``, fractions of them).

    Edge bands: a hard edge switches the whole contact on where a sphere already deep in
    the panel's plane slides into its footprint (up to 190 J from nothing against 9 J of
    boundary work on ``tiny`` at 40 MPa: docs/engine.md, "Walls"); over a band the force
    comes in with the sphere's travel. A bounded panel is one-sided: a sphere whose centre
    is behind its plane (one that came round its edge, e.g. a loose particle drifting
    between two rings of a membrane) does not touch it; counting the whole overlap would
    push it with the force of more than a radius of overlap (a runaway blow-up at ~5% strain
    at 40 MPa, docs/failure.md)."""
    rel = x - wx
    ov = r - rel.dot(wn)
    weight = 1.0
    if ov > 0.0:
        weight = panel_weight(rel.dot(e1), h1, b1) * panel_weight(rel.dot(e2), h2, b2)
        if (h1 > 0.0 or h2 > 0.0) and ov > r:
            weight = 0.0
    return ti.max(ov, 0.0), weight


@ti.func
def wall_contact(overlap: f64, kmod: f64, r: f64):
    """(normal force [N], stiffness [N/m]) of a frictionless wall contact:
    ``k_w = kmod pi R`` with ``kmod = factor E_c`` (SPEC §5), ``F = k_w overlap``."""
    kw = kmod * PI * r
    return kw * overlap, kw


@ti.func
def panel_edge_work(ov0: f64, ov1: f64, weight0: f64, weight1: f64, kw: f64) -> f64:
    """Energy [J] a bounded panel gives a sphere in a step where its weight there changes
    (``wall_overlap``: the sphere moves across an edge band, or the one-sided rule switches
    the contact): ``ov0, ov1`` the overlaps with its plane before and after the step,
    ``weight0, weight1`` the weights.

    The panel pushes along its normal only, so its energy ``w k_w ov^2 / 2`` also changes with
    the weight, which no force pays for: the budget pairs each step's force with the travel
    (a trapezoid over the step), and the step's change of the stored energy beyond that work
    is ``k_w ov0 ov1 (w1 - w0) / 2`` exactly. A hard edge (w from 0 to 1 in a step) gives
    ``k_w ov0 ov1 / 2``; 0 where the weight stays or the sphere is apart either side."""
    return 0.5 * kw * ov0 * ov1 * (weight1 - weight0)
