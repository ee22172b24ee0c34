"""``taichi-gcm study``: error against run time over rate, rate control, layout, damping and
resolution (studies/study.py runs it and checks the knob values, ``with_knobs``; this module
reads the flags' text)."""
from __future__ import annotations

from pathlib import Path

from taichi_gcm.cli.common import EXIT_OK, out_dir, positive
from taichi_gcm.errors import InputError


def add_arguments(st) -> None:
    st.add_argument("--out", default="runs/study")
    st.add_argument("--overwrite", action="store_true", help="redo runs whose directory holds a finished run of "
                    "other settings (refused otherwise; finished runs of the same settings are always reused)")
    st.add_argument("--params", default="GCM-A1")
    st.add_argument("--assembly", default="small", help="cylinder (default small; the full study: coarse)")
    st.add_argument("--disc", default="tiny-disc", help="Brazilian disc (the full study: brazilian-coarse)")
    st.add_argument("--resolutions", default="", help="extra assemblies compared, e.g. coarse,fine")
    st.add_argument("--quick", action="store_true", help="three rates (each also with adaptive loading) and two "
                    "layouts only")
    st.add_argument("--rate-controls", default=None, help="rate controls studied beside the fixed rate, at every "
                    "studied rate: 'adaptive' (default) or '' for none")
    st.add_argument("--redraw", default=None, metavar="STUDY_JSON", help="no run: re-analyse this study.json "
                    "(each knob against its own reference) and write study.json, study.md, study.png to --out")
    st.add_argument("--rates", default=None, help="rate multiples studied, e.g. 8,4,2 (default 8,4,2,1,0.5)")
    st.add_argument("--layouts", default=None, help="layouts studied, ';'-separated, e.g. 'pcm;gcm5'")
    st.add_argument("--alphas", default=None, help="damping values studied, e.g. 0.5,0.8 ('' for none)")
    st.add_argument("--base-rate", type=positive(float, "--base-rate"), default=None,
                    help="rate multiple of the layout and damping rows (default 1)")
    st.add_argument("--reference", default=None, help="reference RATE:LAYOUT (default 0.5:rings(2,8))")


def numbers(text: str, flag: str) -> tuple:
    """Comma-separated numbers (no range: studies.study.with_knobs checks them)."""
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(f"{flag}: expected comma-separated numbers, got {text!r}") from None


def study_overrides(s, args):
    """``s`` with the knob values of the flags (--quick, --rates, --layouts, --alphas,
    --rate-controls, --base-rate, --reference): read here, checked by ``with_knobs``."""
    from taichi_gcm.studies.study import with_knobs
    knobs = {}
    if args.rates is not None:
        knobs["rates"] = numbers(args.rates, "--rates")
    if args.alphas is not None:
        knobs["alphas"] = numbers(args.alphas, "--alphas")
    if args.layouts is not None:
        knobs["layouts"] = tuple(v.strip() for v in args.layouts.split(";") if v.strip())
    if getattr(args, "rate_controls", None) is not None:
        knobs["rate_controls"] = tuple(c.strip() for c in args.rate_controls.split(",") if c.strip())
    if args.reference is not None:
        rate, _, layout = args.reference.partition(":")
        rates = numbers(rate, "--reference")
        if not rates:
            raise InputError(f"--reference: expected RATE:LAYOUT, got {args.reference!r}")
        knobs["reference"] = (rates[0], layout)
    return with_knobs(s, quick=getattr(args, "quick", False), base_rate=args.base_rate, **knobs)


def run(args) -> int:
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.studies.study import StudySettings, check_study, run_study
    if args.redraw is not None:
        return redraw(args)
    extra = tuple(a.strip() for a in args.resolutions.split(",") if a.strip())
    s = study_overrides(StudySettings(params=args.params, assembly=args.assembly, disc=args.disc, assemblies=extra),
                        args)
    check_study(s)                                          # every run's inputs, before --out is made
    check_out_dir(out_dir(args.out))
    study = run_study(s, out_dir(args.out), overwrite=args.overwrite)
    return written(study, args.out)


def written(study: dict, out) -> int:
    """study.png beside the study.json and study.md in ``out`` (where the render layer is
    installed); study.md to stdout."""
    try:
        from taichi_gcm.render.study_plot import plot_study
        plot_study(study, Path(out) / "study.png")
    except ImportError:                                      # pragma: no cover
        pass
    print((Path(out) / "study.md").read_text())
    return EXIT_OK


def redraw(args) -> int:
    """``study --redraw STUDY_JSON``: the analysis and the plot again, from measured rows."""
    from taichi_gcm.studies.study_report import reanalyse
    source = Path(args.redraw)
    if not source.is_file():
        raise InputError(f"--redraw: no study.json at {source}")
    try:
        study = reanalyse(source, out_dir(args.out))
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"--redraw: {source} is not a study.json ({type(exc).__name__}: {exc})") from None
    return written(study, args.out)
