"""Gather lab-test run directories into docs/table2.json and the tables of docs/table2.md.

    python tools/table2_docs.py --small runs/table2-small \
        --full runs/coarse-uniaxial-A1 runs/coarse-brazilian-A1 runs/table2-fine-B/* ...

--small: run directories or `taichi-gcm table2` output directories (every finished run in them).
For both, a later run of the same set, test and confinement replaces an earlier one (so a
re-run with other settings can stand in for a campaign's run).
--full (alias --coarse): run directories of the paper's full-size specimens (coarse and fine;
any mix of sets, of uniaxial, triaxial and Brazilian runs, possibly at different rates;
directories without a result.json are skipped). Both are summarised like a campaign (Mohr-Coulomb over the uniaxial and the triaxial
peaks; a run still hardening at its strain cap has no peak and stays out of the fit). Prints the
markdown tables; writes docs/table2.json.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from taichi_gcm.studies.campaign import RESULT_KEYS, CampaignSettings, format_markdown, summarise
from taichi_gcm.runner.request import RunRequest
from taichi_gcm.rundir.reader import finished_runs, read_result
from taichi_gcm.rundir.writer import write_json


def run_dirs(paths: list[str]) -> list[Path]:
    """Finished run directories among ``paths`` (a campaign directory stands for its runs)."""
    return finished_runs(paths)


def run_name(d) -> str:
    """A run's name as table2.json records it: campaign folder / run folder (no machine path)."""
    d = Path(d).resolve()
    return f"{d.parent.name}/{d.name}"


def table_from_runs(dirs: list[str]) -> dict:
    latest = {}
    for d in run_dirs(dirs):
        r = read_result(d, keys=RESULT_KEYS)
        latest[(r["params"], r["test"], r["confinement_MPa"])] = (d, r)
    dirs, results = [d for d, _ in latest.values()], [r for _, r in latest.values()]
    names = sorted({r["params"] for r in results})
    runs = [RunRequest(test=r["test"], params=r["params"], assembly=r["assembly"],
                       confinement_MPa=r["confinement_MPa"], layout=r["layout"], rate=r["rate_m_per_step"])
            for r in results]
    table = summarise(CampaignSettings(sets=tuple(names)), runs, results)
    for name in names:
        table["sets"][name]["runs"] = {f"{r['test']}-{r['confinement_MPa']:g}MPa": dict(
            run=run_name(d), rate_m_per_step=r["rate_m_per_step"], peak_MPa=r["peak_MPa"], steps=r["steps"],
            wall_s=r["wall_s"], status=r["status"]) for d, r in zip(dirs, results) if r["params"] == name}
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", nargs="+", required=True)
    ap.add_argument("--full", "--coarse", dest="full", nargs="+", required=True)
    ap.add_argument("--out", default="docs/table2.json")
    args = ap.parse_args(argv)
    small = table_from_runs(args.small)
    full = table_from_runs(args.full)
    write_json(Path(args.out), dict(full=full, small=small))
    print("## full size\n\n" + format_markdown(full) + "\n## small\n\n" + format_markdown(small))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
