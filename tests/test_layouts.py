"""Local-point layouts: weights and disc moments against the uniform disc."""
import numpy as np
import pytest

from taichi_gcm.errors import InputError
from taichi_gcm.engine.layouts import disc_moments, gcm5, parse_layout, pcm, rings


@pytest.mark.parametrize("name", ["pcm", "gcm5", "rings(1,3)", "rings(3,8)", "rings:6:12"])
def test_weights_sum_to_one(name):
    lay = parse_layout(name)
    assert lay.shape[1] == 3
    assert np.isclose(lay[:, 2].sum(), 1.0)
    assert np.all(lay[:, 2] > 0)
    assert np.all(np.hypot(lay[:, 0], lay[:, 1]) <= 1.0 + 1e-12)


def test_gcm5_is_1_6_times_the_disc():
    ss, tt, polar = disc_moments(gcm5())
    assert np.isclose(ss, 0.4) and np.isclose(tt, 0.4) and np.isclose(polar, 0.8)
    assert np.isclose(ss / 0.25, 1.6)


def test_pcm_has_no_moment_arm():
    assert disc_moments(pcm()) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("n_rings,per_ring", [(1, 4), (2, 6), (5, 16)])
def test_rings_match_the_uniform_disc(n_rings, per_ring):
    ss, tt, polar = disc_moments(rings(n_rings, per_ring))
    assert np.isclose(ss, 0.25, rtol=1e-12) and np.isclose(tt, 0.25, rtol=1e-12)
    assert np.isclose(polar, 0.5, rtol=1e-12)


@pytest.mark.parametrize("bad", ["pcm2", "rings(0,4)", "rings(2,2)", "", "gcm"])
def test_bad_layout_names_are_refused(bad):
    with pytest.raises(InputError):
        parse_layout(bad)
