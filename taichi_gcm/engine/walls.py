"""The walls' part of the step kernel (kernels.py, ``integrate_phase``): each wall's reaction
(deterministic per-wall sums), a sphere's contact with a wall (``laws.wall_overlap`` with the
wall's columns), the panel-edge work of the energy budget, and the walls' motion (servo).
"""
import taichi as ti

from taichi_gcm.engine.columns import (CC_SKIN, FL_BLOW_STEP, FL_FROZEN, FL_REBUILD, PC_R, P_X, WC_BAND1,
                                       WC_BAND2, WC_HALF1, WC_HALF2, WC_KMOD, WC_VMAX, WG_E1, WG_E2, WG_N,
                                       WL_FORCE, WL_GAIN, WL_KSUM, WL_PARTIAL, WL_TARGET, WL_WORK, W_V, W_X,
                                       W_XREF)
from taichi_gcm.engine.schema import NO_STEP, WALL_CHUNKS
from taichi_gcm.engine.fields import f64, vec3
from taichi_gcm.engine.laws import panel_edge_work, servo_speed, wall_contact, wall_overlap


@ti.func
def wall_sum(w, k0, k1, particle: ti.template(), particle_const: ti.template(), wall: ti.template(),
             wall_geom: ti.template(), wall_const: ti.template(), wall_lists: ti.template()):
    """Normal force [N] and contact stiffness [N/m] of entries k0..k1-1 of wall w's
    candidate list, summed in list (particle index) order."""
    n_walls = wall.shape[0]
    total, ksum = 0.0, 0.0
    kmod = wall_const[w, WC_KMOD]
    for k in range(k0, k1):
        i = wall_lists[n_walls + 1 + k]
        ov, weight = touch(particle[i, P_X], particle_const[i, PC_R], w, wall[w, W_X], wall_geom, wall_const)
        if ov > 0.0 and weight > 0.0:
            fn, kw = wall_contact(ov, kmod, particle_const[i, PC_R])
            total += weight * fn
            ksum += weight * kw
    return total, ksum


@ti.func
def touch(x: vec3, r: f64, w, wx: vec3, wall_geom: ti.template(), wall_const: ti.template()):
    """``laws.wall_overlap`` (overlap [m], weight) of the sphere at ``x`` with wall w at ``wx``."""
    return wall_overlap(x, r, wx, wall_geom[w, WG_N], wall_geom[w, WG_E1], wall_geom[w, WG_E2],
                        wall_const[w, WC_HALF1], wall_const[w, WC_HALF2], wall_const[w, WC_BAND1],
                        wall_const[w, WC_BAND2])


@ti.func
def last_step_edge_work(x: vec3, v: vec3, r: f64, ov: f64, weight: f64, w, dt: f64, wall: ti.template(),
                        wall_geom: ti.template(), wall_const: ti.template()) -> f64:
    """``laws.panel_edge_work`` of the last step for the sphere now at ``x`` (overlap ``ov``
    and weight with wall w): where it and the wall were before the step, each position less
    its last travel (``v dt``, the wall's ``W_V dt``), in the wall's geometry now (what the
    host changed between steps is its own term, Solver.set_wall_geometry). Unbounded walls: 0."""
    work = 0.0
    if wall_const[w, WC_HALF1] > 0.0 or wall_const[w, WC_HALF2] > 0.0:
        x0, wx0 = x - v * dt, wall[w, W_X] - wall[w, W_V] * dt
        ov0, weight0 = touch(x0, r, w, wx0, wall_geom, wall_const)
        if weight0 != weight and ov0 > 0.0 and ov > 0.0:
            _, kw = wall_contact(0.0, wall_const[w, WC_KMOD], r)
            work = panel_edge_work(ov0, ov, weight0, weight, kw)
    return work


@ti.func
def wall_reactions(particle: ti.template(), particle_const: ti.template(), wall: ti.template(),
                   wall_geom: ti.template(), wall_const: ti.template(), wall_lists: ti.template(),
                   features: ti.template(), wall_load: ti.template()):
    """Each wall's normal force and contact stiffness, deterministic: each wall sums its
    particles in index order (serially on the CPU; in WALL_CHUNKS fixed chunks, then the
    chunks in order, with ``parallel_walls``: the same bits for any thread count, where a
    GPU would otherwise sum a platen's ~N/16 candidates on one thread)."""
    n_walls = wall.shape[0]
    if ti.static(features.parallel_walls):
        if ti.static(features.serial):
            ti.loop_config(serialize=True)
        for w, j in ti.ndrange(n_walls, WALL_CHUNKS):
            lo, hi = wall_lists[w], wall_lists[w + 1]
            size = (hi - lo + WALL_CHUNKS - 1) // WALL_CHUNKS
            start = lo + j * size
            total, ksum = wall_sum(w, start, ti.min(hi, start + size), particle, particle_const,
                                   wall, wall_geom, wall_const, wall_lists)
            wall_load[w, WL_PARTIAL + 2 * j] = total
            wall_load[w, WL_PARTIAL + 2 * j + 1] = ksum
        if ti.static(features.serial):
            ti.loop_config(serialize=True)
        for w in range(n_walls):
            total, ksum = 0.0, 0.0
            for j in range(WALL_CHUNKS):
                total += wall_load[w, WL_PARTIAL + 2 * j]
                ksum += wall_load[w, WL_PARTIAL + 2 * j + 1]
            wall_load[w, WL_FORCE] = total
            wall_load[w, WL_KSUM] = ksum
    else:
        ti.loop_config(serialize=True)
        for w in range(n_walls):
            total, ksum = wall_sum(w, wall_lists[w], wall_lists[w + 1], particle, particle_const,
                                   wall, wall_geom, wall_const, wall_lists)
            wall_load[w, WL_FORCE] = total
            wall_load[w, WL_KSUM] = ksum


@ti.func
def move_walls(dt: f64, features: ti.template(), wall_geom: ti.template(), wall_const: ti.template(),
               contact_const: ti.template(), wall_load: ti.template(), flags: ti.template(),
               wall: ti.template()):
    """The walls move (servo-driven ones at ``laws.servo_speed`` along their normal); a
    detected blow-up freezes the state for inspection."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        if flags[FL_BLOW_STEP] != NO_STEP:
            flags[FL_FROZEN] = 1
        if ti.static(features.walls):
            for w in range(wall.shape[0]):
                v_old = wall[w, W_V]
                if ti.static(features.servo):
                    gain = wall_load[w, WL_GAIN]
                    if gain > 0.0:
                        vn = servo_speed(wall_load[w, WL_TARGET], wall_load[w, WL_FORCE], wall_load[w, WL_KSUM],
                                         gain, wall_const[w, WC_VMAX], dt)
                        wall[w, W_V] = vn * wall_geom[w, WG_N]
                if ti.static(features.energy):
                    # the reaction of this step's positions times the wall's mid-step travel
                    # (the pairing of the particles' damping work: docs/engine.md, "Energy")
                    wall_load[w, WL_WORK] += wall_load[w, WL_FORCE] * \
                        (0.5 * (v_old + wall[w, W_V])).dot(wall_geom[w, WG_N]) * dt
                wall[w, W_X] += wall[w, W_V] * dt
                if (wall[w, W_X] - wall[w, W_XREF]).norm() > 0.5 * contact_const[CC_SKIN]:
                    flags[FL_REBUILD] = 1
