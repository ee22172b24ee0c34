"""Property-based tests (hypothesis): the GCM point law's return mapping never leaves a
force outside the strength envelope and a cracked point never carries tension (called
directly and through a driven bond); input validation accepts exactly the documented
ranges and turns any file, however broken, into an InputError."""
import math

import numpy as np
import pytest
import taichi as ti
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from taichi_gcm.engine import columns, schema
from taichi_gcm.errors import InputError
from taichi_gcm.runner.request import RunRequest, check_request
from taichi_gcm.materials import PARAMETER_SETS, parameter_set
from taichi_gcm.verification.pair import drive, make_pair
from taichi_gcm.genesis.specimen import (MODULUS_GPA, PARTICLE_SIZE_MM, POROSITY_RANGE, SPECIMEN_SIZE_MM, STRESS_MPA,
                                 load_specimen)

from test_point_law import law

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
REL = 1e-12          # the kernel's |fs| (sqrt of a sum of squares) against np.hypot


# ---------------------------------------------------------------------- the point law
def ratios():
    """Force / strength ratios, with the exact strength and its neighbours. Ratios below
    1e-100 (forces below ~1e-100 N) are left out: see the underflow test below."""
    return st.one_of(st.floats(-20.0, 20.0).filter(lambda r: r == 0.0 or abs(r) > 1e-100),
                     st.sampled_from([-1.0, 1.0, 0.0, -1.0 - 1e-15, 1.0 + 1e-15]))


@st.composite
def law_rows(draw):
    kn = draw(st.floats(1e3, 1e12))
    fnt = draw(st.floats(1e-3, 1e6))
    fs_j = draw(st.floats(1e-3, 1e6))
    mu = draw(st.floats(0.0, 2.0))
    U = draw(ratios()) * fnt / kn
    angle = draw(st.floats(0.0, 2 * math.pi))
    mag = abs(draw(ratios())) * (fs_j + mu * max(kn * U, 0.0))
    state = draw(st.sampled_from([schema.POINT_INTACT, schema.POINT_TENSION, schema.POINT_SHEAR]))
    return [U, mag * math.cos(angle), mag * math.sin(angle), state, kn, fnt, fs_j, mu]


@settings(max_examples=60, **SETTINGS)
@given(st.lists(law_rows(), min_size=1, max_size=64))
def test_return_mapping_stays_inside_the_envelope(rows):
    rows = np.array(rows)
    out = law(rows)
    U, state_in, kn, fnt, fs_j, mu = rows[:, 0], rows[:, 3], rows[:, 4], rows[:, 5], rows[:, 6], rows[:, 7]
    Fn, fs, state, cracked = out[:, 0], np.hypot(out[:, 1], out[:, 2]), out[:, 3], out[:, 4]
    intact = state == schema.POINT_INTACT
    # intact points: within the tension cut-off and the Mohr-Coulomb shear limit, force = kn U
    assert np.all(Fn[intact] >= -fnt[intact])
    assert np.all(fs[intact] <= (fs_j + mu * np.maximum(Fn, 0.0))[intact] * (1 + REL))
    assert np.array_equal(Fn[intact], kn[intact] * U[intact])
    # cracked points: no tension, Coulomb friction only
    assert np.all(Fn[~intact] >= 0.0)
    assert np.all(fs[~intact] <= mu[~intact] * Fn[~intact] * (1 + REL))
    # a crack is for good, reported once, in the mode tested first (tension)
    assert np.all(state[state_in != schema.POINT_INTACT] == state_in[state_in != schema.POINT_INTACT])
    assert np.array_equal(cracked == 1, (state_in == schema.POINT_INTACT) & ~intact)
    new_tension = (state_in == schema.POINT_INTACT) & (kn * U < -fnt)
    assert np.all(state[new_tension] == schema.POINT_TENSION)


def test_cracked_point_without_compression_drops_even_an_underflowing_shear_force():
    """Found by hypothesis: |fs|^2 underflowed below ~1e-154 N and such a force survived."""
    out = law([[-0.002, 2.5e-209, 0.0, schema.POINT_INTACT, 1000.0, 1.0, 1.0, 0.0]])
    assert out[0, 3] == schema.POINT_TENSION and out[0, 0] == 0.0
    assert out[0, 1] == 0.0


