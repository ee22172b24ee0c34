"""The error-against-run-time study on the tiny specimens (pipeline and bookkeeping)."""
import json
from dataclasses import asdict

import pytest

from taichi_gcm.studies.study import StudySettings, plan, run_study
from taichi_gcm.studies.study_report import analyse, format_markdown, reanalyse, recommend


def test_plan_has_reference_first_and_no_precision_knob():
    rows = plan(StudySettings())
    assert rows[0][0] == "reference" and rows[0][1]["rate"] == 0.5
    assert {k for k, _ in rows} == {"reference", "rate", "rate_control", "layout", "alpha"}
    assert {s["precision"] for _, s in rows} == {"f64"}


def test_plan_runs_adaptive_loading_at_every_studied_rate_beside_the_fixed_base():
    s = StudySettings()
    controls = [st for k, st in plan(s) if k == "rate_control"]
    assert controls[0] == dict(plan(s)[1][1], rate=s.base_rate, rate_control="fixed")
    assert [(st["rate"], st["rate_control"]) for st in controls[1:]] == [(r, "adaptive") for r in s.rates]
    assert all(st["rate_control"] == "fixed" for k, st in plan(s) if k != "rate_control")
    assert "rate_control" not in {k for k, _ in plan(StudySettings(rate_controls=()))}


def test_recommend_picks_the_fastest_within_tolerance():
    rows = [dict(knob="rate", supported=True, wall_s=w, setting={"rate": w}, own_reference={"rate": 10},
                 error_vs_own_reference={"E_GPa": e, "qu_MPa": q}) for w, e, q in
            ((10, 0.001, 0.001), (5, 0.01, 0.015), (2, 0.01, 0.05))]
    assert recommend(rows)["setting"] == {"rate": 5}
    assert recommend(rows, tolerance=0.005)["setting"] == {"rate": 10}
    assert recommend(rows, 1e-4) is None


def _row(knob, values, wall, **over):
    setting = dict(dict(rate=1.0, layout="gcm5", alpha=0.7, assembly="small", precision="f64",
                        rate_control="fixed"), **over)
    return dict(knob=knob, setting=setting, supported=True, wall_s=wall, steps=100,
                **dict(zip(("E_GPa", "nu", "qu_MPa", "sigma_t_MPa"), values)))


def _fake_study(rings_shift=0.06):
    """Rates converged to 1e-4 with gcm5; rings(2,8), the named reference's layout, 6% lower."""
    gcm5, rings = (61.6, 0.165, 200.0, 23.5), tuple(v * (1 - rings_shift) for v in (61.6, 0.165, 200.0, 23.5))
    near = lambda k: tuple(v * (1 + k * 1e-4) for v in gcm5)
    rows = [_row("reference", rings, 800, rate=0.5, layout="rings(2,8)"),
            _row("rate", near(3), 30, rate=4.0), _row("rate", near(1), 120), _row("rate", gcm5, 250, rate=0.5),
            _row("rate_control", near(1), 120), _row("rate_control", near(2), 20, rate=4.0, rate_control="adaptive"),
            _row("rate_control", near(1), 80, rate_control="adaptive"),
            _row("layout", (61.0, 0.166, 190.0, 10.0), 100, layout="pcm"), _row("layout", near(1), 120),
            _row("layout", rings, 400, layout="rings(2,8)"),
            _row("alpha", near(5), 130, alpha=0.5)]
    settings = asdict(StudySettings(rates=(4.0, 1.0, 0.5), alphas=(0.5,)))
    return analyse(settings, rows, dict(E_GPa=72.8, nu=0.19, qu_MPa=202.1, sigma_t_MPa=28.7))


