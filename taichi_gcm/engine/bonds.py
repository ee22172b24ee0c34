"""The bond phase of the step kernel (kernels.advance; paper eqs. 4-13, SPEC §1-2): per bond,
the 3D-GCM contact: the frame update (the incremental rotation of the bond's in-plane axis),
the local points' kinematics, the bond law of ``Features.bond_law`` at each point (laws/),
the crack records, and the bond's resultant force and the moments on both particles
(derived from the point forces).

Shear forces are stored in the bond's own in-plane frame ``(s, t)``. The frame is
rotated every step by the bond's incremental rotation (the exact rotation taking the
old normal to the new one, then the twist ``((w_A + w_B)/2 . n) dt`` about ``n``),
which is exactly the rotation SPEC §2 prescribes for the stored shear force: keeping
the components in the rotating frame applies it for free.
"""
from collections import namedtuple

import taichi as ti

from taichi_gcm.engine.columns import (BC_RB, B_E, B_F, B_MA, B_MB, B_N, B_S, FL_BLOW_KIND, FL_BLOW_PARTICLE,
                                       FL_BLOW_STEP, FL_FROZEN, FL_LOG_COUNT, FL_LOG_OVERFLOW, FL_TENSION,
                                       PC_R, PI_STATE, PI_STEP, PT_D, PT_FS, PT_FT, PT_U, PT_WP, P_V, P_W,
                                       P_X)
from taichi_gcm.engine.schema import BLOW_BOND, POINT_INTACT, POINT_SOFTENING, POINT_TENSION
from taichi_gcm.engine.fields import f64, vec2, vec3, vec6
from taichi_gcm.engine.laws import rotate_frame

# layouts with more points than this run a loop instead of unrolled code (compile time)
UNROLL_POINTS = 8
# a bond whose normal turns by more than 60 deg in one step is a blow-up (BLOW_BOND)
BOND_TURN_COS = 0.5

# Groups of a bond point's arguments, passed to the ti.funcs as ``ti.template()``: records
# made at compile time of the caller's values and arrays, read by name (no copies, the same
# compiled code as the flat argument lists)
# the per-bond arrays a point reads and writes
PointArrays = namedtuple("PointArrays", "bond_const point_f point_int flags log")
# the bond's frame (unit normal n, in-plane axes s, t) and its contact point x0 [m]
BondFrame = namedtuple("BondFrame", "n s t x0")
# the relative motion at x0 in the frame (eq. 8): the velocity's components (c0n, c0s, c0t)
# [m/s] and the spin difference's terms of a point's velocity along s (csn, cst: n, t) and
# along t (ctn, cts: n, s) [rad/s]
BondMotion = namedtuple("BondMotion", "c0n c0s c0t csn cst ctn cts")


@ti.func
def law_point(e, j, consts, wj, U, vs, vt, dt, law: ti.template(), arrays: ti.template()):
    """The bond ``law``'s point (laws.BondLaw.point) at point j of bond e (``arrays``: PointArrays).

    A point that cracks in tension loses, in the energy budget, the energy of the step's
    midpoint, ``sqrt(E_before E_trial)`` (``1/2 kn U_old U`` for a normal spring), not its trial
    energy: the particles' work pairs the force before the step with the travel into the crack
    (docs/engine.md, "Energy budget"); without it, each crack leaves half a step of work undone,
    which grows with the step's travel in a post-peak cascade (5.7% of W on ``small``). Only
    ``energy`` changes; unused, the second call is compiled out."""
    fs_old = vec2(arrays.point_f[e, j, PT_FS], arrays.point_f[e, j, PT_FT])
    Fn, fs, state, cracked, energy = law.point(consts, wj, U, fs_old, vs, vt, dt, arrays.point_int[e, j, PI_STATE])
    if cracked != 0 and state == POINT_TENSION:
        _, _, _, _, before = law.point(consts, wj, arrays.point_f[e, j, PT_U], fs_old, 0.0, 0.0, dt, POINT_INTACT)
        energy[0] = ti.sqrt(before[2] * (energy[0] + energy[2])) - energy[2]
    return Fn, fs, state, cracked, energy


