"""Each law of laws/ called directly (through a tiny test kernel) at analytic points,
and the bond-law records against their closed forms. The point law's own cases are in
tests/test_point_law.py; the bond through the step kernel in tests/test_bond_closed_form.py."""
import math

import numpy as np
import pytest
import taichi as ti

from taichi_gcm.engine import laws
from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import vec3
from taichi_gcm.engine.layouts import parse_layout
from taichi_gcm.materials import parameter_set
from taichi_gcm.genesis.packing import contact_stiffness
from taichi_gcm.verification.pair import drive, make_pair

A1, A2 = parameter_set("GCM-A1"), parameter_set("GCM-A2")
nd2 = ti.types.ndarray(dtype=ti.f64, ndim=2)


def call(kernel, rows, n_out):
    """Run ``kernel(inp, out)`` over the rows of ``rows``; returns ``out`` (len(rows), n_out)."""
    rows = np.asarray(rows, np.float64)
    inp, out = ti.ndarray(ti.f64, shape=rows.shape), ti.ndarray(ti.f64, shape=(len(rows), n_out))
    inp.from_numpy(rows)
    kernel(inp, out)
    return out.to_numpy()


@ti.func
def v3(a: ti.template(), i, k: ti.template()):
    return vec3(a[i, k], a[i, k + 1], a[i, k + 2])


