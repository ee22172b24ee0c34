"""taichi-gcm calibrate (studies/calibrate*.py): the normalised space, the residuals, the search
on a closed-form model whose optimum is known, restart reuse, bad input, the CLI, and one real
evaluation on the tiny specimens."""
import json
import math

import numpy as np
import pytest

from taichi_gcm.labtests import UNIAXIAL, lab_test
from taichi_gcm.materials import parameter_set
from taichi_gcm.errors import InputError
from taichi_gcm.studies import calibrate
from taichi_gcm.studies.calibrate import CalibrationSettings, jacobian_points, run_calibration
from taichi_gcm.studies.calibrate_space import (MISSING_RESIDUAL, TARGETS, Target, check_targets, make_space,
                                                parse_target)

FREE = ("E_c", "sigma_t", "tau", "mu")
FIT = tuple(TARGETS[label] for label in ("E", "q_u", "sigma_t", "phi"))
# the optimum of the closed form below for the granite's E, q_u, sigma_t, phi
OPTIMUM = dict(E_c=69 / 1.15, sigma_t=2 * 9.3, tau=(200 - 3 * 18.6) / 2, mu=(59 - 30) / 25)


class ClosedForm:
    """A fake evaluator: macro properties as simple functions of the micro-parameters."""

    def __init__(self):
        self.points = 0

    def __call__(self, jobs):
        self.points += len(jobs)
        out = []
        for _, m, _ in jobs:
            st, tau = m.sigma_t / 1e6, m.tau / 1e6
            out.append(dict(E_GPa=1.15 * m.E_compression / 1e9, sigma_t_MPa=0.5 * st, qu_MPa=2 * tau + 3 * st,
                            phi_deg=30 + 25 * m.mu))
        return out


def settings(**kw):
    return CalibrationSettings(**{**dict(base="GCM-A1", free=FREE, targets=FIT, max_runs=4 * 60), **kw})


@pytest.fixture(scope="module")
def closed_form(tmp_path_factory):
    out = tmp_path_factory.mktemp("calibration")
    model = ClosedForm()
    record = run_calibration(settings(), out, evaluator=model, log=lambda *_: None)
    return out, model, record


def test_the_search_finds_the_closed_form_optimum(closed_form):
    out, model, rec = closed_form
    best = rec["best"]
    for name, value in OPTIMUM.items():
        assert best["parameters"][name] == pytest.approx(value, rel=2e-3), name
    assert best["error"] < 1e-2 and rec["status"].startswith("converged")
    assert model.points == rec["counts"]["evaluations"] <= rec["counts"]["budget_evaluations"]
    errors = [h["best_error"] for h in rec["history"]]
    assert errors == sorted(errors, reverse=True) and errors[0] > 1      # from the base set, A1, downhill
    saved = json.loads((out / "calibration.json").read_text())
    assert saved["best"]["key"] == best["key"] and len(saved["evaluations"]) == model.points
    assert (out / best["dir"] / "eval.json").is_file()
    md = (out / "calibration.md").read_text()
    assert "## Sensitivity at the best point" in md and "| sigma_t | MPa | 33.5 |" in md


def test_sensitivity_and_uncertainty_match_the_closed_form(closed_form):
    _, _, rec = closed_form
    s = rec["sensitivity"]
    el = lambda p, m: s["macros"][p][m]["elasticity"]
    assert el("E_c", "E_GPa") == pytest.approx(1.0, abs=1e-3)
    assert el("sigma_t", "sigma_t_MPa") == pytest.approx(1.0, abs=1e-3)
    assert el("E_c", "qu_MPa") == 0 and el("mu", "E_GPa") == 0
    mu = rec["best"]["parameters"]["mu"]
    assert el("mu", "phi_deg") == pytest.approx(25 * mu / (30 + 25 * mu), rel=2e-3)
    # E = 1.15 E_c alone fixes E_c: the fit moves by one tolerance at E = 69 x 1.1 or 69 / 1.1
    u = s["uncertainty"]["E_c"]
    assert u["alone"] == pytest.approx([69 / 1.1 / 1.15, 69 * 1.1 / 1.15], rel=2e-3)
    assert u["joint"] == pytest.approx(u["alone"], rel=1e-6)
    # q_u depends on sigma_t and tau: re-fitting tau widens sigma_t's interval
    st = s["uncertainty"]["sigma_t"]
    assert st["joint"][1] - st["joint"][0] > st["alone"][1] - st["alone"][0]


