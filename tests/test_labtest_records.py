"""The lab-test records: each kind's rate, specimen and measurements in one place (closed forms)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from taichi_gcm.errors import InputError
from taichi_gcm.labtests import BRAZILIAN, LAB_TESTS, TRIAXIAL, UNIAXIAL, lab_test


def test_registry_names_are_the_records_names():
    assert all(name == t.name for name, t in LAB_TESTS.items())
    assert lab_test("triaxial") is TRIAXIAL and lab_test(BRAZILIAN) is BRAZILIAN
    with pytest.raises(InputError, match="unknown test 'shear'.*uniaxial, triaxial, brazilian"):
        lab_test("shear")


def test_the_papers_rates_and_specimens():
    # paper section 3: 0.25e-8 m per step in compression, 0.75e-9 in the Brazilian test
    assert UNIAXIAL.rate == TRIAXIAL.rate == 0.25e-8 and BRAZILIAN.rate == 0.75e-9
    assert (UNIAXIAL.specimen, TRIAXIAL.specimen, BRAZILIAN.specimen) == ("cylinder", "cylinder", "disc")
    assert [t.name for t in LAB_TESTS.values() if t.membrane] == ["triaxial"]
    assert BRAZILIAN.assembly_for("coarse") == "brazilian-coarse" and UNIAXIAL.assembly_for("fine") == "fine"


def test_compression_record_is_displacement_over_gap_and_load_over_section():
    geom = dict(diameter=0.02, height=0.04)
    strain, stress, lateral = UNIAXIAL.measure(1e-5, 1e4, 0.04, geom, lambda: -1e-4)
    assert strain == pytest.approx(2.5e-4) and lateral == -1e-4
    assert stress == pytest.approx(1e4 / (math.pi * 0.01 ** 2), rel=1e-14)


def test_brazilian_record_is_the_splitting_stress_and_never_asks_for_lateral_strain():
    geom = dict(diameter=0.05, thickness=0.025)
    never = lambda: pytest.fail("the Brazilian test has no lateral strain")   # noqa: E731
    strain, stress, lateral = BRAZILIAN.measure(1e-4, 2e4, 0.05, geom, never)
    assert strain == pytest.approx(2e-3) and lateral == 0.0
    assert stress == pytest.approx(2 * 2e4 / (math.pi * 0.05 * 0.025), rel=1e-14)


def test_compression_results_on_a_linear_elastic_curve():
    E, nu, sigma3 = 60e9, 0.2, 5e6
    eps = np.linspace(0.0, 3e-3, 61)
    dev = E * eps
    dev[41:] = dev[40] * np.linspace(0.95, 0.5, 20)             # post-peak drop after eps = 2e-3
    res = TRIAXIAL.results(eps, dev + sigma3, -nu * eps, np.zeros_like(eps), sigma3)
    assert res["E_GPa"] == pytest.approx(60.0, rel=1e-9) and res["nu"] == pytest.approx(0.2, rel=1e-9)
    assert res["deviator_peak_MPa"] == pytest.approx(E * 2e-3 / 1e6)


def test_brazilian_results_are_the_peak():
    stress = np.array([0.0, 5e6, 9e6, 4e6])
    res = BRAZILIAN.results(np.arange(4.0), stress, np.zeros(4), np.array([0.0, 1.0, 2.0, 3.0]), 0.0)
    assert res == dict(sigma_t_MPa=9.0, peak_load_N=2.0)