@ti.func
def law_point_history(e, j, consts, wj, U, vs, vt, dt, law: ti.template(), arrays: ti.template()):
    """``law_point`` of a law with a point history (laws.BondLaw.history), the columns point_f
    (PT_D, PT_WP) only its scenes allocate: read only for a POINT_SOFTENING point (an intact
    one has none: zeros), written only where the point softens or cracks; a point that starts
    softening gets its state here (a crack's is written by the caller, with its record). The
    approach before the step goes with it (the law's energy terms: the step's midpoint)."""
    point_f, point_int = ti.static(arrays.point_f, arrays.point_int)
    state0 = point_int[e, j, PI_STATE]
    h = vec2(0.0, 0.0)
    if state0 == POINT_SOFTENING:
        h = vec2(point_f[e, j, PT_D], point_f[e, j, PT_WP])
    Fn, fs, state, cracked, energy, h = law.point(consts, wj, U, vec2(point_f[e, j, PT_FS], point_f[e, j, PT_FT]),
                                                  vs, vt, dt, state0, h, point_f[e, j, PT_U], arrays.bond_const, e)
    if state == POINT_SOFTENING or cracked != 0:
        point_f[e, j, PT_D] = h[0]
        point_f[e, j, PT_WP] = h[1]
        if state != state0 and cracked == 0:
            point_int[e, j, PI_STATE] = state
    return Fn, fs, state, cracked, energy


LAW_POINT = {False: law_point, True: law_point_history}          # by BondLaw.history, under ti.static


@ti.func
def bond_point(e, j, layout: ti.template(), R, frame: ti.template(), motion: ti.template(), dt, step, consts,
               law: ti.template(), arrays: ti.template()):
    """Local point j of bond e of radius R [m]: kinematics (eq. 8-10) from the bond's
    ``frame`` (BondFrame) and relative ``motion`` (BondMotion), the bond ``law``'s point
    (trial forces, eq. 11-12, and the point law, with the bond's ``consts`` from
    ``law.load``), the crack record (``arrays``: PointArrays). Returns its contributions (Fn, Fs_s, Fs_t, t Fn, s Fn,
    s Fs_t - t Fs_s) to the bond's resultant, and its energy terms (laws: released, slipped,
    stored [J])."""
    pa = R * layout[j, 0]
    pb = R * layout[j, 1]
    wj = layout[j, 2]
    point_f, point_int, flags, log = ti.static(arrays.point_f, arrays.point_int, arrays.flags, arrays.log)
    # point velocity v_j = v0 + dw x (pa s + pb t), in the bond frame
    vn = motion.c0n + pa * motion.csn + pb * motion.ctn
    vs = motion.c0s + pb * motion.cts
    vt = motion.c0t + pa * motion.cst
    U = point_f[e, j, PT_U] - vn * dt                           # approach > 0
    Fn, fs, state, cracked, energy = ti.static(LAW_POINT[law.history])(e, j, consts, wj, U, vs, vt, dt, law, arrays)
    point_f[e, j, PT_U] = U
    point_f[e, j, PT_FS] = fs[0]
    point_f[e, j, PT_FT] = fs[1]
    if cracked:
        point_int[e, j, PI_STATE] = state
        point_int[e, j, PI_STEP] = step
        ti.atomic_add(flags[FL_TENSION + state - POINT_TENSION], 1)
        slot = ti.atomic_add(flags[FL_LOG_COUNT], 1)
        if slot < log.shape[0]:
            xj = frame.x0 + pa * frame.s + pb * frame.t
            log[slot, 0] = e
            log[slot, 1] = j
            log[slot, 2] = state
            log[slot, 3] = step
            for c in ti.static(range(3)):
                log[slot, 4 + c] = xj[c]
                log[slot, 7 + c] = frame.n[c]
        else:
            flags[FL_LOG_OVERFLOW] = 1
    return vec6(Fn, fs[0], fs[1], pb * Fn, pa * Fn, pa * fs[1] - pb * fs[0]), energy


