"""The paper's qualitative findings on a small, fast specimen (the tiny cylinder):

* the bilinear sets (A2) give a higher Poisson's ratio than A1;
* mu = 0 (A3) gives a clearly lower friction angle than A1;
* the point contact (pcm) gives a lower friction angle than gcm5.

Friction angles come from the Mohr-Coulomb line through the uniaxial peak and one
triaxial peak. The paper's findings, with the paper's contact: ``cracked_contact = "bond"``
(with the "surface" default the pcm-gcm5 difference on this tiny cylinder shrinks below the
3 deg asked here: docs/table2.md). Full-size numbers are in docs/table2.md (a command, not a test).
"""
import math

import pytest

from taichi_gcm.materials import parameter_set
from taichi_gcm.labtests.measure import mohr_coulomb
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.run import run_lab_test
from taichi_gcm.runner.scene import SceneSettings, build_scene

RATE = 1e-8
CONFINEMENT = 20e6


_RUNS = {}


def peak(assembly, test, material, layout="gcm5", confinement=0.0):
    """One run's result, computed once per module (the A1 uniaxial serves two tests)."""
    key = (id(assembly), test, material.name, layout, confinement)
    if key not in _RUNS:
        _RUNS[key] = _run(assembly, test, material, layout, confinement)
    return _RUNS[key]


def _run(assembly, test, material, layout, confinement):
    sc = build_scene(test, assembly.x, assembly.r, assembly.edges, assembly.geometry, material,
                     SceneSettings(layout=layout, cracked_contact="bond"))
    return run_lab_test(sc, LoadSettings(rate=RATE, confinement=confinement))


def friction_angle(assembly, material, layout="gcm5"):
    uni = peak(assembly, "uniaxial", material, layout)
    tri = peak(assembly, "triaxial", material, layout, CONFINEMENT)
    return mohr_coulomb([0.0, CONFINEMENT / 1e6], [uni["peak_MPa"], tri["peak_MPa"]])["phi_deg"]


@pytest.fixture(scope="module")
def phi_a1(tiny):
    return friction_angle(tiny, parameter_set("GCM-A1"))


def test_bilinear_set_raises_poisson_ratio(tiny):
    nu_a1 = peak(tiny, "uniaxial", parameter_set("GCM-A1"))["nu"]
    nu_a2 = peak(tiny, "uniaxial", parameter_set("GCM-A2"))["nu"]
    assert nu_a2 > nu_a1 + 0.02


def test_zero_friction_lowers_the_friction_angle(tiny, phi_a1):
    phi_a3 = friction_angle(tiny, parameter_set("GCM-A3"))
    assert phi_a3 < phi_a1 - 5.0


def test_point_contact_lowers_the_friction_angle(tiny, phi_a1):
    phi_pcm = friction_angle(tiny, parameter_set("GCM-A1"), layout="pcm")
    assert phi_pcm < phi_a1 - 3.0