def test_each_knob_is_measured_against_its_own_reference_and_the_layout_is_a_model_choice():
    study = _fake_study()
    assert study["references"]["numerical"]["rate"] == 0.5 and study["references"]["numerical"]["layout"] == "gcm5"
    for r in study["rows"][1:]:
        if r["knob"] in ("rate", "rate_control", "alpha"):
            assert r["error_kind"] == "numerical" and r["own_reference"] == study["references"]["numerical"]
            assert max(r["error_vs_own_reference"].values()) < 1e-3        # not the layout's 6%
            assert abs(r["error_vs_reference"]["qu_MPa"] - 0.06 / 0.94) < 2e-3
    layout = {r["setting"]["layout"]: r for r in study["rows"] if r["knob"] == "layout"}
    assert all(r["error_kind"] == "model choice" and r["own_reference"]["layout"] == "rings(2,8)"
               for r in layout.values())
    assert abs(layout["gcm5"]["error_vs_own_reference"]["qu_MPa"] - 0.06 / 0.94) < 2e-3
    assert layout["rings(2,8)"]["error_vs_own_reference"]["qu_MPa"] == 0.0
    assert study["recommended"]["setting"]["rate_control"] == "adaptive"     # 20 s, within 2% of x0.5
    assert study["recommended_rate"]["setting"]["rate"] == 4.0
    md = format_markdown(study)
    assert "Model choices" in md and "rate x4 adaptive" in md


def test_an_old_study_json_is_reanalysed_and_redrawn_without_runs(tmp_path):
    old = _fake_study()
    for r in old["rows"]:                     # as written before the own references
        for k in ("error_vs_own_reference", "own_reference", "error_kind"):
            r.pop(k, None)
        r["setting"].pop("rate_control")
        r["error_vs_slowest_rate"] = {}
    old["rows"] = [r for r in old["rows"] if r["knob"] != "rate_control"]
    (tmp_path / "old.json").write_text(json.dumps(old))
    study = reanalyse(tmp_path / "old.json", tmp_path / "new")
    rate = next(r for r in study["rows"] if r["knob"] == "rate")
    assert rate["error_kind"] == "numerical" and max(rate["error_vs_own_reference"].values()) < 1e-3
    assert "error_vs_slowest_rate" not in rate
    assert json.loads((tmp_path / "new" / "study.json").read_text())["references"]["numerical"]["rate"] == 0.5
    from taichi_gcm.render.study_plot import plot_study
    assert plot_study(study, tmp_path / "study.png").stat().st_size > 1000


def test_tiny_study_runs_end_to_end(tmp_path, assembly_cache):
    s = StudySettings(assembly="tiny", disc="tiny-disc", rates=(4.0,), layouts=("pcm",), alphas=(),
                      base_rate=4.0, reference=dict(rate=4.0, layout="pcm"))
    study = run_study(s, tmp_path, log=lambda *_: None)
    ref = study["rows"][0]
    assert ref["error_vs_reference"]["qu_MPa"] == 0.0
    adaptive = next(r for r in study["rows"] if r["setting"]["rate_control"] == "adaptive")
    assert adaptive["error_kind"] == "numerical" and adaptive["wall_s"] > 0
    assert adaptive["own_reference"] == study["references"]["numerical"] != ref["setting"]
    assert (tmp_path / "uni-tiny-gcm5-r4-a0.7-adaptive" / "result.json").is_file()
    pcm = next(r for r in study["rows"] if r["knob"] == "layout")
    assert pcm["error_kind"] == "model choice" and pcm["error_vs_own_reference"]["qu_MPa"] == 0.0
    saved = json.loads((tmp_path / "study.json").read_text())
    assert len(saved["rows"]) == len(study["rows"])
    assert "Error against run time" in (tmp_path / "study.md").read_text()
    from taichi_gcm.render.study_plot import plot_study
    assert plot_study(study, tmp_path / "study.png").stat().st_size > 1000
    again = run_study(s, tmp_path, log=lambda *_: None)              # restarted: every run reused
    assert [r.get("qu_MPa") for r in again["rows"]] == [r.get("qu_MPa") for r in study["rows"]]
    assert [r.get("wall_s") for r in again["rows"]] == [r.get("wall_s") for r in study["rows"]]


