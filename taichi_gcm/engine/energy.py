"""The energy budget of a run: boundary work against what the specimen stores and dissipates.

    W + W_edge + W_host = dE_strain + K + D_damping + D_friction + E_released

* ``W``: the work of the walls on the particles (wall_load WL_WORK, accumulated in the step:
  each step's reaction times the wall's mid-step travel) and of what drives the
  prescribed-velocity particles (the force they resist times their travel, P_E0);
* ``W_edge``: the energy bounded panels give particles (or take from them) where a panel's
  weight changes under a sphere overlapping its plane (an edge band, the one-sided rule;
  ``laws.panel_edge_work``, particle row P_EW[0], counted by the step kernel);
* ``W_host``: the work of the host's changes of the walls between steps (a following
  membrane's panels re-centred and resized, Solver.set_wall_geometry): the change of the
  wall-contact energy across each, ``add_host_work`` (P_EW[1]);
* ``E_strain``: the elastic energy now stored in intact points, cracked points in
  compression, unbonded contacts and wall contacts (this module's kernel, from the laws:
  ``spring_energy`` of each spring's force), minus what was stored at step 0 (particle row
  P_E0, set when the solver starts a fresh state; genesis leaves contact overlaps);
* ``K``: kinetic energy with the masses the step used (scaled ones in quasi-static mode);
* ``D_damping``: work against local damping (``laws.damping_work``, per particle);
* ``D_friction``: friction work of cracked points (bond_vec B_E) and unbonded contacts;
* ``E_released``: elastic energy lost by points in the step they crack.

The pairing makes the discrete balance close to round-off plus O(step^2) terms: each
step's forces are paired with the mid-step velocity (``(v_old + v_new) / 2``), for which
``m (v_new^2 - v_old^2) / 2`` is exactly the work of the force minus the damping work. The
accumulators are compiled in only with ``Features.energy`` (``finalize(energy=True)``);
the stored energies are evaluated here, at a record, never in the step loop. Applied forces
(``external``) do work this budget does not count: ``budget`` refuses scenes with them.
"""

import dataclasses

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import STORAGES, f64, nd_f, nd_f2, nd_i, nd_i2, nd_v3_2, vec2
from taichi_gcm.engine.walls import last_step_edge_work, touch
from taichi_gcm.engine.laws import spring_energy, unbonded_stiffness, wall_contact
from taichi_gcm.errors import InputError

# columns of the per-particle output of the stored-energy kernel: elastic energy [J] of
# intact points, cracked points, unbonded contacts, wall contacts; compressive point force
# [N] of all points, and of cracked points whose particle surfaces are apart there (U below
# the pair's initial gap: the force the "bond" reading carries across empty space); with
# Features.energy, the panel-edge work of the last step [J] (kernels.last_step_edge_work: the
# step kernel adds it to P_EW at the start of the next step, after the record) and the wall
# contacts' forces now times half the last step's approach [J] (the part of the last step
# the budget pairs with them: add_host_work)
E_INTACT, E_CRACKED, E_CONTACTS, E_WALLS, FN_ALL, FN_GAP, W_EDGE, W_HALF = range(8)
N_STORED = 8
TERMS = ("boundary_work", "panel_edge_work", "wall_host_work", "mass_scaling", "strain_intact", "strain_cracked",
         "strain_contacts", "strain_walls", "strain_initial", "kinetic", "damping", "friction_points",
         "friction_contacts", "released")


@ti.func
def _point_energy(law: ti.template(), consts, w, U, e, j, dt, state, bond_const: ti.template(), point_f: ti.template()):
    fn, _, _, _, energy = law.point(consts, w, U, vec2(point_f[e, j, columns.PT_FS], point_f[e, j, columns.PT_FT]), 0.0, 0.0,
                                    dt, state)
    return fn, energy


