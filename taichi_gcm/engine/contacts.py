"""Unbonded particle contacts and the uniform-grid neighbour search (SPEC §2, §3).

Pairs that are not bonded but come into contact (fragments, sliding faces) get a
frictional point contact (laws.unbonded_stiffness, laws.unbonded_force): normal force
``Kn * overlap`` with ``Kn = E_c pi Rmin^2 / (R_A + R_B)``, incremental shear
``Ks = eta Kn`` rotated with the contact plane, and Coulomb's limit ``|Fs| <= mu Fn``.
No tension, no moment transfer beyond the lever arm.

Candidate pairs (gap below a skin) come from a uniform grid with a counting sort, built
in Taichi whenever some particle has moved more than half the skin since the last build
(the integrator raises a flag; the solver rebuilds at its next synchronisation). Cells
and candidate lists are filled in particle-index order so a run stays bit-for-bit
repeatable. Particles outside the grid bounds are clamped into the edge cells, which
keeps every pair within reach of each other (clamping only shrinks cell distances).
Shear history is carried across rebuilds by looking each new pair up in the old list.

Contact order (``CONTACT_ORDERS``): with "index" (the default) each particle's candidates
are sorted by partner index, so the per-particle gather adds its contacts in an order no
grid decides; a candidate that does not touch adds exactly zero. A run's bits then do not
depend on the grid's origin and cell size, the skin or when the lists are rebuilt, which
is what lets a batch of scenes (engine/batch.py) repeat each scene alone. "grid" keeps the
order of the cell scan (the earlier runs' order, bit for bit).

Groups: a particle only pairs with particles, and a wall only lists particles, of its own
group (``group``, ``wall_group``: all 0 in a single scene; a batch's scenes each have one).
"""
import taichi as ti

from taichi_gcm.engine.fields import STORAGES, f64, nd_f, nd_f2, nd_i, nd_i2, nd_v3_2, vec3
from taichi_gcm.engine.laws import rotate_vector, unbonded_force, unbonded_stiffness
from taichi_gcm.engine.columns import (CC_E, CC_ETA, CC_MU, CC_SKIN, CV_E, CV_F, CV_FS, CV_K, CV_MI, CV_MJ,
                                       CV_N, FL_CONTACT_OVERFLOW, FL_FROZEN, FL_N_CONTACTS, PC_R, P_V, P_W,
                                       P_X, P_XREF, WC_HALF1, WC_HALF2, WG_E1, WG_E2, WG_N, W_X, W_XREF)


@ti.func
def contact_phase(contact_pair: ti.template(), contact_const: ti.template(), particle_const: ti.template(),
                  particle: ti.template(), dt: f64, serial: ti.template(), energy: ti.template(),
                  flags: ti.template(), contact_vec: ti.template()):
    """Per candidate pair: the unbonded contact force on j and the moments on i and j
    (with ``energy``, the step's friction work in row CV_E)."""
    E = contact_const[CC_E]
    eta = contact_const[CC_ETA]
    mu = contact_const[CC_MU]
    # only the live candidates (not the whole capacity, ~2N rows): the loop's bound is
    # read once when the loop starts
    n_live = flags[FL_N_CONTACTS]
    if flags[FL_FROZEN] != 0:
        n_live = 0
    if ti.static(serial):
        ti.loop_config(serialize=True)
    for c in range(n_live):
        i, j = contact_pair[c, 0], contact_pair[c, 1]
        xi, xj = particle[i, P_X], particle[j, P_X]
        ri, rj = particle_const[i, PC_R], particle_const[j, PC_R]
        dvec = xj - xi
        d = dvec.norm()
        ov = ri + rj - d
        zero = vec3(0.0, 0.0, 0.0)
        if ov <= 0.0 or d <= 0.0:
            for row in ti.static((CV_N, CV_FS, CV_F, CV_MI, CV_MJ, CV_K)):
                contact_vec[c, row] = zero
            if ti.static(energy):
                contact_vec[c, CV_E] = zero
        else:
            n = dvec / d
            kn, ks = unbonded_stiffness(E, eta, ri, rj)
            xc = xi + (ri - 0.5 * ov) * n
            wi, wj = particle[i, P_W], particle[j, P_W]
            vrel = particle[j, P_V] + wj.cross(xc - xj) - particle[i, P_V] - wi.cross(xc - xi)
            fs = zero
            n_old = contact_vec[c, CV_N]
            if n_old.norm_sqr() > 0.0:                       # touching before: carry the shear
                fs = rotate_vector(n_old, n, contact_vec[c, CV_FS], 0.5 * (wi + wj).dot(n) * dt)
                fs = fs - fs.dot(n) * n
            fn, fs, slipped = unbonded_force(kn, ks, mu, ov, n, fs, vrel, dt)
            if ti.static(energy):
                contact_vec[c, CV_E] = vec3(slipped, 0.0, 0.0)
            F = fn * n + fs
            di, dj = (xc - xi).norm(), (xc - xj).norm()
            contact_vec[c, CV_N] = n
            contact_vec[c, CV_FS] = fs
            contact_vec[c, CV_F] = F
            contact_vec[c, CV_MI] = -(xc - xi).cross(F)
            contact_vec[c, CV_MJ] = (xc - xj).cross(F)
            contact_vec[c, CV_K] = vec3(2.0 * (kn + ks), ks * (di * di + di * dj), ks * (dj * dj + di * dj))


