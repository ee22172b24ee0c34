"""Uniaxial compression (paper section 3): a cylinder between two platens, the top one
moving down (the paper's 0.25e-8 m per step; by default 2x that, 5e-9: inside issue 15's bounds
on the paper's coarse and fine cylinders with 51-52 % of the steps; 4x misses them on the fine one,
docs/performance.md), lateral strain from particle displacements."""
from taichi_gcm.labtests.base import LabTest

UNIAXIAL = LabTest(name="uniaxial", specimen="cylinder", rate=0.25e-8, max_strain=0.02, default_rate_multiple=2.0)
