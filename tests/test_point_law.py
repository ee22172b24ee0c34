"""The local-point law (paper Figure 2, SPEC §2) called directly, and through a bond."""
import numpy as np
import pytest
import taichi as ti

from taichi_gcm.engine import laws
from taichi_gcm.engine import columns, schema
from taichi_gcm.engine.fields import vec2
from taichi_gcm.materials import parameter_set
from taichi_gcm.verification.pair import drive, make_pair


@ti.kernel
def _law(inp: ti.types.ndarray(dtype=ti.f64, ndim=2), out: ti.types.ndarray(dtype=ti.f64, ndim=2),
         surface: ti.template()):
    for i in range(inp.shape[0]):
        Fn, fs, state, cracked = laws.point_law(inp[i, 0], vec2(inp[i, 1], inp[i, 2]), ti.i32(inp[i, 3]),
                                                inp[i, 4], inp[i, 5], inp[i, 6], inp[i, 7], inp[i, 8], surface)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = Fn, fs[0], fs[1], state, cracked


def law(rows, gap=None):
    """The point law at rows (U, fs, ft, state, kn, Fnt, Fs, mu); with ``gap`` [m], the
    ``"surface"`` cracked contact with that initial surface gap."""
    rows = np.asarray(rows, np.float64)
    rows = np.hstack([rows, np.full((len(rows), 1), 0.0 if gap is None else gap)])
    inp = ti.ndarray(ti.f64, shape=rows.shape)
    inp.from_numpy(rows)
    out = ti.ndarray(ti.f64, shape=(len(rows), 5))
    _law(inp, out, gap is not None)
    return out.to_numpy()


KN, FNT, FS, MU = 1e8, 100.0, 150.0, 0.3


def test_tension_cut_off_and_exact_strength():
    U_at = -FNT / KN
    o = law([[U_at, 0, 0, 0, KN, FNT, FS, MU],            # exactly at strength: intact
             [U_at * 1.000001, 0, 0, 0, KN, FNT, FS, MU]])  # just beyond: tension crack, no force
    assert o[0, 3] == schema.POINT_INTACT and o[0, 0] == pytest.approx(-FNT)
    assert o[1, 3] == schema.POINT_TENSION and o[1, 4] == 1 and o[1, 0] == 0.0


def test_shear_strength_grows_with_compression():
    Fn = 200.0
    limit = FS + MU * Fn
    o = law([[Fn / KN, limit, 0, 0, KN, FNT, FS, MU],
             [Fn / KN, 0.6 * limit, 0.8 * limit * 1.000001, 0, KN, FNT, FS, MU],
             [-50.0 / KN, FS * 1.000001, 0, 0, KN, FNT, FS, MU]])   # tension: no friction gain
    assert o[0, 3] == schema.POINT_INTACT and o[0, 1] == limit
    assert o[1, 3] == schema.POINT_SHEAR
    # cracked in the same step: Coulomb friction along the trial direction
    assert np.hypot(o[1, 1], o[1, 2]) == pytest.approx(MU * Fn)
    assert o[1, 1] / o[1, 2] == pytest.approx(0.6 / 0.8)
    assert o[2, 3] == schema.POINT_SHEAR and o[2, 0] == 0.0 and o[2, 1] == 0.0


def test_tension_is_tested_before_shear():
    o = law([[-2 * FNT / KN, 10 * FS, 0, 0, KN, FNT, FS, MU]])
    assert o[0, 3] == schema.POINT_TENSION


def test_cracked_point_carries_compression_and_friction_only():
    rng = np.random.default_rng(0)
    rows = []
    for _ in range(200):
        U = rng.uniform(-5, 5) * FNT / KN
        fs = rng.normal(size=2) * FS * 2
        rows.append([U, fs[0], fs[1], rng.integers(1, 3), KN, FNT, FS, MU])
    o = law(rows)
    assert np.all(o[:, 0] >= 0)
    assert np.all(np.hypot(o[:, 1], o[:, 2]) <= MU * o[:, 0] * (1 + 1e-12) + 1e-300)
    assert np.all(o[:, 4] == 0)                      # already cracked: no new event
    U = np.array(rows)[:, 0]
    assert np.allclose(o[U > 0, 0], KN * U[U > 0])


