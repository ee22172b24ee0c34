"""Tests of the crack analytics (``taichi_gcm.analysis``) on constructed data with known
answers: closed forms, invariants, crack sets with known planes, orientations and events,
and a Gutenberg-Richter sample with a known b. No Taichi run."""
from __future__ import annotations

import json
import time

import numpy as np
import pytest

from taichi_gcm import analysis as A

CYL = dict(kind="cylinder", diameter=0.02, height=0.04)
Z = np.array([0.0, 0.0, 1.0])


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def in_cylinder(rng, n, radius=0.01, height=0.04):
    """(n, 3) points uniform in the cylinder of axis z, base z = 0."""
    p = np.zeros((0, 3))
    while len(p) < n:
        q = rng.uniform([-radius, -radius, 0.0], [radius, radius, height], (2 * n, 3))
        p = np.vstack([p, q[np.hypot(q[:, 0], q[:, 1]) <= radius]])
    return p[:n]


def normal_of(dip_deg, azimuth_deg):
    """Unit normal of a plane dipping ``dip_deg`` from horizontal towards ``azimuth_deg``."""
    d, a = np.radians(dip_deg), np.radians(azimuth_deg)
    return np.array([np.sin(d) * np.cos(a), np.sin(d) * np.sin(a), np.cos(d)])


# ------------------------------------------------------------------------ shape, bonds

def test_shape_radial_depth_and_volume_closed_forms():
    s = A.shape_of(CYL)
    p = np.array([[0.0, 0.0, 0.02], [0.006, 0.008, 0.02], [0.0, 0.0, 0.001], [0.02, 0.0, 0.02]])
    assert np.allclose(s.radial(p), [0.0, 0.01, 0.0, 0.02])
    assert np.allclose(s.depth(p), [0.01, 0.0, 0.001, -0.01])
    assert s.volume == pytest.approx(np.pi * 1e-4 * 0.04)
    disc = A.shape_of(dict(kind="disc", diameter=0.05, thickness=0.025))
    assert np.allclose(disc.axis, [0, 1, 0]) and np.allclose(disc.centre, [0, 0, 0.025])
    assert disc.radial(np.array([[0.03, 0.01, 0.025 + 0.04]]))[0] == pytest.approx(0.05)


def test_bond_accounting_of_a_hand_made_set():
    # 6 bonds with 3 points each; bond 0 fully cracked, 1 one point, 2 two points (one row
    # repeated: counted once), 5 fully cracked; 3 and 4 intact
    bond = np.array([0, 0, 0, 1, 2, 2, 2, 5, 5, 5])
    point = np.array([0, 1, 2, 0, 0, 1, 1, 2, 1, 0])
    centres = np.array([[0.0, 0.0, 0.02], [0.009, 0.0, 0.02], [0.0, 0.0, 0.039],
                        [0.0, 0.008, 0.02], [0.002, 0.0, 0.02], [0.0, -0.0095, 0.002]])
    out = A.bond_accounting(bond, point, 6, 3, centres, A.shape_of(CYL), surface_depth=0.002)
    assert (out["bonds_any"], out["bonds_all"], out["points_cracked"]) == (4, 2, 9)
    assert out["any_fraction"] == pytest.approx(4 / 6) and out["point_fraction"] == pytest.approx(9 / 18)
    reg = out["regions"]
    # centre: r < 0.01 / sqrt 2 = 7.07 mm -> bonds 0, 2, 4; rim 1, 3, 5
    assert (reg["centre"]["bonds"], reg["centre"]["bonds_any"], reg["centre"]["bonds_all"]) == (3, 2, 1)
    assert (reg["rim"]["bonds"], reg["rim"]["bonds_any"], reg["rim"]["bonds_all"]) == (3, 2, 1)
    # surface: within 2 mm of a face -> bonds 1 (1 mm from the side), 2 (1 mm from the top), 5
    assert (reg["surface"]["bonds"], reg["surface"]["bonds_any"], reg["surface"]["points_cracked"]) == (3, 3, 6)
    assert reg["interior"]["bonds_any"] + reg["surface"]["bonds_any"] == out["bonds_any"]


def test_bond_centres_are_the_radius_weighted_contact_points():
    x = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    c = A.bond_centres(x, np.array([1.0, 2.0]), np.array([[0, 1]]))
    assert np.allclose(c, [[1.0, 0.0, 0.0]])


# ------------------------------------------------------------------------ thresholds