@ti.func
def _point_energy_history(law: ti.template(), consts, w, U, e, j, dt, state, bond_const: ti.template(),
                          point_f: ti.template()):
    h = vec2(0.0, 0.0)
    if state == schema.POINT_SOFTENING:
        h = vec2(point_f[e, j, columns.PT_D], point_f[e, j, columns.PT_WP])
    fn, _, _, _, energy, _ = law.point(consts, w, U, vec2(point_f[e, j, columns.PT_FS], point_f[e, j, columns.PT_FT]), 0.0,
                                       0.0, dt, state, h, U, bond_const, e)
    return fn, energy


@ti.func
def point_energy(law: ti.template(), consts, w, U, e, j, dt, state, bond_const: ti.template(), point_f: ti.template()):
    """(normal force [N], energy terms [J]) of point j of bond e as it stands (no motion),
    with its history where the law has one (laws.BondLaw.history)."""
    return ti.static(_point_energy_history if law.history else _point_energy)(law, consts, w, U, e, j, dt, state,
                                                                              bond_const, point_f)


def make_stored(hot):
    """The stored-energy kernel with the hot arrays annotated by ``hot`` (kernels.make_advance)."""

    @ti.kernel
    def stored(bond_const: hot.f2, layout: hot.f2, particle_const: hot.f2, csr: hot.i,
               wall_geom: nd_v3_2, wall_const: nd_f2, contact_const: nd_f, dt: f64, features: ti.template(),
               particle: hot.v3_2, point_f: hot.f3, point_int: hot.i3, wall: nd_v3_2, contact_pair: nd_i2,
               contact_vec: nd_v3_2, contact_csr: nd_i, wall_lists: nd_i, gaps: nd_f, out: nd_f2):
        """Per particle: the elastic energy [J] of its bonds where it is A (intact and softening
        points; cracked and slit points), of its unbonded contacts where it is i, and of its wall contacts;
        the compressive force of its bonds' points (all; cracked ones with ``U < gaps[e]``,
        the bond's initial surface gap); the panel-edge work of its last step (energy only)."""
        n_particles = particle.shape[0]
        n_walls = wall.shape[0]
        for i in range(n_particles):
            intact, cracked, contacts, walls, fn_all, fn_gap, edge, half = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            if ti.static(features.bonds):
                for k in range(csr[i], csr[i + 1]):
                    code = csr[n_particles + 1 + k]
                    if code & 1 == 0:
                        e = code >> 1
                        consts = features.bond_law.load(bond_const, e)
                        for j in range(layout.shape[0]):
                            state = point_int[e, j, columns.PI_STATE]
                            U = point_f[e, j, columns.PT_U]
                            fn, energy = point_energy(features.bond_law, consts, layout[j, columns.LY_W], U, e, j, dt,
                                                      state, bond_const, point_f)
                            fn_all += ti.max(fn, 0.0)
                            if state == schema.POINT_INTACT or state == schema.POINT_SOFTENING:
                                intact += energy[2]
                            else:
                                cracked += energy[2]
                                if U < gaps[e]:
                                    fn_gap += ti.max(fn, 0.0)
            if ti.static(features.contacts):
                ri = particle_const[i, columns.PC_R]
                for k in range(contact_csr[i], contact_csr[i + 1]):
                    code = contact_csr[n_particles + 1 + k]
                    if code & 1 == 0:
                        c = code >> 1
                        j = contact_pair[c, 1]
                        rj = particle_const[j, columns.PC_R]
                        ov = ri + rj - (particle[j, columns.P_X] - particle[i, columns.P_X]).norm()
                        if ov > 0.0:
                            kn, ks = unbonded_stiffness(contact_const[columns.CC_E], contact_const[columns.CC_ETA], ri, rj)
                            fs_sq = 0.0
                            if contact_vec[c, columns.CV_N].norm_sqr() > 0.0:
                                fs_sq = contact_vec[c, columns.CV_FS].norm_sqr()
                            contacts += spring_energy(kn * ov, fs_sq, kn, ks)
            if ti.static(features.walls):
                x, r = particle[i, columns.P_X], particle_const[i, columns.PC_R]
                n_cand = (wall_lists.shape[0] - n_walls - n_particles - 2) // 2
                base = n_walls + 1 + n_cand
                for k in range(wall_lists[base + i], wall_lists[base + i + 1]):
                    w = wall_lists[base + n_particles + 1 + k]
                    ov, weight = touch(x, r, w, wall[w, columns.W_X], wall_geom, wall_const)
                    if ov > 0.0 and weight > 0.0:
                        fn, kw = wall_contact(ov, wall_const[w, columns.WC_KMOD], r)
                        walls += weight * spring_energy(fn, 0.0, kw, 0.0)
                        if ti.static(features.energy):
                            approach = (wall[w, columns.W_V] - particle[i, columns.P_V]).dot(wall_geom[w, columns.WG_N]) * dt
                            half += 0.5 * weight * fn * approach
                    if ti.static(features.energy):
                        edge += last_step_edge_work(x, particle[i, columns.P_V], r, ov, weight, w, dt, wall, wall_geom,
                                                    wall_const)
            out[i, E_INTACT] = intact
            out[i, E_CRACKED] = cracked
            out[i, E_CONTACTS] = contacts
            out[i, E_WALLS] = walls
            out[i, FN_ALL] = fn_all
            out[i, FN_GAP] = fn_gap
            out[i, W_EDGE] = edge
            out[i, W_HALF] = half

    return stored