def test_a_restart_runs_nothing_new(closed_form):
    out, _, rec = closed_form
    again = ClosedForm()
    rec2 = run_calibration(settings(), out, evaluator=again, log=lambda *_: None)
    assert again.points == 0 and rec2["counts"]["evaluations_made"] == 0
    assert rec2["best"]["key"] == rec["best"]["key"] and rec2["counts"]["evaluations"] == rec["counts"]["evaluations"]
    first, second = rec2["sessions"]                           # the cost of both sessions is kept
    assert first["runs_made"] == 4 * rec["counts"]["evaluations"] and second["runs_made"] == 0
    assert rec2["total"]["cpu_s"] == pytest.approx(first["cpu_s"] + second["cpu_s"])


def test_the_best_is_the_searchs_not_a_lower_sensitivity_point(tmp_path):
    s = settings()
    space = make_space(parameter_set(s.base), s.free)
    evals = calibrate.Evaluations(tmp_path, space, s.targets, ClosedForm(), s.runs(), budget=3, log=lambda *_: None)
    far, near = evals.batch([np.full(4, 0.1), np.full(4, 0.5)], "start")
    evals.chosen = near["key"]                                  # the search ended here
    lower = evals.batch([space.to_unit([OPTIMUM[n] for n in FREE])], "sensitivity")[0]
    assert evals.lowest()["key"] == lower["key"] != near["key"] and evals.best()["key"] == near["key"]
    with pytest.raises(calibrate.BudgetSpent):
        evals.batch([np.full(4, 0.9)], "step")


def test_verify_runs_the_best_set_on_another_specimen(tmp_path):
    s = settings(confinements_MPa=(), targets=FIT[:3], verify=("small,tiny-disc", "coarse"))
    model = ClosedForm()
    rec = run_calibration(s, tmp_path, evaluator=model, log=lambda *_: None)
    small, v = rec["verify"]
    assert (small["assembly"], small["disc"]) == ("small", "tiny-disc")
    assert (v["assembly"], v["disc"], v["confinements_MPa"]) == ("coarse", "brazilian-coarse", [10.0, 40.0])
    assert v["key"] != rec["best"]["key"] and v["macros"] == rec["best"]["macros"]     # the model ignores the size
    assert model.points == rec["counts"]["evaluations"] + 2
    assert "## Verification on coarse / brazilian-coarse, confinements 10, 40 MPa" in (tmp_path / "calibration.md").read_text()


def test_a_restart_redoes_only_missing_evaluations(tmp_path):
    model = ClosedForm()
    rec = run_calibration(settings(), tmp_path, evaluator=model, log=lambda *_: None)
    lost = [r["dir"] for r in rec["evaluations"][3:6]]
    for d in lost:
        (tmp_path / d / "eval.json").unlink()                  # as if killed before these finished
    again = ClosedForm()
    rec2 = run_calibration(settings(), tmp_path, evaluator=again, log=lambda *_: None)
    assert again.points == len(lost) and rec2["best"]["key"] == rec["best"]["key"]


def test_the_budget_stops_the_search(tmp_path):
    n = len(FREE)
    s = settings(max_runs=4 * (2 + 2 * n))                     # the start, one Jacobian, a step, the sensitivity
    rec = run_calibration(s, tmp_path, evaluator=ClosedForm(), log=lambda *_: None)
    assert rec["status"] == "budget spent"
    assert rec["counts"]["evaluations"] <= s.max_evals and "sensitivity" in rec
    assert rec["best"]["error"] < rec["history"][0]["best_error"]


