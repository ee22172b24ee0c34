"""The brittle 3D-GCM bond point law (paper Figure 2, SPEC §2) and its host side, as pure
``ti.func``s and NumPy functions: ``point_law`` (Mohr-Coulomb with a tension cut-off, then
compression and Coulomb friction once cracked), a point's normal stiffness (one modulus or
bilinear), the per-bond ``load`` of its constants, the point with its trial shear force and
energy terms (``_gcm_point`` and its four variants, the ``point`` of the GCM records in
registry.py), ``Material -> bond_const`` (eq. 19-20, the eq. 18 stiffness sums) and the
closed forms of one bond. Tests: tests/test_laws.py, tests/test_point_law.py."""
import math

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import f64, vec2, vec3


@ti.func
def point_law(U: f64, fs: vec2, state: ti.i32, kn_j: f64, fnt_j: f64, fs_j: f64, mu: f64,
              gap: f64, surface: ti.template()):
    """The local-point constitutive law (paper Figure 2, SPEC §2).

    U     : accumulated normal approach [m] (positive = compression); kn_j its stiffness
    fs    : trial shear force in the bond frame [N]
    state : POINT_INTACT / POINT_TENSION / POINT_SHEAR before this step
    gap, surface : where a cracked point pushes again (``cracked_contact``, SPEC §2):
            ``surface`` False (``"bond"``): at the bond's reference ``U = 0``; True
            (``"surface"``): once the particle surfaces touch, ``Fn = kn_j (U - gap)``
            with ``gap = max(d0 - R_A - R_B, 0)`` [m] the bond's initial surface gap
    Returns (Fn, fs, state, cracked_now) with ``Fn = kn_j U``. Intact: brittle Mohr-Coulomb
    with a tension cut-off, ``Fn < -Fnt_j`` cracks in tension, else ``|fs| > Fs_j + mu
    max(Fn, 0)`` in shear (a force exactly at strength stays intact); cracked: no tension
    and Coulomb friction ``|Fs| <= mu Fn``, applied in the step it cracks.
    """
    Fn = kn_j * U
    cracked_now = 0
    if state == schema.POINT_INTACT:
        if Fn < -fnt_j:
            state = schema.POINT_TENSION
            cracked_now = 1
        elif fs.norm() > fs_j + mu * ti.max(Fn, 0.0):
            state = schema.POINT_SHEAR
            cracked_now = 1
    if state != schema.POINT_INTACT:
        if ti.static(surface):
            Fn = kn_j * (U - gap)
        Fn = ti.max(Fn, 0.0)
        limit = mu * Fn
        if limit <= 0.0:
            fs = ti.Vector([0.0, 0.0])     # no friction to carry it (also a shear force whose |fs|^2 underflows)
        else:
            mag = fs.norm()
            if mag > limit:
                fs = fs * (limit / mag)
    return Fn, fs, state, cracked_now


@ti.func
def normal_stiffness_linear(U: f64, w: f64, kn: f64, kn_t: f64) -> f64:
    """A point's normal stiffness ``kn_j = w_j Kn`` (eq. 19, one modulus)."""
    return w * kn


@ti.func
def normal_stiffness_bilinear(U: f64, w: f64, kn: f64, kn_t: f64) -> f64:
    """``kn_j = w_j Kn(tension)`` when ``U_j < 0``, else ``w_j Kn(compression)`` (Table 1 rows
    A2/B2; the normal force is in total form, so the switch is exact)."""
    k = w * kn
    if U < 0.0:
        k = w * kn_t
    return k


@ti.func
def gcm_load(bond_const: ti.template(), e):
    """Bond e's constants the GCM point law reads, loaded once per bond:
    (Kn, Kn tension, Ks, Fnt, Fs, mu) [N/m, N/m, N/m, N, N, -]."""
    return ti.Vector([bond_const[e, columns.BC_KN], bond_const[e, columns.BC_KN_T], bond_const[e, columns.BC_KS],
                      bond_const[e, columns.BC_FNT], bond_const[e, columns.BC_FS], bond_const[e, columns.BC_MU]], f64)


