"""The confinement each membrane ring holds (membrane.csv: held / target per ring) at given axial
strains, and its statistics from a strain on (docs/failure.md, issue 16 item 2).

    python tools/membrane_rings.py runs/tri40-follow-6pct [--at 2,3,4,5,6] [--from 2]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--at", default="2,3,4,5,6", help="axial strains [%%] of the table rows")
    ap.add_argument("--from", dest="start", type=float, default=2.0, help="statistics over records from this strain [%%]")
    a = ap.parse_args(argv)
    path = Path(a.run_dir) / "membrane.csv"
    if not path.is_file():
        print(f"{path}: no membrane.csv (not a triaxial run?)", file=sys.stderr)
        return 2
    data = np.genfromtxt(path, delimiter=",", names=True)
    rings = [n for n in data.dtype.names if n.startswith("ring_")]
    eps = 100 * data["axial_strain"]
    ratio = np.column_stack([data[n] for n in rings])
    print("| strain | " + " | ".join(f"r{n.split('_')[1]}" for n in rings) + " |")
    print("|---|" + "---|" * len(rings))
    for target in (float(x) for x in a.at.split(",")):
        i = int(np.argmin(np.abs(eps - target)))
        if abs(eps[i] - target) > 0.05:
            continue
        print(f"| {target:g} % | " + " | ".join(f"{v:.3f}" for v in ratio[i]) + " |")
    sel = eps >= a.start
    worst = np.max(np.abs(ratio[sel] - 1), axis=1)
    print(f"\nrecords from {a.start:g} %: {sel.sum():,}; median worst ring {100 * np.median(worst):.2f} % off; "
          f"within 2 %: {100 * np.mean(worst <= 0.02):.0f} % of records, within 5 %: {100 * np.mean(worst <= 0.05):.0f} %; "
          f"largest {100 * worst.max():.0f} %; strain reached {eps.max():.2f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