def point_forces(sv):
    """Normal force (kn_j U, bilinear aware) and |shear| of every point, with the bond
    constants: Fn, |Fs|, state, Fnt_j, Fs_j, mu (M,P) each."""
    m = sv.model
    c, w = m.host["bond_const"], m.host["layout"][None, :, 2]
    pf = sv.state.numpy("point_f")[: m.n_bonds]
    U = pf[..., columns.PT_U]
    kn = np.where(U < 0, c[:, columns.BC_KN_T, None], c[:, columns.BC_KN, None]) * w
    state = sv.state.numpy("point_int")[: m.n_bonds, :, columns.PI_STATE]
    return (kn * U, np.hypot(pf[..., columns.PT_FS], pf[..., columns.PT_FT]), state, c[:, columns.BC_FNT, None] * w,
            c[:, columns.BC_FS, None] * w, c[:, columns.BC_MU, None])


motion = st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0),     # v_b / (1e-8 m per step)
                   st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-2.0, 2.0),     # w_b / (1e-5 rad per step)
                   st.integers(1, 30))


@settings(max_examples=25, **SETTINGS)
@given(st.sampled_from(["GCM-A1", "GCM-A2", "GCM-A3"]), st.sampled_from(["pcm", "gcm5", "rings(2,4)"]),
       st.lists(motion, min_size=1, max_size=6))
def test_a_driven_bond_never_leaves_the_envelope(name, layout, moves):
    sv = make_pair(parameter_set(name), layout)
    was_cracked = np.zeros((1, sv.model.n_points), bool)
    for vx, vy, vz, wx, wy, wz, n in moves:
        drive(sv, n, v_b=1e-8 * np.array([vx, vy, vz]), w_b=1e-5 * np.array([wx, wy, wz]))
        Fn, Fs, state, fnt, fs_j, mu = point_forces(sv)
        intact = state == schema.POINT_INTACT
        assert np.all(Fn[intact] >= -fnt[intact] * (1 + REL))
        assert np.all(Fs[intact] <= (fs_j + mu * np.maximum(Fn, 0.0))[intact] * (1 + REL))
        carried = np.maximum(Fn, 0.0)                       # the law clips cracked points' tension
        assert np.all(Fs[~intact] <= (mu * carried)[~intact] * (1 + REL) + 1e-300)
        assert not np.any(was_cracked & intact)             # cracks never heal
        was_cracked |= ~intact
    # the bond's resultant normal force never pulls through a fully cracked bond
    if np.all(was_cracked):
        F, _, _ = sv.state.bond_forces(1)
        n = sv.state.numpy("bond_vec")[0, columns.B_N]
        assert F[0] @ n >= -1e-12 * abs(float(fnt.max()))


# ---------------------------------------------------------------------- input validation
def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, int):
        return str(v)
    return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'


GOOD = dict(name="probe", shape="cylinder", diameter_mm=10.0, height_mm=20.0, d_min_mm=1.5, d_max_mm=2.49,
            porosity=0.35, seed=1)
junk = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
                 st.text(alphabet="abcdefxyz-_. 0123456789", max_size=8))


@st.composite
def specimen_tables(draw):
    """The good tiny specimen with some keys changed to junk, dropped, or added."""
    table = dict(GOOD)
    for key in draw(st.lists(st.sampled_from(sorted(GOOD) + ["thickness_mm", "isotropic_stress_MPa",
                                                             "contact_modulus_GPa", "colour"]), max_size=3)):
        action = draw(st.sampled_from(["junk", "drop", "scale", "scale"]))
        if action == "drop":
            table.pop(key, None)
        elif action == "scale" and isinstance(table.get(key), float):
            table[key] = table[key] * draw(st.sampled_from([1e-3, 1e3, 1e6, -1.0, 0.0, 0.9, 1.1, 1.2]))
        else:
            table[key] = draw(junk)
    return table


