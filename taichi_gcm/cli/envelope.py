"""The ``taichi-gcm envelope`` command line: the strength envelope of finished runs
(``analysis/envelope.py`` does the work; argparse lives in the CLI modules only)."""
from __future__ import annotations

from pathlib import Path

from taichi_gcm.errors import InputError


def add_arguments(env) -> None:
    env.add_argument("runs", nargs="+", help="run directories, or directories of runs (a table2 output)")
    env.add_argument("--json", default=None, help="also write the envelope as JSON to this file")
    env.add_argument("--plot", default=None, help="also draw the peaks and the Mohr-Coulomb line to this PNG")


def run(args) -> int:
    from taichi_gcm.analysis.envelope import envelope, format_markdown, read_results, run_dirs
    from taichi_gcm.rundir.writer import write_json
    env = envelope(read_results(run_dirs(args.runs)))
    if args.json:
        write_json(Path(args.json), env)
    if args.plot:
        if "mohr_coulomb" not in env:
            raise InputError("--plot needs peaks at two or more confinements")
        from taichi_gcm.render import plot_envelope
        plot_envelope([(p["sigma3_MPa"], p["sigma1_MPa"]) for p in env["points"]], None, Path(args.plot))
    print(format_markdown(env), end="")
    return 0
