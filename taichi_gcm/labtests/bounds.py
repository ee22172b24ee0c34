"""The committed study's error bound for a run's settings (``taichi_gcm/data/study.json``).

Read by whoever asks for a run (the CLI's and the API's ``runner.request.run_request``, the campaign),
never by the run itself: a run's numbers do not depend on the study. It reads the table only,
so nothing here imports the runs (no import cycle through the study that makes the table).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from taichi_gcm.labtests import lab_test
from taichi_gcm.labtests.loading import FIXED
from taichi_gcm.resources import package_dir

STUDY_FILE = package_dir("taichi_gcm.data") / "study.json"
COARSE_STUDY_FILE = STUDY_FILE.with_name("study-coarse.json")


def study_error_bound(test: str, layout: str, alpha: float, rate: float, assembly: str | None,
                      study_file: Path | None = None, rate_control: str = FIXED) -> dict:
    """What the committed study (taichi_gcm/data/study.json) found for a run's settings: the row with
    the same layout, damping, rate multiple and rate control, its errors against its own reference
    (``error_vs_own_reference``: numerical for a rate or damping, a model difference for a layout;
    ``studies.study_report``) and against the study's named reference, and on which specimen the
    study was made. A setting the study did not cover says so."""
    if study_file is None and assembly in ("coarse", "brazilian-coarse") and COARSE_STUDY_FILE.is_file():
        hit = study_error_bound(test, layout, alpha, rate, assembly, COARSE_STUDY_FILE, rate_control)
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
    hits = [row for row in study.get("rows", [])
            if (row.get("supported") and row["setting"]["layout"] == layout
                and math.isclose(row["setting"]["alpha"], alpha)
                and math.isclose(row["setting"]["rate"], multiple, rel_tol=1e-6)
                and row["setting"].get("rate_control", FIXED) == rate_control)]
    if hits:                          # the named reference row has no own reference: a knob's row first
        row = next((r for r in hits if "error_vs_own_reference" in r), hits[0])
        own = {k: row[k] for k in ("error_vs_own_reference", "own_reference", "error_kind") if k in row}
        return dict(status="studied", study_assembly=row["setting"]["assembly"], run_assembly=assembly,
                    setting=row["setting"], **own, error_vs_reference=row["error_vs_reference"],
                    reference=study["rows"][0]["setting"])
    return dict(status="setting not covered by the study", rate_multiple=multiple, layout=layout, alpha=alpha,
                rate_control=rate_control)
