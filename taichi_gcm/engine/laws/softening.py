"""The softening 3D-GCM point law (the paper's conclusion: "softening at the contact level"),
as pure ``ti.func``s, and its host side (``softening_constants``, ``softening_closed_forms``);
its bond-law records are in registry.py (``SOFTENING_LAWS``).

A local point of normal stiffness ``kn`` and shear stiffness ``ks``, tensile strength ``Fnt``
and cohesion ``Fs`` (eq. 19-20, weighted, SPEC §2) and friction ``mu``:

* elastic with the original stiffnesses, ``Fn = kn U`` in compression and
  ``Fn = min(kn (U + w_p), 0)`` in tension (``w_p >= 0`` the plastic crack opening: a point
  pulled apart and let go stays open by ``w_p``, and its faces push again from ``U = 0``, as a
  cracked point's do, SPEC §2);
* strength: the brittle law's Mohr-Coulomb with tension cut-off (paper Figure 2), both
  cohesive terms scaled by ``1 - D``: ``T = -Fn <= (1 - D) Fnt`` and
  ``|Fs| <= (1 - D) Fs + mu <Fn>`` (``<Fn> = max(Fn, 0)``, with the optional cap
  ``min(<Fn>, Fnc)``); a point that reaches it first (``D = 0``) passes the same test as today;
* softening, linear in the plastic displacements: the return to the envelope opens the crack
  by ``dw`` (tension) and slides it by ``ds`` (shear, no dilation), and
  ``dD = dw / w_c1 + ds / w_c2`` with ``w_c1 = 2 G_f1 / sigma_t``, ``w_c2 = 2 G_f2 / tau``.
  In pure mode I the tensile force falls linearly from ``Fnt`` to 0 as ``w_p`` goes from 0 to
  ``w_c1``: the point dissipates ``Fnt w_c1 / 2 = G_f1 w_j pi Rb^2``; in pure mode II the
  cohesion dissipates ``G_f2 w_j pi Rb^2`` (friction ``mu <Fn>`` dissipates on top, as today);
* mixed mode: along a proportional path the rule spends the fractions ``G_I / G_f1`` and
  ``G_II / G_f2`` of the two energies with ``G_I / G_f1 + G_II / G_f2 = 1``: the linear
  criterion of rock fracture mechanics (Shen & Stephansson 1994's F-criterion; a power law of
  exponent 1), the lower bound of the power-law family, and the one whose return is linear in
  ``dD``: the step solves it exactly, ``dD = (p a + q b) / (1 - p Fnt - q Fs)`` with the excesses
  ``a``, ``b`` over the envelope and ``p = 1 / (kn w_c1)``, ``q = 1 / (ks w_c2)`` of the active
  branches (no lag of a step, no iteration; a branch that the shrinking envelope activates
  within the step is added and the step solved once more);
* a point past its strength is POINT_SOFTENING (not a crack: neither logged nor counted); only
  such a point's history is read and written (bonds.law_point_history), so the intact
  points of a softening scene cost what the brittle law's do, plus a few flops;
* when ``D`` reaches 1 within a step, or the point cannot soften (``1 - p Fnt - q Fs <= 0``: the
  elastic energy a point holds at its strength, ``sigma_t^2 d0 / (2 E_c)`` per unit area in
  mode I, exceeds ``G_f``, a snap-back no point under displacement control can follow; or
  ``G_f = 0``), it cracks, in that step, exactly as the brittle point does: state
  POINT_TENSION (the tension branch active) or POINT_SHEAR, logged and counted then, and from
  then on a compression-and-friction point exactly like today's cracked point.

Why linear softening: the cohesive-crack law of Hillerborg (1976) in its simplest form; it
has a finite critical opening (an exponential law never ends, so a point would never become a
cracked contact and never be logged); the step's return is exact; and its one parameter per
mode is the fracture energy. Why plasticity (elastic unloading) rather than a secant damage:
the stored shear force is incremental (eqs. 11-12), which a plastic return keeps as it is; the
friction term stays whole while the cohesion softens; and the stored energy is the springs'
``Fn^2 / 2 kn + |Fs|^2 / 2 ks``, as for every other point.

Energy per step (laws' ``(released, slipped, stored)``): a softening step releases the work
of the cohesion along its envelope, ``(dw Fnt + ds Fs) (1 - D - dD / 2)`` (exact: the envelope
is linear over the step), and slips ``ds mu <Fn>`` (friction); so a pulled or sheared point
releases ``G_f w_j pi Rb^2`` in all, to round-off. The step it cracks loses, as the brittle
point's, its trial elastic energy minus the cracked point's, of which the friction ``mu Fn``
times the slip of that return is slipped and the rest released (a tension crack: the energy of
the step's midpoint, ``sqrt(E_before E_trial)``, as the brittle law's, ``_softening_point``);
a cracked point slips the force before the step times the slip (bond._gcm_point).
"""
import math

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import f64, vec2, vec3
from taichi_gcm.engine.laws.bond import gcm_closed_forms, gcm_constants, spring_energy