@ti.func
def cell_of(x: vec3, origin: vec3, h: f64, dims: ti.template()):
    c = ti.Vector([0, 0, 0])
    for k in ti.static(range(3)):
        c[k] = ti.math.clamp(ti.i32(ti.floor((x[k] - origin[k]) / h)), 0, dims[k] - 1)
    return c


def make_build_contacts(hot):
    """The contact-search kernel, hot arrays annotated by ``hot`` (kernels.make_advance)."""

    @ti.kernel
    def build_contacts(
            # inputs
            particle_const: hot.f2, csr: hot.i, bond_ab: hot.i2, contact_const: nd_f, grid_f: nd_f, grid_i: nd_i,
            old_pair: nd_i2, old_vec: nd_v3_2, old_start: nd_i, has_bonds: ti.template(), group: nd_i,
            by_index: ti.template(),
            # state
            particle: hot.v3_2, flags: nd_i,
            # scratch and outputs
            cell_start: nd_i, cell_items: nd_i, count: nd_i, new_pair: nd_i2, new_vec: nd_v3_2,
            new_start: nd_i, contact_csr: nd_i):
        """Grid counting sort, candidate pairs (i < j, gap < skin, not bonded, same group) in
        particle order (each particle's by partner index with ``by_index``), shear history from
        the old list, and the per-particle contact incidence.
        ``grid_f`` = (origin x, y, z, cell size); ``grid_i`` = (nx, ny, nz)."""
        n_part = particle.shape[0]
        origin = vec3(grid_f[0], grid_f[1], grid_f[2])
        h = grid_f[3]
        nx, ny, nz = grid_i[0], grid_i[1], grid_i[2]
        n_cells = nx * ny * nz
        skin = contact_const[CC_SKIN]
        cap = new_pair.shape[0]
        # 1. counting sort of particles into cells (serial: deterministic order)
        ti.loop_config(serialize=True)
        for _ in range(1):
            for c in range(n_cells + 1):
                cell_start[c] = 0
            for i in range(n_part):
                cc = cell_of(particle[i, P_X], origin, h, ti.Vector([nx, ny, nz]))
                cell_start[(cc[0] * ny + cc[1]) * nz + cc[2] + 1] += 1
            for c in range(n_cells):
                cell_start[c + 1] += cell_start[c]
            for c in range(n_cells):
                count[c] = cell_start[c]
            for i in range(n_part):
                cc = cell_of(particle[i, P_X], origin, h, ti.Vector([nx, ny, nz]))
                cid = (cc[0] * ny + cc[1]) * nz + cc[2]
                cell_items[count[cid]] = i
                count[cid] += 1
        # 2. candidates per particle, counted then written in the same order
        for i in range(n_part):
            count[i] = 0
        for i in range(n_part):
            count[i] = neighbour_pairs(i, False, 0, origin, h, grid_i, skin, has_bonds, group, by_index, particle,
                                       particle_const, csr, bond_ab, cell_start, cell_items, old_pair, old_vec,
                                       old_start, new_pair, new_vec)
        ti.loop_config(serialize=True)
        for _ in range(1):
            new_start[0] = 0
            for i in range(n_part):
                new_start[i + 1] = new_start[i] + count[i]
            total = new_start[n_part]
            flags[FL_N_CONTACTS] = ti.min(total, cap)
            if total > cap:
                flags[FL_CONTACT_OVERFLOW] = 1
        for i in range(n_part):
            neighbour_pairs(i, True, new_start[i], origin, h, grid_i, skin, has_bonds, group, by_index, particle,
                            particle_const, csr, bond_ab, cell_start, cell_items, old_pair, old_vec, old_start,
                            new_pair, new_vec)
            particle[i, P_XREF] = particle[i, P_X]
        # 3. per-particle incidence of the contacts (offsets, then codes 2*c + side)
        ti.loop_config(serialize=True)
        for _ in range(1):
            n_c = flags[FL_N_CONTACTS]
            for i in range(n_part + 1):
                contact_csr[i] = 0
            for c in range(n_c):
                contact_csr[new_pair[c, 0] + 1] += 1
                contact_csr[new_pair[c, 1] + 1] += 1
            for i in range(n_part):
                contact_csr[i + 1] += contact_csr[i]
            for i in range(n_part):
                count[i] = contact_csr[i]
            for c in range(n_c):
                for side in ti.static(range(2)):
                    p = new_pair[c, side]
                    contact_csr[n_part + 1 + count[p]] = 2 * c + side
                    count[p] += 1
    return build_contacts