STORED = {name: make_stored(hot) for name, hot in STORAGES.items()}


def stored_energy(solver, features=None) -> np.ndarray:
    """(N, N_STORED) per particle now: elastic energies [J] (E_INTACT ... E_WALLS),
    compressive point forces [N] (FN_ALL, FN_GAP) and the panel-edge work of the last step
    [J] (W_EDGE, with ``Features.energy``); ``features``: what to compile in (default the
    solver's)."""
    m, st = solver.model, solver.state
    mn, sn = solver.kernel_arrays()
    out = ti.ndarray(f64, shape=(m.n_particles, N_STORED))
    gaps = ti.ndarray(f64, shape=(max(m.n_bonds, 1),))
    if m.n_bonds:
        gaps.from_numpy(np.ascontiguousarray(m.host["bond_const"][:, columns.BC_GAP]))
    STORED[solver.storage](mn["bond_const"], mn["layout"], mn["particle_const"], mn["csr"], mn["wall_geom"],
                           mn["wall_const"], mn["contact_const"], m.dt, features or solver.features, sn["particle"],
                           sn["point_f"], sn["point_int"], sn["wall"], sn["contact_pair"], sn["contact_vec"],
                           sn["contact_csr"], sn["wall_lists"], gaps, out)
    return out.to_numpy()


def wall_terms(solver) -> np.ndarray:
    """(N, 3) per particle now, of its wall contacts: elastic energy, the panel-edge work of
    the last step and their forces times half the last step's approach [J] (E_WALLS, W_EDGE,
    W_HALF of ``stored_energy``, with the kernel compiled for the walls alone)."""
    walls_only = dataclasses.replace(solver.features, bonds=False, contacts=False)
    return stored_energy(solver, walls_only)[:, [E_WALLS, W_EDGE, W_HALF]]


def add_host_work(solver, before: np.ndarray) -> None:
    """Count a change the host made to the walls between steps (Solver.set_wall_geometry:
    panels moved within their planes, resized) as work done on the particles; ``before``:
    ``wall_terms`` before the change.

    The change is instantaneous, at the end of a step: its work is the change of the
    wall-contact energy across it, less the change of the forces times half the step's
    approach (the step kernel pairs the force after the change with the half of that step
    it did not see), to particle row P_EW[1]. The step kernel then counts that step's
    panel-edge work in the walls as they are now; the change moves it to the walls as they
    were, where the particles met them (P_EW[0])."""
    after = wall_terms(solver)
    energy, edge, half = (after - before).T
    data = solver.state.nd["particle"].to_numpy()
    data[:, columns.P_EW, 0] -= edge
    data[:, columns.P_EW, 1] += energy - half
    solver.state.nd["particle"].from_numpy(data)