@ti.func
def softening_normal_force(U, wp, kn):
    """The elastic normal force [N] of a point of approach ``U`` [m] and plastic opening
    ``wp`` [m]: ``kn U`` in compression, ``min(kn (U + wp), 0)`` in tension."""
    Fn = kn * U
    if U < 0.0:
        Fn = ti.min(kn * (U + wp), 0.0)
    return Fn


@ti.func
def damage_step(a, b, ta, sa, kn, ks, fnt, fs_j, wc1, wc2):
    """The damage increment ``dD`` [-] of a step whose tension (``ta``) and shear (``sa``)
    branches are active with excesses ``a``, ``b`` [N] over the envelope at the old ``D``
    (linear mixed-mode rule, exact); -1 where the point cannot soften (snap-back, or a zero
    critical displacement of an active branch): it cracks."""
    p, q, ok = 0.0, 0.0, 1
    if ta != 0:
        if wc1 > 0.0:
            p = 1.0 / (kn * wc1)
        else:
            ok = 0
    if sa != 0:
        if wc2 > 0.0:
            q = 1.0 / (ks * wc2)
        else:
            ok = 0
    den = 1.0 - p * fnt - q * fs_j
    x = -1.0
    if ok != 0 and den > 0.0:
        x = (p * a + q * b) / den
    return x


