"""The ``taichi-gcm`` command (argparse lives here only; the library does the work).

    taichi-gcm run uniaxial|triaxial|brazilian [--assembly NAME|FILE] [--params GCM-A1] ...
                   [--checkpoint-every N] [--snapshot-every N]
    taichi-gcm table2 [--sets GCM-A1,...] [--out DIR] [--workers N] [--scheduler ADDRESS]
    taichi-gcm calibrate [--base GCM-S3] [--free E_c,...] [--E 69] ... [--max-runs N] [--out DIR]  (cli_calibrate.py)
    taichi-gcm resume RUN_DIR                (continue from the newest intact checkpoint)
    taichi-gcm envelope RUN_DIR... [--json F] [--plot F.png]   (cli_envelope.py)
    taichi-gcm cube [--n-side 6] [--steps 2000] [--out DIR]
    taichi-gcm stability [--cases moduli,...] [--size small|large] [--out DIR]
    taichi-gcm genesis [NAME|FILE.toml|FILE.npz] [--seed N] [--no-cache] [--out FILE.npz]
    taichi-gcm render RUN_DIR [...]          (see render/cli.py)

Exit codes: 0 success; 2 bad input or usage (one line on stderr, no traceback);
1 a run that failed for another reason; 130 interrupted.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from taichi_gcm import __version__
from taichi_gcm.errors import GcmError, InputError
from taichi_gcm.engine.schema import CONTACT_ORDERS, CRACKED_CONTACTS, DEFAULT_CONTACT_ORDER, DEFAULT_CRACKED_CONTACT
from taichi_gcm.labtests import LAB_TESTS

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """argparse that raises InputError instead of printing usage and exiting."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def _positive(kind, name):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"{name} must be {what}, got {text!r}") from None
        if not value > 0 or value != value:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return value
    return parse