def test_the_normalised_space_round_trips_on_its_grid():
    space = make_space(parameter_set("GCM-A2"), ("E_c", "sigma_t", "mu", "G_f2"), {"G_f2": (0.0, 1000.0)})
    values = (48.0, 25.0, 0.3, 0.0)
    u = space.to_unit(values)
    assert u[1] == pytest.approx(math.log(25 / 5) / math.log(80 / 5)) and u[2] == pytest.approx(0.2) and u[3] == 0
    assert space.from_unit(u) == pytest.approx(values)
    assert space.from_unit([0.5, 0.5, 0.123456789, 0.123456789])[2:] == (0.18525, 123.5)   # GRID of the range
    assert space.from_unit([2.0, -1.0, 0.0, 1.0]) == (150.0, 5.0, 0.0, 1000.0)           # clipped to the bounds
    m = space.material((60.0, 25.0, 0.3, 100.0), "x")
    assert m.E_compression == 60e9 and m.E_tension == pytest.approx(30e9)                # A2's ratio 24 / 48 kept
    assert m.G_f2 == 100.0 and m.tau == parameter_set("GCM-A2").tau                      # the rest from the base


def test_jacobian_steps_stay_inside_the_bounds():
    points, steps = jacobian_points([0.2, 0.98], 0.05)
    assert list(steps) == [0.05, -0.05]
    assert points[1] == pytest.approx([0.2, 0.93]) and points[0] == pytest.approx([0.25, 0.98])


def test_residuals_count_tolerances():
    E, nu = TARGETS["E"], TARGETS["nu"]
    assert E.residual(69 * 1.1) == pytest.approx(1.0) and E.residual(69 / 1.1) == pytest.approx(-1.0)
    assert nu.residual(0.30) == pytest.approx(1.0)
    assert E.residual(None) == E.residual(float("nan")) == nu.residual(None) == MISSING_RESIDUAL
    assert parse_target("q_u", "150:30") == Target("qu_MPa", 150.0, 30.0, True, "q_u", "MPa")
    assert parse_target("phi", "off") is None


@pytest.mark.parametrize("kw, message", [
    (dict(free=("E_c", "hardness")), "unknown parameter(s) hardness"),
    (dict(free=("sigma_t",), bounds=(("sigma_t", -1.0, 20.0),)), "lower bound -1 MPa must be > 0"),
    (dict(free=("mu",), bounds=(("mu", -0.1, 1.0),)), "lower bound -0.1 must be >= 0"),
    (dict(free=("mu",), bounds=(("mu", 1.0, 0.5),)), "must be below the upper bound"),
    (dict(free=("mu",), bounds=(("tau", 10.0, 50.0),)), "--bounds for tau, which --free does not name"),
    (dict(free=("mu", "mu")), "more than once"),
    (dict(targets=(Target("nu", 0.7, 0.04, False, "nu", ""),)), "nu = 0.7 is impossible"),
    (dict(targets=(Target("sigma_t_MPa", 300.0, 4.0, True, "sigma_t", "MPa"), TARGETS["q_u"])),
     "no rock is as strong in tension"),
    (dict(targets=(Target("E_GPa", 69.0, 0.0, True, "E", "GPa"),)), "tolerance must be a finite number > 0"),
    (dict(targets=()), "no target left"),
    (dict(confinements_MPa=()), "need triaxial runs"),
    (dict(max_runs=8), "need at least"),
    (dict(base="GCM-Q9"), "unknown parameter set"),
])
def test_bad_input_is_refused_before_any_run(tmp_path, kw, message):
    with pytest.raises(InputError, match=None) as err:
        run_calibration(settings(**kw), tmp_path / "out", evaluator=lambda jobs: pytest.fail("ran"))
    assert message in str(err.value) and not (tmp_path / "out").exists()
    with pytest.raises(InputError):
        check_targets([TARGETS["E"], TARGETS["E"]])