@settings(max_examples=150, **SETTINGS)
@given(table=specimen_tables())
def test_a_specimen_file_is_valid_or_an_input_error_naming_it(table, tmp_path):
    path = tmp_path / "prop.toml"
    path.write_text("[specimen]\n" + "".join(f"{k} = {toml_value(v)}\n" for k, v in table.items()))
    try:
        spec = load_specimen(path)
    except InputError as exc:
        event("refused")
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    event("accepted")
    # accepted: everything within the documented ranges, in SI
    for value, (lo, hi) in ((spec.diameter, SPECIMEN_SIZE_MM), (spec.length, SPECIMEN_SIZE_MM),
                            (spec.d_min, PARTICLE_SIZE_MM), (spec.d_max, PARTICLE_SIZE_MM)):
        assert lo * 1e-3 <= value <= hi * 1e-3
    assert POROSITY_RANGE[0] <= spec.porosity <= POROSITY_RANGE[1]
    assert STRESS_MPA[0] * 1e6 <= spec.isotropic_stress <= STRESS_MPA[1] * 1e6
    assert MODULUS_GPA[0] * 1e9 <= spec.contact_modulus <= MODULUS_GPA[1] * 1e9
    assert spec.d_min <= spec.d_max and 2 * spec.d_max <= min(spec.diameter, spec.length)
    assert set(table) <= {"name", "shape", "diameter_mm", "height_mm", "thickness_mm", "d_min_mm", "d_max_mm",
                          "porosity", "seed", "isotropic_stress_MPa", "contact_modulus_GPa", "description"}
    assert spec.particle_count() >= 10 and isinstance(spec.seed, int) and not isinstance(spec.seed, bool)


@settings(max_examples=100, **SETTINGS)
@given(data=st.binary(max_size=300))
def test_any_bytes_are_a_specimen_or_an_input_error(data, tmp_path):
    path = tmp_path / "bytes.toml"
    path.write_bytes(data)
    with pytest.raises(InputError):
        load_specimen(path)                 # no random bytes make a complete valid specimen


numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1.0, 2.0), st.floats(0.0, 1e-4),
                    st.integers(-5, 5))


def mostly(valid):
    """Values that are mostly (3 in 4) drawn from the valid range, else anything."""
    return st.one_of(valid, valid, valid, numbers)


@settings(max_examples=200, **SETTINGS)
@given(st.sampled_from(["uniaxial", "triaxial"]), st.sampled_from(sorted(PARAMETER_SETS)),
       mostly(st.floats(0.0, 0.99)), mostly(st.floats(0.01, 0.99)), mostly(st.floats(1e-4, 0.5)),
       st.one_of(st.none(), mostly(st.floats(1e-10, 1e-5))), st.one_of(st.just(0.0), mostly(st.floats(0.0, 500.0))))
def test_run_settings_are_accepted_exactly_within_their_ranges(test, params, alpha, stop, strain, rate, confinement):
    req = RunRequest(test=test, params=params, assembly="tiny", alpha=alpha, stop_fraction=stop, max_strain=strain,
                     rate=rate, confinement_MPa=confinement)
    m = parameter_set(params)

    def finite(x):
        return not isinstance(x, bool) and math.isfinite(x)

    expected = (finite(alpha) and 0 <= alpha < 1 and finite(stop) and 0 < stop < 1
                and finite(strain) and 0 < strain <= 0.5
                and (rate is None or (finite(rate) and 0 < rate <= min(1e-3 * 0.020,   # tiny: 20 mm high
                                                                    20 * 0.25e-8)))   # 20x the paper's rate
                and finite(confinement) and confinement >= 0
                and (confinement == 0 or test == "triaxial")
                and confinement * 1e6 <= min(1e9, 10 * max(m.sigma_t, m.tau)))
    try:
        checked = check_request(req)
    except InputError:
        event("refused")
        assert not expected
    else:
        event("accepted")
        assert expected
        assert checked.load.confinement == confinement * 1e6 and checked.geometry["kind"] == "cylinder"
