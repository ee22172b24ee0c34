"""``taichi-gcm resume RUN_DIR``: continue a run from its newest intact checkpoint. Its options
are the run settings a resume takes (labtests.settings: ``resume``): the stop rules and threads
default to the run's own, the backend, progress and crack maps as for ``run``."""
from __future__ import annotations

import sys

from taichi_gcm.cli.common import add_setting


def add_arguments(p) -> None:
    from taichi_gcm.labtests import settings as run_settings
    p.add_argument("run_dir", help="run directory of a run started with --checkpoint-every")
    for s in run_settings.settings():
        if s.resume == "own":
            add_setting(p, s, default=None, help_default="the run's own" + (
                ", from its checkpoint" if s.where == "run" else
                " (only where the run ends changes; resume.log records it)"))
        elif s.resume == "same":
            add_setting(p, s)


def run(args) -> int:
    from taichi_gcm.cli.run import report
    from taichi_gcm.engine.backend import env_threads, init
    from taichi_gcm.labtests import settings as run_settings
    from taichi_gcm.runner.request import STOP_RULES, check_resume_dir, recorded_threads, resume_run
    from taichi_gcm.rundir.lock import locked
    run_settings.check(dict(threads=args.threads))
    out = check_resume_dir(args.run_dir)
    with locked(out, note="resume"):                        # refused while another process writes it
        threads = args.threads
        if threads is None and env_threads() is None and args.arch == "cpu":
            threads = recorded_threads(out)                 # the run's own, not this machine's default
            if threads is not None and args.progress:
                print(f"taichi-gcm: {threads} CPU thread(s), as the run was (--threads to change)", file=sys.stderr)
        init(arch=args.arch, threads=threads)
        result = resume_run(out, progress=args.progress,
                            say=lambda line: print(f"taichi-gcm: {line}", file=sys.stderr),
                            stop={name: getattr(args, name) for name in STOP_RULES})
    return report(args, out, result, f"{result['test']} {result['params']}")
