"""The laboratory tests, one record each (paper section 3, SPEC §5).

A :class:`LabTest` says everything that differs between test kinds: the specimen it needs,
the walls it adds, the paper's loading rate, the strain cap, what a record measures, which
fields its result adds and how the renderer labels it. The scene builder, the protocol, the
campaign, the study, the CLI and the renderer all read the record; none of them switches on
the test's name. A new test kind is one file plus one line below.

Importing this package loads NumPy only (the renderer reads it too).
"""
from __future__ import annotations

from taichi_gcm.errors import InputError
from taichi_gcm.labtests.base import LabTest
from taichi_gcm.labtests.brazilian import BRAZILIAN
from taichi_gcm.labtests.triaxial import TRIAXIAL
from taichi_gcm.labtests.uniaxial import UNIAXIAL

LAB_TESTS: dict[str, LabTest] = {t.name: t for t in (UNIAXIAL, TRIAXIAL, BRAZILIAN)}


def lab_test(name) -> LabTest:
    """The record of a test kind by name (a LabTest passes through)."""
    if isinstance(name, LabTest):
        return name
    try:
        return LAB_TESTS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown test {name!r}; use one of {', '.join(LAB_TESTS)}") from None


def peak_reached(res: dict) -> bool:
    """Whether a run's largest stress is a peak: it stopped post-peak, or a strain cap
    stopped it well after its maximum (a run still hardening at the cap has no peak)."""
    if res.get("status", "post-peak") == "post-peak":
        return True
    cap = res.get("load_settings", {}).get("max_strain")
    return (res.get("status") == "strain cap" and cap is not None
            and res.get("strain_at_peak", cap) < 0.95 * cap)


__all__ = ["BRAZILIAN", "LAB_TESTS", "LabTest", "TRIAXIAL", "UNIAXIAL", "lab_test", "peak_reached"]