def test_sigma_cd_at_the_known_maximum_of_the_volumetric_strain():
    eps = np.linspace(0.0, 4e-3, 41)                  # records every 1e-4
    q = 50e3 * eps                                      # MPa, linear
    eps_star = 2.83e-3                                  # between records
    vol = eps - eps ** 2 / (2 * eps_star)               # maximum at eps_star
    peak = 40
    out = A.crack_damage(q, vol, peak, lateral=-0.3 * eps)
    assert out["reversal"] and out["sigma_cd_MPa"] == pytest.approx(50e3 * eps_star, rel=1e-9)
    # still compacting at the peak: no sigma_cd
    assert A.crack_damage(q, eps, peak)["sigma_cd_MPa"] is None
    # no lateral strain measured (Brazilian): no sigma_cd
    assert A.crack_damage(q, vol, peak, lateral=np.zeros_like(eps))["sigma_cd_MPa"] is None


def test_sigma_ci_where_the_crack_count_departs_from_zero():
    q = np.linspace(0.0, 200.0, 201)                    # one record per MPa
    n = np.where(q > 80.0, 20.0 * (q - 80.0), 0.0)      # cracks start at 80 MPa, 2400 at the peak
    n[30] = 1.0                                         # one stray early crack ...
    n[31:81] = 1.0
    out = A.stress_thresholds(q, np.zeros_like(q), -np.ones_like(q), n, peak=200, fraction=0.01)
    # ... sets the first crack but not the departure: 1% of 2401 = 24.01 cracks -> 80 + 23.01 / 20 MPa
    assert out["sigma_first_crack_MPa"] == pytest.approx(30.0)
    assert out["sigma_ci_MPa"] == pytest.approx(80.0 + (24.01 - 1.0) / 20.0 + 0.0, abs=0.06)
    assert out["sigma_ci_over_peak"] == pytest.approx(out["sigma_ci_MPa"] / 200.0)
    assert A.crack_initiation(q, np.zeros_like(q), 200)["sigma_ci_MPa"] is None


def test_energy_budget_of_a_linear_loading_is_all_elastic():
    u = np.linspace(0.0, 1e-4, 51)
    k = 4e8
    out = A.energy_budget(k * u, u, peak=50)
    assert out["stiffness_N_per_m"] == pytest.approx(k)
    assert out["work_J"][-1] == pytest.approx(0.5 * k * u[-1] ** 2)
    assert np.allclose(out["dissipated_J"], 0.0, atol=1e-9 * out["work_J"][-1])
    # a load drop at fixed displacement dissipates what the spring loses
    load = np.concatenate([k * u, [0.5 * k * u[-1]]])
    out = A.energy_budget(load, np.concatenate([u, [u[-1]]]), peak=50)
    assert out["dissipated_J"][-1] == pytest.approx(0.75 * 0.5 * k * u[-1] ** 2)


# ------------------------------------------------------------------------ orientation

def test_normals_along_z_give_a_fabric_of_e_z_e_z():
    n = np.tile(Z, (100, 1))
    out = A.orientation_statistics(n, np.full(100, 1e-3), 1e-5, Z)
    pr = out["fabric_principal"]
    assert np.allclose(pr["eigenvalues"], [1.0, 0.0, 0.0], atol=1e-12)
    assert abs(pr["eigenvectors"][0] @ Z) == pytest.approx(1.0) and pr["angle_to_axis_deg"][0] == pytest.approx(0.0)
    assert pr["anisotropy"] is None                    # lambda_3 = 0
    assert out["angle_to_axis"]["counts"][0] == 100 and out["angle_to_axis"]["mean_abs_cos"] == 1.0
    # crack-density tensor: trace = crack area per volume
    assert np.trace(out["density_tensor_per_m"]) == pytest.approx(100 * np.pi * 1e-6 / 1e-5)
    assert out["density_scalar"] == pytest.approx(100 * 1e-9 / 1e-5)


def test_fabric_of_a_cone_of_normals_and_of_isotropic_normals(rng):
    theta = np.radians(35.0)
    phi = rng.uniform(0, 2 * np.pi, 4000)
    cone = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.full(4000, np.cos(theta))], 1)
    f = A.fabric_tensor(cone)
    assert np.trace(f) == pytest.approx(1.0)
    assert f[2, 2] == pytest.approx(np.cos(theta) ** 2, abs=1e-12)
    assert f[0, 0] == pytest.approx(0.5 * np.sin(theta) ** 2, abs=0.01)
    iso = unit(rng.normal(size=(20000, 3)))
    out = A.orientation_statistics(iso, np.full(20000, 1e-3), 1.0, Z)
    assert np.allclose(out["fabric_principal"]["eigenvalues"], 1 / 3, atol=0.015)
    h = out["angle_to_axis"]
    assert np.allclose(h["counts"], h["isotropic"], rtol=0.1) and h["mean_abs_cos"] == pytest.approx(0.5, abs=0.01)
    # axial splitting: normals normal to the axis -> lambda along z is the smallest
    lateral = unit(np.column_stack([rng.normal(size=(500, 2)), 0.05 * rng.normal(size=500)]))
    pr = A.principal(A.fabric_tensor(lateral), Z)
    assert pr["angle_to_axis_deg"][2] < 2.0 and pr["anisotropy"] > 50


