"""The settings of a lab-test run, declared once.

One ``Setting`` per knob of ``taichi-gcm run`` and ``taichi_gcm.run_test``: its name (the
Python keyword and the key in result.json's ``settings``), unit, default, help, the tests it
applies to, whether it changes a run's bits, why the default and where it was measured, and its
check. The rest is derived from ``SETTINGS``: the options of ``taichi-gcm run`` and the stop
rules ``taichi-gcm resume`` shares (cli/run.py), the keywords and docstring of ``run_test``
(api.py), ``RunRequest``'s fields (runner/request.py), the README's option table
(``python -m taichi_gcm.cli.docs``), the check of every value before any work (``check``) and
result.json's ``settings`` block. A new setting is one entry below, its use, and tests.

Where a setting goes (``where``): "request", a field of the run's ``RunRequest``; "run", an
argument of the run itself (``api.run_in_dir``: the backend and what is written besides the
result); "caller", done by whoever asked for the run once it ends (the crack maps).

The defaults are the code's: the loading settings' are ``LoadSettings``' field defaults, the
cracked contact and contact order the engine's (``engine.schema``); the layout and damping
defaults are the ones below, which ``runner.scene.SceneSettings`` reads.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields
from typing import Callable

from taichi_gcm.engine.schema import CONTACT_ORDERS, CRACKED_CONTACTS, DEFAULT_CONTACT_ORDER, DEFAULT_CRACKED_CONTACT
from taichi_gcm.errors import InputError, SettingError
from taichi_gcm.labtests import LAB_TESTS
from taichi_gcm.labtests.loading import MEMBRANES, RATE_CONTROLS, LoadSettings
from taichi_gcm.materials import PARAMETER_SETS

SAME = "same"                 # Setting.api_default: the API's default is the CLI's
KINDS = ("number", "count", "choice", "flag", "text")
ARCHS = ("cpu", "cuda", "gpu")
MAX_STRAIN_CAP = 0.5          # a strain cap is a fraction: 0.02 = 2 %
MAX_RECORD_EVERY = 1_000_000
_LOAD = {f.name: f.default for f in fields(LoadSettings)}
MEMBRANE_TESTS = tuple(t.name for t in LAB_TESTS.values() if t.membrane)


def show(value) -> str:
    """A value as a message shows it: numbers short (1e-8, 0.7, 70), the rest as repr."""
    if isinstance(value, float):
        return re.sub(r"e([+-])0*(\d)", r"e\1\2", f"{value:g}")
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return repr(value)


def _esc(text: str) -> str:
    return str(text).replace("{", "{{").replace("}", "}}")


def refuse(name: str, text: str, *others: str):
    """SettingError "NAME TEXT" (``text`` with ``{1}``... for ``others``, further settings)."""
    raise SettingError("{0} " + text, name, *others)


def number(lo=None, hi=None, lo_open=False, hi_open=False, inf=False, hint=""):
    """A check: a finite number (``inf``: or +inf) in the bounds."""
    def check(name, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            refuse(name, f"must be a number, got {_esc(show(value))}")
        if math.isnan(value) or (math.isinf(value) and not (inf and value > 0)):
            refuse(name, f"must be a finite number, got {show(value)}")
        if lo is not None and (value < lo or (lo_open and value == lo)):
            refuse(name, f"must be {'>' if lo_open else '>='} {show(lo)}, got {show(value)}{_esc(hint)}")
        if hi is not None and (value > hi or (hi_open and value == hi)):
            refuse(name, f"must be {'<' if hi_open else '<='} {show(hi)}, got {show(value)}{_esc(hint)}")
    return check


def count(lo=1, hi=None, off=False):
    """A check: a whole number >= ``lo`` (and <= ``hi``); ``off``: 0 also (nothing)."""
    def check(name, value):
        if isinstance(value, bool) or not isinstance(value, int):
            refuse(name, f"must be a whole number, got {_esc(show(value))}")
        if off and value == 0:
            return
        if value < lo or (hi is not None and value > hi):
            refuse(name, f"must be a whole number {f'in [{lo}, {hi}]' if hi is not None else f'>= {lo}'}, "
                         f"got {value}")
    return check


def _threads(name, value):
    from taichi_gcm.engine.backend import check_threads
    count(1)(name, value)
    try:
        check_threads(value, "\0")
    except InputError as exc:
        raise SettingError(_esc(str(exc)).replace("\0", "{0}"), name) from None


def _layout(name, value):
    from taichi_gcm.engine.layouts import MAX_POINTS_PER_BOND, parse_layout
    if not isinstance(value, str):
        refuse(name, f"must be a layout name (gcm5, pcm, rings(N,M)), got {_esc(show(value))}")
    try:
        points = len(parse_layout(value))
    except InputError as exc:
        raise SettingError("{0}: " + _esc(exc), name) from None
    if points > MAX_POINTS_PER_BOND:
        refuse(name, f"{_esc(value)} has {points} points per bond, more than {MAX_POINTS_PER_BOND}")


def _text(what):
    def check(name, value):
        if not isinstance(value, str) or not value:
            refuse(name, f"must be {what}, got {_esc(show(value))}")
    return check


@dataclass(frozen=True)
class Setting:
    """One setting of a run (module docstring).

    name     : the Python keyword (``run_test``, ``RunRequest``) and result.json key; the CLI flag
               is derived from it (``flag``)
    kind     : KINDS: "number" (a float), "count" (a whole number), "choice" (one of ``choices``),
               "flag" (True or False), "text"
    unit     : the unit of a number ("MPa", "m per step", "steps"), None for a fraction, a
               dimensionless number or a name
    default  : the value when not given (None: ``default_text`` says what happens)
    help     : what it does (one sentence, the CLI's help and the README's)
    why      : why the default, and where that was measured (a doc path)
    tests    : the test kinds it applies to (None: every one)
    bits     : whether it changes the run's results bit for bit (False: only speed, or what is
               written besides the result)
    check    : (name, value) -> None, raising SettingError naming the setting; choices and
               flags are checked by their kind
    api_default : the default of ``run_test`` where it differs (progress: off in a script)
    resume   : whether ``taichi-gcm resume`` takes it: "own" (default: the run's own value),
               "same" (with the same default as ``run``), None (no)
    cli_flag : a flag other than the derived one (kept from earlier versions)
    """

    name: str
    kind: str
    unit: str | None
    default: object
    help: str
    why: str
    tests: tuple | None = None
    bits: bool = True
    where: str = "request"
    choices: tuple = ()
    check: Callable | None = None
    default_text: str | None = None
    api_default: object = SAME
    resume: str | None = None
    cli_flag: str | None = None
    metavar: str | None = None

    @property
    def flag(self) -> str:
        """The CLI's flag: --max-steps; a flag on by default is turned off by --no-NAME."""
        if self.cli_flag:
            return self.cli_flag
        dashed = self.name.replace("_", "-")
        return f"--no-{dashed}" if self.kind == "flag" and self.default is True else f"--{dashed}"

    @property
    def api_value(self):
        """The default of ``run_test``'s keyword."""
        return self.default if self.api_default == SAME else self.api_default

    def default_words(self, api: bool = False) -> str:
        """The default as the help and the README show it."""
        value = self.api_value if api else self.default
        if self.default_text is not None and value is None:
            return self.default_text
        if self.kind == "flag":
            return "on" if value else "off"
        if isinstance(value, str):
            return value
        return show(value) if value is not None else "none"

    def applies_to(self) -> tuple:
        return tuple(LAB_TESTS) if self.tests is None else tuple(self.tests)

    def validate(self, value) -> None:
        """Refuse a bad value (SettingError naming this setting); None passes where the default is None."""
        if value is None and (self.default is None or self.api_value is None):
            return
        if self.kind == "choice" and value not in self.choices:
            refuse(self.name, f"must be one of {', '.join(self.choices)}, got {_esc(show(value))}")
        if self.kind == "flag" and not isinstance(value, bool):
            refuse(self.name, f"must be True or False, got {_esc(show(value))}")
        if self.check is not None:
            self.check(self.name, value)


def _rate_words() -> str:
    return "the test's: " + "; ".join(
        f"{t.name} {show(t.default_rate)}" + (f" ({show(t.default_rate_multiple)}x the paper's)"
                                           if t.default_rate_multiple != 1 else f" (the paper's, {t.default_rate_control})")
        for t in LAB_TESTS.values()) + "; the paper's, fixed, for a softening-law set"


S = Setting
SETTINGS: tuple[Setting, ...] = (
    S("assembly", "text", None, None, "the specimen: a name (tiny, small, coarse, fine, tiny-disc, small-disc, "
      "brazilian-coarse, brazilian-fine), a specimen .toml or an assembly .npz",
      "each parameter set's own size, the one the paper used for it (materials.SET_ASSEMBLY; docs/table2.md)",
      check=_text("a specimen name or file"), default_text="the parameter set's own", metavar="NAME|FILE"),
    S("params", "text", None, "GCM-A1", f"the parameter set ({', '.join(PARAMETER_SETS)}) or FILE.toml:SET",
      "the paper's first set (Table 2; docs/table2.md)", check=_text("a parameter-set name or FILE.toml:SET"),
      metavar="SET"),
    S("confinement_MPa", "number", "MPa", _LOAD["confinement"] / 1e6, "the confining stress of the membrane",
      "no confinement unless asked (the paper's triaxials: 5, 10, 20, 40 MPa; docs/table2.md)",
      tests=MEMBRANE_TESTS, check=number(0.0, hint=" MPa"), cli_flag="--confinement", metavar="MPA"),
    S("layout", "text", None, "gcm5", "the bonds' local points: gcm5 (the paper's), pcm (one point), rings(N,M)",
      "the paper's five points; the study's error bounds are for it (docs/study.md)", check=_layout),
    S("cracked_contact", "choice", None, DEFAULT_CRACKED_CONTACT, "where a cracked point of a gapped pair pushes "
      "again: surface (once the particle surfaces touch) or bond (its reference, the paper's literal reading)",
      "surface: on the paper's coarse specimens its 0-40 MPa fit, 46.4 deg / 42.0 MPa, is near the paper's "
      "44 deg / 42.5 MPa, where bond gives 53.9 deg / 30.2 MPa (docs/table2.md)",
      choices=CRACKED_CONTACTS),
    S("contact_order", "choice", None, DEFAULT_CONTACT_ORDER, "the order a particle adds its unbonded contacts: "
      "index (by partner) or grid (the cell-scan order of version 0.2.0 and before, to repeat those runs bit for bit)",
      "index: a run's bits do not depend on the search grid (docs/engine.md)", choices=CONTACT_ORDERS),
    S("rate", "number", "m per step", _LOAD["rate"], "the platen speed, a fixed rate",
      "the fastest rates inside the study's error bounds, measured at full size against the paper's rate "
      "(docs/performance.md, docs/study.md)", check=number(0.0, lo_open=True, hint=" m per step"),
      default_text=_rate_words(), metavar="M_PER_STEP"),
    S("allow_fast_rate", "flag", None, False, "run a rate above 20x the paper's (refused otherwise)",
      "results depend on the rate above ~20x the paper's: x8 keeps E and q_u within 2 % (docs/study.md)",
      bits=False),
    S("rate_control", "choice", None, _LOAD["rate_control"], "fixed (the platen at the rate throughout) or "
      "adaptive (up to 8x the rate while the specimen is quiet and balanced, the rate from its first crack on)",
      "adaptive where it was measured inside the error bounds: the Brazilian disc (docs/performance.md)",
      choices=RATE_CONTROLS, default_text="the test's without a rate (adaptive for brazilian, fixed for the "
      "cylinder tests and softening-law sets), fixed with one"),
    S("membrane", "choice", None, _LOAD["membrane"], "the membrane's panels: follow (they follow the platens and "
      "hold the confinement on their contacted area) or fixed (version 0.2.0's panels)",
      "follow: the confinement stays on the deformed specimen's surface (docs/failure.md)",
      tests=MEMBRANE_TESTS, choices=MEMBRANES),
    S("iso_settle", "number", None, _LOAD["iso_settle"], "the isotropic stage also waits until the platens and "
      "panels creep slower than this fraction of the loading's axial strain rate (e.g. 0.02)",
      "inf, the force tolerance alone, the protocol of every run so far; 0.02 is the measured choice to try "
      "(docs/performance.md)", tests=MEMBRANE_TESTS, check=number(0.0, lo_open=True, inf=True)),
    S("energy", "flag", None, False, "keep the energy budget (boundary work, strain, kinetic, damping, friction, "
      "released): energy.csv, result.json's energy, the residual in history.csv",
      "off: it costs ~5-10 % per step (docs/engine.md)", bits=False),
    S("alpha", "number", None, 0.7, "the local damping coefficient",
      "the damping every measurement here was made with; the study's damping rows measure its error "
      "(docs/study.md)",
      check=number(0.0, 1.0, hi_open=True, hint=" (local damping coefficient, default 0.7)")),
    S("stop_fraction", "number", None, _LOAD["stop_fraction"], "stop once the stress falls below this fraction of "
      "the peak (counted once bonds have broken since the peak)", "the stop the lab tests run with unless told; the campaign's "
      "confined runs on the coarse cylinder used 0.9 (docs/table2.md)", check=number(0.0, 1.0, lo_open=True, hi_open=True,
                                         hint=" (a fraction of the peak: 0.7 = 70 %)"), resume="own"),
    S("max_strain", "number", None, _LOAD["max_strain"], "stop at this axial strain (Brazilian: platen "
      "displacement / diameter)", "past every peak of the paper's tests; a triaxial hardens longer (docs/table2.md)",
      check=number(0.0, MAX_STRAIN_CAP, lo_open=True, hint=" (a fraction: 0.02 = 2 %)"),
      default_text="the test's: " + ", ".join(f"{t.name} {show(t.max_strain)}" for t in LAB_TESTS.values()),
      resume="own"),
    S("max_steps", "count", "steps", _LOAD["max_steps"], "stop after this many loading steps",
      "none: the stop fraction or the strain cap ends a run", check=count(1), default_text="no cap", resume="own"),
    S("record_every", "count", "steps", _LOAD["record_every"], "steps between measurements (history.csv rows)",
      "the solver synchronises with the host once per record: checkpoints, snapshots and the stop rules "
      "act there (docs/engine.md)",
      check=count(1, MAX_RECORD_EVERY)),
    S("arch", "choice", None, "cpu", "the Taichi backend", "the CPU runs everywhere; the CUDA path and its "
      "check against the CPU's results are in docs/performance.md", where="run", choices=ARCHS, resume="same"),
    S("threads", "count", None, None, "CPU threads", "Taichi's default, every core the process may use "
      "(docs/performance.md)", bits=False, where="run", check=_threads,
      default_text="every core, or $TAICHI_GCM_THREADS", resume="own"),
    S("progress", "flag", None, True, "a progress line on stderr (run.log either way)",
      "on at a terminal; off from a script or a notebook", bits=False, where="run", api_default=False,
      resume="same"),
    S("render", "flag", None, True, "draw crack_map.png and crack_map_peak.png at the end",
      "on: the first look at a run (docs/render.md)", bits=False, where="caller", resume="same"),
    S("checkpoint_every", "count", "steps", None, "write the whole state every N steps (a multiple of "
      "record_every) to OUT/checkpoints, keeping the last two; continue with 'taichi-gcm resume OUT'",
      "off: a run that may be cut short asks for it (docs/reliability.md)", bits=False, where="run",
      check=count(1), default_text="off", metavar="N"),
    S("snapshot_every", "count", "steps", None, "save the particle state every N loading steps (a multiple of "
      "record_every) to OUT/snapshots, for the ParaView series of 'taichi-gcm render OUT --vtk'",
      "off: snapshots take disk space (docs/render.md)", bits=False, where="run", check=count(1, off=True),
      default_text="off", metavar="N"),
    S("overwrite", "flag", None, False, "replace a run already in the run directory, removing its files",
      "off: a result is never replaced silently", bits=False, where="run"),
)
del S

BY_NAME = {s.name: s for s in SETTINGS}
DEFAULTS = {s.name: s.default for s in SETTINGS}


def settings(where: str | None = None, table=None) -> tuple[Setting, ...]:
    """The settings (of ``table``, default SETTINGS), all or those that go ``where``."""
    table = SETTINGS if table is None else table
    return tuple(s for s in table if where is None or s.where == where)


def setting(name: str) -> Setting:
    return BY_NAME[name]


def flag_of(name: str) -> str:
    """The CLI flag of a setting by name (the name itself where it is none)."""
    for s in SETTINGS:                        # not BY_NAME: a test may add a setting
        if s.name == name:
            return s.flag
    return name


def check(values: dict) -> None:
    """Check every value of ``values`` (name -> value) by its setting: SettingError otherwise."""
    for name, value in values.items():
        setting(name).validate(value)


def run_values(given: dict, table=None) -> dict:
    """The values of the settings that are not a request's (where "run" or "caller"): ``given``
    with the defaults of ``run_test`` filled in, each checked; InputError for a name that is none."""
    names = [s for s in settings(table=table) if s.where != "request"]
    unknown = sorted(set(given) - {s.name for s in names})
    if unknown:
        raise InputError(f"unknown run setting(s) {', '.join(unknown)}; they are {', '.join(s.name for s in names)}")
    values = {s.name: given.get(s.name, s.api_value) for s in names}
    for s in names:
        s.validate(values[s.name])
    return values


def describe(s: Setting, api: bool = False) -> str:
    """One line on a setting: its help, unit, default, tests (the CLI's help, the API's docstring)."""
    unit = f" [{s.unit}]" if s.unit else ""
    tests = "" if s.tests is None else f" ({', '.join(s.tests)} only)"
    return f"{s.help}{unit}{tests}; default: {s.default_words(api)}"