@ti.kernel
def _stiffness(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        out[i, 0] = laws.normal_stiffness_linear(inp[i, 0], inp[i, 1], inp[i, 2], inp[i, 3])
        out[i, 1] = laws.normal_stiffness_bilinear(inp[i, 0], inp[i, 1], inp[i, 2], inp[i, 3])
        out[i, 2], out[i, 3] = laws.unbonded_stiffness(inp[i, 4], inp[i, 5], inp[i, 6], inp[i, 7])


def test_point_stiffness_and_unbonded_stiffness():
    o = call(_stiffness, [[+1e-9, 0.2, 10.0, 4.0, 50e9, 0.25, 1e-3, 1e-3],
                          [-1e-9, 0.2, 10.0, 4.0, 50e9, 0.25, 1e-3, 2e-3]], 4)
    assert list(o[:, 0]) == [2.0, 2.0]                        # w Kn, either sign
    assert list(o[:, 1]) == [2.0, 0.2 * 4.0]                  # tension: w Kn(tension)
    kn_equal = 50e9 * math.pi * 1e-3 / 2                      # E pi R^2 / 2R
    kn_unequal = 50e9 * math.pi * 1e-6 / 3e-3                 # E pi Rmin^2 / (R_A + R_B)
    assert o[0, 2] == pytest.approx(kn_equal, rel=1e-15) and o[0, 3] == pytest.approx(0.25 * kn_equal, rel=1e-15)
    assert o[1, 2] == pytest.approx(kn_unequal, rel=1e-15)
    host = contact_stiffness(50e9, np.array([1e-3, 1e-3]), np.array([1e-3, 2e-3]))
    assert host == pytest.approx(o[:, 2], rel=1e-15)          # genesis' NumPy twin: the same law


@ti.kernel
def _unbonded(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        fn, fs, _ = laws.unbonded_force(inp[i, 0], inp[i, 1], inp[i, 2], inp[i, 3], v3(inp, i, 4), v3(inp, i, 7),
                                     v3(inp, i, 10), inp[i, 13])
        out[i, 0] = fn
        for c in ti.static(range(3)):
            out[i, 1 + c] = fs[c]


def test_unbonded_force_is_linear_then_coulomb():
    kn, ks, mu, ov = 1e8, 2.5e7, 0.3, 1e-7
    # shear velocity 1e-9 m/step along y (its normal part, along x, is ignored), no carried force
    small = [kn, ks, mu, ov, 1, 0, 0, 0, 0, 0, 5e-9, 1e-9, 0, 1.0]
    # a carried shear force far above the friction limit: scaled back onto mu Fn
    large = [kn, ks, mu, ov, 1, 0, 0, 0, 0, 100.0, 0, 0, 0, 1.0]
    o = call(_unbonded, [small, large], 4)
    assert o[0, 0] == kn * ov and o[0, 1:] == pytest.approx([0, -ks * 1e-9, 0], rel=1e-15)
    assert o[1, 0] == kn * ov and o[1, 3] == pytest.approx(mu * kn * ov, rel=1e-15)


@ti.kernel
def _wall(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        ov, weight = laws.wall_overlap(v3(inp, i, 0), inp[i, 3], vec3(0.0, 0.0, 0.0), vec3(0.0, 0.0, 1.0),
                                       vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), inp[i, 4], inp[i, 5],
                                       inp[i, 7], inp[i, 8])
        out[i, 0] = ov * weight
        out[i, 1], out[i, 2] = laws.wall_contact(ov, inp[i, 6], inp[i, 3])
        out[i, 3] = weight


def test_wall_overlap_and_contact():
    r, kmod = 1e-3, 50e9
    o = call(_wall, [[0, 0, 0.9e-3, r, 0, 0, kmod, 0, 0],           # unbounded plane: overlap 0.1 mm
                     [0, 0, 1.1e-3, r, 0, 0, kmod, 0, 0],           # apart
                     [2e-3, 0, 0.9e-3, r, 1e-3, 0, kmod, 0, 0],     # off a bounded panel (half extent 1 mm)
                     [0.5e-3, 0, 0.9e-3, r, 1e-3, 1e-3, kmod, 0, 0],
                     [0.5e-3, 0, -0.2e-3, r, 1e-3, 1e-3, kmod, 0, 0],   # centre behind a bounded panel
                     [0.5e-3, 0, -0.2e-3, r, 0, 0, kmod, 0, 0]], 4)     # behind an unbounded plane
    kw = kmod * math.pi * r                                   # k_w = factor E_c pi R (SPEC §5)
    assert o[:, 0] == pytest.approx([1e-4, 0, 0, 1e-4, 0, 1.2e-3], rel=1e-12, abs=0)
    assert o[0, 2] == kw and o[0, 1] == pytest.approx(kw * 1e-4, rel=1e-12)
    assert o[[0, 3, 5], 3].tolist() == [1.0, 1.0, 1.0] and o[[2, 4], 3].tolist() == [0.0, 0.0]


def test_panel_force_ramps_down_over_its_edge_band():
    """A panel of half extents 1 mm with edge bands of 20% (x) and 10% (y): full force up to
    0.8 mm (x), then q^2 (3 - 2 q) down to 0 at the edge (q = (1 mm - |x|) / 0.2 mm), the
    product along both axes; a hard edge (band 0) keeps its whole force up to the edge."""
    r, kmod, h = 1e-3, 50e9, 1e-3
    rows = [[x, y, 0.9e-3, r, h, h, kmod, 0.2, 0.1] for x, y in
            ((0.8e-3, 0.0), (0.9e-3, 0.0), (-0.95e-3, 0.0), (0.9e-3, 0.95e-3), (1e-3, 0.0), (1.01e-3, 0.0))]
    rows.append([0.999e-3, 0.0, 0.9e-3, r, h, h, kmod, 0.0, 0.0])
    w = call(_wall, rows, 4)[:, 3]
    smooth = lambda q: q * q * (3 - 2 * q)
    assert w == pytest.approx([1.0, smooth(0.5), smooth(0.25), smooth(0.5) * smooth(0.5), 0.0, 0.0, 1.0],
                              rel=1e-9, abs=1e-15)


@ti.kernel
def _edge(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        out[i, 0] = laws.panel_edge_work(inp[i, 0], inp[i, 1], inp[i, 2], inp[i, 3], inp[i, 4])


def test_panel_edge_work_is_the_energy_no_force_paid():
    """(ov0, ov1, w0, w1, k_w): a sphere at plane overlaps 2 then 3 whose panel weight goes
    from 0 to 1 (a hard edge) gets k_w 2 3 / 2 (its energy after the step, k 3^2 / 2, less the
    trapezoid work k 3 (3 - 2) / 2), from 1 to 0 gives it back, across part of a band the
    share; nothing where the weight stays or the sphere is apart."""
    k = 4.0
    o = call(_edge, [[2, 3, 0, 1, k], [2, 3, 1, 0, k], [2, 3, 0.25, 0.75, k], [2, 3, 0.5, 0.5, k],
                     [0, 3, 0, 1, k]], 1)[:, 0]
    assert o.tolist() == [0.5 * k * 6, -0.5 * k * 6, 0.25 * k * 6, 0.0, 0.0]


@ti.kernel
def _motion(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        v = laws.damped_increment(v3(inp, i, 0), v3(inp, i, 3), inp[i, 6], inp[i, 7], inp[i, 8])
        for c in ti.static(range(3)):
            out[i, c] = v[c]
        out[i, 3] = laws.scaled_mass(inp[i, 9], inp[i, 6], inp[i, 8])
        out[i, 4] = laws.servo_speed(inp[i, 10], inp[i, 11], inp[i, 12], inp[i, 13], inp[i, 14], inp[i, 8])


def test_damping_mass_scaling_and_servo():
    alpha = 0.5
    # force 2 on each component; velocity +1, -1, 0: damping -alpha |F| sign(v)
    row = [2, 2, 2, 1, -1, 0, alpha, 1.0, 1.0, 8.0, 10.0, 4.0, 2.0, 0.3, 1.0]
    o = call(_motion, [row, row[:8] + [2.0] + row[9:12] + [0.0] + row[13:]], 5)
    assert list(o[0, :3]) == [1 + (2 - 1), -1 + (2 + 1), 0 + 2]
    assert o[0, 3] == 0.25 * 1.5 * 8.0                        # 0.25 (1 + alpha) k dt^2
    assert o[1, 3] == 0.25 * 1.5 * 8.0 * 4.0
    assert o[0, 4] == pytest.approx(0.3 * 6.0 / 2.0)          # gain err / k_sum (dt = 1), under the cap
    assert o[1, 4] == 1.0 / 2.0                               # nothing touches: full speed vmax / dt


@ti.kernel
def _rotate(inp: nd2, out: nd2):
    for i in range(inp.shape[0]):
        a = laws.rotate_vector(v3(inp, i, 0), v3(inp, i, 3), v3(inp, i, 6), inp[i, 9])
        for c in ti.static(range(3)):
            out[i, c] = a[c]


def test_rotate_vector_takes_the_normal_along_then_twists():
    c, s = math.cos(0.3), math.sin(0.3)
    o = call(_rotate, [[1, 0, 0, c, s, 0, 1, 0, 0, 0.0],           # n_old itself goes to n_new
                       [0, 0, 1, 0, 0, 1, 1, 0, 0, 0.5]], 3)       # a twist of 0.5 rad about n
    assert o[0] == pytest.approx([c, s, 0], abs=1e-15)
    assert o[1] == pytest.approx([math.cos(0.5), math.sin(0.5), 0], abs=1e-15)


def test_bond_law_records():
    assert laws.bond_law_for(A1) is laws.GCM and laws.bond_law_for(A2) is laws.GCM_BILINEAR
    assert laws.GCM.columns == tuple(c.name for c in schema.BY_NAME["bond_const"].columns)
    lay = parse_layout("gcm5")
    r, d0 = np.array([1e-3]), np.array([2e-3])
    c = laws.GCM.constants(A2, r, r, d0, lay)[0]
    area = math.pi * 1e-6
    kn, kn_t = A2.E_compression * area / 2e-3, A2.E_tension * area / 2e-3
    assert c[columns.BC_KN] == pytest.approx(kn, rel=1e-15) and c[columns.BC_KN_T] == pytest.approx(kn_t, rel=1e-15)
    assert c[columns.BC_KS] == pytest.approx(A2.eta * kn, rel=1e-15)
    assert c[columns.BC_FNT] == pytest.approx(A2.sigma_t * area) and c[columns.BC_FS] == pytest.approx(A2.tau * area)
    assert c[columns.BC_KT] == pytest.approx(2 * (kn + A2.eta * kn), rel=1e-15)          # eq. 18
    # k_theta = Ks d^2 + Ks d d + 2 (Ks + Kn) Rb^2 sum w r^2, d = 1 mm to x0; gcm5: sum w r^2 = 0.8
    ks = A2.eta * kn
    assert c[columns.BC_KTH_A] == pytest.approx(2 * ks * 1e-6 + 2 * (ks + kn) * 1e-6 * 0.8, rel=1e-14)


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_closed_forms_of_the_record_are_those_of_the_kernel(layout):
    """The record's closed forms against a bonded pair driven through the step kernel."""
    cf = laws.GCM.closed_forms(A1, 1e-3, 2e-3, parse_layout(layout))
    sv = make_pair(A1, layout)
    drive(sv, 10, v_b=[-1e-10, 0, 0])                         # approach 1e-9 m
    F, _, _ = sv.state.bond_forces(1)
    assert F[0, 0] == pytest.approx(cf["axial"] * 1e-9, rel=1e-9)
    sv = make_pair(A1, layout)
    drive(sv, 10, v_b=[0, 1e-10, 0])
    F, _, _ = sv.state.bond_forces(1)
    assert -F[0, 1] == pytest.approx(cf["shear"] * 1e-9, rel=1e-6)


def test_softening_records_declare_their_features_and_constants():
    """The softening records (laws.SOFTENING_LAWS): one per (bilinear, surface, cap), each
    naming what it compiles in; its constants are the GCM ones plus the critical opening
    and slip and the cap; its closed forms the fracture energies of the bond."""
    from taichi_gcm.engine.features import Features
    for (bilinear, surface, cap), law in laws.SOFTENING_LAWS.items():
        f = Features(bond_law=law)
        assert (f.softening, f.bilinear, f.surface_contact, f.compressive_cap) == (True, bilinear, surface, cap)
        assert laws.BOND_LAWS[law.name] is law
    for law in (laws.GCM, laws.GCM_BILINEAR, laws.GCM_SURFACE, laws.GCM_BILINEAR_SURFACE):
        assert not Features(bond_law=law).softening and not law.history
    mat = A1.with_(G_f1=100.0, G_f2=500.0, sigma_c=150e6)
    lay = parse_layout("gcm5")
    r, d0 = np.array([1e-3, 1.2e-3]), np.array([2.1e-3, 2.3e-3])
    c, ref = laws.softening_constants(mat, r, r + 1e-4, d0, lay), laws.gcm_constants(mat, r, r + 1e-4, d0, lay)
    assert np.array_equal(c[:, :columns.BC_WC1], ref[:, :columns.BC_WC1])
    assert np.all(c[:, columns.BC_WC1] == 2 * 100.0 / mat.sigma_t) and np.all(c[:, columns.BC_WC2] == 2 * 500.0 / mat.tau)
    assert c[:, columns.BC_FNC] == pytest.approx(150e6 * math.pi * r ** 2, rel=1e-15)
    cf = laws.softening_closed_forms(mat, 1e-3, 2e-3, lay)
    area = math.pi * 1e-6
    assert cf["energy_I"] == pytest.approx(100.0 * area) and cf["energy_II"] == pytest.approx(500.0 * area)
    assert cf["brittle_energy_I"] == pytest.approx(0.5 * cf["tension"] ** 2 / cf["axial"])
    assert laws.bond_law_for(mat).name == "gcm-softening-cap"
