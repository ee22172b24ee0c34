"""``taichi-gcm stability``: stiff and extreme cases in both modes (verification/suite.py)."""
from __future__ import annotations

from taichi_gcm.cli.common import EXIT_FAIL, EXIT_OK, out_dir


def add_arguments(stab) -> None:
    stab.add_argument("--cases", default="", help="comma-separated cases (default all: moduli,radius_ratio,...)")
    stab.add_argument("--size", default="small", choices=("small", "large"))
    stab.add_argument("--out", default="runs/stability")


def run(args) -> int:
    from taichi_gcm.runner.request import check_out_dir
    from taichi_gcm.verification.suite import check_cases, run_suite, table
    cases = check_cases([c.strip() for c in args.cases.split(",") if c.strip()], named=bool(args.cases.strip()))
    check_out_dir(out_dir(args.out))
    rows = run_suite(cases, size=args.size, out_dir=args.out,
                     echo=lambda r: print(table([r]).splitlines()[1], flush=True))
    print(table(rows))
    print(f"wrote {args.out}/stability.json, stability.md")
    return EXIT_OK if all(r["ok"] for r in rows) else EXIT_FAIL
