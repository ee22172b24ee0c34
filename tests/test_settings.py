"""The run settings, declared once (labtests/settings.py): the CLI's options, run_test's keywords
and docstring, RunRequest's fields, the README's table, the checks and result.json's settings
block all come from the record; a new setting needs no other edit to appear in them."""
import inspect
import json
from dataclasses import fields

import pytest

from taichi_gcm import api
from taichi_gcm.cli import build_parser, docs, main
from taichi_gcm.errors import InputError, SettingError
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.labtests import settings as run_settings
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.request import RunRequest
from taichi_gcm.runner.scene import SceneSettings


def subparser(name):
    parser = build_parser()
    return next(a for a in parser._actions if a.dest == "command").choices[name]


def test_every_setting_is_complete():
    assert len(run_settings.SETTINGS) >= 17 and len(run_settings.BY_NAME) == len(run_settings.SETTINGS)
    for s in run_settings.SETTINGS:
        assert s.kind in run_settings.KINDS and s.where in ("request", "run", "caller"), s.name
        assert s.help and s.why, s.name
        assert s.flag.startswith("--") and " " not in s.flag, s.name
        assert set(s.applies_to()) <= set(LAB_TESTS), s.name
        assert s.kind != "choice" or s.default is None or s.default in s.choices, s.name
        if s.default is not None:
            s.validate(s.default)                          # a default passes its own check
    flags = [s.flag for s in run_settings.SETTINGS]
    assert len(set(flags)) == len(flags)
    # only speed or outputs: the settings that leave a run's bits as they are
    assert {s.name for s in run_settings.SETTINGS if not s.bits} >= {"threads", "progress", "snapshot_every",
                                                           "checkpoint_every", "render", "overwrite"}


def test_the_defaults_are_the_codes_own():
    load = {f.name: f.default for f in fields(LoadSettings)}
    for name in ("rate", "stop_fraction", "max_strain", "max_steps", "record_every", "membrane", "rate_control",
                 "iso_settle"):
        assert run_settings.DEFAULTS[name] == load[name], name
    assert run_settings.DEFAULTS["confinement_MPa"] == load["confinement"] / 1e6
    from taichi_gcm.engine.schema import DEFAULT_CONTACT_ORDER, DEFAULT_CRACKED_CONTACT
    assert run_settings.DEFAULTS["cracked_contact"] == DEFAULT_CRACKED_CONTACT
    assert run_settings.DEFAULTS["contact_order"] == DEFAULT_CONTACT_ORDER
    scene = SceneSettings()
    for name in ("layout", "alpha", "cracked_contact", "contact_order", "energy"):
        assert getattr(scene, name) == run_settings.DEFAULTS[name], name
    # RunRequest: test and every request setting, with the record's defaults
    req = RunRequest(test="uniaxial")
    assert [f.name for f in fields(RunRequest)] == ["test"] + [s.name for s in run_settings.settings("request")]
    assert all(getattr(req, s.name) == s.default for s in run_settings.settings("request"))


def test_run_test_has_the_records_keywords_and_docstring():
    sig = inspect.signature(api.run_test)
    names = [n for n in sig.parameters if n not in ("test", "out")]
    assert names == [s.name for s in run_settings.SETTINGS if s.name in ("assembly", "params")] + \
        [s.name for s in run_settings.SETTINGS if s.name not in ("assembly", "params")]
    assert set(names) == {s.name for s in run_settings.SETTINGS}
    for s in run_settings.SETTINGS:
        assert sig.parameters[s.name].default == s.api_value, s.name
        assert f"    {s.name} : " in api.run_test.__doc__, s.name
    assert sig.parameters["progress"].default is False and run_settings.setting("progress").default is True
    assert "[m per step]" in api.run_test.__doc__ and "[MPa]" in api.run_test.__doc__


def test_the_cli_options_are_the_records():
    run = subparser("run")
    by_dest = {a.dest: a for a in run._actions}
    for s in run_settings.SETTINGS:
        action = by_dest[s.name]
        assert s.flag in action.option_strings, s.name
        assert f"default: {s.default_words()}".replace("%", "%%") in action.help, s.name
        if s.unit:
            assert f"[{s.unit}]" in action.help, s.name
    resume = {a.dest: a for a in subparser("resume")._actions}
    for s in run_settings.SETTINGS:
        assert (s.name in resume) == (s.resume is not None), s.name
    for name in ("stop_fraction", "max_strain", "max_steps", "threads"):
        assert resume[name].default is None and "the run's own" in resume[name].help
    # the flags of before, each with its meaning
    args = build_parser().parse_args(["run", "triaxial", "--confinement", "10", "--no-progress", "--no-render",
                                      "--rate", "2e-8", "--max-steps", "300", "--iso-settle", "inf",
                                      "--allow-fast-rate", "--membrane", "fixed", "--record-every", "50"])
    assert args.confinement_MPa == 10.0 and args.progress is False and args.render is False
    assert args.rate == 2e-8 and args.max_steps == 300 and args.iso_settle == float("inf")
    assert args.allow_fast_rate is True and args.membrane == "fixed" and args.record_every == 50
    assert args.overwrite is False and args.energy is False and args.threads is None


