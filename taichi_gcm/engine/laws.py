"""Every force law of the engine, as pure ``ti.func``s, and the bond laws' host side, in one place.

The kernels (kernels.py, contacts.py) do kinematics, gathers and bookkeeping and call
these laws; they do not contain one. Each law has its equation here and its closed-form
test in tests/test_laws.py (each ``ti.func`` called through a tiny test kernel at
analytic points). Equation numbers are the paper's (Monteiro Azevedo & Lemos, 3D-GCM);
signs and units as SPEC §1: compression positive, SI.

* bond: ``point_law`` (Figure 2) and the ``BondLaw`` records (``GCM``, ``GCM_BILINEAR``):
  constant columns, ``Material -> constants`` (eq. 19-20, eq. 18 stiffness sums), the
  point's normal stiffness, closed forms; chosen by ``bond_law_for(material)`` and
  compiled in through ``Features.bond_law``; the softening records (``SOFTENING_LAWS``, the
  point law of softening.py with its point history and optional compressive cap);
* unbonded contact: ``unbonded_stiffness`` (eq. 19 with ``d0 = R_A + R_B``; genesis'
  NumPy twin is packing.contact_stiffness, which says why) and ``unbonded_force`` (no
  tension, Coulomb);
* wall (in wall_laws.py, imported here): ``wall_overlap`` (with a bounded panel's edge bands,
  ``panel_weight``), ``wall_contact`` (``k_w = factor E_c pi R``, SPEC §5), and the energy a panel
  gives where its weight changes (``panel_edge_work``);
* motion: ``damped_increment`` (eqs. 1-3), ``scaled_mass`` (eq. 17-18 with the (1 + alpha)
  of docs/engine.md), ``servo_speed`` (the membrane and isotropic servo);
* frame kinematics shared by bonds and contacts: ``rotate_frame``, ``rotate_vector``.
"""

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import f64, vec2, vec3
from taichi_gcm.engine.softening import softening_normal_force, softening_point_law
from taichi_gcm.engine.wall_laws import panel_edge_work, panel_weight, wall_contact, wall_overlap  # noqa: F401

PI = 3.141592653589793


# ---------------------------------------------------------------------- frame kinematics
@ti.func
def rotate_frame(n_old: vec3, n_new: vec3, s_old: vec3, twist: f64) -> vec3:
    """Carry the in-plane axis ``s`` with the bond: the exact rotation taking ``n_old`` to
    ``n_new`` (for ``s`` normal to ``n_old``, Rodrigues reduces to
    ``s - (s . n_new) / (1 + c) (n_old + n_new)``, whose result is normal to ``n_new`` for
    any ``s``, so round-off never accumulates off the plane), then the twist about
    ``n_new``, then one Newton step of the length (``s (3 - |s|^2) / 2``: the rotation keeps
    the length, so its error is round-off and the step squares it). Same result as
    ``rotate_vector`` + re-projection + ``normalized()`` to 1e-15, without the square root and
    divisions on the bond's dependent chain (x1.15 on the bond phase, docs/performance.md)."""
    c = n_old.dot(n_new)                       # >= kernels.BOND_TURN_COS, checked by the caller
    s1 = s_old - (s_old.dot(n_new) / (1.0 + c)) * (n_old + n_new)
    sn, omc = twist - twist ** 3 / 6.0, 0.5 * twist ** 2 - twist ** 4 / 24.0
    if ti.abs(twist) > 1e-3:
        sn, omc = ti.sin(twist), 1.0 - ti.cos(twist)
    s2 = (1.0 - omc) * s1 + sn * n_new.cross(s1)
    len2 = s2.dot(s2)
    if ti.abs(len2 - 1.0) > 1e-6:              # not a unit vector to begin with
        s2 = s2 / ti.sqrt(len2)
        len2 = 1.0
    return s2 * (1.5 - 0.5 * len2)


@ti.func
def rotate_vector(n_old: vec3, n_new: vec3, v: vec3, twist: f64) -> vec3:
    """Rotate ``v`` by the exact rotation taking unit ``n_old`` to unit ``n_new``
    (Rodrigues, written without trigonometry), then by ``twist`` radians about ``n_new``."""
    c = n_old.dot(n_new)
    k = n_old.cross(n_new)
    v1 = c * v + k.cross(v) + (k.dot(v) / (1.0 + c)) * k
    # sin and 1 - cos of the twist: Taylor series for the tiny angles of a step (exact to
    # round-off below 1e-3 rad; a trigonometric call costs more than a whole point law)
    sn, omc = twist - twist ** 3 / 6.0, 0.5 * twist ** 2 - twist ** 4 / 24.0
    if ti.abs(twist) > 1e-3:
        sn, omc = ti.sin(twist), 1.0 - ti.cos(twist)
    return v1 + sn * n_new.cross(v1) - omc * (v1 - n_new.dot(v1) * n_new)


