"""The Table 2 campaign on tiny specimens: local process pool and a local Dask cluster."""
import json
import math

import pytest

from taichi_gcm.studies.campaign import CampaignSettings, format_markdown, plan, run_campaign, summarise
from taichi_gcm.errors import InputError

QUICK = dict(sets=("GCM-A1",), confinements_MPa=(10.0,), assembly="tiny", disc="tiny-disc", rate=1e-8,
             brazilian_rate=1e-8)


def test_plan_lists_every_run_in_order():
    runs = plan(CampaignSettings(sets=("GCM-A1", "GCM-B1")))
    assert [r.test for r in runs[:6]] == ["uniaxial"] + ["triaxial"] * 4 + ["brazilian"]
    assert runs[0].assembly == "coarse" and runs[6].assembly == "fine" and runs[5].assembly == "brazilian-coarse"
    with pytest.raises(InputError):
        plan(CampaignSettings(sets=("GCM-Q",)))


def test_summary_fits_mohr_coulomb_through_the_peaks():
    settings = CampaignSettings(sets=("GCM-A1",), confinements_MPa=(10.0, 20.0))
    runs = plan(settings)
    N, q = 4.0, 100.0                                          # phi = asin(3/5) = 36.87 deg, c = 25
    fake = [dict(peak_MPa=q + N * r.confinement_MPa, E_GPa=70.0, nu=0.2, sigma_t_MPa=20.0, wall_s=1.0,
                 steps=10, assembly="x") for r in runs]
    row = summarise(settings, runs, fake)["sets"]["GCM-A1"]
    assert row["phi_deg"] == pytest.approx(math.degrees(math.asin(0.6)))
    assert row["c_MPa"] == pytest.approx(25.0)
    assert row["qu_over_sigma_t"] == pytest.approx(5.0)
    md = format_markdown({"sets": {"GCM-A1": row}})
    assert "| | paper |" in md and "Lac du Bonnet" in md


@pytest.fixture(scope="module")
def pool_campaign(tmp_path_factory, assembly_cache):
    out = tmp_path_factory.mktemp("campaign")
    return out, run_campaign(CampaignSettings(**QUICK), out, workers=2, log=lambda *_: None)


def test_campaign_in_a_process_pool(pool_campaign):
    tmp_path, table = pool_campaign
    row = table["sets"]["GCM-A1"]
    assert row["qu_MPa"] > 0 and row["sigma_t_MPa"] > 0 and row["E_GPa"] > 0
    assert row["peaks"]["sigma1_MPa"][1] > row["peaks"]["sigma1_MPa"][0]       # confinement strengthens
    saved = json.loads((tmp_path / "table2.json").read_text())
    assert saved["sets"]["GCM-A1"]["qu_MPa"] == pytest.approx(row["qu_MPa"])
    assert (tmp_path / "table2.md").exists()
    for name in ("GCM-A1-uniaxial", "GCM-A1-triaxial-10MPa", "GCM-A1-brazilian"):
        assert (tmp_path / name / "result.json").exists()


def test_campaign_on_a_local_dask_cluster(tmp_path, pool_campaign):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        table = run_campaign(CampaignSettings(**QUICK), tmp_path, scheduler=cluster.scheduler_address,
                             log=lambda *_: None)
    # same runs, same numbers: the cluster only changes where they run
    pool = pool_campaign[1]["sets"]["GCM-A1"]
    for key in ("qu_MPa", "sigma_t_MPa", "E_GPa", "phi_deg"):
        assert table["sets"]["GCM-A1"][key] == pytest.approx(pool[key], rel=1e-12)


def test_a_restarted_campaign_reuses_finished_runs_only(pool_campaign):
    from taichi_gcm.studies.campaign import finished_result
    out, table = pool_campaign
    runs = plan(CampaignSettings(**QUICK))
    dirs = [out / n for n in ("GCM-A1-uniaxial", "GCM-A1-triaxial-10MPa", "GCM-A1-brazilian")]
    assert all(finished_result(r, d) is not None for r, d in zip(runs, dirs))
    from dataclasses import replace
    assert finished_result(replace(runs[0], rate=2e-8), dirs[0]) is None          # another rate
    assert finished_result(replace(runs[0], layout="pcm"), dirs[0]) is None
    assert finished_result(runs[1], dirs[0]) is None                               # another test
    logged = []
    again = run_campaign(CampaignSettings(**QUICK), out, workers=2, log=logged.append)
    assert sum(line.startswith("reused") for line in logged) == len(runs)
    assert again["sets"]["GCM-A1"]["qu_MPa"] == table["sets"]["GCM-A1"]["qu_MPa"]


