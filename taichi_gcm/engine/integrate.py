"""The integration phase of the step kernel (kernels.advance; paper eqs. 1-3, 17-18, SPEC §1):
the walls' reactions (walls.py), then per particle the gather of its bonds' and unbonded
contacts' forces through CSR incidence lists (no float atomics, so a run is bit-for-bit
repeatable), its wall contacts, the scaled (quasi-static) or real masses, local non-viscous
damping and the centred-difference update, the energy terms of ``Features.energy``, the
blow-up checks and the rebuild flags; then the walls move (servo, walls.py).
"""
import taichi as ti

from taichi_gcm.engine.columns import (B_F, B_MA, B_MB, CC_SKIN, CV_E, CV_F, CV_K, CV_MI, CV_MJ,
                                       FL_BLOW_KIND, FL_BLOW_PARTICLE, FL_BLOW_STEP, FL_FROZEN, FL_OVERRUN,
                                       FL_REBUILD, PC_INERTIA, PC_KTH_BONDS, PC_KT_BONDS, PC_MASS, PC_R, P_E,
                                       P_E0, P_EW, P_F, P_FEXT, P_M, P_V, P_W, P_X, P_XREF, WC_KMOD, WG_N,
                                       W_X)
from taichi_gcm.engine.schema import BLOW_NAN, BLOW_RUNAWAY, BLOW_UNRESISTED
from taichi_gcm.engine.fields import f64, vec3
from taichi_gcm.engine.laws import damped_increment, damping_work, scaled_mass, wall_contact
from taichi_gcm.engine.walls import last_step_edge_work, move_walls, touch, wall_reactions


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
def integrate_phase(model: ti.template(), state: ti.template(), dt: f64, alpha: f64, max_move: f64,
                    step: ti.i32, features: ti.template()):
    """Wall reactions, then per particle: gather, wall contacts, scaled or real masses,
    damping and the centred-difference update; then the walls move. ``model``, ``state``:
    the step's arrays (fields.StepModel, StepState).
    ``particle[:, P_F/P_M]`` keep the contact force and moment of the step."""
    csr, contact_const, particle_const, particle_kind, wall_geom, wall_const = ti.static(
        model.csr, model.contact_const, model.particle_const, model.particle_kind, model.wall_geom,
        model.wall_const)
    particle, bond_vec, contact_csr, contact_vec, wall, wall_load, wall_lists, flags = ti.static(
        state.particle, state.bond_vec, state.contact_csr, state.contact_vec, state.wall, state.wall_load,
        state.wall_lists, state.flags)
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
