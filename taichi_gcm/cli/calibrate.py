"""The ``taichi-gcm calibrate`` command line: its flags and the CalibrationSettings they make
(argparse lives in the CLI modules only; cli/__init__.py dispatches here, studies/calibrate.py does the work)."""
from __future__ import annotations

from taichi_gcm.cli.common import EXIT_OK, out_dir, positive
from taichi_gcm.engine.schema import CRACKED_CONTACTS
from taichi_gcm.errors import InputError

TARGET_FLAGS = {"E": "--E", "nu": "--nu", "q_u": "--qu", "sigma_t": "--sigma-t", "phi": "--phi", "c": "--c",
                "q_u/sigma_t": "--ratio"}


def add_arguments(cal) -> None:
    """The ``calibrate`` flags."""
    from taichi_gcm.studies.calibrate import CalibrationSettings
    from taichi_gcm.studies.calibrate_space import DEFAULT_FREE, PARAMETERS, TARGETS
    d = CalibrationSettings()
    cal.add_argument("--out", default="runs/calibrate")
    cal.add_argument("--overwrite", action="store_true", help="redo runs whose directory holds a finished run of "
                     "other settings (finished evaluations of the same settings are always reused)")
    cal.add_argument("--base", default=d.base, help="the set the search starts from and whose other parameters it keeps")
    cal.add_argument("--free", default=",".join(DEFAULT_FREE), help="free parameters: " + ", ".join(PARAMETERS))
    cal.add_argument("--bounds", default="", help="NAME=LO:HI,... in file units over the defaults ("
                     + ", ".join(f"{p.name} {p.lo:g}-{p.hi:g}" for p in PARAMETERS.values()) + ")")
    for label, flag in TARGET_FLAGS.items():
        t = TARGETS[label]
        cal.add_argument(flag, dest=f"target_{label}", default="off" if flag == "--ratio" else f"{t.value:g}",
                         metavar="VALUE[:TOL]", help=f"target {label} [{t.unit or '-'}] or off (tolerance {t.tolerance:g})")
    cal.add_argument("--assembly", default=d.assembly, help="cylinder of every evaluation")
    cal.add_argument("--disc", default=d.disc, help="Brazilian disc of every evaluation")
    cal.add_argument("--confinements", default="10,40", help="triaxial confinements, MPa ('' for none)")
    cal.add_argument("--rate", type=positive(float, "--rate"), default=d.rate,
                     help="platen speed of the cylinder tests, m per step (default: each test's default rate "
                     "for the set, as table2: the paper's for a softening-law set)")
    cal.add_argument("--brazilian-rate", type=positive(float, "--brazilian-rate"), default=d.brazilian_rate,
                     help="platen speed of the Brazilian test, m per step (default: its default rate for the set)")
    cal.add_argument("--stop-fraction", type=float, default=d.stop_fraction, help="stop below this fraction of peak")
    cal.add_argument("--max-steps", type=positive(int, "--max-steps"), default=None, help="step cap per run")
    cal.add_argument("--layout", default=d.layout)
    cal.add_argument("--cracked-contact", default=d.cracked_contact, choices=CRACKED_CONTACTS)
    cal.add_argument("--max-runs", type=positive(int, "--max-runs"), default=d.max_runs,
                     help="lab-test runs at most, reused ones and the sensitivity included")
    cal.add_argument("--initial", type=int, default=0, help="Latin-hypercube points before the local search")
    cal.add_argument("--step", type=positive(float, "--step"), default=d.step,
                     help="finite-difference step, a fraction of each bound range")
    cal.add_argument("--seed", type=int, default=0)
    cal.add_argument("--no-sensitivity", action="store_true", help="no sensitivity at the best point")
    cal.add_argument("--verify", action="append", default=[], help="run the best set on CYLINDER[,DISC], e.g. "
                     "coarse (repeat for several)")
    cal.add_argument("--verify-confinements", default=None, help="triaxials of --verify, MPa (default the "
                     "calibration's, or 10,40 if it has none)")
    cal.add_argument("--workers", type=positive(int, "--workers"), default=1)
    cal.add_argument("--threads", type=positive(int, "--threads"), default=None, help="Taichi threads per run")
    cal.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    cal.add_argument("--batch", type=positive(int, "--batch"), default=1,
                     help="step an evaluation's runs that can share a kernel together (its uniaxial and "
                     "Brazilian tests; its triaxials), the same numbers as alone; for a GPU (docs/performance.md)")


def _mpa(text: str, flag: str) -> tuple:
    try:
        return tuple(float(c) for c in text.split(",") if c.strip())
    except ValueError:
        raise InputError(f"{flag} must be numbers in MPa separated by commas, got {text!r}") from None


def settings_from(args):
    """The CalibrationSettings of parsed ``calibrate`` arguments (targets, bounds, confinements
    parsed here; every value checked by calibrate.check_calibration)."""
    from taichi_gcm.studies.calibrate import CalibrationSettings
    from taichi_gcm.studies.calibrate_space import parse_bounds, parse_target
    verify_confinements = (None if args.verify_confinements is None
                           else _mpa(args.verify_confinements, "--verify-confinements"))
    targets = tuple(t for t in (parse_target(label, getattr(args, f"target_{label}")) for label in TARGET_FLAGS) if t)
    bounds = tuple((n, lo, hi) for n, (lo, hi) in parse_bounds(args.bounds).items())
    return CalibrationSettings(base=args.base, free=tuple(n.strip() for n in args.free.split(",") if n.strip()),
                               bounds=bounds, targets=targets, assembly=args.assembly, disc=args.disc,
                               confinements_MPa=_mpa(args.confinements, "--confinements"), rate=args.rate,
                               brazilian_rate=args.brazilian_rate, stop_fraction=args.stop_fraction,
                               layout=args.layout, cracked_contact=args.cracked_contact, max_runs=args.max_runs,
                               initial=args.initial, step=args.step, seed=args.seed,
                               sensitivity=not args.no_sensitivity, verify=tuple(args.verify),
                               max_steps=args.max_steps, verify_confinements=verify_confinements)


def run(args) -> int:
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.studies.calibrate import run_calibration
    s = settings_from(args)
    out = check_out_dir(out_dir(args.out))
    run_calibration(s, out, workers=args.workers, scheduler=args.scheduler, threads=args.threads,
                    overwrite=args.overwrite, batch=args.batch)
    print((out / "calibration.md").read_text())
    return EXIT_OK