def compression_across_gaps(solver, stored=None) -> dict:
    """The share of all compressive point force now carried by cracked points whose particle
    surfaces are apart (``U`` below the pair's initial gap): with ``cracked_contact = "bond"``
    the force pushed across empty space (SPEC §2); 0 with ``"surface"`` by construction.
    Returns dict(share, force_N, total_N)."""
    s = (stored_energy(solver) if stored is None else stored).sum(axis=0)
    total, gap = float(s[FN_ALL]), float(s[FN_GAP])
    return dict(share=gap / total if total > 0 else 0.0, force_N=gap, total_N=total)


def check_energy(model) -> None:
    """Refuse a budget this module cannot close: no accumulators, or applied forces."""
    if not model.features.energy:
        raise InputError("energy budget: finalize the Model with energy=True")
    if model.features.external:
        raise InputError("energy budget: applied forces do work it does not count; load the scene "
                         "with walls or prescribed-velocity particles")


def start(solver) -> None:
    """Store the energy of a fresh state (step 0) in particle row P_E0."""
    if solver.state.step != 0:
        return
    e0 = stored_energy(solver)[:, :FN_ALL].sum(axis=1)
    data = solver.state.nd["particle"].to_numpy()
    data[:, columns.P_E0, 0] = e0
    solver.state.nd["particle"].from_numpy(data)


def budget(solver, stored=None) -> dict:
    """The energy budget now [J] (TERMS) and ``residual = (W + W_edge + W_host - sum) /
    (W + W_edge + W_host)`` (NaN while that is 0);
    ``stored``: ``stored_energy(solver)`` if the caller has it already."""
    check_energy(solver.model)
    m, st = solver.model, solver.state
    part = st.nd["particle"].to_numpy()[: m.n_particles]
    bond = st.nd["bond_vec"].to_numpy()[: m.n_bonds, columns.B_E] if m.n_bonds else np.zeros((0, 3))
    dt = m.dt
    load = st.nd["wall_load"].to_numpy()[: m.n_walls]
    wall = st.nd["wall"].to_numpy()[: m.n_walls]
    normal = m.host["wall_n"][: m.n_walls]
    # the accumulated work pairs each step's forces with the travel to the middle of the
    # next step; the stored energies are those of the end of the step: add the last half step
    half = 0.5 * dt * float(np.sum(load[:, columns.WL_FORCE] * np.einsum("ij,ij->i", wall[:, columns.W_V], normal))) \
        if m.n_walls else 0.0
    driven = m.host["kind"] != 0
    half -= 0.5 * dt * float(np.sum(part[driven, columns.P_F] * part[driven, columns.P_V]) +
                             np.sum(part[driven, columns.P_M] * part[driven, columns.P_W]))
    work = (float(load[:, columns.WL_WORK].sum()) if m.n_walls else 0.0) + float(part[:, columns.P_E0, 1].sum()) + half
    stored = stored_energy(solver) if stored is None else stored
    e = stored[:, :FN_ALL].sum(axis=0)
    # the step kernel counts a step's panel-edge work at the start of the next one: add the last step's
    edge = float(part[:, columns.P_EW, 0].sum() + stored[:, W_EDGE].sum())
    host = float(part[:, columns.P_EW, 1].sum())
    rescaled = float(part[:, columns.P_EW, 2].sum())
    out = dict(boundary_work=work, panel_edge_work=edge, wall_host_work=host, mass_scaling=rescaled,
               strain_intact=float(e[E_INTACT]), strain_cracked=float(e[E_CRACKED]),
               strain_contacts=float(e[E_CONTACTS]), strain_walls=float(e[E_WALLS]),
               strain_initial=float(part[:, columns.P_E0, 0].sum()), kinetic=float(part[:, columns.P_E, 1].sum()),
               damping=float(part[:, columns.P_E, 0].sum()), friction_points=float(bond[:, 1].sum()),
               friction_contacts=float(part[:, columns.P_E, 2].sum()), released=float(bond[:, 0].sum()))
    accounted = (out["strain_intact"] + out["strain_cracked"] + out["strain_contacts"] + out["strain_walls"]
                 - out["strain_initial"] + out["kinetic"] + out["damping"] + out["friction_points"]
                 + out["friction_contacts"] + out["released"])
    total = work + edge + host + rescaled
    out["residual"] = (total - accounted) / total if total != 0.0 else float("nan")
    return out