# ------------------------------------------------------------------------ events, b-value

def test_cracks_close_in_space_and_time_form_one_event(rng):
    centre_a, centre_b = np.array([0.0, 0.0, 0.02]), np.array([0.0, 0.0, 0.03])
    blob = lambda c, n: c + rng.normal(scale=1e-4, size=(n, 3))      # noqa: E731
    pos = np.vstack([blob(centre_a, 40), blob(centre_a, 25), blob(centre_b, 10)])
    step = np.concatenate([rng.integers(100, 104, 40), rng.integers(1000, 1004, 25), rng.integers(100, 104, 10)])
    labels = A.cluster_events(pos, step, distance=1e-3, steps=10)
    sizes = sorted(np.bincount(labels).tolist())
    assert sizes == [10, 25, 40]
    table = A.event_table(labels, pos, step, np.ones(len(step)))
    assert table["first_step"][-1] >= 1000 and table["size"][-1] == 25       # ordered by first step
    big = int(np.argmax(table["size"]))
    assert np.allclose(table["centroid"][big], centre_a, atol=1e-4) and table["area_m2"][big] == 40
    assert np.allclose(table["magnitude"], np.log10(table["size"]))


@pytest.mark.parametrize("b_true", [0.8, 1.5])
def test_aki_b_value_of_a_gutenberg_richter_sample(rng, b_true):
    m_min = 1.0
    m = m_min + rng.exponential(np.log10(np.e) / b_true, 3000)
    fit = A.b_value(m, m_min)
    lo, hi = fit["ci95"]
    assert lo <= b_true <= hi and fit["n"] == 3000 and fit["sigma"] == pytest.approx(fit["b"] / np.sqrt(3000))
    # magnitudes from 0.95 binned to 0.1 units (bin centres 1.0, 1.1, ...): Utsu's half-bin
    # correction keeps it; without it b is biased low by about 1.15 b x 0.05
    binned = np.round((m - 0.05) / 0.1) * 0.1
    fit = A.b_value(binned, m_min, bin_width=0.1)
    assert fit["ci95"][0] <= b_true <= fit["ci95"][1]
    # and the 95% interval covers b in about 95% of samples
    samples = m_min + rng.exponential(np.log10(np.e) / b_true, (400, 200))
    b = np.log10(np.e) / (samples.mean(axis=1) - m_min)
    half = 1.96 / np.sqrt(200)
    cover = np.mean((b * (1 - half) <= b_true) & (b_true <= b * (1 + half)))
    assert 0.9 <= cover <= 0.99


def test_b_value_of_integer_event_sizes_and_the_completeness_size(rng):
    b_true = 1.2
    x = 5.5 * rng.uniform(size=6000) ** (-1 / b_true)       # continuous Pareto from 5.5
    sizes = np.rint(x).astype(int)                          # integer sizes >= 6
    sizes = np.concatenate([sizes, np.ones(3000, int), np.full(2000, 2)])   # an excess of small ones
    fit = A.b_value_of_sizes(sizes, 6)
    assert fit["ci95"][0] <= b_true <= fit["ci95"][1]
    best = A.fit_size_distribution(sizes)
    assert best["s_min"] >= 3 and abs(best["b"] - b_true) < 3 * best["sigma"]


# ------------------------------------------------------------------------ planes

def test_fit_plane_of_points_on_a_plane_is_exact(rng):
    n = normal_of(62.0, 30.0)
    u = unit(np.cross(n, [1.0, 0.0, 0.0]))
    v = np.cross(n, u)
    pts = 0.01 + rng.uniform(-0.01, 0.01, (200, 1)) * u + rng.uniform(-0.01, 0.01, (200, 1)) * v
    fit = A.fit_plane(pts)
    assert fit["rms_m"] < 1e-15 and abs(fit["normal"] @ n) == pytest.approx(1.0)
    assert A.plane_angles(fit["normal"], Z)["dip_deg"] == pytest.approx(62.0)
    assert A.plane_angles(Z, Z) == {"dip_deg": 0.0, "angle_to_axis_deg": 90.0}