def test_the_committed_readme_holds_the_generated_table():
    text = docs.README.read_text()
    assert docs.with_table(text) == text, "run python -m taichi_gcm.cli.docs"
    assert docs.main(["--check"]) == 0
    for s in run_settings.SETTINGS:
        assert f"| `{s.name}` | `{s.flag}`" in text, s.name


@pytest.mark.parametrize("values, message", [
    (dict(max_steps=-3), "max_steps must be a whole number >= 1, got -3"),
    (dict(max_steps=2.5), "max_steps must be a whole number, got 2.5"),
    (dict(rate=-1e-8), "rate must be > 0, got -1e-8 m per step"),
    (dict(alpha=float("nan")), "alpha must be a finite number, got nan"),
    (dict(stop_fraction=70.0), "stop_fraction must be < 1, got 70"),
    (dict(record_every=0), "record_every must be a whole number in [1, 1000000], got 0"),
    (dict(membrane="loose"), "membrane must be one of follow, fixed, got 'loose'"),
    (dict(energy="yes"), "energy must be True or False, got 'yes'"),
    (dict(layout="gcm7"), "layout: unknown local-point layout 'gcm7'"),
    (dict(iso_settle=0.0), "iso_settle must be > 0, got 0"),
])
def test_the_library_names_the_setting_and_the_cli_its_flag(values, message):
    with pytest.raises(SettingError) as err:
        run_settings.check(values)
    assert str(err.value).startswith(message)
    (name,) = values
    flagged = err.value.spelled(run_settings.flag_of)
    assert flagged.startswith(message.replace(name, run_settings.setting(name).flag, 1))
    run_settings.check(dict(iso_settle=float("inf"), max_steps=None, snapshot_every=0))       # off / none pass


def test_a_bad_value_is_refused_by_run_test_by_name_and_by_the_cli_by_flag(tmp_path, capsys):
    with pytest.raises(InputError, match=r"^max_steps must be a whole number >= 1, got -3$"):
        api.run_test("uniaxial", "tiny", out=tmp_path / "a", max_steps=-3, render=False)
    assert main(["run", "uniaxial", "--assembly", "tiny", "--max-steps=-3", "--out", str(tmp_path / "b")]) == 2
    assert capsys.readouterr().err.strip() == "taichi-gcm: error: --max-steps must be a whole number >= 1, got -3"
    assert main(["run", "uniaxial", "--assembly", "tiny", "--record-every", "100", "--snapshot-every", "150",
                 "--out", str(tmp_path / "c")]) == 2
    assert "--snapshot-every 150 must be a multiple of --record-every 100" in capsys.readouterr().err
    assert not any((tmp_path / d).exists() for d in "abc")


def test_a_new_setting_is_one_entry(monkeypatch):
    """A fake ``probe_every`` added to the record: the CLI's help, run_test's docstring and
    signature and the README's table have it, without another edit."""
    probe = run_settings.Setting("probe_every", "count", "steps", None, "write a probe reading every N steps",
                      "off: nothing asks for it yet (docs/engine.md)", bits=False, where="run", check=run_settings.count(1),
                      default_text="off")
    monkeypatch.setattr(run_settings, "SETTINGS", run_settings.SETTINGS + (probe,))
    run = subparser("run")
    action = next(a for a in run._actions if a.dest == "probe_every")
    assert action.option_strings == ["--probe-every"] and "[steps]; default: off" in action.help
    assert "--probe-every N" in run.format_help()
    assert "    probe_every : write a probe reading every N steps [steps]; default: off" in api.run_test_doc()
    assert api.run_test_signature().parameters["probe_every"].kind is inspect.Parameter.KEYWORD_ONLY
    assert "| `probe_every` | `--probe-every` | steps | off | all | no (speed or outputs only) |" \
        in docs.settings_table()
    assert run_settings.flag_of("probe_every") == "--probe-every"
    with pytest.raises(SettingError, match="probe_every must be a whole number >= 1, got 0"):
        probe.validate(0)


def test_result_json_has_every_settings_resolved_value(tmp_path, assembly_cache):
    out = tmp_path / "run"
    assert main(["run", "uniaxial", "--assembly", "tiny", "--max-steps", "200", "--record-every", "50",
                 "--no-render", "--no-progress", "--out", str(out)]) == 0
    res = json.loads((out / "result.json").read_text())
    block = res["settings"]
    assert set(block) >= {s.name for s in run_settings.SETTINGS}
    # what result.json had before stays beside it
    assert {"layout", "rate_m_per_step", "alpha", "mode", "arch", "precision"} <= set(block)
    from taichi_gcm.labtests import UNIAXIAL
    assert block["rate"] == UNIAXIAL.default_rate == res["rate_m_per_step"]         # the test's, written out
    assert block["rate_control"] == res["rate_control"] == "fixed"
    assert block["max_strain"] == UNIAXIAL.max_strain and block["assembly"] == "tiny"
    assert block["max_steps"] == 200 and block["record_every"] == 50 and block["progress"] is False
    assert block["render"] is False and block["checkpoint_every"] is None and isinstance(block["threads"], int)
