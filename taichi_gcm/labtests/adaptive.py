"""Adaptive quasi-static loading (issue 15): the platen fast while the specimen is elastic
and quiet, the converged rate once it cracks.

Most steps of a lab test at the paper's rate are spent on the elastic ramp (on ``small``,
GCM-A1: the first crack at ~0.2% axial strain of a ~0.4% peak strain), where the
error-against-run-time study (docs/study.md) finds E unchanged to 0.05% at 8x the rate. The
controller reads what a record measures, no schedule tuned to one test:

* a quiet record (no new crack, and the two platens' reactions agree within
  ``imbalance``: the specimen is in equilibrium with its load) lets the speed grow by
  ``growth`` per record, up to ``max_multiple`` times the base rate;
* a mismatch of the platen reactions above ``imbalance`` (the loading outruns the
  specimen) lowers it by the same factor (not below the base rate);
* the first new crack drops it to the base rate for the rest of the test (``latched``): the
  failure process always runs at the converged rate.

The speed starts at the base rate. Pure Python: the driver calls ``next`` once per record and
checkpoints its two numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

from taichi_gcm.errors import InputError


@dataclass(frozen=True)
class AdaptiveRate:
    """max_multiple : fastest platen speed, as a multiple of the base rate
    growth       : speed factor per quiet record (and the cut per unbalanced one)
    imbalance    : |F_top - F_bottom| / mean above which a record is unbalanced"""

    max_multiple: float = 8.0
    growth: float = 1.25
    imbalance: float = 0.02

    def validate(self) -> None:
        if not (self.max_multiple >= 1.0):
            raise InputError(f"adaptive rate: max_multiple must be >= 1, got {self.max_multiple}")
        if not (self.growth > 1.0):
            raise InputError(f"adaptive rate: growth must be > 1, got {self.growth}")
        if not (self.imbalance > 0.0):
            raise InputError(f"adaptive rate: imbalance must be > 0, got {self.imbalance}")

    def next(self, multiple: float, latched: bool, new_cracks: int, top_force: float,
             bottom_force: float) -> tuple[float, bool]:
        """(multiple, latched) for the next record from this record's new cracks and the two
        platens' reactions [N]."""
        if latched or new_cracks > 0:
            return 1.0, True
        mean = 0.5 * (abs(top_force) + abs(bottom_force))
        mismatch = abs(top_force - bottom_force) / mean if mean > 0 else 0.0
        if mismatch > self.imbalance:
            return max(1.0, multiple / self.growth), False
        return min(self.max_multiple, multiple * self.growth), False
