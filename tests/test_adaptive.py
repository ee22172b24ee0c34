"""The adaptive loading controller (labtests/adaptive.py), as a function of what a record measures."""
import pytest

from taichi_gcm.errors import InputError
from taichi_gcm.labtests.adaptive import AdaptiveRate


def test_quiet_records_speed_up_to_the_cap():
    ctl, m, latched = AdaptiveRate(max_multiple=8.0, growth=2.0), 1.0, False
    seen = []
    for _ in range(5):
        m, latched = ctl.next(m, latched, 0, 100.0, 100.5)
        seen.append(m)
    assert seen == [2.0, 4.0, 8.0, 8.0, 8.0] and not latched


def test_an_unbalanced_record_slows_down_not_below_the_base_rate():
    ctl = AdaptiveRate(growth=2.0, imbalance=0.02)
    assert ctl.next(8.0, False, 0, 100.0, 95.0) == (4.0, False)      # 5% mismatch
    assert ctl.next(1.0, False, 0, 100.0, 50.0) == (1.0, False)


def test_the_first_crack_latches_the_base_rate():
    ctl = AdaptiveRate()
    m, latched = ctl.next(8.0, False, 3, 100.0, 100.0)
    assert (m, latched) == (1.0, True)
    # quiet again later: it stays at the base rate
    assert ctl.next(m, latched, 0, 100.0, 100.0) == (1.0, True)


def test_no_load_yet_is_not_unbalanced():
    assert AdaptiveRate(growth=1.5).next(1.0, False, 0, 0.0, 0.0) == (1.5, False)


@pytest.mark.parametrize("bad", [dict(max_multiple=0.5), dict(growth=1.0), dict(imbalance=0.0)])
def test_impossible_settings_are_refused(bad):
    with pytest.raises(InputError, match="adaptive rate"):
        AdaptiveRate(**bad).validate()