def test_two_conjugate_planes_and_noise_are_found_within_one_degree(rng):
    """Two planes through the specimen centre dipping 65 deg towards opposite azimuths (a
    conjugate pair crossing on the axis), 0.15 mm scatter, and 40% uniform noise."""
    shape = A.shape_of(CYL)
    planes = [normal_of(65.0, 20.0), normal_of(65.0, 200.0)]
    pts = []
    for n in planes:
        u = unit(np.cross(n, [0.0, 0.0, 1.0]))
        v = np.cross(n, u)
        grid = shape.centre + rng.uniform(-0.03, 0.03, (6000, 1)) * u + rng.uniform(-0.03, 0.03, (6000, 1)) * v
        grid = grid[shape.depth(grid) >= 0][:700]
        pts.append(grid + rng.normal(scale=1.5e-4, size=grid.shape))
    noise = in_cylinder(rng, 560)
    pts = np.vstack(pts + [noise])
    out = A.macro_fractures(pts, shape, Z, link=1.5e-3, tol=6e-4, min_size=100, friction_angle_deg=40.0)
    found = out["planes"][:2]
    assert len(found) == 2 and all(p["localised"] for p in found)
    for true in planes:
        best = max(found, key=lambda p: abs(p["normal"] @ true))
        assert np.degrees(np.arccos(min(1.0, abs(best["normal"] @ true)))) < 1.0
        assert best["dip_deg"] == pytest.approx(65.0, abs=1.0)
        assert best["dip_minus_mohr_coulomb_deg"] == pytest.approx(0.0, abs=1.0)     # 45 + 40/2 = 65
        assert best["rms_m"] < 3e-4 and 600 <= best["size"] <= 800
    # evenly spread points: nothing localised
    flat = A.macro_fractures(in_cylinder(rng, 1500), shape, Z, link=1.5e-3, tol=6e-4, min_size=100)
    assert not any(p["localised"] for p in flat["planes"])


# ------------------------------------------------------------------------ the whole report

def synthetic_log(rng, k=16000, n_bonds=6000, points=5):
    """A crack log of k cracks: axial-splitting normals, steps growing towards the peak."""
    bond = np.repeat(rng.permutation(n_bonds), points)[:k]
    point = np.tile(np.arange(points), n_bonds)[:k]
    step = np.sort(rng.integers(30000, 50000, k))
    normal = unit(np.column_stack([rng.normal(size=(k, 2)), 0.2 * rng.normal(size=k)]))
    return dict(bond=bond, point=point, mode=(rng.uniform(size=k) < 0.15).astype(np.int8), step=step,
                position=in_cylinder(rng, k), normal=normal, rb=np.full(k, 7e-4))


def synthetic_history(log, records=500):
    s = np.linspace(0, 50000, records + 1)
    eps = s / 50000 * 4e-3
    q = 200.0 * np.sin(np.pi / 2 * s / 45000).clip(0)
    n = np.searchsorted(log["step"], s, side="right").astype(float)
    return dict(step=s, axial_strain=eps, lateral_strain=-0.2 * eps, volumetric_strain=0.6 * eps - 100 * eps ** 2,
                axial_stress_MPa=q, confinement_MPa=np.zeros_like(s), cracks_tension=n, cracks_shear=0 * n,
                platen_disp_m=eps * 0.04, load_N=q * 1e6 * np.pi * 1e-4)


def test_crack_analytics_is_json_ready_and_fast(rng):
    log = synthetic_log(rng)
    hist = synthetic_history(log)
    A.crack_analytics(log, hist, CYL, 6000, 5)                 # warm (imports)
    t0 = time.perf_counter()
    out = A.crack_analytics(log, hist, CYL, 6000, 5, friction_angle=46.0, particle_radius=9.5e-4)
    wall = time.perf_counter() - t0
    assert wall < 3.0                                          # ~0.4 s on the 2-core VM
    json.dumps(out, allow_nan=False)
    assert out["peak"]["step"] == 45000 and out["bonds"]["final"]["points_cracked"] == 16000
    assert out["bonds"]["final"]["bonds_all"] == 3200
    th = out["thresholds"]                 # vol max at eps 3e-3, step 37500
    assert th["sigma_cd_MPa"] == pytest.approx(200.0 * np.sin(np.pi / 2 * 37500 / 45000), rel=1e-3)
    assert 0 < th["sigma_ci_MPa"] < th["sigma_cd_MPa"]
    assert out["orientation"]["final"]["fabric_principal"]["angle_to_axis_deg"][2] < 5.0
    assert out["events"]["count"] > 0 and "table" not in out["events"]
    assert out["macro_fractures"]["final"]["mohr_coulomb_dip_deg"] == 68.0
    assert "members" not in str(out)
    detail = A.crack_analytics(log, hist, CYL, 6000, 5, details=True)
    assert detail["events"]["table"]["size"].sum() == 16000


def test_analyse_run_reads_a_run_directory(tmp_path):
    from test_render import make_run

    run = make_run(tmp_path / "u", tension=300, shear=50)
    out = A.analyse_run(run)
    assert out["peak"]["cracks_final"] == 350 and out["bonds"]["final"]["bonds"] > 0
    assert set(out["bonds"]["final"]["regions"]) == {"centre", "rim", "surface", "interior"}
    json.dumps(out, allow_nan=False)
