"""Strain gauges on the specimen and the area-corrected axial stress (issue 16 items 2 and 6):
closed forms on host arrays, no Taichi."""
import math

import numpy as np
import pytest

from taichi_gcm.errors import GcmError
from taichi_gcm.labtests import BRAZILIAN, TRIAXIAL, UNIAXIAL
from taichi_gcm.labtests.measure import area_corrected_stress, gauge_sets, gauge_strains


def affine(x, axial, radial, z_fixed=0.0):
    """Positions shortened by ``axial`` along z about ``z_fixed`` and stretched by ``radial``
    about the axis (compression positive axial, expansion positive radial)."""
    y = np.array(x, float)
    y[:, :2] *= 1.0 + radial
    y[:, 2] = z_fixed + (y[:, 2] - z_fixed) * (1.0 - axial)
    return y


@pytest.mark.parametrize("axial, radial, z_fixed", [(2e-3, 4e-4, 0.0), (0.03, 0.012, 0.013), (-1e-3, -2e-4, 0.02)])
def test_gauges_read_an_affine_deformation_exactly(tiny, axial, radial, z_fixed):
    sets = gauge_sets(tiny.x, tiny.r)
    ref = tiny.x + [0.0, 0.0, 3e-4]                               # the reference is any configuration
    g_axial, g_lateral = gauge_strains(sets, ref, affine(ref, axial, radial, z_fixed))
    assert g_axial == pytest.approx(axial, rel=1e-10)
    assert g_lateral == pytest.approx(-radial, rel=1e-10)         # lateral strain: compression positive


def test_gauges_are_blind_to_a_rigid_axial_shift_and_read_from_the_reference(tiny):
    sets = gauge_sets(tiny.x, tiny.r)
    ref = affine(tiny.x, 1e-3, 2e-4)                              # e.g. after the isotropic stage
    assert gauge_strains(sets, ref, ref + [0.0, 0.0, 5e-4]) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert gauge_strains(sets, ref, affine(ref, 5e-3, 1e-3))[0] == pytest.approx(5e-3, rel=1e-10)


def test_gauge_sets_are_end_slabs_off_the_platens_and_a_mid_height_outer_ring(tiny):
    x, r = tiny.x, tiny.r
    sets = gauge_sets(x, r)
    z_low, z_high = np.min(x[:, 2] - r), np.max(x[:, 2] + r)
    height, d = z_high - z_low, 2 * np.mean(r)
    z = x[:, 2]
    assert np.all((z[sets["bottom"]] >= z_low + d) & (z[sets["bottom"]] <= z_low + 0.2 * height))
    assert np.all((z[sets["top"]] <= z_high - d) & (z[sets["top"]] >= z_high - 0.2 * height))
    ring = sets["ring"]
    assert np.all(np.abs(z[ring] - 0.5 * (z_low + z_high)) <= 0.1 * height)
    surface = np.max(np.hypot(x[:, 0], x[:, 1]) + r)
    assert np.all(np.hypot(x[ring, 0], x[ring, 1]) + r[ring] >= surface - d)
    assert min(len(v) for v in sets.values()) >= 10
    with pytest.raises(GcmError, match="no particle in the bottom, top"):
        gauge_sets(x[:3], r[:3])


def test_area_corrected_stress_is_the_load_over_the_current_section():
    load, radius = 2.0e4, 0.01
    assert area_corrected_stress(load, radius, 0.0) == pytest.approx(load / (math.pi * radius ** 2), rel=1e-15)
    # a bulging specimen (lateral strain -1 %, compression positive) has a 1.01 R section
    assert area_corrected_stress(load, radius, -0.01) == pytest.approx(load / (math.pi * 0.0101 ** 2), rel=1e-14)
    geom = dict(diameter=0.02, height=0.04)
    assert UNIAXIAL.corrected_stress(load, geom, -0.01) == area_corrected_stress(load, radius, -0.01)
    assert math.isnan(BRAZILIAN.corrected_stress(load, dict(diameter=0.05, thickness=0.02), 0.0))
    assert UNIAXIAL.gauges and TRIAXIAL.gauges and not BRAZILIAN.gauges


def test_results_give_gauge_moduli_and_the_corrected_peak():
    E, nu, sigma3 = 60e9, 0.2, 5e6
    eps = np.linspace(0.0, 3e-3, 61)
    dev = E * eps
    dev[41:] = dev[40] * np.linspace(0.95, 0.5, 20)
    lateral = -nu * eps
    corrected = (dev + sigma3) * 0.98 / 1e6
    corrected[45] = 200.0                                         # the corrected curve's own peak
    columns = dict(gauge_axial_strain=0.8 * eps, gauge_lateral_strain=0.9 * lateral,
                   axial_stress_corrected_MPa=corrected)
    res = TRIAXIAL.results(eps, dev + sigma3, lateral, np.zeros_like(eps), sigma3, columns=columns)
    assert res["E_GPa"] == pytest.approx(60.0, rel=1e-9)
    assert res["E_gauge_GPa"] == pytest.approx(60.0 / 0.8, rel=1e-9)
    assert res["nu_gauge"] == pytest.approx(0.2 * 0.9 / 0.8, rel=1e-9)
    assert res["peak_corrected_MPa"] == 200.0 and res["deviator_peak_corrected_MPa"] == pytest.approx(195.0)
    assert "E_gauge_GPa" not in BRAZILIAN.results(eps, dev, lateral, dev, 0.0, columns=columns)