@ti.func
def bond_phase(model: ti.template(), state: ti.template(), dt: f64, step: ti.i32, features: ti.template()):
    """Per bond: the 3D-GCM contact. Writes the force on B and the moments on A and on B
    about their centres into ``bond_vec`` [N, N m]; cracks are appended to ``log``.
    ``model``, ``state``: the step's arrays (fields.StepModel, StepState)."""
    bond_ab, bond_const, layout, particle_const = ti.static(model.bond_ab, model.bond_const, model.layout,
                                                            model.particle_const)
    particle, bond_vec, point_f, point_int, flags, log = ti.static(state.particle, state.bond_vec, state.point_f,
                                                                   state.point_int, state.flags, state.log)
    n_points = ti.static(features.n_points)
    if ti.static(features.serial):
        ti.loop_config(serialize=True)
    for e in range(bond_ab.shape[0]):
        if flags[FL_FROZEN] != 0:
            continue
        a, b = bond_ab[e, 0], bond_ab[e, 1]
        xa, xb = particle[a, P_X], particle[b, P_X]
        va, vb = particle[a, P_V], particle[b, P_V]
        wa, wb = particle[a, P_W], particle[b, P_W]
        ra, rb = particle_const[a, PC_R], particle_const[b, PC_R]
        dvec = xb - xa
        d = dvec.norm()
        n = dvec / d                                            # eq. 4
        n_old = bond_vec[e, B_N]
        turn = n_old.dot(n)
        if turn < BOND_TURN_COS or ti.math.isnan(turn):
            # the centre line turned by more than 60 deg in one step: the centres were
            # pushed through (or right next to) each other, and the bond frame and its
            # incremental rotation mean nothing any more; stop instead of integrating it
            ti.atomic_min(flags[FL_BLOW_STEP], step)
            ti.atomic_min(flags[FL_BLOW_PARTICLE], a)
            ti.atomic_max(flags[FL_BLOW_KIND], BLOW_BOND)
        twist = 0.5 * (wa + wb).dot(n) * dt
        s = rotate_frame(n_old, n, bond_vec[e, B_S], twist)
        t = n.cross(s)
        bond_vec[e, B_N] = n
        bond_vec[e, B_S] = s
        d_a = ra - 0.5 * (ra + rb - d)                         # |x0 - xA|, eq. 5
        d_b = d - d_a                                           # |x0 - xB|
        x0 = xa + d_a * n
        # relative velocity at x0 (eq. 8): v0 = vB - vA - (d_b wB + d_a wA) x n, and the
        # spin difference dw, both projected on the bond frame (s, t, n right-handed,
        # so (dw x s).n = -dw.t, (dw x s).t = dw.n, (dw x t).n = dw.s, (dw x t).s = -dw.n)
        dv = vb - va
        wl = d_b * wb + d_a * wa
        dw = wb - wa
        c0n = dv.dot(n)
        c0s = dv.dot(s) - wl.dot(t)
        c0t = dv.dot(t) + wl.dot(s)
        dwn = dw.dot(n)
        csn, cst = -dw.dot(t), dwn
        ctn, cts = dw.dot(s), -dwn
        consts = features.bond_law.load(bond_const, e)
        R = bond_const[e, BC_RB]
        arrays = ti.static(PointArrays(bond_const, point_f, point_int, flags, log))
        frame = ti.static(BondFrame(n, s, t, x0))
        motion = ti.static(BondMotion(c0n, c0s, c0t, csn, cst, ctn, cts))
        acc = vec6(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        lost = vec3(0.0, 0.0, 0.0)
        if ti.static(n_points <= UNROLL_POINTS):
            for j in ti.static(range(n_points)):
                part, energy = bond_point(e, j, layout, R, frame, motion, dt, step, consts, features.bond_law, arrays)
                acc += part
                lost += energy
        else:
            for j in range(n_points):
                part, energy = bond_point(e, j, layout, R, frame, motion, dt, step, consts, features.bond_law, arrays)
                acc += part
                lost += energy
        if ti.static(features.energy):
            if lost[0] != 0.0 or lost[1] != 0.0:               # most bonds, most steps: nothing
                bond_vec[e, B_E] += vec3(lost[0], lost[1], 0.0)
        sum_fn, sum_fss, sum_fst, sum_bfn, sum_afn, sum_twist = acc[0], acc[1], acc[2], acc[3], acc[4], acc[5]
        F = sum_fn * n + sum_fss * s + sum_fst * t               # eq. 13-14, on B
        Mc = sum_bfn * s - sum_afn * t + sum_twist * n          # sum_j r_j x F_j
        nxF = sum_fss * t - sum_fst * s                         # n x F
        bond_vec[e, B_F] = F
        bond_vec[e, B_MA] = -(d_a * nxF + Mc)                   # (x0 - xA) x F = d_a n x F
        bond_vec[e, B_MB] = Mc - d_b * nxF                      # (x0 - xB) x F = -d_b n x F
