"""The ``taichi-gcm`` command: one module per command in this package (argparse lives in these
modules only; the library does the work and checks the values).

    taichi-gcm run uniaxial|triaxial|brazilian [--assembly NAME|FILE] [--params GCM-A1] ...
    taichi-gcm resume RUN_DIR                (continue from the newest intact checkpoint)
    taichi-gcm genesis [NAME|FILE.toml|FILE.npz] [--seed N] [--no-cache] [--out FILE.npz]
    taichi-gcm render RUN_DIR [...]          (taichi-gcm render --help)
    taichi-gcm table2 [--sets GCM-A1,...] [--out DIR] [--workers N] [--scheduler ADDRESS]
    taichi-gcm calibrate [--base GCM-S3] [--free E_c,...] [--E 69] ... [--max-runs N] [--out DIR]
    taichi-gcm envelope RUN_DIR... [--json F] [--plot F.png]
    taichi-gcm study [--quick] [--rates 8,4,2] ... [--out DIR]
    taichi-gcm stability [--cases moduli,...] [--size small|large] [--out DIR]
    taichi-gcm cube [--n-side 6] [--steps 2000] [--out DIR]

``COMMANDS`` is the table: a command's name, its module (``add_arguments(parser)``,
``run(args) -> exit code``; a ``raw`` command takes its arguments itself, ``run_argv(argv)``)
and its one line of help. The options of ``run`` and ``resume`` are the run settings' record
(labtests.settings); an error about a setting names its flag (``--max-steps``).

Exit codes: 0 success; 2 bad input or usage (one line on stderr, no traceback);
1 a run that failed for another reason; 130 interrupted.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import import_module

from taichi_gcm import __version__
from taichi_gcm.cli.common import EXIT_FAIL, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, Parser  # noqa: F401 (the codes)
from taichi_gcm.errors import GcmError, InputError, SettingError


@dataclass(frozen=True)
class Command:
    """A command of ``taichi-gcm``: its name, module (under taichi_gcm.cli) and help line."""

    name: str
    module: str
    help: str
    raw: bool = False            # takes its own arguments (run_argv)

    def load(self):
        return import_module(f"taichi_gcm.cli.{self.module}")


COMMANDS: tuple[Command, ...] = (
    Command("run", "run", "run a laboratory test and write a run directory"),
    Command("resume", "resume", "continue a run from its newest intact checkpoint"),
    Command("genesis", "genesis", "make (or load from cache) an assembly and print its statistics"),
    Command("render", "render", "render a run directory (taichi-gcm render --help)", raw=True),
    Command("table2", "table2", "the Table 2 campaign: uniaxial, triaxial set and Brazilian per set"),
    Command("calibrate", "calibrate", "micro-parameters from macro targets (calibration.json/md)"),
    Command("envelope", "envelope", "strength envelope of finished runs: Mohr-Coulomb, interval angles, "
            "Hoek-Brown, sigma_t"),
    Command("study", "study", "error against run time over rate, layout, damping, resolution"),
    Command("stability", "stability", "stiff and extreme cases in both modes (stability.json/md)"),
    Command("cube", "cube", "compress a small bonded cube between boundary particle layers"),
)
BY_NAME = {c.name: c for c in COMMANDS}


def build_parser() -> Parser:
    p = Parser(prog="taichi-gcm", description="Bonded-particle rock fracture with the 3D-GCM contact model")
    p.add_argument("--version", action="version", version=f"taichi-gcm {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=Parser)
    for c in COMMANDS:
        parser = sub.add_parser(c.name, help=c.help, add_help=not c.raw)
        if not c.raw:
            c.load().add_arguments(parser)
    return p


def message(exc: InputError) -> str:
    """An InputError's line: a setting named by its flag (labtests.settings.flag_of)."""
    if isinstance(exc, SettingError):
        from taichi_gcm.labtests.settings import flag_of
        return exc.spelled(flag_of)
    return str(exc)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in BY_NAME and BY_NAME[argv[0]].raw:
        return _raw(BY_NAME[argv[0]], argv[1:])
    from taichi_gcm.rundir import provenance
    recorded = provenance.set_command(["taichi-gcm", *argv])    # result.json's provenance.command
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise InputError(f"give a command: {', '.join(c.name for c in COMMANDS)} "
                             "(taichi-gcm --help lists them)")
        return BY_NAME[args.command].load().run(args)
    except InputError as exc:
        print(f"taichi-gcm: error: {message(exc)}", file=sys.stderr)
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


def _raw(command: Command, argv) -> int:
    try:
        module = command.load()
    except ImportError as exc:                               # pragma: no cover
        print(f"taichi-gcm: error: the {command.name} layer is not installed ({exc})", file=sys.stderr)
        return EXIT_FAIL
    return module.run_argv(argv)


if __name__ == "__main__":                                   # pragma: no cover
    sys.exit(main())