def _non_negative(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="taichi-gcm", description="Bonded-particle rock fracture with the 3D-GCM contact model")
    p.add_argument("--version", action="version", version=f"taichi-gcm {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    run = sub.add_parser("run", help="run a laboratory test and write a run directory")
    run.add_argument("test", choices=tuple(LAB_TESTS))
    run.add_argument("--assembly", help="coarse | fine | brazilian-coarse | brazilian-fine | tiny | small | "
                     "tiny-disc | small-disc | a specimen .toml | an assembly .npz (default: the set's assembly)")
    run.add_argument("--specimen", help="a specimen .toml file (same as --assembly FILE.toml)")
    run.add_argument("--params", default="GCM-A1", help="parameter set (GCM-A1, A2, A3, B1, B2) or FILE.toml:SET")
    run.add_argument("--confinement", type=_non_negative, default=0.0, help="confining stress, MPa (triaxial)")
    run.add_argument("--out", default=None, help="run directory (default runs/<test>-<params>)")
    run.add_argument("--overwrite", action="store_true", help="replace a run already in --out, removing "
                     "an earlier run's files (refused otherwise: a result is never replaced silently)")
    run.add_argument("--layout", default="gcm5", help="local points: gcm5 (paper), pcm, rings(N,M)")
    run.add_argument("--cracked-contact", default=DEFAULT_CRACKED_CONTACT, choices=CRACKED_CONTACTS,
                     help="where a cracked point of a gapped pair pushes again: surface (once the particle "
                     "surfaces touch, the default) or bond (its reference, the paper's literal reading); "
                     "docs/table2.md")
    run.add_argument("--contact-order", default=DEFAULT_CONTACT_ORDER, choices=CONTACT_ORDERS,
                     help="order in which a particle adds its unbonded contacts: index (by partner, the "
                     "default: a run's bits do not depend on the search grid) or grid (the cell-scan order "
                     "of the runs before session 10, to repeat them bit for bit); docs/engine.md")
    run.add_argument("--rate", type=_positive(float, "--rate"), default=None,
                     help="platen speed, m per step, a fixed rate (default the test's: "
                     + "; ".join(f"{t.name} {t.default_rate:g}" + (f" ({t.default_rate_multiple:g}x the paper's)"
                                 if t.default_rate_multiple != 1 else f" (the paper's, {t.default_rate_control})")
                                 for t in LAB_TESTS.values()) + "; docs/performance.md)")
    run.add_argument("--allow-fast-rate", action="store_true",
                     help="run a rate above 20x the paper's (refused otherwise: rate-dependent results)")
    run.add_argument("--membrane", default="follow", choices=("follow", "fixed"),
                     help="triaxial membrane: follow (panels follow the platens and hold the confinement on "
                     "their contacted area, the default) or fixed (the panels of the runs before issue 16)")
    run.add_argument("--rate-control", default=None, choices=("fixed", "adaptive"),
                     help="fixed: the platen at --rate throughout; adaptive: up to 8x --rate while the specimen is "
                     "quiet and balanced, --rate from its first crack on (docs/performance.md). Default: the test's "
                     "(adaptive for brazilian, fixed for the cylinder tests) without --rate, fixed with it")
    run.add_argument("--iso-settle", type=float, default=float("inf"),
                     help="triaxial isotropic stage: it also waits until the platens and panels creep slower than "
                     "this fraction of the loading's axial strain rate (e.g. 0.02; default inf: the force tolerance "
                     "alone; docs/performance.md)")
    run.add_argument("--energy", action="store_true",
                     help="keep the energy budget (boundary work, strain, kinetic, damping, friction, released): "
                     "energy.csv, result.json energy, the residual in history.csv (costs ~5-10%% per step)")
    run.add_argument("--alpha", type=float, default=0.7, help="local damping coefficient (default 0.7)")
    run.add_argument("--stop-fraction", type=float, default=0.7, help="stop below this fraction of peak")
    run.add_argument("--max-strain", type=_positive(float, "--max-strain"), default=None,
                     help="stop at this axial strain (default 0.02; triaxial 0.06)")
    run.add_argument("--max-steps", type=_positive(int, "--max-steps"), default=None)
    run.add_argument("--record-every", type=_positive(int, "--record-every"), default=100)
    run.add_argument("--threads", type=_positive(int, "--threads"), default=None)
    run.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "gpu"))
    run.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    run.add_argument("--no-render", action="store_true", help="skip crack_map.png and crack_map_peak.png")
    run.add_argument("--checkpoint-every", type=_positive(int, "--checkpoint-every"), default=None,
                     help="write the whole state every N steps (a multiple of --record-every) to "
                     "OUT/checkpoints, keeping the last two; continue with 'taichi-gcm resume OUT'")
    run.add_argument("--snapshot-every", type=_positive(int, "--snapshot-every"), default=None,
                     help="save the particle state every N loading steps (a multiple of --record-every) to "
                     "OUT/snapshots, for the ParaView series of 'taichi-gcm render OUT --vtk' (default off)")
    res = sub.add_parser("resume", help="continue a run from its newest intact checkpoint")
    res.add_argument("run_dir", help="run directory of a run started with --checkpoint-every")
    res.add_argument("--threads", type=_positive(int, "--threads"), default=None,
                     help="CPU threads (default: the run's own, from its checkpoint)")
    res.add_argument("--arch", default="cpu", choices=("cpu", "cuda", "gpu"))
    res.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    res.add_argument("--no-render", action="store_true", help="skip crack_map.png and crack_map_peak.png")
    res.add_argument("--stop-fraction", type=float, default=None, help="stop below this fraction of the peak "
                     "instead of the run's own (only where the run ends changes; resume.log records it)")
    res.add_argument("--max-strain", type=_positive(float, "--max-strain"), default=None, help="a new strain cap")
    res.add_argument("--max-steps", type=_positive(int, "--max-steps"), default=None, help="a new step cap")
    from taichi_gcm.cli.table2 import add_parser as add_table2
    add_table2(sub, _positive)
    from taichi_gcm.cli.calibrate import add_parser as add_calibrate
    add_calibrate(sub, _positive)
    from taichi_gcm.cli.envelope import add_parser as add_envelope
    add_envelope(sub)
    st = sub.add_parser("study", help="error against run time over rate, layout, damping, resolution")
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
    st.add_argument("--base-rate", type=_positive(float, "--base-rate"), default=None,
                    help="rate multiple of the layout and damping rows (default 1)")
    st.add_argument("--reference", default=None, help="reference RATE:LAYOUT (default 0.5:rings(2,8))")
    stab = sub.add_parser("stability", help="stiff and extreme cases in both modes (stability.json/md)")
    stab.add_argument("--cases", default="", help="comma-separated cases (default all: moduli,radius_ratio,...)")
    stab.add_argument("--size", default="small", choices=("small", "large"))
    stab.add_argument("--out", default="runs/stability")
    cube = sub.add_parser("cube", help="compress a small bonded cube between boundary particle layers")
    cube.add_argument("--n-side", type=_positive(int, "--n-side"), default=6)
    cube.add_argument("--steps", type=_positive(int, "--steps"), default=2000)
    cube.add_argument("--rate", type=_positive(float, "--rate"), default=1e-8)
    cube.add_argument("--params", default="GCM-A1")
    cube.add_argument("--layout", default="gcm5")
    cube.add_argument("--out", default=None)
    gen = sub.add_parser("genesis", help="make (or load from cache) an assembly and print its statistics")
    gen.add_argument("assembly", nargs="?", default="coarse")
    gen.add_argument("--seed", type=int, default=None)
    gen.add_argument("--no-cache", action="store_true")
    gen.add_argument("--out", default=None)
    sub.add_parser("render", help="render a run directory (taichi-gcm render --help)", add_help=False)
    return p


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "render":
        return _render(argv[1:])
    from taichi_gcm.rundir import provenance
    recorded = provenance.set_command(["taichi-gcm", *argv])    # result.json's provenance.command
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise InputError("give a command: run, resume, table2, calibrate, envelope, study, stability, cube, genesis or render "
                             "(taichi-gcm --help lists them)")
        if args.command == "genesis":
            from taichi_gcm.cli.genesis import run as run_genesis
            return run_genesis(args.assembly, seed=args.seed, no_cache=args.no_cache, out=args.out)
        if args.command == "cube":
            return _cube(args)
        if args.command == "table2":
            from taichi_gcm.cli.table2 import run as table2
            return table2(args, _out_dir)
        if args.command == "study":
            return _study(args)
        if args.command == "calibrate":
            return _calibrate(args)
        if args.command == "envelope":
            from taichi_gcm.cli.envelope import run as envelope
            return envelope(args)
        if args.command == "stability":
            return _stability(args)
        if args.command == "resume":
            return _resume(args)
        return _run(args)
    except InputError as exc:
        print(f"taichi-gcm: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("taichi-gcm: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except MemoryError:                                      # past the estimate (memory.check_scene_memory)
        print("taichi-gcm: run failed: out of memory", file=sys.stderr)
        return EXIT_FAIL
    except GcmError as exc:
        from taichi_gcm.errors import Interrupted
        print(f"taichi-gcm: {'interrupted' if isinstance(exc, Interrupted) else 'run failed'}: {exc}",
              file=sys.stderr)
        return EXIT_INTERRUPTED if isinstance(exc, Interrupted) else EXIT_FAIL
    finally:
        provenance.reset_command(recorded)


def _render(argv) -> int:
    try:
        from taichi_gcm.cli.render import main as render_main
    except ImportError as exc:                               # pragma: no cover
        print(f"taichi-gcm: error: the render layer is not installed ({exc})", file=sys.stderr)
        return EXIT_FAIL
    try:
        return render_main(argv)
    except InputError as exc:                                # bad input: one line, exit 2, as for the rest
        print(f"taichi-gcm render: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


def _run(args) -> int:
    from taichi_gcm.api import default_run_dir, run_in_dir
    from taichi_gcm.runner.request import RunRequest
    if args.assembly and args.specimen:
        raise InputError("give either --assembly or --specimen, not both")
    request = RunRequest(test=args.test, params=args.params, assembly=args.assembly or args.specimen,
                         confinement_MPa=args.confinement, layout=args.layout,
                         cracked_contact=args.cracked_contact, contact_order=args.contact_order, rate=args.rate,
                         alpha=args.alpha, stop_fraction=args.stop_fraction, max_strain=args.max_strain,
                         max_steps=args.max_steps, record_every=args.record_every,
                         allow_fast_rate=args.allow_fast_rate, membrane=args.membrane,
                         rate_control=args.rate_control, energy=args.energy, iso_settle=args.iso_settle)
    out = _out_dir(args.out) if args.out is not None else default_run_dir(args.test, args.params)
    # one implementation with taichi_gcm.run_test: every input checked before Taichi or genesis
    result = run_in_dir(request, out, arch=args.arch, threads=args.threads, progress=not args.no_progress,
                        checkpoint_every=args.checkpoint_every, snapshot_every=args.snapshot_every,
                        overwrite=args.overwrite)
    return _report(args, out, result, f"{args.test} {request.params}")


def _out_dir(text: str, flag: str = "--out") -> Path:
    if not text.strip():
        raise InputError(f"{flag} is empty: give a directory")
    return Path(text)


def _resume(args) -> int:
    from taichi_gcm.engine.backend import check_threads
    from taichi_gcm.runner.request import check_resume_dir, recorded_threads, resume_run
    from taichi_gcm.rundir.lock import locked
    check_threads(args.threads)
    out = check_resume_dir(args.run_dir)
    with locked(out, note="resume"):                        # refused while another process writes it
        from taichi_gcm.engine.backend import env_threads, init
        threads = args.threads
        if threads is None and env_threads() is None and args.arch == "cpu":
            threads = recorded_threads(out)                 # the run's own, not this machine's default
            if threads is not None and not args.no_progress:
                print(f"taichi-gcm: {threads} CPU thread(s), as the run was (--threads to change)", file=sys.stderr)
        init(arch=args.arch, threads=threads)
        result = resume_run(out, progress=not args.no_progress,
                            say=lambda line: print(f"taichi-gcm: {line}", file=sys.stderr),
                            stop=dict(stop_fraction=args.stop_fraction, max_strain=args.max_strain,
                                      max_steps=args.max_steps))
    return _report(args, out, result, f"{result['test']} {result['params']}")


def _report(args, out: Path, result: dict, what: str) -> int:
    if not args.no_render:
        _crack_map(out)
    keys = ("E_GPa", "nu", "peak_MPa", "sigma_t_MPa", "cracks_tension", "cracks_shear", "steps", "wall_s")
    summary = ", ".join(f"{k}={result[k]:.4g}" if isinstance(result.get(k), float) else f"{k}={result.get(k)}"
                        for k in keys if k in result)
    print(f"{what} on {result['assembly']}: {summary}")
    print(f"wrote {out}/result.json, history.csv, cracks.csv"
          + ("" if args.no_render else ", crack_map.png, crack_map_peak.png"))
    return EXIT_OK


def _calibrate(args) -> int:
    from taichi_gcm.cli.calibrate import settings_from
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.studies.calibrate import run_calibration
    s = settings_from(args)
    out = check_out_dir(_out_dir(args.out))
    run_calibration(s, out, workers=args.workers, scheduler=args.scheduler, threads=args.threads,
                    overwrite=args.overwrite, batch=args.batch)
    print((out / "calibration.md").read_text())
    return EXIT_OK


def _study(args) -> int:
    from taichi_gcm.studies.study import StudySettings, run_study
    if args.redraw is not None:
        return _study_redraw(args)
    extra = tuple(a.strip() for a in args.resolutions.split(",") if a.strip())
    s = StudySettings(params=args.params, assembly=args.assembly, disc=args.disc, assemblies=extra)
    if args.quick:
        s = StudySettings(params=args.params, assembly=args.assembly, disc=args.disc, assemblies=extra,
                          rates=(4.0, 2.0, 1.0), layouts=("pcm", "gcm5"), alphas=(0.7,),
                          reference=dict(rate=0.5, layout="gcm5"))
    s = _study_overrides(s, args)
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.studies.study import check_study
    check_study(s)                                          # every run's inputs, before --out is made
    check_out_dir(_out_dir(args.out))
    study = run_study(s, _out_dir(args.out), overwrite=args.overwrite)
    return _study_written(study, args.out)


def _study_written(study: dict, out) -> int:
    """study.png beside the study.json and study.md in ``out`` (where the render layer is
    installed); study.md to stdout."""
    try:
        from taichi_gcm.render.study_plot import plot_study
        plot_study(study, Path(out) / "study.png")
    except ImportError:                                      # pragma: no cover
        pass
    print((Path(out) / "study.md").read_text())
    return EXIT_OK


def _study_redraw(args) -> int:
    """``study --redraw STUDY_JSON``: the analysis and the plot again, from measured rows."""
    from taichi_gcm.studies.study_report import reanalyse
    source = Path(args.redraw)
    if not source.is_file():
        raise InputError(f"--redraw: no study.json at {source}")
    try:
        study = reanalyse(source, _out_dir(args.out))
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"--redraw: {source} is not a study.json ({type(exc).__name__}: {exc})") from None
    return _study_written(study, args.out)


def _study_overrides(s, args):
    """The study's knob values from --rates/--layouts/--alphas/--base-rate/--reference."""
    from dataclasses import replace

    from taichi_gcm.engine.layouts import parse_layout as parse

    def parse_layout(text, flag="--layouts"):
        try:
            return parse(text)
        except InputError as exc:
            raise InputError(f"{flag}: {exc}") from None

    def numbers(text, flag):
        try:
            values = tuple(float(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise InputError(f"{flag}: expected comma-separated numbers, got {text!r}") from None
        if any(not (v > 0) for v in values):
            raise InputError(f"{flag}: every value must be > 0, got {text!r}")
        return values

    over = {}
    if args.rates is not None:
        over["rates"] = numbers(args.rates, "--rates")
    if args.alphas is not None:
        over["alphas"] = numbers(args.alphas, "--alphas")
        if any(a >= 1 for a in over["alphas"]):
            raise InputError(f"--alphas: damping must be in (0, 1), got {args.alphas!r}")
    if args.layouts is not None:
        over["layouts"] = tuple(l.strip() for l in args.layouts.split(";") if l.strip())
        for layout in over["layouts"]:
            parse_layout(layout)
    if getattr(args, "rate_controls", None) is not None:
        from taichi_gcm.labtests.loading import FIXED, RATE_CONTROLS
        over["rate_controls"] = tuple(c.strip() for c in args.rate_controls.split(",") if c.strip())
        bad = [c for c in over["rate_controls"] if c not in RATE_CONTROLS or c == FIXED]
        if bad:
            raise InputError(f"--rate-controls: {', '.join(map(repr, bad))}: use "
                             f"{', '.join(c for c in RATE_CONTROLS if c != FIXED)} (the fixed rate is always studied)")
    if args.base_rate is not None:
        over["base_rate"] = args.base_rate
    if args.reference is not None:
        rate, _, layout = args.reference.partition(":")
        parse_layout(layout, "--reference")
        over["reference"] = dict(rate=numbers(rate, "--reference")[0], layout=layout)
    return replace(s, **over)


def _stability(args) -> int:
    from taichi_gcm.verification.suite import run_suite, table
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.verification.suite import CASES
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in cases if c not in CASES]
    if unknown or (args.cases.strip() and not cases):
        raise InputError(f"--cases: unknown case(s) {', '.join(unknown) or '(none named)'}; known: {', '.join(CASES)}")
    check_out_dir(_out_dir(args.out))
    rows = run_suite(cases, size=args.size, out_dir=args.out,
                     echo=lambda r: print(table([r]).splitlines()[1], flush=True))
    print(table(rows))
    print(f"wrote {args.out}/stability.json, stability.md")
    return EXIT_OK if all(r["ok"] for r in rows) else EXIT_FAIL


def _cube(args) -> int:
    from taichi_gcm.runner.request import resolve_material
    from taichi_gcm.verification.cube import check_cube, run_cube_compression
    material = resolve_material(args.params)
    check_cube(args.n_side, args.layout, args.out)
    res = run_cube_compression(material, n_side=args.n_side, steps=args.steps,
                               rate=args.rate, layout=args.layout, out_dir=args.out)
    print(f"cube {args.n_side}^3: {res['n_particles']} particles, {res['n_bonds']} bonds, {res['steps']} steps, "
          f"apparent modulus {res['apparent_modulus_GPa']:.4g} GPa, final stress {res['final_stress_MPa']:.4g} MPa"
          + (f"; wrote {args.out}" if args.out else ""))
    return EXIT_OK


def _crack_map(out: Path) -> None:
    from taichi_gcm.api import write_crack_maps
    try:
        write_crack_maps(out)                # crack_map.png, crack_map_peak.png (where it failed)
    except ImportError as exc:                               # pragma: no cover
        print(f"taichi-gcm: warning: no crack map, render layer unavailable ({exc})", file=sys.stderr)


if __name__ == "__main__":                                   # pragma: no cover
    sys.exit(main())