def test_cli_calibrate_writes_the_record(tmp_path, monkeypatch, capsys):
    from taichi_gcm.cli import main

    class FakeRuns:
        def __init__(self, *args, **kwargs):
            self.model = ClosedForm()

        def __call__(self, jobs):
            return self.model(jobs)

    monkeypatch.setattr(calibrate, "RunEvaluator", FakeRuns)
    out = tmp_path / "cal"
    argv = ["calibrate", "--base", "GCM-A1", "--free", ",".join(FREE), "--nu", "off", "--c", "off",
            "--max-runs", "240", "--out", str(out)]
    assert main(argv) == 0
    assert "# Calibration" in capsys.readouterr().out
    rec = json.loads((out / "calibration.json").read_text())
    assert rec["command"][:2] == ["taichi-gcm", "calibrate"] and rec["best"]["error"] < 1e-2
    assert main(argv + ["--free", "E_c,hardness"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown parameter(s) hardness" in err[0]
    assert main(argv + ["--nu", "0.6"]) == 2 and "impossible" in capsys.readouterr().err


def test_one_real_evaluation_on_tiny_is_reused(tmp_path, tiny, tiny_disc):
    """The campaign's runs of one point (uniaxial and Brazilian, capped at a few hundred steps:
    the plumbing, not the physics), then the same point again: nothing new runs."""
    s = CalibrationSettings(base="GCM-A1", free=("sigma_t",), targets=FIT[:3], assembly="tiny", disc="tiny-disc",
                            confinements_MPa=(), max_steps=100)
    space = make_space(parameter_set(s.base), s.free)
    ev = calibrate.RunEvaluator(s, tmp_path, s.runs(), log=lambda *_: None)       # Taichi as the session's
    evals = calibrate.Evaluations(tmp_path, space, s.targets, ev, s.runs(), budget=1, log=lambda *_: None)
    row = evals.batch([space.start()], "start")[0]
    d = tmp_path / row["dir"]
    assert (d / "params.toml").is_file() and (d / "eval.json").is_file()
    assert row["macros"]["runs_made"] == 2 and row["macros"]["qu_MPa"] > 0
    assert sorted(p.name for p in d.iterdir() if p.is_dir()) == [f"{d.name}-brazilian", f"{d.name}-uniaxial"]
    res = json.loads((d / f"{d.name}-uniaxial" / "result.json").read_text())
    assert res["params"] == d.name and res["load_settings"]["stop_fraction"] == 0.9
    assert np.isclose(res["rate_m_per_step"], UNIAXIAL.default_rate)        # GCM-A1's default, as table2
    (d / "eval.json").unlink()                                 # the runs are there: reused one by one
    again = calibrate.Evaluations(tmp_path, space, s.targets, ev, s.runs(), budget=1, log=lambda *_: None)
    row2 = again.batch([space.start()], "start")[0]
    assert row2["macros"]["runs_made"] == 0 and row2["macros"]["qu_MPa"] == row["macros"]["qu_MPa"]


@pytest.mark.parametrize("base", ["GCM-S3", "GCM-A1"])
def test_an_evaluation_runs_each_test_at_its_default_rate_as_table2(base):
    """Every run of an evaluation at its test's default rate and rate control for the set, those
    of table2's runs of it: the paper's rate, fixed, for the softening-law default base GCM-S3
    (not measured inside the fast rate's bounds), the fast defaults for the brittle GCM-A1."""
    from taichi_gcm.runner.request import check_request
    from taichi_gcm.studies.calibrate_evals import plan_eval
    from taichi_gcm.studies.campaign import CampaignSettings, plan
    s = CalibrationSettings(base=base)
    assert s.rate is None and s.brazilian_rate is None
    table2 = {(r.test, r.confinement_MPa): check_request(r).load
              for r in plan(CampaignSettings(sets=(base,), confinements_MPa=s.confinements_MPa, assembly=s.assembly,
                                             disc=s.disc))}
    runs = plan_eval(s, base, s.runs())[1]
    assert len(runs) == s.runs_per_eval == len(table2)
    for req in runs:
        load, lab = check_request(req).load, lab_test(req.test)
        assert (load.rate, load.rate_control) == (table2[req.test, req.confinement_MPa].rate,
                                                  table2[req.test, req.confinement_MPa].rate_control)
        if parameter_set(base).softening:
            assert load.rate == lab.rate and load.rate_control == "fixed"
        else:
            assert load.rate == lab.default_rate and load.rate_control == lab.default_rate_control
