"""The step kernel of the 3D-GCM engine (paper sections 2.1-2.3, SPEC sections 2-3).

A step is one kernel launch (``advance``) of three phases:

* ``integrate_phase``: wall reactions (deterministic per-wall sums, walls.py), then per particle
  a gather of its bonds' and contacts' forces through CSR incidence lists (no float
  atomics, so a run is bit-for-bit repeatable), wall contacts, the mass scaling of eqs.
  17-18, local non-viscous damping (eqs. 1-3) and the centred-difference update; then the
  walls move (servo, walls.py);
* ``bond_phase``: per bond, the 3D-GCM contact (eqs. 4-13): frame update, local-point
  kinematics, the bond law (``Features.bond_law``), and the bond's resultant force and the
  moments on both particles (SPEC §1: moments derived from the point forces);
* ``contact_phase`` (contacts.py): unbonded frictional contacts of the candidate pairs
  found by the grid search.

The laws themselves are in laws.py; this module holds the kinematics, gathers and
bookkeeping around them. The arrays are declared in schema.py (columns, units). The hot
arrays arrive as ``ti.ndarray``s (one compiled kernel serves every scene) or as Taichi
fields (``make_advance(fields.FIELD_HOT)``); the others are always ndarrays. The one
static template argument, ``features`` (features.Features), compiles out what a scene
does not use (point count, bond law, quasi-static or dynamic masses, walls, servo,
unbonded contacts, applied forces). ``step_args`` assembles the arguments by name.

Shear forces are stored in the bond's own in-plane frame ``(s, t)``. The frame is
rotated every step by the bond's incremental rotation (the exact rotation taking the
old normal to the new one, then the twist ``((w_A + w_B)/2 . n) dt`` about ``n``),
which is exactly the rotation SPEC §2 prescribes for the stored shear force: keeping
the components in the rotating frame applies it for free.
"""
import inspect

import taichi as ti

from taichi_gcm.engine.columns import (BC_RB, B_E, B_F, B_MA, B_MB, B_N, B_S, CC_SKIN, CV_E, CV_F, CV_K,
                                       CV_MI, CV_MJ, FL_BLOW_KIND, FL_BLOW_PARTICLE, FL_BLOW_STEP, FL_FROZEN,
                                       FL_LOG_COUNT, FL_LOG_OVERFLOW, FL_OVERRUN, FL_REBUILD, FL_TENSION,
                                       PC_INERTIA, PC_KTH_BONDS, PC_KT_BONDS, PC_MASS, PC_R, PI_STATE,
                                       PI_STEP, PT_D, PT_FS, PT_FT, PT_U, PT_WP, P_E, P_E0, P_EW, P_F,
                                       P_FEXT, P_M, P_V, P_W, P_X, P_XREF, WC_KMOD, WG_N, W_X)
from taichi_gcm.engine.schema import (BLOW_BOND, BLOW_NAN, BLOW_RUNAWAY, BLOW_UNRESISTED, HOT_MODEL,
                                      HOT_STATE, POINT_INTACT, POINT_SOFTENING, POINT_TENSION)
from taichi_gcm.engine.contacts import contact_phase
from taichi_gcm.engine.fields import STORAGES, f64, nd_f, nd_f2, nd_i, nd_i2, nd_v3_2, vec2, vec3, vec6
from taichi_gcm.engine.laws import damped_increment, damping_work, rotate_frame, scaled_mass, wall_contact
from taichi_gcm.engine.walls import last_step_edge_work, move_walls, touch, wall_reactions

# layouts with more points than this run a loop instead of unrolled code (compile time)
UNROLL_POINTS = 8
# a bond whose normal turns by more than 60 deg in one step is a blow-up (BLOW_BOND)
BOND_TURN_COS = 0.5


