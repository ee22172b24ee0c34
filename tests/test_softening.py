"""The softening point law (engine/laws/softening.py) against closed forms: the law
itself through a tiny test kernel that walks one point along a displacement path, and a
bonded pair (scenes/pair.py) pulled and sheared through softening with the energy budget on;
partial bonding (POINT_SLIT) and the compressive cap."""
import math

import numpy as np
import pytest
import taichi as ti

from taichi_gcm.engine import columns, laws, schema
from taichi_gcm.engine.builder import slit_points
from taichi_gcm.engine.fields import vec2
from taichi_gcm.materials import parameter_set
from taichi_gcm.engine.laws.softening import softening_point_law
from taichi_gcm.verification.pair import make_pair

nd1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
nd2 = ti.types.ndarray(dtype=ti.f64, ndim=2)
A1 = parameter_set("GCM-A1")
R = 1e-3
AREA = math.pi * R ** 2
KN = A1.E_compression * AREA / (2 * R)
KS = A1.eta * KN
FNT, FS = A1.sigma_t * AREA, A1.tau * AREA
D0 = FNT / KN                                    # opening at the tensile strength [m]


@ti.kernel
def _walk(path: nd2, par: nd1, const: nd2, out: nd2, cap: ti.template(), brittle: ti.template()):
    """One point along ``path`` rows (U, slip increment along s, along t), carrying its shear
    force, state and history: ``par`` = (kn, ks, fnt, fs, mu, wc1, wc2, fnc), ``const`` a one-row
    bond_const with the critical opening and slip; ``out`` rows = (Fn, Fs_s, Fs_t, state,
    cracked_now, D, w_p, released, slipped); ``brittle`` walks the paper's point law
    (laws.point_law) instead."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        fs = vec2(0.0, 0.0)
        state = 0
        h = vec2(0.0, 0.0)
        for k in range(path.shape[0]):
            fs_old = fs
            fs = fs - par[1] * vec2(path[k, 1], path[k, 2])
            Fn, cracked = 0.0, 0
            lost = vec2(0.0, 0.0)
            if ti.static(brittle):
                Fn, fs, state, cracked = laws.point_law(path[k, 0], fs, state, par[0], par[2], par[3], par[4],
                                                        0.0, False)
            else:
                Fn, fs, state, cracked, h, lost = softening_point_law(
                    path[k, 0], fs, fs_old, state, h, par[0], par[1], par[2], par[3], par[4], par[7], 0.0, const, 0,
                    False, cap)
            out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = Fn, fs[0], fs[1], state, cracked
            out[k, 5], out[k, 6], out[k, 7], out[k, 8] = h[0], h[1], lost[0], lost[1]


def walk(U, slip, wc1=0.0, wc2=0.0, mu=A1.mu, fnc=None, brittle=False):
    """The point law along approaches ``U`` (n,) [m] and shear slips ``slip`` (n,) [m] (total,
    along s); returns ``out`` (n, 9) of ``_walk``."""
    U = np.asarray(U, float)
    ds = np.diff(np.concatenate([[0.0], np.broadcast_to(np.asarray(slip, float), U.shape)]))
    path = np.stack([U, ds, np.zeros_like(U)], 1)
    par = np.array([KN, KS, FNT, FS, mu, wc1, wc2, 0.0 if fnc is None else fnc])
    a, p, o = ti.ndarray(ti.f64, path.shape), ti.ndarray(ti.f64, (8,)), ti.ndarray(ti.f64, (len(U), 9))
    c = ti.ndarray(ti.f64, (1, columns.N_BOND_CONST))
    row = np.zeros((1, columns.N_BOND_CONST))
    row[0, columns.BC_WC1], row[0, columns.BC_WC2] = wc1, wc2
    a.from_numpy(path)
    p.from_numpy(par)
    c.from_numpy(row)
    _walk(a, p, c, o, fnc is not None, brittle)
    return o.to_numpy()


def mode_I_force(delta, wc1):
    """Closed form of a pulled point: tension [N] at opening ``delta`` [m]."""
    return np.where(delta <= D0, KN * delta, np.clip(FNT * (wc1 - delta) / (wc1 - D0), 0.0, None))


def test_mode_I_force_opening_curve_and_fracture_energy():
    G = 100.0                                        # J/m2 (a point of the whole area)
    wc1 = 2 * G / A1.sigma_t
    delta = np.linspace(0, 1.3 * wc1, 5001)[1:]
    o = walk(-delta, 0.0, wc1=wc1)
    assert np.abs(-o[:, 0] - mode_I_force(delta, wc1)).max() < 1e-9 * FNT
    state = o[:, 3].astype(int)
    assert set(state[delta < D0]) == {schema.POINT_INTACT}
    first = int(np.argmax(o[:, 4]))
    assert o[:, 4].sum() == 1 and state[first] == schema.POINT_TENSION        # one crack, where D would pass 1
    assert delta[first - 1] < wc1 <= delta[first] and set(state[first:]) == {schema.POINT_TENSION}
    assert set(state[(delta > D0) & (delta < delta[first - 1])]) == {schema.POINT_SOFTENING}
    assert np.all(np.diff(o[:first, 5]) >= 0) and o[first, 5] == 1.0      # D grows to 1
    assert o[:, 7].sum() == pytest.approx(G * AREA, rel=1e-6) and o[:, 8].sum() == 0.0


def test_mode_II_force_slip_curve_cohesion_and_friction_energies():
    G, U0 = 500.0, 2e-6
    wc2 = 2 * G / A1.tau
    fn = KN * U0
    top = FS + A1.mu * fn
    s = np.linspace(0, 1.3 * (wc2 + top / KS), 6001)[1:]
    o = walk(np.full_like(s, U0), s, wc2=wc2)
    assert np.all(o[:, 0] == fn)                                        # no dilation
    # closed form: elastic to Fs + mu Fn, then the cohesion falls linearly with the plastic slip
    D = np.clip((s - top / KS) / (wc2 - FS / KS), 0.0, 1.0)
    expected = np.where(s <= top / KS, KS * s, A1.mu * fn + FS * (1 - D))
    assert np.abs(np.hypot(o[:, 1], o[:, 2]) - expected).max() < 1e-9 * FS
    assert o[:, 4].sum() == 1 and schema.POINT_SHEAR in o[:, 3]
    plastic = s[-1] - A1.mu * fn / KS
    assert o[:, 7].sum() == pytest.approx(G * AREA, rel=1e-6)            # cohesion: G_f2 x area
    assert o[:, 8].sum() == pytest.approx(A1.mu * fn * plastic, rel=1e-6)    # friction: mu Fn x slip


def test_mixed_mode_spends_the_energies_by_the_linear_rule():
    """A proportional path (opening and slip together, both branches past their strength):
    the cohesive work of each mode, G_I = int T dw_p and G_II the rest, obeys
    G_I / G_f1 + G_II / G_f2 = 1 (the linear interaction, softening.py)."""
    G1, G2 = 100.0, 400.0
    wc1, wc2 = 2 * G1 / A1.sigma_t, 2 * G2 / A1.tau
    t = np.linspace(0, 1, 20001)[1:]
    o = walk(-3 * wc1 * t, 2 * wc2 * t, wc1=wc1, wc2=wc2)
    assert o[:, 4].sum() == 1
    tension, wp = -o[:, 0], o[:, 6]
    G_I = float(np.sum(0.5 * (tension[1:] + tension[:-1]) * np.diff(wp))) / AREA
    G_II = o[:, 7].sum() / AREA - G_I
    assert 0.05 < G_I / G1 < 0.95
    assert G_I / G1 + G_II / G2 == pytest.approx(1.0, abs=2e-3)


def test_zero_or_small_fracture_energy_is_the_brittle_law():
    """G_f = 0, or a G_f below the elastic energy the point holds at its strength (a snap-back
    that no point under displacement control follows), cracks at once: the brittle curve bit
    for bit; above it the softening branch shrinks onto the brittle curve as G_f falls."""
    delta = np.linspace(0, 3 * D0, 3001)[1:]
    slip = 0.4 * delta * KN / KS
    brittle = walk(-delta, slip, brittle=True)
    for wc1 in (0.0, 0.5 * D0, 0.999 * D0):
        soft = walk(-delta, slip, wc1=wc1, wc2=0.0)
        assert np.array_equal(soft[:, :5], brittle[:, :5])
    gaps = []
    for eps in (0.1, 0.01, 0.001):
        soft = walk(-delta, 0.0, wc1=D0 * (1 + eps))
        ref = walk(-delta, 0.0, brittle=True)
        gaps.append(np.abs(soft[:, 0] - ref[:, 0]).sum() * (delta[1] - delta[0]))
    # the area between the curves, (wc1 - d0) Fnt / 2, goes to zero with G_f - G_brittle
    assert gaps[0] == pytest.approx(0.1 * D0 * FNT / 2, rel=0.05)
    assert gaps[1] < 0.15 * gaps[0] and gaps[2] < 0.15 * gaps[1]


def test_unloading_is_elastic_and_reclosing_pushes_from_the_reference():
    wc1 = 5 * D0
    path = np.concatenate([np.linspace(0, -2 * D0, 201)[1:], np.linspace(-2 * D0, 2 * D0, 401)[1:]])
    o = walk(path, 0.0, wc1=wc1)
    k = 199                                          # the turning point: softened, D = 0.25
    D, wp = o[k, 5], o[k, 6]
    assert D == pytest.approx(0.25, rel=1e-9) and -o[k, 0] == pytest.approx(0.75 * FNT, rel=1e-9)
    back = path[k + 1:]
    expected = np.where(back < -wp, KN * (back + wp), np.where(back < 0, 0.0, KN * back))
    assert np.abs(o[k + 1:, 0] - expected).max() < 1e-9 * FNT
    assert np.all(o[k + 1:, 5] == D) and np.all(o[k + 1:, 3] == schema.POINT_SOFTENING)


def test_compressive_cap_bounds_the_friction_term_of_intact_points():
    """With a cap Fnc the shear strength is Fs + mu min(Fn, Fnc): below the cap as before,
    above it flat (closed form of the first crack of a point sheared at fixed compression)."""
    fnc = 3 * FNT
    for fn in (1.0 * FNT, 6.0 * FNT):
        top = FS + A1.mu * min(fn, fnc)
        s = np.linspace(0, 1.2 * top / KS, 4001)[1:]
        o = walk(np.full_like(s, fn / KN), s, fnc=fnc)
        first = int(np.argmax(o[:, 4]))
        assert o[first, 3] == schema.POINT_SHEAR
        assert KS * s[first - 1] <= top < KS * s[first]
        # once cracked, friction on the whole compression (today's cracked point, no cap)
        assert np.hypot(o[-1, 1], o[-1, 2]) == pytest.approx(A1.mu * fn, rel=1e-12)


# ------------------------------------------------------------------ through a bonded pair
S1 = A1.with_(G_f1=100.0, name="S1")


def pull(sv, n, step):
    sv.state.set_velocity([1], [[step, 0.0, 0.0]])
    out = []
    for _ in range(n):
        sv.step(250)
        out.append(-sv.state.bond_forces(1)[0][0][0])
    return np.array(out)


@pytest.mark.parametrize("layout", ["pcm", "gcm5"])
def test_pulled_pair_softens_and_releases_G_f1_times_the_area(layout):
    sv = make_pair(S1, layout, energy=True)
    assert sv.features.bond_law.name == "gcm-softening" and sv.features.softening
    step = 5e-10
    wc1 = 2 * S1.G_f1 / S1.sigma_t
    F = pull(sv, int(1.2 * wc1 / step / 250), step)
    delta = step * 250 * np.arange(1, len(F) + 1)
    assert np.abs(F - mode_I_force(delta, wc1)).max() < 1e-8 * FNT
    assert sv.crack_counts() == (sv.model.n_points, 0)
    cracks = sv.cracks()
    assert np.all(cracks["step"] * step >= wc1 * (1 - 1e-9))          # logged when G_f is spent
    b = sv.energy()
    assert b["released"] == pytest.approx(S1.G_f1 * AREA, rel=1e-6)    # sum over the points: G_f1 w_j pi Rb^2
    assert b["friction_points"] == 0.0 and abs(b["residual"]) < 1e-5


def test_sheared_pair_releases_G_f2_times_the_area():
    """Compressed, then slid sideways until the cohesion is spent (mu = 0: no friction term):
    the cohesion releases G_f2 pi Rb^2 and the budget closes."""
    mat = A1.with_(mu=0.0, G_f2=500.0, name="S2")
    sv = make_pair(mat, "gcm5", energy=True)
    sv.state.set_velocity([1], [[-1e-9, 0.0, 0.0]])
    sv.step(2000)                 # U = 2e-6 m, in small steps (a velocity change costs F ds / 2 of the budget)
    step = 2e-9
    wc2 = 2 * mat.G_f2 / mat.tau
    sv.state.set_velocity([1], [[0.0, step, 0.0]])
    shear = []
    for _ in range(int(1.15 * (wc2 + FS / KS) / step / 250)):
        sv.step(250)
        F = sv.state.bond_forces(1)[0][0]
        n = sv.state.numpy("bond_vec")[0, columns.B_N]
        shear.append(np.linalg.norm(F - F.dot(n) * n))
    shear = np.array(shear)
    assert shear.max() == pytest.approx(FS, rel=1e-2) and shear[-1] < 1e-6 * FS     # sampled every 250 steps
    assert sv.crack_counts() == (0, sv.model.n_points)
    b = sv.energy()
    assert b["released"] == pytest.approx(mat.G_f2 * AREA, rel=2e-3)   # the pair's rotation: ~s / d
    assert abs(b["residual"]) < 1e-3


def test_zero_fracture_energy_is_the_brittle_record_and_run():
    zero = A1.with_(G_f1=0.0, G_f2=0.0, slit_fraction=0.0, name="zero")
    assert laws.bond_law_for(zero) is laws.GCM and not zero.softening
    assert laws.bond_law_for(A1.with_(sigma_c=200e6)).name == "gcm-softening-cap"
    assert laws.bond_law_for(parameter_set("GCM-A2").with_(G_f2=1.0), "surface").name == \
        "gcm-softening-bilinear-surface"
    runs = []
    for mat in (A1, zero):
        sv = make_pair(mat, "gcm5")
        pull(sv, 30, 2e-9)
        runs.append((sv.state.numpy("point_f").tobytes(), sv.state.numpy("point_int").tobytes(),
                     sv.cracks().tobytes()))
    assert runs[0] == runs[1]


# ------------------------------------------------------------------ partial bonding
def test_slit_fraction_is_as_asked_and_seeded():
    n_bonds, n_points, f = 4000, 5, 0.3
    states = slit_points(n_bonds, n_points, f, seed=7)
    n = states.size
    k = int(np.count_nonzero(states == schema.POINT_SLIT))
    assert abs(k - f * n) < 4 * math.sqrt(n * f * (1 - f))            # binomial, 4 sigma
    assert set(np.unique(states)) == {schema.POINT_INTACT, schema.POINT_SLIT}
    assert np.array_equal(states, slit_points(n_bonds, n_points, f, seed=7))
    assert not np.array_equal(states, slit_points(n_bonds, n_points, f, seed=8))
    assert np.all(slit_points(10, 5, 0.0, seed=7) == schema.POINT_INTACT)


def test_gapped_bonds_left_wholly_unbonded_as_asked():
    n_bonds = 4000
    gapped = np.arange(n_bonds) % 3 != 0
    states = slit_points(n_bonds, 5, 0.0, 3, gapped, 0.4)
    whole = np.all(states == schema.POINT_SLIT, axis=1)
    assert np.all(states[~gapped] == schema.POINT_INTACT) and np.all(whole | (states == schema.POINT_INTACT).all(1))
    n, k = int(gapped.sum()), int(whole.sum())
    assert abs(k - 0.4 * n) < 4 * math.sqrt(n * 0.4 * 0.6)
    # through the builder: a pair 1 um apart is gapped, a touching one is not
    mat = A1.with_(slit_gapped_fraction=1.0)
    for d0, slit in ((2 * R + 1e-6, True), (2 * R, False)):
        sv = make_pair(mat, "gcm5", d0=d0)
        assert np.all((sv.state.numpy("point_int")[0, :, columns.PI_STATE] == schema.POINT_SLIT) == slit)
        assert sv.features.bond_law is laws.GCM                 # partial bonding alone: the brittle law


def test_slit_points_carry_no_tension_coulomb_friction_only_and_are_no_cracks():
    mat = A1.with_(slit_fraction=0.4, name="slits")
    sv = make_pair(mat, "rings(3,8)", seed=3, energy=True)
    lay = sv.model.host["layout"]
    slit = sv.state.numpy("point_int")[0, :, columns.PI_STATE] == schema.POINT_SLIT
    assert 0 < slit.sum() < len(lay)
    bonded = 1.0 - lay[slit, 2].sum()
    # pulled within strength: only the bonded points carry tension
    pull(sv, 1, 1e-9)
    delta = 250e-9
    assert -sv.state.bond_forces(1)[0][0][0] == pytest.approx(bonded * KN * delta, rel=1e-9)
    pf = sv.state.numpy("point_f")[0]
    # pulled to failure: the bonded points crack (and are logged), the slit ones never
    pull(sv, 20, 1e-9)
    assert sum(sv.crack_counts()) == int((~slit).sum())
    assert set(sv.cracks()["point"]) == set(np.nonzero(~slit)[0])
    # pushed back into compression and slid: every point (slit or cracked) carries mu Fn at most
    sv.state.set_velocity([1], [[-2e-8, 0.0, 0.0]])
    sv.step(500)
    sv.state.set_velocity([1], [[0.0, 1e-8, 0.0]])
    sv.step(2000)
    pf = sv.state.numpy("point_f")[0]
    fn = KN * lay[:, 2] * np.clip(pf[:, columns.PT_U], 0, None)
    fs = np.hypot(pf[:, columns.PT_FS], pf[:, columns.PT_FT])
    assert np.all(fn > 0) and np.allclose(fs, A1.mu * fn, rtol=1e-9)
    assert sum(sv.crack_counts()) == int((~slit).sum())
    assert np.all(sv.state.numpy("point_int")[0, slit, columns.PI_STATE] == schema.POINT_SLIT)
    assert sv.energy()["friction_points"] > 0


def test_readers_of_point_states_do_not_count_slits_or_softening_points_as_cracks():
    from taichi_gcm.render.vtk_out import particle_damage
    bonds = np.array([[0, 1], [1, 2]])
    states = np.array([[schema.POINT_SLIT, schema.POINT_SOFTENING, schema.POINT_TENSION, 0],
                       [schema.POINT_SHEAR, schema.POINT_SLIT, schema.POINT_SLIT, 0]], np.int8)
    np.testing.assert_allclose(particle_damage(bonds, states, 3), [1 / 4, 2 / 8, 1 / 4])


@pytest.mark.parametrize("change, words", [
    (dict(G_f1=-1.0), "G_f1 must be a finite number >= 0"), (dict(G_f2=math.inf), "G_f2 must be a finite"),
    (dict(slit_fraction=1.0), "slit_fraction must be a number in [0, 1)"),
    (dict(slit_fraction=-0.2), "slit_fraction must be"), (dict(sigma_c=0.0), "sigma_c must be a finite number > 0"),
    (dict(slit_gapped_fraction=1.5), "slit_gapped_fraction must be a number in [0, 1]"),
])
def test_material_refuses_bad_softening_parameters(change, words):
    from taichi_gcm.errors import InputError
    with pytest.raises(InputError, match=re_escape(words)):
        A1.with_(**change)


def re_escape(text):
    import re
    return re.escape(text)


def test_brittle_tension_of_a_softening_record_closes_the_budget_as_the_brittle_law():
    """G_f1 = 0 with G_f2 > 0: the softening record cracks in tension at once, releasing the
    energy of the step's midpoint as the brittle law does (bonds.law_point), so the budget
    closes to round-off; the same steps and forces as the brittle record."""
    runs = {}
    for mat in (A1, A1.with_(G_f2=500.0, name="S2")):
        sv = make_pair(mat, "gcm5", energy=True)
        sv.state.set_velocity([1], [[1e-9, 0.0, 0.0]])
        sv.step(2000)
        runs[sv.features.bond_law.name] = (sv.crack_counts(), sv.energy(), sv.cracks()["step"].tolist())
    (c0, b0, s0), (c1, b1, s1) = runs["gcm"], runs["gcm-softening"]
    assert c0 == c1 == (5, 0) and s0 == s1
    assert b1["released"] == pytest.approx(b0["released"], rel=1e-12) and abs(b1["residual"]) < 1e-9