@ti.func
def gcm_surface_load(bond_const: ti.template(), e):
    """``gcm_load`` and the bond's initial surface gap [m] (``cracked_contact = "surface"``)."""
    return ti.Vector([bond_const[e, columns.BC_KN], bond_const[e, columns.BC_KN_T], bond_const[e, columns.BC_KS],
                      bond_const[e, columns.BC_FNT], bond_const[e, columns.BC_FS], bond_const[e, columns.BC_MU],
                      bond_const[e, columns.BC_GAP]], f64)


@ti.func
def spring_energy(fn: f64, fs_sq: f64, kn: f64, ks: f64) -> f64:
    """Elastic energy [J] of a linear normal and shear spring holding normal force ``fn``
    and shear force of squared magnitude ``fs_sq``: ``fn^2 / (2 kn) + |fs|^2 / (2 ks)``
    (a spring of zero stiffness holds no force and no energy)."""
    e = 0.0
    if kn > 0.0:
        e += 0.5 * fn * fn / kn
    if ks > 0.0:
        e += 0.5 * fs_sq / ks
    return e


@ti.func
def _gcm_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32,
               normal_stiffness: ti.template(), surface: ti.template()):
    """One local point of weight ``w``: ``kn_j`` (eq. 19), the shear trial force
    ``Fs_j = Fs_j(old) - w Ks v_shear dt`` in the bond frame (eqs. 11-12), then the point law
    (with ``surface``, the gap is ``c[6]``). Also returns the point's energy terms [J]
    ``(released, slipped, stored)``: the elastic energy lost in the step it cracks (trial
    intact energy minus the cracked point's), the friction work of a cracked point that
    slides (the force before the step times the slip, ``Fs_old . (Fs_trial - Fs) / ks_j``), and
    the energy it stores after the step
    (``spring_energy``; unused results cost nothing: the compiler drops them)."""
    kn_j = normal_stiffness(U, w, c[0], c[1])
    ks_j = w * c[2]
    fs = fs_old - (ks_j * dt) * vec2(vs, vt)
    gap = 0.0
    if ti.static(surface):
        gap = c[6]
    Fn, fs_new, state_new, cracked = point_law(U, fs, state, kn_j, w * c[3], w * c[4], c[5], gap, surface)
    released, slipped = 0.0, 0.0
    if cracked:                                    # rare: the divisions only where needed
        released = spring_energy(kn_j * U, fs.norm_sqr(), kn_j, ks_j) - spring_energy(Fn, fs_new.norm_sqr(), kn_j, ks_j)
    elif state != schema.POINT_INTACT:
        if fs.norm_sqr() > fs_new.norm_sqr() and ks_j > 0.0:      # it slid
            # the force before the step times the slip (what the trial spring could not
            # hold): the particles' work pairs that force with the step's travel
            slipped = fs_old.dot(fs - fs_new) / ks_j
    stored = spring_energy(Fn, fs_new.norm_sqr(), kn_j, ks_j)     # dropped where unused (the step)
    return Fn, fs_new, state_new, cracked, vec3(released, slipped, stored)


@ti.func
def gcm_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32):
    """The GCM point with one modulus: (Fn, Fs, state, cracked_now, energy) (``_gcm_point``)."""
    return _gcm_point(c, w, U, fs_old, vs, vt, dt, state, normal_stiffness_linear, False)


@ti.func
def gcm_bilinear_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32):
    """The GCM point with tension and compression moduli (``_gcm_point``)."""
    return _gcm_point(c, w, U, fs_old, vs, vt, dt, state, normal_stiffness_bilinear, False)


@ti.func
def gcm_surface_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32):
    """``gcm_point`` whose cracked points push once the surfaces touch."""
    return _gcm_point(c, w, U, fs_old, vs, vt, dt, state, normal_stiffness_linear, True)


