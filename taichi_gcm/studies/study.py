"""Error against run time (``taichi-gcm study``).

Runs one knob at a time away from a base setting and reports, for each setting, the macro
results (E, nu, q_u from a uniaxial test; sigma_t from a Brazilian test) and the wall time;
``studies.study_report`` measures each row against its own converged reference (a numerical
knob against the slowest fixed rate of the base model, a layout as a model choice against the
finest layout) and against the paper's Table 2.

Knobs: loading rate per step, rate control (labtests/adaptive.py, at every studied rate),
local-point layout, particle resolution (assembly), damping coefficient. There is no precision
knob: the engine is f64 only (positions and accumulated displacements must be f64, SPEC §3;
issue 15 chose "a real f32 engine or none": none, until typed f32 storage exists and is measured
here).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

from taichi_gcm.studies.campaign import PAPER_TABLE2, run_or_reuse
from taichi_gcm.labtests import BRAZILIAN, UNIAXIAL
from taichi_gcm.labtests.loading import ADAPTIVE, FIXED
from taichi_gcm.runner.request import RunRequest
from taichi_gcm.rundir.lock import check_campaign_dir, locked
from taichi_gcm.studies.study_report import analyse, paper_values, write_study


@dataclass(frozen=True)
class StudySettings:
    """A study: the base setting and the values each knob takes.

    rates are multiples of the default rates (0.25e-8 m/step compression, 0.75e-9 Brazilian);
    rate_controls (loading.RATE_CONTROLS besides the base "fixed") each run at every studied rate
    """

    params: str = "GCM-A1"
    assembly: str = "small"
    disc: str = "tiny-disc"
    rates: tuple = (8.0, 4.0, 2.0, 1.0, 0.5)
    layouts: tuple = ("pcm", "gcm5", "rings(2,8)")
    alphas: tuple = (0.5, 0.8)
    rate_controls: tuple = (ADAPTIVE,)
    assemblies: tuple = ()                  # extra resolutions, e.g. ("coarse", "fine")
    base_rate: float = 1.0
    base_layout: str = "gcm5"
    base_alpha: float = 0.7
    reference: dict = field(default_factory=lambda: dict(rate=0.5, layout="rings(2,8)"))


def _setting(s: StudySettings, **over) -> dict:
    base = dict(rate=s.base_rate, layout=s.base_layout, alpha=s.base_alpha, assembly=s.assembly,
                precision="f64", rate_control=FIXED)
    base.update(over)
    return base


def plan(s: StudySettings) -> list[tuple[str, dict]]:
    rows = [("reference", _setting(s, **s.reference))]
    rows += [("rate", _setting(s, rate=r)) for r in s.rates]
    if s.rate_controls:                              # the fixed base rate beside the others
        rows += [("rate_control", _setting(s))]
        rows += [("rate_control", _setting(s, rate=r, rate_control=c)) for c in s.rate_controls for r in s.rates]
    rows += [("layout", _setting(s, layout=l)) for l in s.layouts]
    rows += [("alpha", _setting(s, alpha=a)) for a in s.alphas]
    rows += [("resolution", _setting(s, assembly=a)) for a in s.assemblies]
    return rows


QUICK = dict(rates=(4.0, 2.0, 1.0), layouts=("pcm", "gcm5"), alphas=(0.7,), reference=dict(rate=0.5, layout="gcm5"))


def with_knobs(s: StudySettings, quick: bool = False, rates=None, layouts=None, alphas=None, rate_controls=None,
               base_rate=None, reference=None) -> StudySettings:
    """``s`` with the knob values of ``taichi-gcm study`` (None: as they are; ``quick``: three
    rates, two layouts, no damping change first), each checked: rate multiples and damping
    values (tuples of numbers) > 0 and damping < 1, layouts (names) that parse, rate controls of
    loading.RATE_CONTROLS but the fixed rate (always studied), the base rate > 0 and the
    reference ``(rate, layout)``. InputError naming the flag otherwise."""
    from dataclasses import replace

    from taichi_gcm.engine.layouts import parse_layout
    from taichi_gcm.errors import InputError
    from taichi_gcm.labtests.loading import RATE_CONTROLS

    def layout_ok(text, flag):
        try:
            parse_layout(text)
        except InputError as exc:
            raise InputError(f"{flag}: {exc}") from None

    def positive(values, flag):
        if any(not (v > 0) for v in values):
            raise InputError(f"{flag}: every value must be > 0, got {','.join(f'{v:g}' for v in values)!r}")
        return tuple(float(v) for v in values)

    over = dict(QUICK) if quick else {}
    if rates is not None:
        over["rates"] = positive(rates, "--rates")
    if alphas is not None:
        over["alphas"] = positive(alphas, "--alphas")
        if any(a >= 1 for a in over["alphas"]):
            raise InputError(f"--alphas: damping must be in (0, 1), got {','.join(f'{a:g}' for a in alphas)!r}")
    if layouts is not None:
        over["layouts"] = tuple(layouts)
        for layout in over["layouts"]:
            layout_ok(layout, "--layouts")
    if rate_controls is not None:
        over["rate_controls"] = tuple(rate_controls)
        bad = [c for c in over["rate_controls"] if c not in RATE_CONTROLS or c == FIXED]
        if bad:
            raise InputError(f"--rate-controls: {', '.join(map(repr, bad))}: use "
                             f"{', '.join(c for c in RATE_CONTROLS if c != FIXED)} (the fixed rate is always studied)")
    if base_rate is not None:
        if not (base_rate > 0):
            raise InputError(f"--base-rate must be > 0, got {base_rate:g}")
        over["base_rate"] = float(base_rate)
    if reference is not None:
        rate, layout = reference
        layout_ok(layout, "--reference")
        over["reference"] = dict(rate=positive((rate,), "--reference")[0], layout=layout)
    return replace(s, **over)


def check_study(s: StudySettings) -> None:
    """Every run of the study checked (runner.request.check_request) before its directory is made
    or genesis runs (the runs ``_measure`` makes); at least one rate and one layout."""
    from taichi_gcm.errors import InputError
    from taichi_gcm.runner.request import check_request
    if not s.rates:
        raise InputError("--rates names no rate multiple; give e.g. --rates 4,2,1")
    if not s.layouts:
        raise InputError("--layouts names no layout; give e.g. --layouts 'pcm;gcm5'")
    seen = set()
    for _, setting in plan(s):
        for req in _requests(s, setting):
            if req not in seen:
                seen.add(req)
                check_request(req)


def _requests(s: StudySettings, setting: dict) -> tuple[RunRequest, RunRequest]:
    """The (uniaxial, Brazilian) runs that measure one setting."""
    control = setting.get("rate_control", FIXED)
    return (RunRequest(test=UNIAXIAL.name, params=s.params, assembly=setting["assembly"], layout=setting["layout"],
                       rate=UNIAXIAL.rate * setting["rate"], alpha=setting["alpha"], rate_control=control),
            RunRequest(test=BRAZILIAN.name, params=s.params, assembly=s.disc, layout=setting["layout"],
                       rate=BRAZILIAN.rate * setting["rate"], alpha=setting["alpha"], rate_control=control))


def _measure(s: StudySettings, setting: dict, out: Path, overwrite: bool = False) -> dict:
    control = setting.get("rate_control", FIXED)
    tag = (f"{setting['assembly']}-{setting['layout']}-r{setting['rate']:g}-a{setting['alpha']:g}"
           + ("" if control == FIXED else f"-{control}"))       # a fixed-rate run keeps its directory
    uni_req, bra_req = _requests(s, setting)
    uni = run_or_reuse(uni_req, out / f"uni-{tag}", overwrite)
    bra = run_or_reuse(bra_req, out / f"bra-{tag}", overwrite)
    return dict(supported=True, E_GPa=uni.get("E_GPa"), nu=uni.get("nu"), qu_MPa=uni["peak_MPa"],
                sigma_t_MPa=bra["sigma_t_MPa"], wall_s=uni["wall_s"] + bra["wall_s"],
                steps=uni["steps"] + bra["steps"])


def run_study(s: StudySettings, out_dir, log=print, overwrite: bool = False) -> dict:
    """Run (or reuse, restarted) every setting of the study; write study.json and study.md.
    ``out_dir`` is locked while the study runs; run directories holding a finished run
    of other settings are refused unless ``overwrite`` (rundir)."""
    check_campaign_dir(out_dir, overwrite)
    with locked(out_dir, note="study"):
        return _run_study(s, Path(out_dir), log, overwrite)


def _run_study(s: StudySettings, out: Path, log, overwrite: bool) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    rows, cache = [], {}
    for knob, setting in plan(s):
        key = tuple(sorted(setting.items()))
        if key not in cache:
            cache[key] = _measure(s, setting, out, overwrite)
            log(f"{knob:10s} {setting}: {cache[key]}")
        rows.append(dict(knob=knob, setting=setting, **cache[key]))
    study = analyse(asdict(s), rows, paper_values(PAPER_TABLE2, s.params))
    write_study(study, out)
    return study