# ---------------------------------------------------------------------- bond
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


@dataclass(frozen=True)
class BondLaw:
    """A bond law as a record (YADE's Ip2 + Law2 in one): its name, the bond_const columns
    it fills (schema.py), its ``Material -> constants`` map (including the eq. 18
    stiffness sums the mass scaling reads), and two ``ti.func``s the bond kernel calls
    through ``Features.bond_law``: ``load(bond_const, e)`` (its constants of bond e, once
    per bond) and ``point(c, w, U, fs_old, vs, vt, dt, state) -> (Fn, Fs, state,
    cracked_now, energy)`` (energy: vec3 released, slipped, stored [J]) for a local point of weight ``w``, accumulated approach ``U`` [m],
    stored shear force ``fs_old`` [N] and shear velocity ``(vs, vt)`` in the bond frame;
    and its closed forms. Adding a law: a record here (and its columns in schema.py if
    it needs others), plus its tests. ``cracked_contact`` says where its cracked points
    push again (``CRACKED_CONTACTS``, SPEC §2).

    ``history``: the law carries a per-point history, point_f ``(PT_D, PT_WP)`` (allocated only
    where ``Features.softening``): its ``point`` then takes it as a ninth argument ``h`` (vec2;
    zeros unless the point is POINT_SOFTENING, the only state whose history the callers read)
    and the approach before the step ``U_before`` as a tenth (its energy terms' midpoint), then
    ``bond_const, e`` (the constants it needs only where a point yields, read there), and
    returns ``h`` updated as a sixth result, ``(Fn, Fs, state, cracked_now, energy, h)``;
    the callers (kernels.bond_point, energy's stored-energy kernel) choose the call form under
    ``ti.static``, so the laws without history compile as before."""

    name: str
    columns: tuple
    constants: Callable
    load: Callable
    point: Callable
    closed_forms: Callable
    cracked_contact: str = "bond"
    history: bool = False


CRACKED_CONTACTS = schema.CRACKED_CONTACTS
_GCM_COLUMNS = tuple(c.name for c in schema.BY_NAME["bond_const"].columns)
GCM = BondLaw("gcm", _GCM_COLUMNS, gcm_constants, gcm_load, gcm_point, gcm_closed_forms)
GCM_BILINEAR = BondLaw("gcm-bilinear", _GCM_COLUMNS, gcm_constants, gcm_load, gcm_bilinear_point, gcm_closed_forms)
GCM_SURFACE = BondLaw("gcm-surface", _GCM_COLUMNS, gcm_constants, gcm_surface_load, gcm_surface_point,
                      gcm_closed_forms, cracked_contact="surface")
GCM_BILINEAR_SURFACE = BondLaw("gcm-bilinear-surface", _GCM_COLUMNS, gcm_constants, gcm_surface_load,
                               gcm_bilinear_surface_point, gcm_closed_forms, cracked_contact="surface")


# ---------------------------------------------------------------------- softening bond (issue 17)
@ti.func
def _softening_load(bond_const: ti.template(), e, surface: ti.template(), cap: ti.template()):
    """Bond e's constants of the softening law: ``gcm_load``'s six, the gap (0 without
    ``surface``), the compressive cap [N] (0 without ``cap``); the critical opening and slip
    are read by the point law only where a point yields (softening.softening_point_law)."""
    gap, fnc = 0.0, 0.0
    if ti.static(surface):
        gap = bond_const[e, columns.BC_GAP]
    if ti.static(cap):
        fnc = bond_const[e, columns.BC_FNC]
    return ti.Vector([bond_const[e, columns.BC_KN], bond_const[e, columns.BC_KN_T], bond_const[e, columns.BC_KS],
                      bond_const[e, columns.BC_FNT], bond_const[e, columns.BC_FS], bond_const[e, columns.BC_MU], gap, fnc], f64)