@ti.func
def law_point(e, j, consts, wj, U, vs, vt, dt, law: ti.template(), bond_const: ti.template(), point_f: ti.template(),
              point_int: ti.template()):
    """The bond ``law``'s point (laws.BondLaw.point) at point j of bond e.

    A point that cracks in tension loses, in the energy budget, the energy of the step's
    midpoint, ``sqrt(E_before E_trial)`` (``1/2 kn U_old U`` for a normal spring), not its trial
    energy: the particles' work pairs the force before the step with the travel into the crack
    (docs/engine.md, "Energy budget"); without it, each crack leaves half a step of work undone,
    which grows with the step's travel in a post-peak cascade (5.7% of W on ``small``). Only
    ``energy`` changes; unused, the second call is compiled out."""
    fs_old = vec2(point_f[e, j, PT_FS], point_f[e, j, PT_FT])
    Fn, fs, state, cracked, energy = law.point(consts, wj, U, fs_old, vs, vt, dt, point_int[e, j, PI_STATE])
    if cracked != 0 and state == POINT_TENSION:
        _, _, _, _, before = law.point(consts, wj, point_f[e, j, PT_U], fs_old, 0.0, 0.0, dt, POINT_INTACT)
        energy[0] = ti.sqrt(before[2] * (energy[0] + energy[2])) - energy[2]
    return Fn, fs, state, cracked, energy


@ti.func
def law_point_history(e, j, consts, wj, U, vs, vt, dt, law: ti.template(), bond_const: ti.template(),
                      point_f: ti.template(), point_int: ti.template()):
    """``law_point`` of a law with a point history (laws.BondLaw.history), the columns point_f
    (PT_D, PT_WP) only its scenes allocate: read only for a POINT_SOFTENING point (an intact
    one has none: zeros), written only where the point softens or cracks; a point that starts
    softening gets its state here (a crack's is written by the caller, with its record). The
    approach before the step goes with it (the law's energy terms: the step's midpoint)."""
    state0 = point_int[e, j, PI_STATE]
    h = vec2(0.0, 0.0)
    if state0 == POINT_SOFTENING:
        h = vec2(point_f[e, j, PT_D], point_f[e, j, PT_WP])
    Fn, fs, state, cracked, energy, h = law.point(consts, wj, U, vec2(point_f[e, j, PT_FS], point_f[e, j, PT_FT]),
                                                  vs, vt, dt, state0, h, point_f[e, j, PT_U], bond_const, e)
    if state == POINT_SOFTENING or cracked != 0:
        point_f[e, j, PT_D] = h[0]
        point_f[e, j, PT_WP] = h[1]
        if state != state0 and cracked == 0:
            point_int[e, j, PI_STATE] = state
    return Fn, fs, state, cracked, energy


LAW_POINT = {False: law_point, True: law_point_history}          # by BondLaw.history, under ti.static


@ti.func
def bond_point(e, j, layout: ti.template(), R, c0n, c0s, c0t, csn, cst, ctn, cts, n, s, t, x0,
               dt, step, consts, law: ti.template(), bond_const: ti.template(), point_f: ti.template(),
               point_int: ti.template(), flags: ti.template(), log: ti.template()):
    """Local point j of bond e: kinematics (eq. 8-10), the bond ``law``'s point (trial
    forces, eq. 11-12, and the point law, with the bond's ``consts`` from ``law.load``),
    the crack record. Returns its contributions (Fn, Fs_s, Fs_t, t Fn, s Fn,
    s Fs_t - t Fs_s) to the bond's resultant, and its energy terms (laws: released, slipped,
    stored [J])."""
    pa = R * layout[j, 0]
    pb = R * layout[j, 1]
    wj = layout[j, 2]
    # point velocity v_j = v0 + dw x (pa s + pb t), in the bond frame
    vn = c0n + pa * csn + pb * ctn
    vs = c0s + pb * cts
    vt = c0t + pa * cst
    U = point_f[e, j, PT_U] - vn * dt                           # approach > 0
    Fn, fs, state, cracked, energy = ti.static(LAW_POINT[law.history])(e, j, consts, wj, U, vs, vt, dt, law,
                                                                       bond_const, point_f, point_int)
    point_f[e, j, PT_U] = U
    point_f[e, j, PT_FS] = fs[0]
    point_f[e, j, PT_FT] = fs[1]
    if cracked:
        point_int[e, j, PI_STATE] = state
        point_int[e, j, PI_STEP] = step
        ti.atomic_add(flags[FL_TENSION + state - POINT_TENSION], 1)
        slot = ti.atomic_add(flags[FL_LOG_COUNT], 1)
        if slot < log.shape[0]:
            xj = x0 + pa * s + pb * t
            log[slot, 0] = e
            log[slot, 1] = j
            log[slot, 2] = state
            log[slot, 3] = step
            for c in ti.static(range(3)):
                log[slot, 4 + c] = xj[c]
                log[slot, 7 + c] = n[c]
        else:
            flags[FL_LOG_OVERFLOW] = 1
    return vec6(Fn, fs[0], fs[1], pb * Fn, pa * Fn, pa * fs[1] - pb * fs[0]), energy