def test_a_run_still_hardening_at_the_strain_cap_is_left_out_of_the_fit():
    from taichi_gcm.labtests import peak_reached
    settings = CampaignSettings(sets=("GCM-A1",), confinements_MPa=(10.0, 40.0))
    runs = plan(settings)
    cap = dict(load_settings=dict(max_strain=0.02))
    fake = [dict(peak_MPa=100.0, E_GPa=70.0, nu=0.2, wall_s=1.0, steps=10, assembly="x", status="post-peak"),
            dict(peak_MPa=140.0, status="strain cap", strain_at_peak=0.005, wall_s=1, steps=1, **cap),  # peaked
            dict(peak_MPa=900.0, status="strain cap", strain_at_peak=0.02, wall_s=1, steps=1, **cap),   # hardening
            dict(peak_MPa=20.0, sigma_t_MPa=20.0, wall_s=1.0, steps=10, assembly="x", status="post-peak")]
    assert [peak_reached(f) for f in fake[:3]] == [True, True, False]
    row = summarise(settings, runs, fake)["sets"]["GCM-A1"]
    assert row["peaks"]["sigma3_MPa"] == [0.0, 10.0] and row["no_peak_confinements_MPa"] == [40.0]
    assert row["mohr_coulomb"]["N"] == pytest.approx(4.0)
    assert "no peak within the strain cap" in format_markdown({"sets": {"GCM-A1": row}})


def test_strain_caps_default_per_test_and_a_shorter_capped_run_is_redone(tmp_path):
    """Triaxial runs peak late (6% default cap, 2% for the others); a restarted campaign
    does not reuse a run the strain cap stopped below the cap now asked for, but keeps a
    capped run whose cap was at least as large, and any run that ended post-peak."""
    import json
    from dataclasses import replace
    from taichi_gcm.studies.campaign import finished_result
    from taichi_gcm.runner.request import RunRequest
    from taichi_gcm.labtests.loading import LoadSettings
    assert LoadSettings().max_strain_for("triaxial") == 0.06
    assert LoadSettings().max_strain_for("uniaxial") == LoadSettings().max_strain_for("brazilian") == 0.02
    assert LoadSettings(max_strain=0.01).max_strain_for("triaxial") == 0.01
    req = RunRequest(test="triaxial", params="GCM-A1", assembly="small", confinement_MPa=40.0, rate=1e-8)
    base = dict(test="triaxial", params="GCM-A1", assembly="small", layout="gcm5", confinement_MPa=40.0,
                rate_m_per_step=1e-8, alpha=0.7, cracked_contact=req.cracked_contact, contact_order=req.contact_order)
    for status, cap, reused in [("strain cap", 0.02, False), ("strain cap", 0.06, True),
                                ("strain cap", 0.08, True), ("post-peak", 0.02, True)]:
        (tmp_path / "result.json").write_text(json.dumps(dict(base, status=status,
                                                              load_settings=dict(max_strain=cap, membrane="follow"))))
        assert (finished_result(req, tmp_path) is not None) == reused, (status, cap)
    (tmp_path / "result.json").write_text(json.dumps(dict(base, status="strain cap",
                                                          load_settings=dict(max_strain=0.02, membrane="follow",
                                                                             iso_settle=None))))
    assert finished_result(replace(req, max_strain=0.02), tmp_path) is not None
    # other model or loading choices are other runs: a fixed membrane (or a run from before
    # the membrane followed), the other cracked contact, the grid's contact order, adaptive loading,
    # an isotropic stage that also waited for the creep to stop (iso_settle; null or absent: inf)
    assert req.cracked_contact == "surface"
    follow = dict(max_strain=0.06, membrane="follow", iso_settle=None)
    for other in (dict(load_settings=dict(max_strain=0.06)),
                  dict(load_settings=dict(follow, membrane="fixed")),
                  dict(load_settings=follow, cracked_contact="bond"),
                  dict(load_settings=follow, contact_order="grid"),
                  dict(load_settings=follow, rate_control="adaptive"),
                  dict(load_settings=dict(follow, iso_settle=0.02))):
        (tmp_path / "result.json").write_text(json.dumps(dict(base, status="post-peak", **other)))
        assert finished_result(req, tmp_path) is None, other