@ti.func
def _softening_point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32, h: vec2,
                     U_before: f64, bond_const: ti.template(), e, normal_stiffness: ti.template(),
                     surface: ti.template(), cap: ti.template()):
    """``_gcm_point`` with the softening point law (softening.py), the point history ``h``
    (D, w_p), the approach before the step ``U_before`` [m] and the bond's constants
    ``bond_const[e]`` (read where a point yields): (Fn, Fs, state, cracked_now, energy, h). A point that cracks in tension releases the energy of the step's midpoint,
    ``sqrt(E_before E_trial)`` minus what it keeps, as kernels.law_point has the brittle law's."""
    kn_j = normal_stiffness(U, w, c[0], c[1])
    ks_j = w * c[2]
    fs = fs_old - (ks_j * dt) * vec2(vs, vt)
    Fn, fs_new, state_new, cracked, h_new, lost = softening_point_law(
        U, fs, fs_old, state, h, kn_j, ks_j, w * c[3], w * c[4], c[5], w * c[7], c[6], bond_const, e, surface, cap)
    stored = spring_energy(Fn, fs_new.norm_sqr(), kn_j, ks_j)
    released = lost[0]
    if cracked != 0 and state_new == schema.POINT_TENSION:           # rare; dropped where unused
        kn_b = normal_stiffness(U_before, w, c[0], c[1])
        before = spring_energy(softening_normal_force(U_before, h[1], kn_b), fs_old.norm_sqr(), kn_b, ks_j)
        released = ti.sqrt(before * (released + stored)) - stored
    return Fn, fs_new, state_new, cracked, vec3(released, lost[1], stored), h_new


def softening_constants(material, r_a, r_b, d0, layout) -> np.ndarray:
    """``gcm_constants`` and the softening law's: ``w_c1 = 2 G_f1 / sigma_t``,
    ``w_c2 = 2 G_f2 / tau`` [m], ``Fnc = sigma_c pi Rb^2`` [N] (with a cap)."""
    c = gcm_constants(material, r_a, r_b, d0, layout)
    c[:, columns.BC_WC1] = 2.0 * material.G_f1 / material.sigma_t
    c[:, columns.BC_WC2] = 2.0 * material.G_f2 / material.tau
    if material.sigma_c is not None:
        c[:, columns.BC_FNC] = material.sigma_c * np.pi * np.minimum(r_a, r_b) ** 2
    return c


def softening_closed_forms(material, rb: float, d0: float, layout) -> dict:
    """``gcm_closed_forms`` and, for the whole bond (a point: times ``w_j``), the fracture
    energies ``G_f pi Rb^2`` [J], the critical opening and slip [m], and the elastic energy
    at strength [J] above which a fracture energy softens (below it the point is brittle)."""
    out = gcm_closed_forms(material, rb, d0, layout)
    area = math.pi * rb ** 2
    kn_t = material.E_tension * area / d0
    out.update(energy_I=material.G_f1 * area, energy_II=material.G_f2 * area,
               critical_opening=2.0 * material.G_f1 / material.sigma_t,
               critical_slip=2.0 * material.G_f2 / material.tau,
               brittle_energy_I=0.5 * out["tension"] ** 2 / kn_t,
               brittle_energy_II=0.5 * out["shear_strength"] ** 2 / out["shear"],
               compressive_cap=None if material.sigma_c is None else material.sigma_c * area)
    return out


def _softening_law(bilinear: bool, surface: bool, cap: bool) -> BondLaw:
    stiffness = normal_stiffness_bilinear if bilinear else normal_stiffness_linear

    @ti.func
    def load(bond_const: ti.template(), e):
        return _softening_load(bond_const, e, surface, cap)

    @ti.func
    def point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32, h: vec2, U_before: f64,
              bond_const: ti.template(), e):
        return _softening_point(c, w, U, fs_old, vs, vt, dt, state, h, U_before, bond_const, e, stiffness,
                                surface, cap)

    name = "gcm-softening" + "-bilinear" * bilinear + "-surface" * surface + "-cap" * cap
    return BondLaw(name, _GCM_COLUMNS, softening_constants, load, point, softening_closed_forms,
                   cracked_contact="surface" if surface else "bond", history=True)


# (bilinear, surface, cap) -> record
SOFTENING_LAWS = {(b, s, c): _softening_law(b, s, c) for b in (False, True) for s in (False, True) for c in (False, True)}
BOND_LAWS = {law.name: law for law in (GCM, GCM_BILINEAR, GCM_SURFACE, GCM_BILINEAR_SURFACE,
                                       *SOFTENING_LAWS.values())}