@ti.func
def bond_phase(bond_ab: ti.template(), bond_const: ti.template(), layout: ti.template(),
               particle_const: ti.template(), particle: ti.template(), dt: f64, step: ti.i32,
               features: ti.template(), bond_vec: ti.template(), point_f: ti.template(), point_int: ti.template(),
               flags: ti.template(), log: ti.template()):
    """Per bond: the 3D-GCM contact. Writes the force on B and the moments on A and on B
    about their centres into ``bond_vec`` [N, N m]; cracks are appended to ``log``."""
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
        acc = vec6(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        lost = vec3(0.0, 0.0, 0.0)
        if ti.static(n_points <= UNROLL_POINTS):
            for j in ti.static(range(n_points)):
                part, energy = bond_point(e, j, layout, R, c0n, c0s, c0t, csn, cst, ctn, cts, n, s, t, x0,
                                          dt, step, consts, features.bond_law, bond_const,
                                          point_f, point_int, flags, log)
                acc += part
                lost += energy
        else:
            for j in range(n_points):
                part, energy = bond_point(e, j, layout, R, c0n, c0s, c0t, csn, cst, ctn, cts, n, s, t, x0,
                                          dt, step, consts, features.bond_law, bond_const,
                                          point_f, point_int, flags, log)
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


@ti.func
def gather(i, csr: ti.template(), bond_vec: ti.template(), contact_csr: ti.template(),
           contact_vec: ti.template(), particle_const: ti.template(), features: ti.template()):
    """Force [N], moment [N m] and eq. 18 stiffness sums (k_t [N/m], k_theta [N m]) of
    particle i's bonds and unbonded contacts, in CSR order (no float atomics), and the
    friction work [J] of the last step of the contacts where it is the i side (with
    ``features.energy``)."""
    n_particles = particle_const.shape[0]
    slipped = 0.0
    f = vec3(0.0, 0.0, 0.0)
    m = vec3(0.0, 0.0, 0.0)
    # the bonds' eq. 18 stiffness sums are constant: summed once at finalize in this
    # same CSR order (same bits), so the gather reads only the bonds' forces
    kt, kth = particle_const[i, PC_KT_BONDS], particle_const[i, PC_KTH_BONDS]
    for k in range(csr[i], csr[i + 1]):
        code = csr[n_particles + 1 + k]
        e = code >> 1
        if code & 1:
            f += bond_vec[e, B_F]
            m += bond_vec[e, B_MB]
        else:
            f -= bond_vec[e, B_F]
            m += bond_vec[e, B_MA]
    if ti.static(features.contacts):
        for k in range(contact_csr[i], contact_csr[i + 1]):
            code = contact_csr[n_particles + 1 + k]
            c = code >> 1
            ck = contact_vec[c, CV_K]
            kt += ck[0]
            if code & 1:
                f += contact_vec[c, CV_F]
                m += contact_vec[c, CV_MJ]
                kth += ck[2]
            else:
                f -= contact_vec[c, CV_F]
                m += contact_vec[c, CV_MI]
                kth += ck[1]
                if ti.static(features.energy):
                    slipped += contact_vec[c, CV_E][0]
    return f, m, kt, kth, slipped


@ti.func
def integrate_phase(csr: ti.template(), bond_vec: ti.template(), contact_csr: ti.template(),
                    contact_vec: ti.template(), contact_const: ti.template(), particle_const: ti.template(),
                    particle_kind: ti.template(), wall_geom: ti.template(), wall_const: ti.template(),
                    dt: f64, alpha: f64, max_move: f64, step: ti.i32, features: ti.template(),
                    particle: ti.template(), wall: ti.template(), flags: ti.template(),
                    wall_load: ti.template(), wall_lists: ti.template()):
    """Wall reactions, then per particle: gather, wall contacts, scaled or real masses,
    damping and the centred-difference update; then the walls move.
    ``particle[:, P_F/P_M]`` keep the contact force and moment of the step."""
    n_walls = wall.shape[0]
    n_particles = particle.shape[0]
    if ti.static(features.walls):
        wall_reactions(particle, particle_const, wall, wall_geom, wall_const, wall_lists, features, wall_load)
    if ti.static(features.serial):
        ti.loop_config(serialize=True)
    for i in range(n_particles):
        if flags[FL_FROZEN] != 0:
            continue
        f, m, kt, kth, slipped = gather(i, csr, bond_vec, contact_csr, contact_vec, particle_const, features)
        x = particle[i, P_X]
        r = particle_const[i, PC_R]
        edge = 0.0                                        # panel_edge_work of the last step (energy)
        if ti.static(features.walls):
            n_cand = (wall_lists.shape[0] - n_walls - n_particles - 2) // 2
            base = n_walls + 1 + n_cand
            for k in range(wall_lists[base + i], wall_lists[base + i + 1]):
                w = wall_lists[base + n_particles + 1 + k]
                ov, weight = touch(x, r, w, wall[w, W_X], wall_geom, wall_const)
                if ov > 0.0 and weight > 0.0:
                    fn, kw = wall_contact(ov, wall_const[w, WC_KMOD], r)
                    f += (weight * fn) * wall_geom[w, WG_N]
                    kt += 2.0 * (weight * kw)
                if ti.static(features.energy):
                    edge += last_step_edge_work(x, particle[i, P_V], r, ov, weight, w, dt, wall, wall_geom,
                                                wall_const)
        f_last, m_last = vec3(0.0, 0.0, 0.0), vec3(0.0, 0.0, 0.0)   # the last step's (energy, scaled masses)
        if ti.static(features.energy and features.quasi_static):
            f_last, m_last = particle[i, P_F], particle[i, P_M]
        particle[i, P_F] = f
        particle[i, P_M] = m
        if ti.static(features.external):
            f += particle[i, P_FEXT]
        v = particle[i, P_V]
        om = particle[i, P_W]
        unresisted = 0
        damped, kinetic, driven, rescaled = 0.0, 0.0, 0.0, 0.0     # energy terms (features.energy)
        if particle_kind[i] == 0:
            mass, inertia = particle_const[i, PC_MASS], particle_const[i, PC_INERTIA]
            if ti.static(features.quasi_static):
                mass = scaled_mass(kt, alpha, dt)
                inertia = scaled_mass(kth, alpha, dt)
                if ti.static(features.external):
                    # an applied force on a particle with no bond, contact or wall: there is
                    # no static solution and a zero scaled mass would silently ignore it
                    if kt == 0.0 and particle[i, P_FEXT].norm() > 0.0:
                        unresisted = 1
            v_old, om_old = v, om
            if mass > 0.0:
                v = damped_increment(f, v, alpha, mass, dt)
            if inertia > 0.0:
                om = damped_increment(m, om, alpha, inertia, dt)
            if ti.static(features.energy):
                damped = damping_work(f, v_old, v, alpha, dt) * ti.cast(mass > 0.0, f64) \
                    + damping_work(m, om_old, om, alpha, dt) * ti.cast(inertia > 0.0, f64)
                # at the end of the step (where the record reads the stored energies): the
                # half-step velocity advanced by this step's force over half a step
                kinetic = 0.5 * (mass * v.norm_sqr() + inertia * om.norm_sqr() + (f.dot(v) + m.dot(om)) * dt)
                if ti.static(features.quasi_static):
                    # scaled masses follow the contacts' stiffness: this step's masses give the
                    # velocity the last step left a kinetic energy no force paid for,
                    # (m_n - m_n-1) v^2 / 2 (the last step's, from P_E[1] less its end term)
                    last = particle[i, P_E][1] - 0.5 * (f_last.dot(v_old) + m_last.dot(om_old)) * dt
                    rescaled = 0.5 * (mass * v_old.norm_sqr() + inertia * om_old.norm_sqr()) - last
        elif ti.static(features.energy):
            # a prescribed particle: what drives it does the work of the force it resists
            driven = -(f.dot(v) + m.dot(om)) * dt
        if ti.static(features.energy):
            prev = particle[i, P_E]
            particle[i, P_E] = vec3(prev[0] + damped, kinetic, prev[2] + slipped)
            if driven != 0.0:
                particle[i, P_E0] += vec3(0.0, driven, 0.0)
            if edge != 0.0 or rescaled != 0.0:
                particle[i, P_EW] += vec3(edge, 0.0, rescaled)
        x_new = x + v * dt
        bad = 0
        for c in ti.static(range(3)):
            if ti.math.isnan(x_new[c]) or ti.math.isinf(x_new[c]) or ti.math.isnan(om[c]) \
                    or ti.math.isinf(om[c]):
                bad = BLOW_NAN
        if bad == 0 and v.norm() * dt > max_move * r:
            bad = BLOW_RUNAWAY
        if unresisted != 0:
            bad = BLOW_UNRESISTED
        if bad != 0:
            ti.atomic_min(flags[FL_BLOW_STEP], step)
            ti.atomic_min(flags[FL_BLOW_PARTICLE], i)
            ti.atomic_max(flags[FL_BLOW_KIND], bad)
        particle[i, P_V] = v
        particle[i, P_W] = om
        particle[i, P_X] = x_new
        if ti.static(features.contacts or features.walls):
            moved = (x_new - particle[i, P_XREF]).norm()
            half_skin = 0.5 * contact_const[CC_SKIN]
            if moved > half_skin:
                flags[FL_REBUILD] = 1                           # same value from any thread
                if moved > 2.0 * half_skin:
                    flags[FL_OVERRUN] = 1
    move_walls(dt, features, wall_geom, wall_const, contact_const, wall_load, flags, wall)


def make_advance(hot):
    """The step kernel with the hot arrays (schema.HOT_MODEL, HOT_STATE) annotated by
    ``hot`` (fields.ND_HOT: ndarrays, compiled once; fields.FIELD_HOT: Taichi fields,
    compiled per set of field shapes)."""

    @ti.kernel
    def advance(
            # model (inputs)
            bond_ab: hot.i2, bond_const: hot.f2, layout: hot.f2, particle_const: hot.f2,
            particle_kind: hot.i, csr: hot.i, wall_geom: nd_v3_2, wall_const: nd_f2, contact_const: nd_f,
            dt: f64, alpha: f64, max_move: f64, step: ti.i32, features: ti.template(),
            # state (read and written)
            particle: hot.v3_2, bond_vec: hot.v3_2, point_f: hot.f3, point_int: hot.i3,
            wall: nd_v3_2, wall_load: nd_f2, flags: nd_i, log: nd_f2,
            contact_pair: nd_i2, contact_vec: nd_v3_2, contact_csr: nd_i, wall_lists: nd_i):
        """One whole step: integrate with the forces of the current configuration (bond
        forces computed at the end of the previous step, wall contacts now), move the walls,
        then compute the bond forces of the new configuration from the velocities that moved
        the particles there (so a bond's increments always match the motion exactly).
        ``features.serial`` runs every loop on one thread (small scenes: a parallel loop
        costs ~0.1 ms to dispatch here, more than a few thousand bonds take to compute)."""
        integrate_phase(csr, bond_vec, contact_csr, contact_vec, contact_const, particle_const, particle_kind,
                        wall_geom, wall_const, dt, alpha, max_move, step, features,
                        particle, wall, flags, wall_load, wall_lists)
        if ti.static(features.bonds):
            bond_phase(bond_ab, bond_const, layout, particle_const, particle, dt, step + 1, features,
                       bond_vec, point_f, point_int, flags, log)
        if ti.static(features.contacts):
            contact_phase(contact_pair, contact_const, particle_const, particle, dt, features.serial,
                          features.energy, flags, contact_vec)
    return advance


ADVANCE = {name: make_advance(hot) for name, hot in STORAGES.items()}
ADVANCE_PARAMS = tuple(inspect.signature(ADVANCE["ndarray"]).parameters)


def step_args(named: dict) -> list:
    """The step kernel's arguments, in its order, from ``named`` (every parameter by name:
    the Model's and State's arrays, dt, alpha, max_move, step, features)."""
    return [named[name] for name in ADVANCE_PARAMS]
