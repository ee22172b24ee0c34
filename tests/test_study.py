"""The error-against-run-time study on the tiny specimens (pipeline and bookkeeping)."""
import json

import pytest

from taichi_gcm.studies.study import StudySettings, plan, recommend, run_study


def test_plan_has_reference_first_and_no_precision_knob():
    rows = plan(StudySettings())
    assert rows[0][0] == "reference" and rows[0][1]["rate"] == 0.5
    assert {k for k, _ in rows} == {"reference", "rate", "layout", "alpha"}
    assert {s["precision"] for _, s in rows} == {"f64"}


def test_recommend_picks_the_fastest_within_tolerance():
    rows = [dict(knob="rate", supported=True, wall_s=w, setting={"rate": w},
                 error_vs_reference={"E_GPa": e, "qu_MPa": q}) for w, e, q in
            ((10, 0.001, 0.001), (5, 0.01, 0.015), (2, 0.01, 0.05))]
    assert recommend(rows)["setting"] == {"rate": 5}
    assert recommend(rows, tolerance=0.005)["setting"] == {"rate": 10}
    from taichi_gcm.studies.study import recommend_rate
    for r in rows:
        r["error_vs_slowest_rate"] = r["error_vs_reference"]
    assert recommend_rate(rows)["setting"] == {"rate": 5} and recommend_rate(rows, 1e-4) is None


def test_tiny_study_runs_end_to_end(tmp_path, assembly_cache):
    s = StudySettings(assembly="tiny", disc="tiny-disc", rates=(4.0,), layouts=("pcm",), alphas=(),
                      reference=dict(rate=2.0, layout="gcm5"))
    study = run_study(s, tmp_path, log=lambda *_: None)
    rows = {r["knob"] + str(r["setting"]["rate"]) + r["setting"]["layout"]: r for r in study["rows"]}
    ref = study["rows"][0]
    assert ref["error_vs_reference"]["qu_MPa"] == 0.0
    pcm = next(r for r in study["rows"] if r["setting"]["layout"] == "pcm")
    assert pcm["error_vs_reference"]["qu_MPa"] > 0 and pcm["wall_s"] > 0
    saved = json.loads((tmp_path / "study.json").read_text())
    assert len(saved["rows"]) == len(study["rows"])
    assert "Error against run time" in (tmp_path / "study.md").read_text()
    from taichi_gcm.render.study_plot import plot_study
    assert plot_study(study, tmp_path / "study.png").stat().st_size > 1000
    again = run_study(s, tmp_path, log=lambda *_: None)              # restarted: every run reused
    assert [r.get("qu_MPa") for r in again["rows"]] == [r.get("qu_MPa") for r in study["rows"]]
    assert [r.get("wall_s") for r in again["rows"]] == [r.get("wall_s") for r in study["rows"]]


def test_result_reports_the_study_bound_for_its_settings(tmp_path):
    from taichi_gcm.studies.bounds import study_error_bound
    study = dict(rows=[dict(knob="reference", supported=True, setting=dict(rate=0.5, layout="gcm5", alpha=0.7,
                                                                       assembly="small", precision="f64"),
                            error_vs_reference={"E_GPa": 0.0, "qu_MPa": 0.0}),
                       dict(knob="rate", supported=True, setting=dict(rate=2.0, layout="gcm5", alpha=0.7,
                                                                  assembly="small", precision="f64"),
                            error_vs_reference={"E_GPa": 0.004, "qu_MPa": 0.013})])
    f = tmp_path / "study.json"
    f.write_text(json.dumps(study))
    hit = study_error_bound("uniaxial", "gcm5", 0.7, 0.5e-8, "coarse", f)
    assert hit["status"] == "studied" and hit["error_vs_reference"]["qu_MPa"] == 0.013
    assert study_error_bound("uniaxial", "pcm", 0.7, 0.5e-8, "coarse", f)["status"].startswith("setting not")
    assert study_error_bound("brazilian", "gcm5", 0.7, 1.5e-9, None, f)["status"] == "studied"
    assert study_error_bound("uniaxial", "gcm5", 0.7, 0.5e-8, None, tmp_path / "none.json")["status"] == \
        "no committed study"


@pytest.mark.parametrize("argv, needle", [
    (["--rates", "8,-1"], "--rates: every value must be > 0"),
    (["--rates", "fast"], "--rates: expected comma-separated numbers"),
    (["--alphas", "0.5,1.2"], "--alphas: damping must be in (0, 1)"),
    (["--layouts", "pcm;hexagon"], "unknown local-point layout 'hexagon'"),
    (["--reference", "0.5:nope"], "unknown local-point layout 'nope'"),
])
def test_study_knob_options_are_validated(argv, needle, tmp_path, capsys):
    from taichi_gcm.cli import main
    assert main(["study", "--out", str(tmp_path / "s"), *argv]) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_study_knob_options_set_the_plan():
    import argparse
    from taichi_gcm.cli import _study_overrides
    args = argparse.Namespace(rates="8,4", layouts="pcm;rings(2,8)", alphas="", base_rate=4.0,
                              reference="2:gcm5")
    s = _study_overrides(StudySettings(), args)
    assert s.rates == (8.0, 4.0) and s.layouts == ("pcm", "rings(2,8)") and s.alphas == ()
    assert s.base_rate == 4.0 and s.reference == dict(rate=2.0, layout="gcm5")
    assert [k for k, _ in plan(s)] == ["reference", "rate", "rate", "layout", "layout"]


def test_a_coarse_run_takes_the_bound_of_the_coarse_study():
    from taichi_gcm.studies.bounds import COARSE_STUDY_FILE, study_error_bound
    if not COARSE_STUDY_FILE.is_file():
        pytest.skip("no committed coarse study")
    hit = study_error_bound("uniaxial", "gcm5", 0.7, 1e-8, "coarse")
    assert hit["status"] == "studied" and hit["study_assembly"] == "coarse"
    assert study_error_bound("uniaxial", "gcm5", 0.7, 0.25e-8, "small")["study_assembly"] == "small"
