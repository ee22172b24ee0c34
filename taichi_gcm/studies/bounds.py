"""The committed study's error bound for a run's settings (``taichi_gcm/data/study.json``).

Read by whoever asks for a run (the CLI's and the API's ``labtests.request.run_request``, the campaign),
never by the run itself: a run's numbers do not depend on the study. It reads the table only,
so nothing here imports the runs (no import cycle through the study that makes the table).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from taichi_gcm.labtests import lab_test
from taichi_gcm.resources import package_dir

STUDY_FILE = package_dir("taichi_gcm.data") / "study.json"
COARSE_STUDY_FILE = STUDY_FILE.with_name("study-coarse.json")


def study_error_bound(test: str, layout: str, alpha: float, rate: float, assembly: str | None,
                      study_file: Path | None = None) -> dict:
    """What the committed study (taichi_gcm/data/study.json) found for a run's settings: the row with
    the same layout, damping and rate multiple, its errors against the reference, and on
    which specimen the study was made. A setting the study did not cover says so."""
    if study_file is None and assembly in ("coarse", "brazilian-coarse") and COARSE_STUDY_FILE.is_file():
        hit = study_error_bound(test, layout, alpha, rate, assembly, COARSE_STUDY_FILE)
        if hit["status"] == "studied":
            return hit                                # the study made on the run's own specimen
    path = Path(study_file or STUDY_FILE)
    if not path.is_file():
        return dict(status="no committed study", file=str(path))
    try:
        study = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return dict(status=f"unreadable study file: {exc}", file=str(path))
    multiple = rate / lab_test(test).rate
    for row in study.get("rows", []):
        st = row["setting"]
        if (row.get("supported") and st["layout"] == layout and math.isclose(st["alpha"], alpha)
                and math.isclose(st["rate"], multiple, rel_tol=1e-6)):
            return dict(status="studied", study_assembly=st["assembly"], run_assembly=assembly,
                        setting=st, error_vs_reference=row["error_vs_reference"],
                        reference=study["rows"][0]["setting"])
    return dict(status="setting not covered by the study", rate_multiple=multiple, layout=layout, alpha=alpha)