def bond_law_for(material, cracked_contact: str = "bond") -> BondLaw:
    """The law of a material: bilinear when its tension and compression moduli differ;
    the softening law where it has a fracture energy or a compressive cap
    (``Material.softening``: G_f1 = G_f2 = 0 without a cap is the brittle law, bit for bit);
    ``cracked_contact`` one of CRACKED_CONTACTS."""
    if cracked_contact not in CRACKED_CONTACTS:
        raise ValueError(f"cracked_contact must be one of {', '.join(CRACKED_CONTACTS)}, got {cracked_contact!r}")
    bilinear = material is not None and material.bilinear
    if material is not None and material.softening:
        return SOFTENING_LAWS[(bilinear, cracked_contact == "surface", material.sigma_c is not None)]
    if cracked_contact == "surface":
        return GCM_BILINEAR_SURFACE if bilinear else GCM_SURFACE
    return GCM_BILINEAR if bilinear else GCM


# ---------------------------------------------------------------------- unbonded contact
@ti.func
def unbonded_stiffness(E: f64, eta: f64, ri: f64, rj: f64):
    """(Kn, Ks) of an unbonded contact: eq. 19 with ``d0 = R_A + R_B``,
    ``Kn = E_c pi Rmin^2 / (R_A + R_B)``, ``Ks = eta Kn`` [N/m]."""
    rmin = ti.min(ri, rj)
    kn = E * PI * rmin * rmin / (ri + rj)
    return kn, eta * kn


@ti.func
def unbonded_force(kn: f64, ks: f64, mu: f64, overlap: f64, n: vec3, fs: vec3, vrel: vec3, dt: f64):
    """(Fn, Fs, slipped) of an unbonded contact: ``Fn = Kn overlap`` (no tension), the
    carried shear force ``fs`` [N] plus ``-Ks v_shear dt``, scaled back to Coulomb's
    ``|Fs| <= mu Fn``; ``slipped`` [J] is the friction work of the step (the carried force
    times the slip the trial spring could not hold)."""
    carried = fs
    fs -= ks * (vrel - vrel.dot(n) * n) * dt
    fn = kn * overlap
    mag = fs.norm()
    slipped = 0.0
    if mag > mu * fn:
        trial = fs
        fs *= mu * fn / mag
        if ks > 0.0:
            slipped = carried.dot(trial - fs) / ks       # as the bond points' (``_gcm_point``)
    return fn, fs, slipped


# ---------------------------------------------------------------------- motion
@ti.func
def damped_increment(force: vec3, velocity: vec3, alpha: f64, mass: f64, dt: f64) -> vec3:
    """The velocity (or spin) after one centred-difference step with local non-viscous
    damping per component (eqs. 1-3, SPEC §1): ``v += (F - alpha |F| sign(v)) / m dt``."""
    v = velocity
    for c in ti.static(range(3)):
        v[c] += (force[c] - alpha * ti.abs(force[c]) * ti.math.sign(v[c])) / mass * dt
    return v


@ti.func
def damping_work(force: vec3, v_old: vec3, v_new: vec3, alpha: f64, dt: f64) -> f64:
    """Work [J] done against local damping in one step of ``damped_increment``: its force
    ``alpha |F| sign(v_old)`` per component times the mid-step velocity ``(v_old + v_new) / 2``
    (so that ``m (v_new^2 - v_old^2) / 2`` equals the work of ``F`` minus this, exactly)."""
    work = 0.0
    for c in ti.static(range(3)):
        work += alpha * ti.abs(force[c]) * ti.math.sign(v_old[c]) * 0.5 * (v_old[c] + v_new[c]) * dt
    return work


@ti.func
def scaled_mass(stiffness: f64, alpha: f64, dt: f64) -> f64:
    """Quasi-static mass (or inertia) from the summed stiffness (eq. 17-18):
    ``m = 0.25 (1 + alpha) k dt^2``. The (1 + alpha) is ours: local damping scales the
    force by up to (1 + alpha) when it opposes the velocity, which makes the paper's 0.25
    unstable for a stiff pair (docs/engine.md, tests/test_mass_scaling.py)."""
    return 0.25 * (1.0 + alpha) * stiffness * dt * dt


@ti.func
def servo_speed(target: f64, force: f64, ksum: f64, gain: f64, vmax: f64, dt: f64) -> f64:
    """Speed of a servo-driven wall along its own normal [m/s]: the step that would close
    the force error through the wall's current contact stiffness, times the gain (< 1),
    ``v = gain (F_target - F) / (k_sum dt)``, clamped to ``vmax`` [m per step] / dt; full
    speed toward the target when nothing touches the wall. Stable for any stiffness."""
    err = target - force
    vcap = vmax / dt
    vn = vcap * ti.math.sign(err)
    if ksum > 0.0:
        vn = ti.math.clamp(gain * err / (ksum * dt), -vcap, vcap)
    return vn