A1 = parameter_set("GCM-A1")
R = 1e-3


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_pulled_bond_cracks_at_Fnt_then_carries_only_compression(layout):
    sv = make_pair(A1, layout)
    kn = A1.E_compression * np.pi * R ** 2 / (2 * R)
    fnt = A1.sigma_t * np.pi * R ** 2
    rate = 1e-8
    k_crit = int(np.floor(fnt / kn / rate)) + 1        # first step beyond strength
    drive(sv, k_crit - 1, v_b=[rate, 0, 0])
    F, _, _ = sv.state.bond_forces(1)
    assert -F[0][0] == pytest.approx(kn * rate * (k_crit - 1), rel=1e-9)
    assert -F[0][0] <= fnt and sv.crack_counts() == (0, 0)
    drive(sv, 1, v_b=[rate, 0, 0])
    cracks = sv.cracks()
    assert len(cracks) == sv.model.n_points and np.all(cracks["mode"] == schema.POINT_TENSION)
    assert np.all(cracks["step"] == k_crit)
    assert np.allclose(sv.state.bond_forces(1)[0], 0.0)
    # push back past the initial position: compression from the original reference
    back = 2 * k_crit * rate
    drive(sv, 100, v_b=[-back / 100, 0, 0])
    F, _, _ = sv.state.bond_forces(1)
    assert F[0][0] == pytest.approx(kn * (back - k_crit * rate), rel=1e-9)
    drive(sv, 100, v_b=[back / 100, 0, 0])             # and pulled again: no tension
    assert sv.state.bond_forces(1)[0][0][0] == pytest.approx(0.0, abs=1e-12 * fnt)


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_sheared_bond_cracks_at_Fs_plus_mu_Fn_then_slides(layout):
    sv = make_pair(A1, layout)
    kn = A1.E_compression * np.pi * R ** 2 / (2 * R)
    ks = A1.eta * kn
    fs = A1.tau * np.pi * R ** 2
    drive(sv, 10, v_b=[-1e-7, 0, 0])                  # compress: Fn = kn * 1e-6
    fn = kn * 1e-6
    assert sv.state.bond_forces(1)[0][0][0] == pytest.approx(fn, rel=1e-9)
    limit = fs + A1.mu * fn
    rate = limit / ks / 400
    history = []
    for _ in range(420):
        drive(sv, 1, v_b=[0, rate, 0])
        F = sv.state.bond_forces(1)[0][0]
        n = sv.state.nd["bond_vec"].to_numpy()[0, columns.B_N]
        f_n = F.dot(n)                                 # normal and shear parts in the bond frame
        history.append((f_n, np.linalg.norm(F - f_n * n), sv.crack_counts()[1]))
    history = np.array(history)
    first = int(np.argmax(history[:, 2] > 0))
    assert history[first, 2] == sv.model.n_points and sv.crack_counts()[0] == 0
    # the step before the crack is within strength; the crack happens at the closed form
    # (the normal force drifts by the second-order opening of the sheared pair)
    assert history[first - 1, 1] <= fs + A1.mu * history[first - 1, 0] * (1 + 1e-9)
    assert history[first - 1, 1] == pytest.approx(limit, rel=5e-3)
    # cracked: Coulomb friction on the compression that remains
    assert history[-1, 1] == pytest.approx(A1.mu * history[-1, 0], rel=1e-9)


def test_bilinear_modulus_on_each_side_of_zero():
    A2 = parameter_set("GCM-A2")
    for sign, modulus in ((+1, A2.E_tension), (-1, A2.E_compression)):
        sv = make_pair(A2, "gcm5")
        delta = 1e-8
        drive(sv, 10, v_b=[sign * delta / 10, 0, 0])
        F, _, _ = sv.state.bond_forces(1)
        assert abs(F[0][0]) == pytest.approx(modulus * np.pi * R ** 2 / (2 * R) * delta, rel=1e-9)


def test_surface_cracked_contact_pushes_only_once_surfaces_touch():
    """``cracked_contact = "surface"`` (SPEC §2): a cracked point of a pair with initial gap
    g carries ``Fn = kn (U - g)`` for U > g and nothing below (closed form); its friction
    follows that force; intact points are unchanged; a zero gap is the ``"bond"`` law."""
    g = 2e-6
    U = np.array([-1e-6, 0.5e-6, 1.9e-6, 2.0e-6, 2.5e-6, 4e-6])
    rows = [[u, 50.0, 0.0, schema.POINT_TENSION, KN, FNT, FS, MU] for u in U]
    o = law(rows, gap=g)
    assert np.array_equal(o[:, 0], np.maximum(KN * (U - g), 0.0))
    assert np.allclose(np.hypot(o[:, 1], o[:, 2]), np.minimum(50.0, MU * np.maximum(KN * (U - g), 0.0)), rtol=1e-14)
    # intact points: the same as the bond law, crack test included
    intact = [[u, 10.0, 0.0, schema.POINT_INTACT, KN, FNT, FS, MU] for u in U]
    assert np.array_equal(law(intact, gap=g), law(intact))
    # a point cracking in shear inside the gap loses its normal force at once
    o = law([[1e-6, 1e3, 0.0, schema.POINT_INTACT, KN, FNT, FS, MU]], gap=g)
    assert o[0, 3] == schema.POINT_SHEAR and o[0, 0] == 0.0 and o[0, 1] == 0.0
    # gap 0 (overlapping pairs): bit for bit the bond law
    assert np.array_equal(law(rows, gap=0.0), law(rows))
