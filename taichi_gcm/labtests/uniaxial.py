"""Uniaxial compression (paper section 3): a cylinder between two platens, the top one
moving down at the paper's 0.25e-8 m per step, lateral strain from particle displacements."""
from taichi_gcm.labtests.base import LabTest

UNIAXIAL = LabTest(name="uniaxial", specimen="cylinder", rate=0.25e-8, max_strain=0.02)
