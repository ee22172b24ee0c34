"""`taichi-gcm envelope`: the strength envelope of finished runs against closed forms
(Mohr-Coulomb and Hoek-Brown peaks made up exactly), capped runs left out, mixed runs refused."""
import json
import math

import pytest

from taichi_gcm.analysis.envelope import envelope, hoek_brown, read_results, run_dirs
from taichi_gcm.cli import main
from taichi_gcm.errors import InputError


def result(test, sigma1, s3=0.0, params="SET", assembly="cyl", **extra):
    r = dict(test=test, params=params, assembly=assembly, layout="gcm5", cracked_contact="surface",
             confinement_MPa=s3, peak_MPa=sigma1, status="post-peak", strain_at_peak=0.004,
             load_settings=dict(max_strain=0.06), E_GPa=60.0, nu=0.2, sigma_t_MPa=None)
    r.update(extra)
    return r


def write_runs(root, rows):
    for i, r in enumerate(rows):
        d = root / f"run-{i}"
        d.mkdir()
        (d / "result.json").write_text(json.dumps(r))
    return root


def mc_line(phi_deg, c):
    N = (1 + math.sin(math.radians(phi_deg))) / (1 - math.sin(math.radians(phi_deg)))
    return lambda s3: 2 * c * math.sqrt(N) + N * s3


def hb_curve(sci, m):
    return lambda s3: s3 + sci * math.sqrt(m * s3 / sci + 1)


def test_a_straight_envelope_gives_its_phi_and_c_and_equal_interval_angles(tmp_path):
    s1 = mc_line(44.0, 42.5)
    rows = [result("uniaxial", s1(0))] + [result("triaxial", s1(s), s) for s in (5, 10, 20, 40)]
    env = envelope(read_results(run_dirs([write_runs(tmp_path, rows)])))
    assert env["mohr_coulomb"]["phi_deg"] == pytest.approx(44.0, abs=1e-9)
    assert env["mohr_coulomb"]["c_MPa"] == pytest.approx(42.5, rel=1e-9)
    assert [i["phi_deg"] for i in env["intervals"]] == pytest.approx([44.0] * 4, abs=1e-9)
    assert env["convex"] is False


def test_hoek_brown_peaks_give_sigma_ci_and_m_i_and_a_concave_envelope():
    s1 = hb_curve(200.0, 25.0)
    s3 = [0, 5, 10, 20, 40]
    hb = hoek_brown(s3, [s1(s) for s in s3])
    assert hb["sigma_ci"] == pytest.approx(200.0, rel=1e-9)
    assert hb["m_i"] == pytest.approx(25.0, rel=1e-9)
    assert hb["r2"] == pytest.approx(1.0, abs=1e-12)
    env = envelope([dict(result("triaxial", s1(s), s), _dir=f"d{s}") for s in s3])
    angles = [i["phi_deg"] for i in env["intervals"]]
    assert all(b < a for a, b in zip(angles, angles[1:]))        # concave: angles fall with confinement
    assert env["convex"] is False


def test_a_convex_envelope_is_flagged_and_a_capped_run_stays_out_of_the_fit(tmp_path):
    pts = {0: 200.0, 10: 260.0, 20: 320.0, 40: 520.0}               # intervals 45.6, 45.6, 54.9 degrees
    rows = [result("uniaxial" if s == 0 else "triaxial", v, s) for s, v in pts.items()]
    rows.append(result("triaxial", 900.0, 60, status="strain cap", strain_at_peak=0.06))   # still hardening
    env = envelope(read_results(run_dirs([write_runs(tmp_path, rows)])))
    assert env["convex"] is True
    assert env["largest_interval_rise_deg"] > 3.0
    assert [p["sigma3_MPa"] for p in env["no_peak"]] == [60]
    assert 60 not in [p["sigma3_MPa"] for p in env["points"]]


def test_sigma_t_and_the_ratio_come_from_the_brazilian_on_its_own_disc(tmp_path):
    rows = [result("uniaxial", 210.0), result("triaxial", 270.0, 10),
            result("brazilian", 21.0, assembly="disc", sigma_t_MPa=21.0)]
    env = envelope(read_results(run_dirs([write_runs(tmp_path, rows)])))
    assert env["sigma_t_MPa"] == 21.0
    assert env["qu_over_sigma_t"] == pytest.approx(10.0)
    assert env["material"]["disc"] == "disc"


@pytest.mark.parametrize("key, value", [("params", "OTHER"), ("assembly", "fine"), ("cracked_contact", "bond")])
def test_runs_of_two_materials_or_specimens_are_refused(tmp_path, key, value):
    rows = [result("uniaxial", 210.0), result("triaxial", 270.0, 10, **{key: value})]
    with pytest.raises(InputError, match=f"their {key} differ"):
        envelope(read_results(run_dirs([write_runs(tmp_path, rows)])))


def test_the_command_prints_the_envelope_and_writes_json(tmp_path, capsys):
    s1 = mc_line(50.0, 30.0)
    (tmp_path / "runs").mkdir()
    write_runs(tmp_path / "runs", [result("uniaxial", s1(0)), result("triaxial", s1(10), 10)])
    assert main(["envelope", str(tmp_path / "runs"), "--json", str(tmp_path / "env.json")]) == 0
    assert "Mohr-Coulomb: φ 50.0°, c 30.0 MPa" in capsys.readouterr().out
    assert json.loads((tmp_path / "env.json").read_text())["mohr_coulomb"]["phi_deg"] == pytest.approx(50.0)
    assert main(["envelope", str(tmp_path / "nothing-here")]) != 0