def test_secant_friction_angles_show_a_bent_envelope():
    """Straight envelope sigma_1 = 100 + 3 sigma_3: 30° in every interval (the fit's angle);
    a steeper segment at high confinement shows as a larger angle there, in the table too."""
    from taichi_gcm.labtests.measure import mohr_coulomb, secant_friction_angles
    s3 = [0.0, 10.0, 5.0, 20.0]                                   # unsorted on purpose
    seg = secant_friction_angles(s3, [100.0 + 3.0 * c for c in s3])
    assert [x["sigma3_MPa"] for x in seg] == [(0.0, 5.0), (5.0, 10.0), (10.0, 20.0)]
    assert [x["phi_deg"] for x in seg] == pytest.approx([30.0] * 3)
    assert mohr_coulomb(s3, [100.0 + 3.0 * c for c in s3])["phi_deg"] == pytest.approx(30.0)
    bent = secant_friction_angles([0.0, 10.0, 40.0], [100.0, 130.0, 490.0])   # N 3, then 12
    assert bent[0]["phi_deg"] == pytest.approx(30.0)
    assert bent[1]["N"] == pytest.approx(12.0) and bent[1]["phi_deg"] > 55.0
    assert math.isnan(secant_friction_angles([0.0, 10.0], [100.0, 90.0])[0]["phi_deg"])
    settings = CampaignSettings(sets=("GCM-A1",), confinements_MPa=(10.0, 40.0))
    fake = [dict(peak_MPa=100.0, E_GPa=70.0, nu=0.2, wall_s=1.0, steps=10, assembly="x", status="post-peak"),
            dict(peak_MPa=130.0, status="post-peak", wall_s=1, steps=1),
            dict(peak_MPa=490.0, status="post-peak", wall_s=1, steps=1),
            dict(peak_MPa=20.0, sigma_t_MPa=20.0, wall_s=1.0, steps=10, assembly="x", status="post-peak")]
    md = format_markdown(summarise(settings, plan(settings), fake))
    assert "0-10 MPa 30.0°" in md and "10-40 MPa" in md


def test_units_group_the_runs_that_can_share_a_kernel():
    from taichi_gcm.studies.campaign import units
    runs = plan(CampaignSettings(sets=("GCM-A1", "GCM-B1"), confinements_MPa=(5.0, 10.0, 20.0)))
    tests = [(r.params, r.test) for r in runs]
    assert units(runs, 1) == [[i] for i in range(len(runs))]
    got = units(runs, 4)
    assert sorted(i for u in got for i in u) == list(range(len(runs)))          # every run once
    for u in got:                                 # one set; triaxials apart from the unconfined tests
        assert len({tests[i][0] for i in u}) == 1 and len({tests[i][1] == "triaxial" for i in u}) == 1
    assert sorted(len(u) for u in got) == [2, 2, 3, 3]
    assert [len(u) for u in units(runs, 2) if tests[u[0]][1] == "triaxial"] == [2, 1, 2, 1]


def test_batched_runs_give_the_pool_campaigns_numbers(tmp_path, pool_campaign):
    """``batch=2``: the set's uniaxial and Brazilian tests step together, with every number of
    the pool campaign's runs of them one by one."""
    from taichi_gcm.studies.campaign import execute_runs, run_dir_name
    out, _ = pool_campaign
    runs = [r for r in plan(CampaignSettings(**QUICK)) if r.test != "triaxial"]
    got = execute_runs(runs, [str(tmp_path / r.test) for r in runs], 1, None, None, lambda *_: None, batch=2)
    for k, (r, res) in enumerate(zip(runs, got)):
        alone = json.loads((out / run_dir_name(r) / "result.json").read_text())
        for key in ("steps", "peak_MPa", "E_GPa", "nu", "sigma_t_MPa", "cracks_tension", "cracks_shear"):
            assert repr(res.get(key)) == repr(alone.get(key)), key
        assert res["batch"] == dict(scenes=2, index=k)
