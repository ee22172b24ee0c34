"""Triaxial compression (paper section 3): the uniaxial test inside a servo-controlled
membrane of planar panels; every wall is first servo-driven to the confining stress
(isotropic stage), then the top platen moves while the panels keep the confinement.

The strain cap is 6%: a confined specimen peaks late (GCM-A1 at 40 MPa on ``small``: 2.6%
strain, and 70% of the peak at 4.4%; at a 2% cap most triaxial runs had no peak,
docs/table2.md). The default rate is 2x the paper's, as the uniaxial test's (inside issue 15's
bounds at 10 MPa on the paper's coarse cylinder, 51 % of the steps; 4x too, 26 %)."""
from taichi_gcm.labtests.base import LabTest

TRIAXIAL = LabTest(name="triaxial", specimen="cylinder", rate=0.25e-8, max_strain=0.06, membrane=True,
                   default_rate_multiple=2.0)
