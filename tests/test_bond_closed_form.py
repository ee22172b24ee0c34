"""Two bonded particles against the closed forms of the 3D-GCM bond (SPEC §2, eq. 19-20).

Both particles are driven kinematically; the bond's force and moments are read at the
final configuration. Displacements are small (1e-9 of a 2 mm bond) so the geometric
non-linearity is below the tolerances.
"""
import numpy as np
import pytest

from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.layouts import disc_moments, parse_layout
from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.pair import drive, make_pair

A1 = parameter_set("GCM-A1")
R = 1e-3
D0 = 2 * R
KN = A1.E_compression * np.pi * R ** 2 / D0
KS = A1.eta * KN
LAYOUTS = ["pcm", "gcm5", "rings(2,8)", "rings(4,12)"]


def bond(solver):
    F, MA, MB = solver.state.bond_forces(1)
    return F[0], MA[0], MB[0]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_axial_stiffness_is_Kn(layout):
    sv = make_pair(A1, layout)
    delta = 1e-9
    drive(sv, 10, v_b=[-delta / 10, 0, 0])            # approach: compression
    F, _, _ = bond(sv)
    assert F[0] == pytest.approx(KN * delta, rel=1e-9)   # B is pushed away (+x)
    assert abs(F[1]) < 1e-9 * KN * delta and abs(F[2]) < 1e-9 * KN * delta


@pytest.mark.parametrize("layout", LAYOUTS)
def test_shear_stiffness_is_Ks(layout):
    sv = make_pair(A1, layout)
    delta = 1e-9
    drive(sv, 10, v_b=[0, delta / 10, 0])
    F, MA, MB = bond(sv)
    assert -F[1] == pytest.approx(KS * delta, rel=1e-6)  # resists the motion
    # the shear force acts at the contact: moments about the centres equal and same sign
    assert MB[2] == pytest.approx(KS * delta * R, rel=1e-6)
    assert MA[2] == pytest.approx(KS * delta * R, rel=1e-6)


def _frame(sv):
    bv = sv.state.nd["bond_vec"].to_numpy()[0]
    return bv[columns.B_N], bv[columns.B_S]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_bending_stiffness(layout):
    sv = make_pair(A1, layout)
    n, s = _frame(sv)
    t = np.cross(n, s)
    lay = parse_layout(layout)
    theta, steps = 1e-7, 10
    for axis, weight_sq in ((s, np.sum(lay[:, 2] * lay[:, 1] ** 2)), (t, np.sum(lay[:, 2] * lay[:, 0] ** 2))):
        sv = make_pair(A1, layout)
        w = axis * theta / 2 / steps                    # A and B turn oppositely: pure bending
        drive(sv, steps, w_a=-w, w_b=w)
        F, MA, MB = bond(sv)
        k_bend = KN * R ** 2 * weight_sq                 # sum_j kn_j t_j^2
        assert -MB.dot(axis) == pytest.approx(k_bend * theta, rel=1e-6, abs=1e-12 * KN * R ** 2 * theta)
        assert np.allclose(MA, -MB, atol=1e-9 * KN * R ** 2 * theta)
        assert np.linalg.norm(F) < 1e-6 * KN * R * theta


@pytest.mark.parametrize("layout", LAYOUTS)
def test_twisting_stiffness(layout):
    sv = make_pair(A1, layout)
    theta, steps = 1e-7, 10
    w = np.array([1.0, 0, 0]) * theta / 2 / steps
    drive(sv, steps, w_a=-w, w_b=w)
    F, MA, MB = bond(sv)
    k_twist = KS * R ** 2 * disc_moments(parse_layout(layout))[2]   # sum_j ks_j (s^2 + t^2)
    assert -MB[0] == pytest.approx(k_twist * theta, rel=1e-6, abs=1e-12 * KS * R ** 2 * theta)
    assert np.linalg.norm(F) < 1e-6 * KS * R * theta


def test_rings_converge_to_the_uniform_disc():
    """Bending/twisting equal the parallel bond's Kn Rb^2/4 and Ks Rb^2/2 for every ring
    count; gcm5 is 1.6 times stiffer. The first-crack bending moment tends to
    sigma_t pi Rb^3 / 4 as rings are added (error shrinks monotonically)."""
    theta = 1e-7
    m_disc = A1.sigma_t * np.pi * R ** 3 / 4
    errors = []
    for n_rings in (1, 2, 4, 8):
        layout = f"rings({n_rings},16)"
        sv = make_pair(A1, layout)
        n, s = _frame(sv)
        drive(sv, 10, w_a=-s * theta / 20, w_b=s * theta / 20)
        _, _, MB = bond(sv)
        assert -MB.dot(s) == pytest.approx(KN * R ** 2 / 4 * theta, rel=1e-5)
        # first crack: outermost point reaches Fnt_j; M = k_bend * theta_crack
        lay = parse_layout(layout)
        tmax = np.max(np.abs(lay[:, 1]))
        theta_crack = A1.sigma_t / (A1.E_compression / D0 * tmax * R)     # U = theta t R
        m_first = KN * R ** 2 / 4 * theta_crack
        errors.append(abs(m_first - m_disc) / m_disc)
    assert errors == sorted(errors, reverse=True)
    assert errors[-1] < 0.15 and errors[0] > 0.3
    assert disc_moments(parse_layout("gcm5"))[1] / 0.25 == pytest.approx(1.6)


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_elastic_energy_of_a_stretched_and_of_a_broken_bond(layout):
    """Intact and stretched by delta: Kn delta^2 / 2. Pulled on past its tensile strength:
    every point cracks in tension and the bond stores nothing, however far it is pulled."""
    sv = make_pair(A1, layout)
    delta = 1e-9
    drive(sv, 10, v_b=[delta / 10, 0, 0])
    assert sv.elastic_energy() == pytest.approx(0.5 * KN * delta ** 2, rel=1e-9)
    crack = 2 * A1.sigma_t * np.pi * R ** 2 / KN                  # twice the strength's opening
    drive(sv, 10, v_b=[crack / 10, 0, 0])
    assert np.all(sv.state.numpy("point_int")[:1, :, columns.PI_STATE] == schema.POINT_TENSION)
    assert sv.elastic_energy() == 0.0