@ti.func
def gcm_bilinear_surface_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32):
    """``gcm_bilinear_point`` whose cracked points push once the surfaces touch."""
    return _gcm_point(c, w, U, fs_old, vs, vt, dt, state, normal_stiffness_bilinear, True)


def gcm_constants(material, r_a, r_b, d0, layout) -> np.ndarray:
    """The bond_const rows (M, schema.N_BOND_CONST) of bonds between radii ``r_a``, ``r_b``
    [m] made at centre distance ``d0`` [m] (SPEC §2): ``Rb = min(R_A, R_B)``,
    ``Kn = E_c pi Rb^2 / d0``, ``Ks = eta Kn`` (eq. 19), ``Fnt = sigma_t pi Rb^2``,
    ``Fs = tau pi Rb^2`` (eq. 20), and the eq. 18 mass-scaling stiffnesses
    ``k_t = 2 (Kn + Ks)``, ``k_theta = Ks d^2 + Ks d_AC d_BC + 2 Ks Rb^2 I + 2 Kn Rb^2 I``
    with ``I = sum_j w_j (s_j^2 + t_j^2)`` and ``d_AC``, ``d_BC`` the distances of the
    centres to ``x0`` (the stiffer modulus of a bilinear set bounds both)."""
    rb = np.minimum(r_a, r_b)
    area = np.pi * rb ** 2
    kn = material.E_compression * area / d0
    kn_t = material.E_tension * area / d0
    ks = material.eta * kn
    knr2 = np.maximum(kn, kn_t) * rb ** 2 * np.sum(layout[:, 2] * (layout[:, 0] ** 2 + layout[:, 1] ** 2))
    ksr2 = ks * rb ** 2 * np.sum(layout[:, 2] * (layout[:, 0] ** 2 + layout[:, 1] ** 2))
    d_ac = np.abs(0.5 * (r_a - r_b + d0))
    d_bc = np.abs(d0 - d_ac)
    c = np.zeros((len(d0), columns.N_BOND_CONST))
    c[:, columns.BC_KN], c[:, columns.BC_KN_T], c[:, columns.BC_KS] = kn, kn_t, ks
    c[:, columns.BC_FNT], c[:, columns.BC_FS] = material.sigma_t * area, material.tau * area
    c[:, columns.BC_MU], c[:, columns.BC_RB] = material.mu, rb
    c[:, columns.BC_KT] = 2.0 * (np.maximum(kn, kn_t) + ks)                          # eq. 18
    c[:, columns.BC_KTH_A] = ks * d_ac ** 2 + ks * d_ac * d_bc + 2 * ksr2 + 2 * knr2
    c[:, columns.BC_KTH_B] = ks * d_bc ** 2 + ks * d_ac * d_bc + 2 * ksr2 + 2 * knr2
    c[:, columns.BC_GAP] = np.maximum(d0 - (r_a + r_b), 0.0)                         # cracked_contact "surface"
    return c


def gcm_closed_forms(material, rb: float, d0: float, layout) -> dict:
    """Closed forms of one bond of a pair (small displacements): axial ``Kn``, shear ``Ks``
    [N/m], bending ``Kn Rb^2 sum w t^2`` about s and twisting ``Ks Rb^2 sum w (s^2+t^2)``
    [N m/rad], tensile and shear strength [N] (eq. 19-20; layouts.disc_moments)."""
    s, t, w = layout[:, 0], layout[:, 1], layout[:, 2]
    area = math.pi * rb ** 2
    kn = material.E_compression * area / d0
    ks = material.eta * kn
    return dict(axial=kn, shear=ks, bending_s=kn * rb ** 2 * float(np.sum(w * t * t)),
                twisting=ks * rb ** 2 * float(np.sum(w * (s * s + t * t))),
                tension=material.sigma_t * area, shear_strength=material.tau * area)