@ti.func
def neighbour_pairs(i, write: ti.template(), slot, origin: vec3, h: f64, grid_i: ti.template(), skin: f64,
                    has_bonds: ti.template(), group: ti.template(), by_index: ti.template(),
                    particle: ti.template(), particle_const: ti.template(),
                    csr: ti.template(), bond_ab: ti.template(), cell_start: ti.template(),
                    cell_items: ti.template(), old_pair: ti.template(), old_vec: ti.template(),
                    old_start: ti.template(), new_pair: ti.template(), new_vec: ti.template()) -> ti.i32:
    """The candidate pairs (i, j > i) of particle i: gap below the skin, not bonded, of i's
    group, j in the 27 cells around i's, in cell then list order (then, with ``by_index``,
    sorted by j). Returns how many; with ``write`` also stores them from row ``slot`` on
    (rows past the capacity are only counted), each with the shear history and forces of
    the same pair in the old list."""
    nx, ny, nz = grid_i[0], grid_i[1], grid_i[2]
    n_part = particle.shape[0]
    xi = particle[i, P_X]
    ri = particle_const[i, PC_R]
    cc = cell_of(xi, origin, h, ti.Vector([nx, ny, nz]))
    found = 0
    for dx, dy, dz in ti.ndrange((-1, 2), (-1, 2), (-1, 2)):
        a, b, c3 = cc[0] + dx, cc[1] + dy, cc[2] + dz
        if 0 <= a < nx and 0 <= b < ny and 0 <= c3 < nz:
            cid = (a * ny + b) * nz + c3
            for k in range(cell_start[cid], cell_start[cid + 1]):
                j = cell_items[k]
                if j > i and group[j] == group[i] and (particle[j, P_X] - xi).norm() - ri - particle_const[j, PC_R] < skin:
                    if not bonded(i, j, csr, bond_ab, n_part, has_bonds):
                        if ti.static(write):
                            row = slot + found
                            if row < new_pair.shape[0]:
                                new_pair[row, 0] = i
                                new_pair[row, 1] = j
                                for q in ti.static(range(6)):
                                    new_vec[row, q] = vec3(0.0, 0.0, 0.0)
                                for o in range(old_start[i], old_start[i + 1]):
                                    if old_pair[o, 1] == j:
                                        for q in ti.static(range(6)):
                                            new_vec[row, q] = old_vec[o, q]
                        found += 1
    if ti.static(write and by_index):
        sort_rows(slot, ti.min(found, new_pair.shape[0] - slot), new_pair, new_vec)
    return found


@ti.func
def sort_rows(slot, n_rows, new_pair: ti.template(), new_vec: ti.template()):
    """Insertion sort of candidate rows slot..slot+n_rows-1 by partner index (column 1),
    their history rows with them (a particle has a few candidates: runs at rebuilds only)."""
    for a in range(1, n_rows):
        b = slot + a
        while b > slot:
            if new_pair[b - 1, 1] <= new_pair[b, 1]:
                break
            j = new_pair[b, 1]
            new_pair[b, 1] = new_pair[b - 1, 1]
            new_pair[b - 1, 1] = j
            for q in ti.static(range(6)):
                v = new_vec[b, q]
                new_vec[b, q] = new_vec[b - 1, q]
                new_vec[b - 1, q] = v
            b -= 1