def test_result_reports_the_study_bound_for_its_settings(tmp_path):
    from taichi_gcm.labtests.bounds import study_error_bound
    study = dict(rows=[dict(knob="reference", supported=True, setting=dict(rate=0.5, layout="gcm5", alpha=0.7,
                                                                       assembly="small", precision="f64"),
                            error_vs_reference={"E_GPa": 0.0, "qu_MPa": 0.0}),
                       dict(knob="rate", supported=True, setting=dict(rate=2.0, layout="gcm5", alpha=0.7,
                                                                  assembly="small", precision="f64"),
                            error_vs_reference={"E_GPa": 0.004, "qu_MPa": 0.013}),
                       dict(knob="rate_control", supported=True, setting=dict(rate=2.0, layout="gcm5", alpha=0.7,
                                                                          assembly="small", precision="f64",
                                                                          rate_control="adaptive"),
                            error_vs_reference={"E_GPa": 0.005, "qu_MPa": 0.02}, error_kind="numerical",
                            error_vs_own_reference={"E_GPa": 0.001, "qu_MPa": 0.003})])
    f = tmp_path / "study.json"
    f.write_text(json.dumps(study))
    hit = study_error_bound("uniaxial", "gcm5", 0.7, 0.5e-8, "coarse", f)
    assert hit["status"] == "studied" and hit["error_vs_reference"]["qu_MPa"] == 0.013
    hit = study_error_bound("uniaxial", "gcm5", 0.7, 0.5e-8, "coarse", f, rate_control="adaptive")
    assert hit["error_kind"] == "numerical" and hit["error_vs_own_reference"]["qu_MPa"] == 0.003
    assert study_error_bound("uniaxial", "gcm5", 0.7, 0.25e-8, "coarse", f, rate_control="adaptive")["status"] \
        .startswith("setting not")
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
    (["--rate-controls", "fixed"], "--rate-controls: 'fixed': use adaptive"),
    (["--redraw", "no-such-study.json"], "--redraw: no study.json at no-such-study.json"),
])
def test_study_knob_options_are_validated(argv, needle, tmp_path, capsys):
    from taichi_gcm.cli import main
    assert main(["study", "--out", str(tmp_path / "s"), *argv]) == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_study_redraw_rewrites_the_analysis_and_plot_without_runs(tmp_path, capsys):
    from taichi_gcm.cli import main
    (tmp_path / "old.json").write_text(json.dumps(_fake_study()))
    assert main(["study", "--redraw", str(tmp_path / "old.json"), "--out", str(tmp_path / "new")]) == 0
    assert "## Numerical error" in capsys.readouterr().out
    assert (tmp_path / "new" / "study.png").stat().st_size > 1000
    assert json.loads((tmp_path / "new" / "study.json").read_text())["references"]["numerical"]["rate"] == 0.5
    (tmp_path / "broken.json").write_text("{}")
    assert main(["study", "--redraw", str(tmp_path / "broken.json"), "--out", str(tmp_path / "b")]) == 2
    assert "is not a study.json" in capsys.readouterr().err


def test_study_knob_options_set_the_plan():
    import argparse
    from taichi_gcm.cli.study import study_overrides as _study_overrides      # reads the text; studies checks it
    args = argparse.Namespace(rates="8,4", layouts="pcm;rings(2,8)", alphas="", base_rate=4.0,
                              reference="2:gcm5", rate_controls="", quick=False)
    s = _study_overrides(StudySettings(), args)
    assert s.rates == (8.0, 4.0) and s.layouts == ("pcm", "rings(2,8)") and s.alphas == ()
    assert s.base_rate == 4.0 and s.reference == dict(rate=2.0, layout="gcm5")
    assert [k for k, _ in plan(s)] == ["reference", "rate", "rate", "layout", "layout"]     # --rate-controls ''
    args.rate_controls = "adaptive"
    s = _study_overrides(StudySettings(), args)
    assert [k for k, _ in plan(s)] == ["reference", "rate", "rate", *["rate_control"] * 3, "layout", "layout"]


def test_a_coarse_run_takes_the_bound_of_the_coarse_study():
    from taichi_gcm.labtests.bounds import COARSE_STUDY_FILE, study_error_bound
    if not COARSE_STUDY_FILE.is_file():
        pytest.skip("no committed coarse study")
    hit = study_error_bound("uniaxial", "gcm5", 0.7, 1e-8, "coarse")
    assert hit["status"] == "studied" and hit["study_assembly"] == "coarse"
    assert study_error_bound("uniaxial", "gcm5", 0.7, 0.25e-8, "small")["study_assembly"] == "small"
