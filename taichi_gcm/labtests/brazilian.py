"""Brazilian (indirect tension) test (paper section 3): a disc of axis y loaded along z
between platens at the paper's 0.75e-9 m per step (by default with adaptive loading: fast while
the disc is quiet, the paper's rate from its first crack; a fixed 2x or 4x rate missed issue 15's
bounds on the disc's crack count at the peak, docs/performance.md); sigma_t = 2 P / (pi D t) at
the peak load. The disc carries no strain gauges and has no section to correct (history.csv's
gauge and corrected-stress columns hold NaN)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taichi_gcm.labtests.measure import brazilian_strength
from taichi_gcm.labtests.base import LabTest


@dataclass(frozen=True)
class Brazilian(LabTest):
    def measure(self, disp, load, gap0, geometry, lateral):
        """Strain = platen displacement / D; 'stress' = the splitting stress of the load."""
        d = geometry["diameter"]
        return disp / d, brazilian_strength(load, d, geometry["thickness"]), 0.0

    def corrected_stress(self, load, geometry, lateral):
        """No section to correct: NaN (history.csv's column is not measured)."""
        return math.nan

    def results(self, strain, stress, lateral, load_N, confinement, columns=None):
        ipk = int(np.argmax(stress))
        return dict(sigma_t_MPa=float(stress[ipk] / 1e6), peak_load_N=float(load_N[ipk]))


BRAZILIAN = Brazilian(name="brazilian", specimen="disc", rate=0.75e-9, max_strain=0.02,
                      assembly_prefix="brazilian-", strength_key="sigma_t_MPa", strength_label="sigma_t",
                      curve="load_N", curve_label="platen load [N]", plot="load_displacement",
                      envelope=False, gauges=False, default_rate_control="adaptive")