@ti.func
def softening_point_law(U, fs, fs_old, state, h, kn, ks, fnt, fs_j, mu, fnc, gap, bond_const: ti.template(), e,
                        surface: ti.template(), cap: ti.template()):
    """The softening local-point law (module docstring).

    U, fs  : accumulated approach [m] (compression > 0), trial shear force in the bond frame [N]
    fs_old : the shear force before the step [N] (a cracked point's friction work, as laws')
    state  : POINT_INTACT / POINT_SOFTENING / POINT_TENSION / POINT_SHEAR / POINT_SLIT
    h      : the point's history (D [-], w_p [m]) before the step (zeros for POINT_INTACT)
    kn, ks : the point's stiffnesses [N/m]; fnt, fs_j : its tensile strength and cohesion [N]
    fnc    : the cap [N]; gap, surface : where a cracked point pushes again (laws.point_law)
    bond_const, e : the bond's constants, of which the critical opening and slip [m]
             (BC_WC1, BC_WC2; 0: brittle in that mode) are read only where the point yields
             (read once per bond, as the others, they cost ~10% of a step in SoA fields: two
             more memory streams for a value that most steps never need)
    Returns (Fn, fs, state, cracked_now, (D, w_p), (released, slipped) [J])."""
    D, wp = h[0], h[1]
    Fn = kn * U
    fs_trial = fs
    cracked_now = 0
    released, slipped = 0.0, 0.0
    # the strength test: an intact point's is the brittle law's (D = 0, w_p = 0), the common
    # case at the brittle law's cost; a softening point's uses its history
    press = ti.max(Fn, 0.0)
    if ti.static(cap):
        press = ti.min(press, fnc)
    yields = 0
    if state == schema.POINT_INTACT:
        if Fn < -fnt or fs.norm() > fs_j + mu * press:
            yields = 1
    elif state == schema.POINT_SOFTENING:
        Fn = softening_normal_force(U, wp, kn)
        press = ti.max(Fn, 0.0)
        if ti.static(cap):
            press = ti.min(press, fnc)
        if -Fn > (1.0 - D) * fnt or fs.norm() > (1.0 - D) * fs_j + mu * press:
            yields = 1
    fn_trial = Fn
    if yields != 0:
        wc1, wc2 = bond_const[e, columns.BC_WC1], bond_const[e, columns.BC_WC2]
        fric = mu * press
        mag = fs.norm()
        a = -Fn - (1.0 - D) * fnt                       # tension beyond the (softened) strength
        b = mag - ((1.0 - D) * fs_j + fric)              # shear beyond it
        ta, sa = ti.cast(a > 0.0, ti.i32), ti.cast(b > 0.0, ti.i32)
        if ta != 0 or sa != 0:
            x = damage_step(a, b, ta, sa, kn, ks, fnt, fs_j, wc1, wc2)
            if x >= 0.0:
                # a branch the shrinking envelope reaches within the step joins it, and the
                # step is solved again (a branch that only this second solve would add waits
                # for the next step: rarer still, and off by its share of one step's dD)
                ta2 = ti.max(ta, ti.cast(a + fnt * x > 0.0, ti.i32))
                sa2 = ti.max(sa, ti.cast(b + fs_j * x > 0.0, ti.i32))
                if ta2 != ta or sa2 != sa:
                    ta, sa = ta2, sa2
                    x = damage_step(a, b, ta, sa, kn, ks, fnt, fs_j, wc1, wc2)
            if x < 0.0 or x >= 1.0 - D:
                state = ti.select(ta != 0, schema.POINT_TENSION, schema.POINT_SHEAR)
                cracked_now = 1
                D = 1.0
            else:
                dw, ds = 0.0, 0.0                       # plastic opening and slip of the step [m]
                if ta != 0:
                    dw = (a + fnt * x) / kn
                    wp += dw
                    Fn = -(1.0 - D - x) * fnt
                if sa != 0:
                    ds = (b + fs_j * x) / ks
                    fs = fs * (((1.0 - D - x) * fs_j + fric) / mag)
                # the work of the cohesion along its envelope (linear in D, itself linear in the
                # plastic displacements: exact) and of friction
                released = (dw * fnt + ds * fs_j) * (1.0 - D - 0.5 * x)
                slipped = ds * fric
                D += x
                state = schema.POINT_SOFTENING
    if state != schema.POINT_INTACT and state != schema.POINT_SOFTENING:
        Fn = kn * U
        if ti.static(surface):
            Fn = kn * (U - gap)
        Fn = ti.max(Fn, 0.0)
        limit = mu * Fn
        if limit <= 0.0:
            fs = vec2(0.0, 0.0)
        else:
            m = fs.norm()
            if m > limit:
                fs = fs * (limit / m)
        lost = fs_trial.norm_sqr() - fs.norm_sqr()
        if cracked_now != 0:
            # the friction that resists the slip of the crack's own return is friction work
            if limit > 0.0 and lost > 0.0:
                slipped = limit * (fs_trial.norm() - fs.norm()) / ks
            released = 0.5 * (fn_trial * fn_trial - Fn * Fn) / kn + 0.5 * lost / ks - slipped
        elif lost > 0.0:
            slipped = fs_old.dot(fs_trial - fs) / ks    # the force before the step times the slip
    return Fn, fs, state, cracked_now, vec2(D, wp), vec2(released, slipped)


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
    ``sqrt(E_before E_trial)`` minus what it keeps, as bonds.law_point has the brittle law's."""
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
