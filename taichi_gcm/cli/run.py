"""``taichi-gcm run``: one lab test into a run directory. Its options are the run settings'
record (labtests.settings.SETTINGS), each with its unit and default; the library checks the
values (``api.run_in_dir``), this module only reads them."""
from __future__ import annotations

import sys
from pathlib import Path

from taichi_gcm.cli.common import EXIT_OK, add_setting, out_dir
from taichi_gcm.errors import InputError
from taichi_gcm.labtests import LAB_TESTS


def add_arguments(p) -> None:
    from taichi_gcm.labtests import settings as run_settings
    p.add_argument("test", choices=tuple(LAB_TESTS))
    for s in run_settings.settings():
        add_setting(p, s)
    p.add_argument("--specimen", help="a specimen .toml file (same as --assembly FILE.toml)")
    p.add_argument("--out", default=None, help="run directory (default runs/<test>-<params>)")


def run(args) -> int:
    from taichi_gcm.api import default_run_dir, run_in_dir
    from taichi_gcm.labtests import settings as run_settings
    from taichi_gcm.runner.request import RunRequest
    if args.assembly and args.specimen:
        raise InputError("give either --assembly or --specimen, not both")
    values = {s.name: getattr(args, s.name) for s in run_settings.settings()}
    values["assembly"] = args.assembly or args.specimen
    request = RunRequest(test=args.test, **{s.name: values[s.name] for s in run_settings.settings("request")})
    out = out_dir(args.out) if args.out is not None else default_run_dir(args.test, args.params)
    # one implementation with taichi_gcm.run_test: every input checked before Taichi or genesis
    result = run_in_dir(request, out, **{s.name: values[s.name] for s in run_settings.settings() if s.where != "request"})
    return report(args, out, result, f"{args.test} {request.params}")


def report(args, out: Path, result: dict, what: str) -> int:
    """The crack maps (unless --no-render) and the run's summary on stdout."""
    if args.render:
        crack_map(out)
    keys = ("E_GPa", "nu", "peak_MPa", "sigma_t_MPa", "cracks_tension", "cracks_shear", "steps", "wall_s")
    summary = ", ".join(f"{k}={result[k]:.4g}" if isinstance(result.get(k), float) else f"{k}={result.get(k)}"
                        for k in keys if k in result)
    print(f"{what} on {result['assembly']}: {summary}")
    print(f"wrote {out}/result.json, history.csv, cracks.csv"
          + (", crack_map.png, crack_map_peak.png" if args.render else ""))
    return EXIT_OK


def crack_map(out: Path) -> None:
    from taichi_gcm.api import write_crack_maps
    try:
        write_crack_maps(out)                # crack_map.png, crack_map_peak.png (where it failed)
    except ImportError as exc:                               # pragma: no cover
        print(f"taichi-gcm: warning: no crack map, render layer unavailable ({exc})", file=sys.stderr)