@ti.func
def bonded(i, j, csr: ti.template(), bond_ab: ti.template(), n_part, has_bonds: ti.template()) -> ti.i32:
    """Whether particles i and j share a bond (scan of i's bond incidence)."""
    hit = 0
    if ti.static(has_bonds):
        for k in range(csr[i], csr[i + 1]):
            e = csr[n_part + 1 + k] >> 1
            if bond_ab[e, 0] == j or bond_ab[e, 1] == j:
                hit = 1
    return hit


def make_build_wall_lists(hot):
    """The wall-list kernel, hot arrays annotated by ``hot`` (kernels.make_advance)."""

    @ti.kernel
    def build_wall_lists(particle_const: hot.f2, wall_geom: nd_v3_2, wall_const: nd_f2, contact_const: nd_f,
                         group: nd_i, wall_group: nd_i, particle: hot.v3_2, wall: nd_v3_2, count: nd_i,
                         wall_lists: nd_i):
        """Candidate particle-wall pairs (within the skin of a wall's plane and panel, of the wall's group), as
        per-wall and per-particle lists in index order (serial: runs at rebuilds only).
        ``count`` (>= W + N) is scratch; the number of pairs found lands in count[0] when
        it exceeds the capacity (the caller then grows ``wall_lists``)."""
        n_walls = wall.shape[0]
        n_part = particle.shape[0]
        cap = (wall_lists.shape[0] - n_walls - n_part - 2) // 2
        skin = contact_const[CC_SKIN]
        ti.loop_config(serialize=True)
        for _ in range(1):
            total = 0
            wall_lists[0] = 0
            for w in range(n_walls):
                for i in range(n_part):
                    if group[i] == wall_group[w] and wall_candidate(particle[i, P_X], particle_const[i, PC_R] + skin,
                                                                    wall, wall_geom, wall_const, w, skin):
                        if total < cap:
                            wall_lists[n_walls + 1 + total] = i
                        total += 1
                wall_lists[w + 1] = ti.min(total, cap)
            base = n_walls + 1 + cap
            for i in range(n_part + 1):
                wall_lists[base + i] = 0
            for k in range(ti.min(total, cap)):
                wall_lists[base + wall_lists[n_walls + 1 + k] + 1] += 1
            for i in range(n_part):
                wall_lists[base + i + 1] += wall_lists[base + i]
            for i in range(n_part):
                count[i] = wall_lists[base + i]
            for w in range(n_walls):
                for k in range(wall_lists[w], wall_lists[w + 1]):
                    i = wall_lists[n_walls + 1 + k]
                    wall_lists[base + n_part + 1 + count[i]] = w
                    count[i] += 1
            for w in range(n_walls):
                wall[w, W_XREF] = wall[w, W_X]
            for i in range(n_part):                 # the reference of the next rebuild test (also
                particle[i, P_XREF] = particle[i, P_X]   # set by the contact search, if the scene has one)
            count[0] = total
    return build_wall_lists



@ti.func
def wall_candidate(x: vec3, reach: f64, wall: ti.template(), wall_geom: ti.template(),
                   wall_const: ti.template(), w, skin: f64) -> ti.i32:
    """Whether a sphere centre x is within ``reach`` of wall w's plane (both sides) and
    of its panel (extents grown by the skin)."""
    rel = x - wall[w, W_X]
    hit = 1
    if rel.dot(wall_geom[w, WG_N]) > reach:
        hit = 0
    h1, h2 = wall_const[w, WC_HALF1], wall_const[w, WC_HALF2]
    if h1 > 0.0 and ti.abs(rel.dot(wall_geom[w, WG_E1])) > h1 + skin:
        hit = 0
    if h2 > 0.0 and ti.abs(rel.dot(wall_geom[w, WG_E2])) > h2 + skin:
        hit = 0
    return hit


BUILD_CONTACTS = {name: make_build_contacts(hot) for name, hot in STORAGES.items()}
BUILD_WALL_LISTS = {name: make_build_wall_lists(hot) for name, hot in STORAGES.items()}
